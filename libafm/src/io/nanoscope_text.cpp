// Bruker (Veeco) Nanoscope Analysis ASCII force export (docs/formats.md, nanoscope-text).
//
//   "\?Force file list"                      <- header lines, each in double quotes; the
//   "\Version: 0x07300000"                      first reads \? where \* is meant
//   "\@Sens. Zsens: V 6.680000 nm/V"
//   "\@Sens. DeflSens: V 36.35000 nm/V"
//   "\Forward vel.: 70.1722"                 <- V/s of the Z piezo (times Zsens: nm/s)
//   "\Spring Constant: 0.07444"
//   "\*Force file list end"
//   Time_s_Ex<TAB>Time_s_Rt<TAB>Calc_Ramp_Ex_nm<TAB>...<TAB>Defl_pN_Rt<TAB>
//   0.000000e+000<TAB>1.151999e+000<TAB>...<TAB>            <- a trailing tab on each row
//
// Column names are QUANTITY_UNIT_SEG or QUANTITY_SEG_UNIT with SEG Ex (extend) or Rt
// (retract). Calc_Ramp grows as the piezo extends toward the sample, so z = +ramp; Defl is
// positive when the cantilever bends up, in repulsion, as ours.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <optional>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "afm/units.hpp"
#include "io/format.hpp"
#include "io/text.hpp"
#include "io/text_rows.hpp"

namespace afm::io::detail {

namespace {

constexpr std::string_view kReader = "Nanoscope text reader";

enum class Role { none, z, deflection, time, height_measured };

struct Column {
  std::string name;
  Role role = Role::none;
  int segment = -1;  // 0 extend, 1 retract, -1 neither
  double factor = 1.0;
  units::Dimension dimension{};
  std::string unit;
};

// Strips the quotes Nanoscope Analysis wraps each header line in.
std::string_view unquote(std::string_view t) {
  t = trim(t);
  if (t.size() >= 2 && t.front() == '"' && t.back() == '"') t = t.substr(1, t.size() - 2);
  return trim(t);
}

bool is_header_start(std::string_view first) {
  first = unquote(first);
  return first == "\\*Force file list" || first == "\\?Force file list";
}

bool is_header_end(std::string_view t) {
  t = unquote(t);
  return t == "\\*Force file list end" || t == "\\*File list end";
}

Column parse_column_name(std::string_view name) {
  Column c;
  c.name = std::string(name);
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= name.size(); ++i) {
    if (i == name.size() || name[i] == '_') {
      parts.emplace_back(name.substr(start, i - start));
      start = i + 1;
    }
  }
  std::string quantity;
  for (const auto& p : parts) {
    if (p == "Ex" || p == "Extend") {
      c.segment = 0;
      continue;
    }
    if (p == "Rt" || p == "Retract") {
      c.segment = 1;
      continue;
    }
    if (c.unit.empty() && !p.empty()) {
      try {
        const units::Unit u = units::parse_unit(p);
        if (u.dimension != units::dim::none) {
          c.unit = p;
          c.factor = u.factor;
          c.dimension = u.dimension;
          continue;
        }
      } catch (const InvalidArgument&) {
        // not a unit: part of the quantity name
      }
    }
    quantity += (quantity.empty() ? "" : "_") + p;
  }
  namespace d = units::dim;
  if ((quantity == "Calc_Ramp" || quantity == "Ramp" || quantity == "Z") && c.dimension == d::length)
    c.role = Role::z;
  else if ((quantity == "ZSensor" || quantity == "Z_Sensor" || quantity == "Height_Sensor") &&
           c.dimension == d::length)
    c.role = Role::height_measured;
  else if (quantity == "Defl" || quantity == "Deflection")
    c.role = Role::deflection;
  else if (quantity == "Time" && c.dimension == d::time)
    c.role = Role::time;
  return c;
}

// A header value such as "V 36.35000 nm/V" (the leading V says the value is a volt-type
// parameter) as SI with the expected dimension.
std::optional<double> sens_value(std::string_view v, const units::Dimension& d) {
  v = trim(v);
  if (v.size() > 2 && (v[0] == 'V' || v[0] == 'S') && v[1] == ' ') v.remove_prefix(2);
  try {
    return units::parse_quantity(v, d, "sensitivity");
  } catch (const InvalidArgument&) {
    return std::nullopt;
  }
}

// "07:32:42 PM Fri Jul 10 2015" -> ("2015-07-10", "19:32:42").
bool parse_date(std::string_view s, std::string& date, std::string& time) {
  std::vector<std::string> w;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && s[i] == ' ') ++i;
    std::size_t j = i;
    while (j < s.size() && s[j] != ' ') ++j;
    if (j > i) w.emplace_back(s.substr(i, j - i));
    i = j;
  }
  if (w.size() != 6 || w[0].size() != 8) return false;
  static constexpr std::array<std::string_view, 12> months = {
      "Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec"};
  int month = 0;
  for (std::size_t k = 0; k < months.size(); ++k)
    if (w[3] == months[k]) month = static_cast<int>(k) + 1;
  int hour = std::atoi(w[0].substr(0, 2).c_str());
  if (month == 0 || hour < 0 || hour > 12 || w[5].size() != 4) return false;
  if (w[1] == "PM" && hour != 12) hour += 12;
  if (w[1] == "AM" && hour == 12) hour = 0;
  date = fmt::format("{}-{:02d}-{:0>2}", w[5], month, w[4]);
  time = fmt::format("{:02d}{}", hour, w[0].substr(2));
  return true;
}

