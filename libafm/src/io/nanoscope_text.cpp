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

// Per segment: which column gives which channel.
struct SegCols {
  int z = -1, defl = -1, time = -1, hm = -1, defl_force = -1;
};

const char* const kSegNames[2] = {"extend", "retract"};

/// Deflection in nm is preferred (keeps the export's calibration visible), then V, then pN.
int deflection_rank(const Column& c) {
  namespace d = units::dim;
  return c.dimension == d::length ? 3 : c.dimension == d::voltage ? 2 : c.dimension == d::force ? 1 : 0;
}

/// Reads one export: the quoted header, the column names, then the rows.
class NanoscopeTextParser {
 public:
  explicit NanoscopeTextParser(const FileData& fd) : fd_(fd), file_(fd.display), cur_(without_bom(fd.view())) {
    curve_.meta.format = "nanoscope-text";
    curve_.meta.source_file = file_;
  }

  ForceCurve parse() {
    read_header();
    set_speeds();
    read_column_names();
    assign_columns();
    start_segments();
    read_rows();
    finish_segments();
    check_segments(curve_, file_, {first_line_[0], first_line_[1]});
    check_force_column();
    return std::move(curve_);
  }

 private:
  const FileData& fd_;
  const std::string& file_;
  FastLines cur_;
  std::string_view line_;
  ForceCurve curve_;
  std::string section_;
  std::optional<double> zsens_m_per_V_, fwd_vel_, rev_vel_;
  std::vector<std::size_t> samps_;
  std::size_t header_line_ = 0;
  char delim_ = '\t';
  std::vector<std::string_view> cells_;
  std::vector<Column> cols_;
  std::array<SegCols, 2> sc_;
  std::array<std::vector<double>, 2> force_col_;  // Defl_pN, kept to check k
  std::array<std::size_t, 2> first_line_{0, 0};

  void read_header() {
    bool ended = false;
    while (cur_.next(line_)) {
      std::string_view t = unquote(line_);
      if (t.empty()) continue;
      if (is_header_end(line_)) {
        ended = true;
        break;
      }
      if (t.front() != '\\') {
        FileLocation where;
        where.line = cur_.line_number();
        throw ParseError(file_, where,
                         fmt::format("{}: expected a \\key: value header line, found '{}'", kReader,
                                     std::string(t.substr(0, 60))));
      }
      t.remove_prefix(1);
      if (!t.empty() && (t.front() == '*' || t.front() == '?')) {
        section_ = std::string(trim(t.substr(1)));
        continue;
      }
      const auto colon = t.find(':');
      if (colon == std::string_view::npos) continue;
      std::string key(trim(t.substr(0, colon)));
      std::string value(trim(t.substr(colon + 1)));
      if (!key.empty() && key.front() == '@') key.erase(0, 1);
      read_header_key(key, value);
      const std::string full = section_.empty() ? key : section_ + "/" + key;
      curve_.meta.extra.emplace(full, value);
    }
    if (!ended) {
      throw ParseError(file_, {},
                       std::string(kReader) + ": no '\\*Force file list end' line (header truncated?)");
    }
  }

  void read_header_key(const std::string& key, const std::string& value) {
    auto number = [&]() -> std::optional<double> {
      double v = 0.0;
      if (parse_double(value, v) && v == v && v - v == 0.0) return v;
      return std::nullopt;
    };
    auto& meta = curve_.meta;
    const bool ciao = section_ == "Ciao force list";
    if (key == "Sens. DeflSens") {
      if (auto v = sens_value(value, units::dim::sensitivity)) meta.deflection_sensitivity_m_per_V = *v;
    } else if (key == "Sens. Zsens") {
      zsens_m_per_V_ = sens_value(value, units::dim::sensitivity);
    } else if (key == "Spring Constant") {
      read_spring_constant(value, number());
    } else if (key == "Forward vel." && ciao) {
      fwd_vel_ = number();
    } else if (key == "Reverse vel." && ciao) {
      rev_vel_ = number();
    } else if (key == "Samps/line" && ciao) {
      read_samps(value);
    } else if (key == "Microscope") {
      meta.instrument = value;
    } else if (key == "Version" && meta.software.empty()) {
      meta.software = "NanoScope " + value;
    } else if (key == "Date" && meta.date.empty()) {
      if (!parse_date(value, meta.date, meta.time)) meta.date = value;
    }
  }

  void read_spring_constant(const std::string& value, std::optional<double> v) {
    if (!v || !(*v > 0.0)) {
      FileLocation where;
      where.line = cur_.line_number();
      throw ParseError(file_, where,
                       fmt::format("{}: \\Spring Constant: expected a positive number, found '{}'",
                                   kReader, value));
    }
    auto& k = curve_.meta.spring_constant_N_per_m;
    if (!k) {
      k = *v;
    } else if (std::abs(*k - *v) > 1e-12 * *v) {
      curve_.warnings.push_back(fmt::format(
          "\\Spring Constant {} (line {}) differs from the first, {}; the first is used", value,
          cur_.line_number(), *k));
    }
  }

