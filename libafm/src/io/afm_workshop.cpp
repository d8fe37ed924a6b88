// AFM Workshop force-distance CSV (docs/formats.md, "afm-workshop"), and the mapping zip
// of one such CSV per grid point ("afm-workshop-map"):
//   Force-Distance Curve
//   File Format:<TAB>3                      <- "key:<TAB>value" header lines
//   Date:<TAB>Wednesday, August 1, 2018
//   Time:<TAB>1:06:09 PM
//   X, um:<TAB>25.000000
//                                           <- blank line
//   Extend Z-Sense(nm),Extend T-B(V),Retract Z-Sense(nm),Retract T-B(V)
//   13843.5800,0.6861,14355.6800,1.2196
// Both segments are stored in time order side by side. Z-Sense grows toward the sample and
// T-B (or Force) grows in repulsion, which are already our signs.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <exception>
#include <optional>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "afm/units.hpp"
#include "core/text.hpp"
#include "io/format.hpp"
#include "io/text.hpp"
#include "io/zip.hpp"

namespace afm::io::detail {

namespace {

constexpr std::string_view kTitle = "Force-Distance Curve";
constexpr const char* kReader = "AFM Workshop reader";

using text::lower;

const char* const kMonths[] = {"january", "february", "march",     "april",   "may",      "june",
                               "july",    "august",   "september", "october", "november", "december"};

int month_number(std::string_view name) {
  const std::string n = lower(name);
  for (int i = 0; i < 12; ++i)
    if (n == kMonths[i]) return i + 1;
  return 0;
}

bool parse_int(std::string_view s, int& v) {
  s = trim(s);
  if (s.empty() || s.size() > 9) return false;
  v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + (c - '0');
  }
  return true;
}

/// "Wednesday, August 1, 2018" or "15 January 2021" (or already "2018-08-01") to
/// YYYY-MM-DD; nullopt when the text is none of these.
std::optional<std::string> normalise_date(std::string_view text) {
  std::vector<std::string_view> words;
  std::string cleaned(text);
  for (char& c : cleaned)
    if (c == ',') c = ' ';
  split_cells(cleaned, ' ', words);
  int d = 0, m = 0, y = 0;
  if (words.size() == 4) {  // weekday, Month d, yyyy
    m = month_number(words[1]);
    if (m == 0 || !parse_int(words[2], d) || !parse_int(words[3], y)) return std::nullopt;
  } else if (words.size() == 3) {  // d Month yyyy, or Month d yyyy
    if (parse_int(words[0], d)) {
      m = month_number(words[1]);
    } else {
      m = month_number(words[0]);
      if (!parse_int(words[1], d)) return std::nullopt;
    }
    if (m == 0 || !parse_int(words[2], y)) return std::nullopt;
  } else if (words.size() == 1 && words[0].size() == 10 && words[0][4] == '-' &&
             words[0][7] == '-') {
    if (!parse_int(words[0].substr(0, 4), y) || !parse_int(words[0].substr(5, 2), m) ||
        !parse_int(words[0].substr(8, 2), d))
      return std::nullopt;
  } else {
    return std::nullopt;
  }
  if (d < 1 || d > 31 || m < 1 || m > 12 || y < 1900 || y > 9999) return std::nullopt;
  return fmt::format("{:04d}-{:02d}-{:02d}", y, m, d);
}

/// "1:41:26 PM" -> "13:41:26", "13:11:45" -> "13:11:45"; nullopt when not a time.
std::optional<std::string> normalise_time(std::string_view text) {
  std::string_view t = trim(text);
  int shift = -1;  // -1: 24 h clock; 0: AM; 12: PM
  const std::string l = lower(t);
  if (l.size() > 2 && (l.ends_with("am") || l.ends_with("pm"))) {
    shift = l.ends_with("pm") ? 12 : 0;
    t = trim(t.substr(0, t.size() - 2));
  }
  std::vector<std::string_view> parts;
  split_cells(t, ':', parts);
  if (parts.size() != 3 && parts.size() != 2) return std::nullopt;
  int h = 0, mi = 0, s = 0;
  if (!parse_int(parts[0], h) || !parse_int(parts[1], mi)) return std::nullopt;
  if (parts.size() == 3 && !parse_int(parts[2], s)) return std::nullopt;
  if (shift >= 0) {
    if (h < 1 || h > 12) return std::nullopt;
    h = h % 12 + shift;  // 12 AM -> 0, 12 PM -> 12
  }
  if (h > 23 || mi > 59 || s > 60) return std::nullopt;
  return fmt::format("{:02d}:{:02d}:{:02d}", h, mi, s);
}

enum class Quantity { z, tb, force };

struct TableColumn {
  bool extend = true;
  Quantity quantity = Quantity::z;
  double factor = 1.0;
  std::string name;
};

struct Parsed {
  ForceCurve curve;
  std::optional<int> point;
  std::optional<double> x_um, y_um;
};

/// A header value that must be a finite number.
double header_number(std::string_view value, const std::string& key, const std::string& file,
                     const std::string& entry, std::size_t line) {
  double v = 0.0;
  if (!parse_double(value, v) || !std::isfinite(v)) {
    FileLocation w = entry_location(entry, line);
    w.entry += (w.entry.empty() ? "" : ", ") + std::string("header key '") + key + "'";
    throw ParseError(file, w,
                     std::string(kReader) + ": expected a number, found '" +
                         std::string(trim(value)).substr(0, 40) + "'");
  }
  return v;
}

/// The unit after the last ", " of a key ("Light Lever Gain, mV/nm" -> "mV/nm").
std::pair<std::string, std::string> split_key_unit(std::string_view key) {
  const auto comma = key.rfind(',');
  if (comma == std::string_view::npos) return {std::string(trim(key)), {}};
  return {std::string(trim(key.substr(0, comma))), std::string(trim(key.substr(comma + 1)))};
}

double key_unit_factor(const std::string& unit, const units::Dimension& expected,
                       const std::string& key, const std::string& file, const std::string& entry,
                       std::size_t line) {
  units::Unit u;
  try {
    u = units::parse_unit(unit);
  } catch (const InvalidArgument& e) {
    throw ParseError(file, entry_location(entry, line), std::string(kReader) + ": header key '" + key + "': " + e.what());
  }
  if (!(u.dimension == expected)) {
    throw ParseError(file, entry_location(entry, line),
                     std::string(kReader) + ": header key '" + key + "': unit '" + unit + "' is " +
                         u.dimension.a_name() + " unit; expected " + expected.name());
  }
  return u.factor;
}

void apply_header(Parsed& p, const std::string& raw_key, std::string_view value,
                  const std::string& file, const std::string& entry, std::size_t line) {
  Metadata& m = p.curve.meta;
  const std::string v(trim(value));
  const auto [name, unit] = split_key_unit(raw_key);
  const std::string lname = lower(name);
  auto num = [&] { return header_number(v, raw_key, file, entry, line); };
  if (lname == "date") {
    if (auto d = normalise_date(v)) {
      m.date = *d;
    } else {
      m.date = v;
      p.curve.warnings.push_back("date '" + v + "' is in no known format; kept as written");
    }
    m.extra["date_as_written"] = v;
  } else if (lname == "time") {
    if (auto t = normalise_time(v)) {
      m.time = *t;
    } else {
      m.time = v;
      p.curve.warnings.push_back("time '" + v + "' is in no known format; kept as written");
    }
    m.extra["time_as_written"] = v;
  } else if (lname == "software version") {
    m.software = "AFM Workshop " + v;
  } else if (lname == "point") {
    const double d = num();
    if (d < 0 || d > 1e9 || d != std::floor(d))
      throw ParseError(file, entry_location(entry, line),
                       std::string(kReader) + ": 'Point' must be a whole number, found '" + v + "'");
    p.point = static_cast<int>(d);
  } else if ((lname == "x" || lname == "y") && !unit.empty()) {
    const double f = key_unit_factor(unit, units::dim::length, raw_key, file, entry, line);
    (lname == "x" ? p.x_um : p.y_um) = num() * f / units::um;
  } else if (lname == "light lever gain" && !unit.empty()) {
    // The gain is photodiode volts per metre of deflection; the sensitivity is its inverse.
    const double f = key_unit_factor(unit, units::Dimension{{1, 1, -3, -1, 0, 0}}, raw_key,
                                     file, entry, line);
    const double g = num();
    m.extra["light_lever_gain"] = v + " " + unit;
    if (g == 1.0) {
      // The software writes 1.000000 when no calibration was entered (afmformats treats
      // it the same way): a placeholder, not a value.
      p.curve.warnings.push_back("Light Lever Gain " + v + " " + unit +
                                 " is the software's placeholder; ignored (give --sensitivity)");
    } else if (g > 0.0) {
      m.deflection_sensitivity_m_per_V = 1.0 / (g * f);
    } else {
      throw ParseError(file, entry_location(entry, line),
                       std::string(kReader) + ": Light Lever Gain must be positive, found '" + v + "'");
    }
  } else if (lname == "force constant" && !unit.empty()) {
    const double f = key_unit_factor(unit, units::dim::stiffness, raw_key, file, entry, line);
    const double k = num();
    m.extra["force_constant"] = v + " " + unit;
    if (k == 1.0) {
      p.curve.warnings.push_back("Force Constant " + v + " " + unit +
                                 " is the software's placeholder; ignored (give --spring-constant)");
    } else if (k > 0.0) {
      m.spring_constant_N_per_m = k * f;
    } else {
      throw ParseError(file, entry_location(entry, line),
                       std::string(kReader) + ": Force Constant must be positive, found '" + v + "'");
    }
  } else if (lname == "z rate" && !unit.empty()) {
    const double f = key_unit_factor(unit, units::dim::velocity, raw_key, file, entry, line);
    const double r = num();
    if (r > 0.0) m.velocity_m_per_s = r * f;
    m.extra["z_rate"] = v + " " + unit;
  } else {
    m.extra[raw_key] = v;
  }
}

TableColumn parse_column(std::string_view cell, const std::string& file, const std::string& entry,
                         std::size_t line, std::size_t col) {
  TableColumn c;
  c.name = std::string(cell);
  const std::string l = lower(cell);
  std::string_view rest;
  if (l.starts_with("extend ")) {
    c.extend = true;
    rest = cell.substr(7);
  } else if (l.starts_with("retract ")) {
    c.extend = false;
    rest = cell.substr(8);
  } else {
    throw ParseError(file, entry_location(entry, line, col),
                     std::string(kReader) + ": column '" + c.name +
                         "': expected 'Extend <quantity>(<unit>)' or 'Retract <quantity>(<unit>)'");
  }
  const auto open = rest.find('(');
  const auto close = rest.rfind(')');
  if (open == std::string_view::npos || close == std::string_view::npos || close < open) {
    throw ParseError(file, entry_location(entry, line, col),
                     std::string(kReader) + ": column '" + c.name + "': expected a unit in parentheses");
  }
  const std::string q = lower(trim(rest.substr(0, open)));
  const std::string unit(trim(rest.substr(open + 1, close - open - 1)));
  units::Dimension expected;
  if (q == "z-sense" || q == "z sense" || q == "z") {
    c.quantity = Quantity::z;
    expected = units::dim::length;
  } else if (q == "t-b" || q == "t-b signal") {
    c.quantity = Quantity::tb;
    expected = units::dim::voltage;
  } else if (q == "force") {
    c.quantity = Quantity::force;
    expected = units::dim::force;
  } else {
    throw ParseError(file, entry_location(entry, line, col),
                     std::string(kReader) + ": column '" + c.name +
                         "': unknown quantity (expected Z-Sense, T-B or Force)");
  }
  units::Unit u;
  try {
    u = units::parse_unit(unit);
  } catch (const InvalidArgument& e) {
    throw ParseError(file, entry_location(entry, line, col), std::string(kReader) + ": column '" + c.name + "': " + e.what());
  }
  if (!(u.dimension == expected)) {
    throw ParseError(file, entry_location(entry, line, col),
                     std::string(kReader) + ": column '" + c.name + "': unit '" + unit + "' is " +
                         u.dimension.a_name() + " unit; expected " + expected.name());
  }
  c.factor = u.factor;
  return c;
}

/// Parses one AFM Workshop CSV. `entry` names the zip entry (empty for a lone file).
/// With header_only, stops before the table (for the map's first pass).
Parsed parse_csv_impl(std::string_view text, const std::string& file, const std::string& entry,
                      bool header_only) {
  Parsed p;
  Metadata& m = p.curve.meta;
  m.format = entry.empty() ? "afm-workshop" : "afm-workshop-map";
  m.source_file = entry.empty() ? file : file + ":" + entry;
  m.instrument = "AFM Workshop";
  require_text(text, file, kReader);
  LineCursor cur(without_bom(text));
  std::string_view line;
  if (!cur.next(line) || trim(line) != kTitle) {
    throw ParseError(file, entry_location(entry, 1),
                     std::string(kReader) + ": expected the title line 'Force-Distance Curve', found '" +
                         std::string(trim(line)).substr(0, 60) + "'");
  }
  std::vector<std::string_view> cells;
  std::vector<TableColumn> cols;
  std::size_t header_line = 0;
  while (cur.next(line)) {
    const std::string_view t = trim(line);
    if (t.empty()) continue;
    const std::string lt = lower(t.substr(0, 8));
    if (!lt.starts_with("extend ") && !lt.starts_with("retract ")) {
      // A "key:<TAB>value" line (a bare "key: value" is accepted too).
      auto sep = t.find(":\t");
      std::size_t vstart = sep + 2;
      if (sep == std::string_view::npos) {
        sep = t.find(':');
        vstart = sep + 1;
      }
      if (sep == std::string_view::npos) {
        throw ParseError(file, entry_location(entry, cur.line_number()),
                         std::string(kReader) + ": expected 'key:<TAB>value' or the table header "
                                                "'Extend Z-Sense(nm),...', found '" +
                             std::string(t).substr(0, 60) + "'");
      }
      apply_header(p, std::string(trim(t.substr(0, sep))), t.substr(vstart), file, entry,
                   cur.line_number());
      continue;
    }
    // The table header.
    header_line = cur.line_number();
    split_cells(t, ',', cells);
    for (std::size_t i = 0; i < cells.size(); ++i)
      cols.push_back(parse_column(cells[i], file, entry, header_line, i + 1));
    break;
  }
  if (header_line == 0) {
    throw ParseError(file, entry_location(entry, cur.line_number()),
                     std::string(kReader) + ": file ends before the table header "
                                            "(expected 'Extend Z-Sense(nm),Extend T-B(V),...')");
  }
  if (header_only) return p;
  int ci[2][2] = {{-1, -1}, {-1, -1}};  // [extend/retract][z/deflection]
  for (std::size_t i = 0; i < cols.size(); ++i) {
    int& slot = ci[cols[i].extend ? 0 : 1][cols[i].quantity == Quantity::z ? 0 : 1];
    if (slot >= 0) {
      throw ParseError(file, entry_location(entry, header_line, i + 1),
                       std::string(kReader) + ": column '" + cols[i].name + "' gives the same quantity as '" +
                           cols[static_cast<std::size_t>(slot)].name + "'");
    }
    slot = static_cast<int>(i);
  }
  const char* names[2][2] = {{"Extend Z-Sense(nm)", "Extend T-B(V) or Extend Force(nN)"},
                             {"Retract Z-Sense(nm)", "Retract T-B(V) or Retract Force(nN)"}};
  for (int s = 0; s < 2; ++s)
    for (int q = 0; q < 2; ++q)
      if (ci[s][q] < 0)
        throw ParseError(file, entry_location(entry, header_line),
                         std::string(kReader) + ": the table header has no '" + names[s][q] + "' column");
  Segment seg[2];
  for (int s = 0; s < 2; ++s) {
    seg[s].kind = s == 0 ? SegmentKind::approach : SegmentKind::retract;
    seg[s].label = s == 0 ? "extend" : "retract";
    const TableColumn& dc = cols[static_cast<std::size_t>(ci[s][1])];
    seg[s].deflection_unit = dc.quantity == Quantity::tb ? DeflectionUnit::volt : DeflectionUnit::newton;
  }
  // Each row is about 30 bytes; reserve from the size that is actually left.
  const std::size_t guess = (text.size() - std::min(text.size(), cur.offset())) / 24 + 1;
  for (auto& s : seg) {
    s.z_m.reserve(guess);
    s.deflection.reserve(guess);
  }
  const std::size_t ncols = cols.size();
  std::size_t rows = 0;
  while (cur.next(line)) {
    const std::string_view t = trim(line);
    if (t.empty()) continue;
    split_cells(t, ',', cells);
    const std::size_t lineno = cur.line_number();
    if (cells.size() != ncols) {
      throw cell_count_error(file, entry_location(entry, lineno), kReader, ncols, "comma-separated cells",
                             cells.size(), cur.at_end());
    }
    for (int s = 0; s < 2; ++s) {
      for (int q = 0; q < 2; ++q) {
        const auto i = static_cast<std::size_t>(ci[s][q]);
        const double v = number_cell(cells[i], file, lineno, i + 1, cols[i].name) * cols[i].factor;
        (q == 0 ? seg[s].z_m : seg[s].deflection).push_back(v);
      }
    }
    ++rows;
  }
  if (rows == 0) {
    throw ParseError(file, entry_location(entry, header_line), std::string(kReader) + ": no data rows after the table header");
  }
  for (auto& s : seg) {
    s.height_measured_m = s.z_m;  // Z-Sense is the closed-loop sensor: it is both
    p.curve.segments.push_back(std::move(s));
  }
  if (p.x_um || p.y_um) {
    GridPosition g;
    g.index = p.point && *p.point > 0 ? static_cast<std::size_t>(*p.point - 1) : 0;
    if (p.x_um) g.x_m = *p.x_um * units::um;
    if (p.y_um) g.y_m = *p.y_um * units::um;
    m.grid = g;
  }
  return p;
}

Parsed parse_csv(std::string_view text, const std::string& file, const std::string& entry,
                 bool header_only) {
  try {
    return parse_csv_impl(text, file, entry, header_only);
  } catch (const ParseError& e) {
    if (entry.empty() || !e.where().entry.empty()) throw;
    FileLocation w = e.where();
    w.entry = "entry " + entry;
    throw ParseError(e.file(), w, e.message());
  }
}

bool is_csv_entry(const std::string& name) { return is_zip_file_entry(name, ".csv"); }

/// The map: one CSV per point. A first pass reads every header for the grid; curves are
/// then parsed one at a time.
class MapReader : public CurveReader {
 public:
  MapReader(std::shared_ptr<const FileData> fd, const ReadOptions& opts)
      : fd_(std::move(fd)), zip_(fd_->view(), fd_->display, fd_->max_unpacked), opts_(opts) {
    for (const auto& name : zip_.names()) {
      if (!is_csv_entry(name)) continue;
      Entry e;
      e.name = name;
      try {
        const std::string text = zip_.read(name);
        Parsed p = parse_csv(text, fd_->display, name, true);
        e.point = p.point;
        e.x_um = p.x_um;
        e.y_um = p.y_um;
      } catch (const Error&) {
        e.error = std::current_exception();
      }
      entries_.push_back(std::move(e));
    }
    if (entries_.empty()) {
      throw ParseError(fd_->display, {}, std::string(kReader) + ": the zip holds no .csv entries");
    }
    const bool all_points = std::all_of(entries_.begin(), entries_.end(),
                                        [](const Entry& e) { return e.point.has_value(); });
    std::stable_sort(entries_.begin(), entries_.end(), [&](const Entry& a, const Entry& b) {
      return all_points ? *a.point < *b.point : a.name < b.name;
    });
    // Grid indices: rank of each distinct x (and y) position.
    auto distinct = [&](auto get) {
      std::vector<double> v;
      for (const auto& e : entries_)
        if (get(e)) v.push_back(*get(e));
      std::sort(v.begin(), v.end());
      std::vector<double> out;
      for (double x : v)
        if (out.empty() || std::fabs(x - out.back()) > 1e-9 * std::max(1.0, std::fabs(x))) out.push_back(x);
      return out;
    };
    xs_ = distinct([](const Entry& e) { return e.x_um; });
    ys_ = distinct([](const Entry& e) { return e.y_um; });
    if (!xs_.empty() && !ys_.empty() && xs_.size() * ys_.size() != entries_.size()) {
      grid_warning_ = fmt::format("the {} curves do not fill the {} x {} grid of their positions",
                                  entries_.size(), xs_.size(), ys_.size());
    }
  }