ForceCurve parse(const FileData& fd) {
  const std::string& file = fd.display;
  ForceCurve curve;
  curve.meta.format = "nanoscope-text";
  curve.meta.source_file = file;
  FastLines cur(without_bom(fd.view()));
  std::string_view line;
  std::string section;
  std::optional<double> zsens_m_per_V, fwd_vel, rev_vel;
  std::vector<std::size_t> samps;
  bool ended = false;
  while (cur.next(line)) {
    std::string_view t = unquote(line);
    if (t.empty()) continue;
    if (is_header_end(line)) {
      ended = true;
      break;
    }
    if (t.front() != '\\') {
      FileLocation where;
      where.line = cur.line_number();
      throw ParseError(file, where,
                       fmt::format("{}: expected a \\key: value header line, found '{}'", kReader,
                                   std::string(t.substr(0, 60))));
    }
    t.remove_prefix(1);
    if (!t.empty() && (t.front() == '*' || t.front() == '?')) {
      section = std::string(trim(t.substr(1)));
      continue;
    }
    const auto colon = t.find(':');
    if (colon == std::string_view::npos) continue;
    std::string key(trim(t.substr(0, colon)));
    std::string value(trim(t.substr(colon + 1)));
    if (!key.empty() && key.front() == '@') key.erase(0, 1);
    auto number = [&]() -> std::optional<double> {
      double v = 0.0;
      if (parse_double(value, v) && v == v && v - v == 0.0) return v;
      return std::nullopt;
    };
    if (key == "Sens. DeflSens") {
      if (auto v = sens_value(value, units::dim::sensitivity))
        curve.meta.deflection_sensitivity_m_per_V = *v;
    } else if (key == "Sens. Zsens") {
      zsens_m_per_V = sens_value(value, units::dim::sensitivity);
    } else if (key == "Spring Constant") {
      const auto v = number();
      if (!v || !(*v > 0.0)) {
        FileLocation where;
        where.line = cur.line_number();
        throw ParseError(file, where,
                         fmt::format("{}: \\Spring Constant: expected a positive number, found '{}'",
                                     kReader, value));
      }
      if (!curve.meta.spring_constant_N_per_m) {
        curve.meta.spring_constant_N_per_m = *v;
      } else if (std::abs(*curve.meta.spring_constant_N_per_m - *v) > 1e-12 * *v) {
        curve.warnings.push_back(fmt::format(
            "\\Spring Constant {} (line {}) differs from the first, {}; the first is used", value,
            cur.line_number(), *curve.meta.spring_constant_N_per_m));
      }
    } else if (key == "Forward vel." && section == "Ciao force list") {
      fwd_vel = number();
    } else if (key == "Reverse vel." && section == "Ciao force list") {
      rev_vel = number();
    } else if (key == "Samps/line" && section == "Ciao force list") {
      std::size_t i = 0;
      while (i < value.size()) {
        while (i < value.size() && value[i] == ' ') ++i;
        std::size_t j = i;
        while (j < value.size() && value[j] != ' ') ++j;
        double v = 0.0;
        if (j > i && parse_double(std::string_view(value).substr(i, j - i), v) && v >= 0 && v < 1e9)
          samps.push_back(static_cast<std::size_t>(v));
        i = j;
      }
    } else if (key == "Microscope") {
      curve.meta.instrument = value;
    } else if (key == "Version" && curve.meta.software.empty()) {
      curve.meta.software = "NanoScope " + value;
    } else if (key == "Date" && curve.meta.date.empty()) {
      if (!parse_date(value, curve.meta.date, curve.meta.time)) curve.meta.date = value;
    }
    const std::string full = section.empty() ? key : section + "/" + key;
    curve.meta.extra.emplace(full, value);
  }
  if (!ended) {
    throw ParseError(file, {},
                     std::string(kReader) + ": no '\\*Force file list end' line (header truncated?)");
  }
  // Piezo speed: the velocities are in V/s of the Z piezo, Zsens converts.
  if (fwd_vel && zsens_m_per_V && *fwd_vel > 0) {
    curve.meta.velocity_m_per_s = *fwd_vel * *zsens_m_per_V;
    if (rev_vel && *rev_vel > 0 && std::abs(*rev_vel - *fwd_vel) > 1e-9 * *fwd_vel)
      curve.meta.retract_velocity_m_per_s = *rev_vel * *zsens_m_per_V;
  }

  // The table's column names.
  std::vector<std::string_view> cells;
  std::size_t header_line = 0;
  while (cur.next(line)) {
    if (trim(line).empty()) continue;
    header_line = cur.line_number();
    break;
  }
  if (header_line == 0) {
    throw ParseError(file, {}, std::string(kReader) + ": no table after the header");
  }
  const char delim = line.find('\t') != std::string_view::npos ? '\t' : ' ';
  cut_cells(line, delim, cells);
  while (!cells.empty() && cells.back().empty()) cells.pop_back();  // the trailing tab
  std::vector<Column> cols;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (cells[i] == cells[j]) {
        FileLocation where;
        where.line = header_line;
        where.column = i + 1;
        throw ParseError(file, where,
                         fmt::format("{}: duplicate column '{}'", kReader, std::string(cells[i])));
      }
    }
    cols.push_back(parse_column_name(cells[i]));
  }
  const std::size_t ncols = cols.size();
  // Per segment: which column gives which channel. Deflection in nm is preferred (keeps
  // the export's calibration visible), then V, then pN.
  struct SegCols {
    int z = -1, defl = -1, time = -1, hm = -1, defl_force = -1;
  };
  std::array<SegCols, 2> sc;
  auto rank = [](const Column& c) {
    namespace d = units::dim;
    return c.dimension == d::length ? 3 : c.dimension == d::voltage ? 2 : c.dimension == d::force ? 1 : 0;
  };
  for (std::size_t i = 0; i < ncols; ++i) {
    const Column& c = cols[i];
    if (c.segment < 0) continue;
    SegCols& s = sc[static_cast<std::size_t>(c.segment)];
    const int ii = static_cast<int>(i);
    switch (c.role) {
      case Role::z:
        if (s.z < 0) s.z = ii;
        break;
      case Role::time:
        if (s.time < 0) s.time = ii;
        break;
      case Role::height_measured:
        if (s.hm < 0) s.hm = ii;
        break;
      case Role::deflection:
        if (rank(c) > 0 && (s.defl < 0 || rank(c) > rank(cols[static_cast<std::size_t>(s.defl)])))
          s.defl = ii;
        if (c.dimension == units::dim::force) s.defl_force = ii;
        break;
      case Role::none: break;
    }
  }
  const char* seg_names[2] = {"extend", "retract"};
  for (std::size_t k = 0; k < 2; ++k) {
    if (sc[k].z < 0 || sc[k].defl < 0) {
      FileLocation where;
      where.line = header_line;
      throw ParseError(file, where,
                       fmt::format("{}: no {} ({}) column for the {} segment (expected e.g. "
                                   "Calc_Ramp_{}_nm and Defl_nm_{})",
                                   kReader, sc[k].z < 0 ? "ramp" : "deflection",
                                   sc[k].z < 0 ? "Calc_Ramp" : "Defl", seg_names[k],
                                   k == 0 ? "Ex" : "Rt", k == 0 ? "Ex" : "Rt"));
    }
  }
  for (std::size_t k = 0; k < 2; ++k) {
    Segment s;
    s.label = seg_names[k];
    s.kind = k == 0 ? SegmentKind::approach : SegmentKind::retract;
    const Column& dc = cols[static_cast<std::size_t>(sc[k].defl)];
    s.deflection_unit = dc.dimension == units::dim::length    ? DeflectionUnit::metre
                        : dc.dimension == units::dim::voltage ? DeflectionUnit::volt
                                                              : DeflectionUnit::newton;
    const std::size_t expect = k < samps.size() ? samps[k] : 0;
    const std::size_t cap = fd.bytes.size() / (2 * std::max<std::size_t>(ncols, 1));
    if (expect > 0 && expect <= cap) {
      s.z_m.reserve(expect);
      s.deflection.reserve(expect);
      if (sc[k].time >= 0) s.time_s.reserve(expect);
    }
    curve.segments.push_back(std::move(s));
  }
  // Rows: every cell must be a number, or empty once a segment's columns have run out
  // (an export with segments of different lengths).
  std::vector<double> vals(ncols, 0.0);
  std::vector<char> present(ncols, 0);
  std::array<bool, 2> done{false, false};
  std::array<std::vector<double>, 2> force_col;  // Defl_pN, kept to check k
  std::array<std::size_t, 2> first_line{0, 0};
  while (cur.next(line)) {
    if (trim(line).empty()) continue;
    const std::size_t lineno = cur.line_number();
    cut_cells(line, delim, cells);
    while (cells.size() > ncols && cells.back().empty()) cells.pop_back();
    if (cells.size() != ncols) {
      throw cell_count_error(file, entry_location({}, lineno), kReader, ncols, "cells", cells.size(), cur.at_end());
    }
    for (std::size_t i = 0; i < ncols; ++i) {
      present[i] = !cells[i].empty();
      if (!present[i]) continue;
      double v = 0.0;
      const char* e = cells[i].data() + cells[i].size();
      const char* q = scan_number(cells[i].data(), e, v);
      if (q != e) v = number_cell(cells[i], file, lineno, i + 1, cols[i].name);
      vals[i] = v;
    }
    for (std::size_t k = 0; k < 2; ++k) {
      const SegCols& s = sc[k];
      std::array<int, 5> used = {s.z, s.defl, s.time, s.hm, s.defl_force};
      std::size_t n_present = 0, n_used = 0;
      for (int u : used) {
        if (u < 0) continue;
        ++n_used;
        n_present += present[static_cast<std::size_t>(u)] ? 1 : 0;
      }
      if (n_present == 0) {
        done[k] = true;
        continue;
      }
      if (done[k] || n_present != n_used) {
        FileLocation where;
        where.line = lineno;
        throw ParseError(file, where,
                         fmt::format("{}: the {} columns have empty and filled cells mixed{}",
                                     kReader, seg_names[k], done[k] ? " (a gap in the segment)" : ""));
      }
      Segment& seg = curve.segments[k];
      if (seg.empty()) first_line[k] = lineno;
      seg.z_m.push_back(vals[static_cast<std::size_t>(s.z)] * cols[static_cast<std::size_t>(s.z)].factor);
      seg.deflection.push_back(vals[static_cast<std::size_t>(s.defl)] *
                               cols[static_cast<std::size_t>(s.defl)].factor);
      if (s.time >= 0)
        seg.time_s.push_back(vals[static_cast<std::size_t>(s.time)] *
                             cols[static_cast<std::size_t>(s.time)].factor);
      if (s.hm >= 0)
        seg.height_measured_m.push_back(vals[static_cast<std::size_t>(s.hm)] *
                                        cols[static_cast<std::size_t>(s.hm)].factor);
      if (s.defl_force >= 0 && s.defl_force != s.defl)
        force_col[k].push_back(vals[static_cast<std::size_t>(s.defl_force)] *
                               cols[static_cast<std::size_t>(s.defl_force)].factor);
    }
  }
  for (std::size_t k = 0; k < 2; ++k) {
    Segment& s = curve.segments[k];
    if (k < samps.size() && samps[k] != s.size()) {
      curve.warnings.push_back(fmt::format("segment {} ({}): {} rows, the header says Samps/line {}",
                                           k, s.label, s.size(), samps[k]));
    }
    // Time runs forward in the export; a segment stored backwards is put in time order.
    if (s.time_s.size() >= 2 && s.time_s.front() > s.time_s.back()) {
      for (auto* v : {&s.z_m, &s.deflection, &s.time_s, &s.height_measured_m})
        std::reverse(v->begin(), v->end());
      std::reverse(force_col[k].begin(), force_col[k].end());
    }
  }
  check_segments(curve, file, {first_line[0], first_line[1]});
  // The export's force column must be k times its deflection column (pN = nm x N/m x 1000).
  if (curve.meta.spring_constant_N_per_m) {
    const double kk = *curve.meta.spring_constant_N_per_m;
    for (std::size_t k = 0; k < 2; ++k) {
      const Segment& s = curve.segments[k];
      if (force_col[k].size() != s.size() || s.deflection_unit != DeflectionUnit::metre) continue;
      std::size_t bad = 0;
      for (std::size_t i = 0; i < s.size(); ++i) {
        const double f = s.deflection[i] * kk;
        if (std::abs(f - force_col[k][i]) > 1e-5 * std::abs(f) + 1e-15) ++bad;
      }
      if (bad > 0) {
        curve.warnings.push_back(fmt::format(
            "segment {} ({}): the force column disagrees with deflection x spring constant "
            "({} N/m) in {} of {} rows",
            k, s.label, kk, bad, s.size()));
      }
    }
  }
  return curve;
}

}  // namespace