  /// Samps/line: the points of each segment, blank-separated.
  void read_samps(const std::string& value) {
    std::size_t i = 0;
    while (i < value.size()) {
      while (i < value.size() && value[i] == ' ') ++i;
      std::size_t j = i;
      while (j < value.size() && value[j] != ' ') ++j;
      double v = 0.0;
      if (j > i && parse_double(std::string_view(value).substr(i, j - i), v) && v >= 0 && v < 1e9)
        samps_.push_back(static_cast<std::size_t>(v));
      i = j;
    }
  }

  /// Piezo speed: the velocities are in V/s of the Z piezo, Zsens converts.
  void set_speeds() {
    if (fwd_vel_ && zsens_m_per_V_ && *fwd_vel_ > 0) {
      curve_.meta.velocity_m_per_s = *fwd_vel_ * *zsens_m_per_V_;
      if (rev_vel_ && *rev_vel_ > 0 && std::abs(*rev_vel_ - *fwd_vel_) > 1e-9 * *fwd_vel_)
        curve_.meta.retract_velocity_m_per_s = *rev_vel_ * *zsens_m_per_V_;
    }
  }

  /// The table's column names.
  void read_column_names() {
    while (cur_.next(line_)) {
      if (trim(line_).empty()) continue;
      header_line_ = cur_.line_number();
      break;
    }
    if (header_line_ == 0) {
      throw ParseError(file_, {}, std::string(kReader) + ": no table after the header");
    }
    delim_ = line_.find('\t') != std::string_view::npos ? '\t' : ' ';
    cut_cells(line_, delim_, cells_);
    while (!cells_.empty() && cells_.back().empty()) cells_.pop_back();  // the trailing tab
    for (std::size_t i = 0; i < cells_.size(); ++i) {
      for (std::size_t j = 0; j < i; ++j) {
        if (cells_[i] == cells_[j]) {
          FileLocation where;
          where.line = header_line_;
          where.column = i + 1;
          throw ParseError(file_, where,
                           fmt::format("{}: duplicate column '{}'", kReader, std::string(cells_[i])));
        }
      }
      cols_.push_back(parse_column_name(cells_[i]));
    }
  }