  std::optional<ForceCurve> next() override {
    if (pos_ >= entries_.size()) return std::nullopt;
    const Entry& e = entries_[pos_];
    const std::size_t order = pos_++;
    if (e.error) std::rethrow_exception(e.error);
    Parsed p = parse_csv(zip_.read(e.name), fd_->display, e.name, false);
    ForceCurve& c = p.curve;
    GridPosition g = c.meta.grid.value_or(GridPosition{});
    g.index = e.point && *e.point > 0 ? static_cast<std::size_t>(*e.point - 1) : order;
    auto rank = [](const std::vector<double>& v, double x) {
      std::size_t best = 0;
      for (std::size_t i = 1; i < v.size(); ++i)
        if (std::fabs(v[i] - x) < std::fabs(v[best] - x)) best = i;
      return best;
    };
    if (e.x_um && e.y_um) {
      g.ix = rank(xs_, *e.x_um);
      g.iy = rank(ys_, *e.y_um);
      g.nx = xs_.size();
      g.ny = ys_.size();
    }
    c.meta.grid = g;
    if (!grid_warning_.empty()) c.warnings.push_back(grid_warning_);
    c.apply(opts_.overrides);
    return std::move(c);
  }
  std::optional<std::size_t> size_hint() const override { return entries_.size(); }
  bool can_continue() const override { return pos_ < entries_.size(); }
  std::string format() const override { return "afm-workshop-map"; }