int probe_nanoscope_text(const FileData& fd) {
  if (fd.is_directory) return 0;
  std::string_view v = fd.view();
  v = without_bom(v);
  const auto nl = v.find_first_of("\r\n");
  const std::string_view first = v.substr(0, nl);
  if (!is_header_start(first)) return 0;
  if (trim(first).front() == '"') return 100;  // quoted: only the ASCII export does that
  // An unquoted header is also how binary Nanoscope files start; claim it only when a
  // text table with _Ex/_Rt columns follows the header end.
  const auto end = v.find("\\*Force file list end");
  if (end == std::string_view::npos) return 0;
  const auto table = v.substr(end, 4096);
  if (table.find('\0') != std::string_view::npos) return 0;
  return (table.find("_Ex") != std::string_view::npos && table.find("_Rt") != std::string_view::npos) ? 90 : 0;
}

std::unique_ptr<CurveReader> open_nanoscope_text(std::shared_ptr<const FileData> fd,
                                                 const ReadOptions& opts) {
  if (fd->is_directory) throw ParseError(fd->display, {}, "is a directory, not a curve file");
  require_text(fd->view(), fd->display, kReader);
  std::vector<ForceCurve> curves;
  curves.push_back(parse(*fd));
  return std::make_unique<VectorReader>("nanoscope-text", std::move(curves), opts);
}

}  // namespace afm::io::detail