  void assign_columns() {
    for (std::size_t i = 0; i < cols_.size(); ++i) {
      const Column& c = cols_[i];
      if (c.segment < 0) continue;
      SegCols& s = sc_[static_cast<std::size_t>(c.segment)];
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
          if (deflection_rank(c) > 0 &&
              (s.defl < 0 || deflection_rank(c) > deflection_rank(cols_[static_cast<std::size_t>(s.defl)])))
            s.defl = ii;
          if (c.dimension == units::dim::force) s.defl_force = ii;
          break;
        case Role::none: break;
      }
    }
    for (std::size_t k = 0; k < 2; ++k) {
      if (sc_[k].z < 0 || sc_[k].defl < 0) {
        FileLocation where;
        where.line = header_line_;
        throw ParseError(file_, where,
                         fmt::format("{}: no {} ({}) column for the {} segment (expected e.g. "
                                     "Calc_Ramp_{}_nm and Defl_nm_{})",
                                     kReader, sc_[k].z < 0 ? "ramp" : "deflection",
                                     sc_[k].z < 0 ? "Calc_Ramp" : "Defl", kSegNames[k],
                                     k == 0 ? "Ex" : "Rt", k == 0 ? "Ex" : "Rt"));
      }
    }
  }

  void start_segments() {
    const std::size_t ncols = cols_.size();
    for (std::size_t k = 0; k < 2; ++k) {
      Segment s;
      s.label = kSegNames[k];
      s.kind = k == 0 ? SegmentKind::approach : SegmentKind::retract;
      const Column& dc = cols_[static_cast<std::size_t>(sc_[k].defl)];
      s.deflection_unit = dc.dimension == units::dim::length    ? DeflectionUnit::metre
                          : dc.dimension == units::dim::voltage ? DeflectionUnit::volt
                                                                : DeflectionUnit::newton;
      const std::size_t expect = k < samps_.size() ? samps_[k] : 0;
      const std::size_t cap = fd_.bytes.size() / (2 * std::max<std::size_t>(ncols, 1));
      if (expect > 0 && expect <= cap) {
        s.z_m.reserve(expect);
        s.deflection.reserve(expect);
        if (sc_[k].time >= 0) s.time_s.reserve(expect);
      }
      curve_.segments.push_back(std::move(s));
    }
  }

  /// Rows: every cell must be a number, or empty once a segment's columns have run out
  /// (an export with segments of different lengths).
  void read_rows() {
    const std::size_t ncols = cols_.size();
    std::vector<double> vals(ncols, 0.0);
    std::vector<char> present(ncols, 0);
    std::array<bool, 2> done{false, false};
    while (cur_.next(line_)) {
      if (trim(line_).empty()) continue;
      const std::size_t lineno = cur_.line_number();
      cut_cells(line_, delim_, cells_);
      while (cells_.size() > ncols && cells_.back().empty()) cells_.pop_back();
      if (cells_.size() != ncols) {
        throw cell_count_error(file_, entry_location({}, lineno), kReader, ncols, "cells", cells_.size(),
                               cur_.at_end());
      }
      for (std::size_t i = 0; i < ncols; ++i) {
        present[i] = !cells_[i].empty();
        if (!present[i]) continue;
        double v = 0.0;
        const char* e = cells_[i].data() + cells_[i].size();
        const char* q = scan_number(cells_[i].data(), e, v);
        if (q != e) v = number_cell(cells_[i], file_, lineno, i + 1, cols_[i].name);
        vals[i] = v;
      }
      for (std::size_t k = 0; k < 2; ++k) add_row(k, lineno, vals, present, done[k]);
    }
  }

  /// The row's cells of segment k: all empty (the segment has ended) or all filled.
  void add_row(std::size_t k, std::size_t lineno, const std::vector<double>& vals,
               const std::vector<char>& present, bool& done) {
    const SegCols& s = sc_[k];
    std::array<int, 5> used = {s.z, s.defl, s.time, s.hm, s.defl_force};
    std::size_t n_present = 0, n_used = 0;
    for (int u : used) {
      if (u < 0) continue;
      ++n_used;
      n_present += present[static_cast<std::size_t>(u)] ? 1 : 0;
    }
    if (n_present == 0) {
      done = true;
      return;
    }
    if (done || n_present != n_used) {
      FileLocation where;
      where.line = lineno;
      throw ParseError(file_, where,
                       fmt::format("{}: the {} columns have empty and filled cells mixed{}",
                                   kReader, kSegNames[k], done ? " (a gap in the segment)" : ""));
    }
    auto value = [&](int c) {
      return vals[static_cast<std::size_t>(c)] * cols_[static_cast<std::size_t>(c)].factor;
    };
    Segment& seg = curve_.segments[k];
    if (seg.empty()) first_line_[k] = lineno;
    seg.z_m.push_back(value(s.z));
    seg.deflection.push_back(value(s.defl));
    if (s.time >= 0) seg.time_s.push_back(value(s.time));
    if (s.hm >= 0) seg.height_measured_m.push_back(value(s.hm));
    if (s.defl_force >= 0 && s.defl_force != s.defl) force_col_[k].push_back(value(s.defl_force));
  }

  void finish_segments() {
    for (std::size_t k = 0; k < 2; ++k) {
      Segment& s = curve_.segments[k];
      if (k < samps_.size() && samps_[k] != s.size()) {
        curve_.warnings.push_back(fmt::format("segment {} ({}): {} rows, the header says Samps/line {}",
                                              k, s.label, s.size(), samps_[k]));
      }
      // Time runs forward in the export; a segment stored backwards is put in time order.
      if (s.time_s.size() >= 2 && s.time_s.front() > s.time_s.back()) {
        for (auto* v : {&s.z_m, &s.deflection, &s.time_s, &s.height_measured_m})
          std::reverse(v->begin(), v->end());
        std::reverse(force_col_[k].begin(), force_col_[k].end());
      }
    }
  }

  /// The export's force column must be k times its deflection column (pN = nm x N/m x 1000).
  void check_force_column() {
    if (!curve_.meta.spring_constant_N_per_m) return;
    const double kk = *curve_.meta.spring_constant_N_per_m;
    for (std::size_t k = 0; k < 2; ++k) {
      const Segment& s = curve_.segments[k];
      if (force_col_[k].size() != s.size() || s.deflection_unit != DeflectionUnit::metre) continue;
      std::size_t bad = 0;
      for (std::size_t i = 0; i < s.size(); ++i) {
        const double f = s.deflection[i] * kk;
        if (std::abs(f - force_col_[k][i]) > 1e-5 * std::abs(f) + 1e-15) ++bad;
      }
      if (bad > 0) {
        curve_.warnings.push_back(fmt::format(
            "segment {} ({}): the force column disagrees with deflection x spring constant "
            "({} N/m) in {} of {} rows",
            k, s.label, kk, bad, s.size()));
      }
    }
  }
};

ForceCurve parse(const FileData& fd) { return NanoscopeTextParser(fd).parse(); }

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