 private:
  struct Entry {
    std::string name;
    std::optional<int> point;
    std::optional<double> x_um, y_um;
    std::exception_ptr error;
  };
  std::shared_ptr<const FileData> fd_;
  ZipArchive zip_;
  ReadOptions opts_;
  std::vector<Entry> entries_;
  std::vector<double> xs_, ys_;
  std::string grid_warning_;
  std::size_t pos_ = 0;
};

bool looks_like_workshop_csv(std::string_view v) {
  v = without_bom(v);
  if (!v.starts_with(kTitle)) return false;
  const auto head = v.substr(0, std::min<std::size_t>(v.size(), 8192));
  return head.find("Z-Sense") != std::string_view::npos || head.find(":\t") != std::string_view::npos;
}

}  // namespace

int probe_afm_workshop(const FileData& fd) {
  if (fd.is_directory) return 0;
  return looks_like_workshop_csv(fd.view()) ? 100 : 0;
}

std::unique_ptr<CurveReader> open_afm_workshop(std::shared_ptr<const FileData> fd,
                                               const ReadOptions& opts) {
  std::vector<ForceCurve> curves;
  curves.push_back(parse_csv(fd->view(), fd->display, {}, false).curve);
  return std::make_unique<VectorReader>("afm-workshop", std::move(curves), opts);
}

int probe_afm_workshop_map(const FileData& fd) {
  if (fd.is_directory || !ZipArchive::looks_like_zip(fd.view())) return 0;
  return probe_zip_by_first_entry(fd.view(), fd.display, ".csv", 64u << 20, looks_like_workshop_csv, 95, 20);
}

std::unique_ptr<CurveReader> open_afm_workshop_map(std::shared_ptr<const FileData> fd,
                                                   const ReadOptions& opts) {
  return std::make_unique<MapReader>(std::move(fd), opts);
}

}  // namespace afm::io::detail
