// The set-point series format (docs/formats.md, "friction set-point series"):
//   # afm-friction-setpoint: 1
//   # spring_constant: 0.31 N/m          <- "# key: value unit" metadata, several pairs per
//   # probe: PC   sample: PC   environment: air     line when separated by 3+ blanks
//   setpoint_V,H0_V,dH1_V,dH2_V          <- header: quantity_unit (or dH_sum_<unit>)
//   -0.10,-0.081,0.0005,0.0006
// Other layouts through SetpointReadOptions::columns ("name:quantity:unit,...").
#include <cmath>
#include <map>
#include <ostream>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/friction.hpp"
#include "afm/units.hpp"
#include "afm/utf8.hpp"
#include "friction/geometry_kernel.hpp"
#include "friction/table_io.hpp"
#include "core/text.hpp"

namespace afm::friction {

namespace {

using text::LineCursor;
using text::number_cell;
using text::split_cells;
using text::trim;

constexpr std::string_view kMagic = "afm-friction-setpoint";
constexpr double kPiD = 3.14159265358979323846;

enum class Q { setpoint, H0, dH1, dH2, dH_sum };

struct Col {
  Q q;
  std::size_t index = 0;  // 0-based cell
  double factor = 1.0;    // to SI
  bool volts = false;
  std::string name;
};

const char* quantity_name(Q q) {
  switch (q) {
    case Q::setpoint: return "setpoint";
    case Q::H0: return "H0";
    case Q::dH1: return "dH1";
    case Q::dH2: return "dH2";
    case Q::dH_sum: return "dH_sum";
  }
  return "?";
}

bool parse_quantity_name(std::string_view s, Q& q) {
  if (s == "setpoint") q = Q::setpoint;
  else if (s == "H0") q = Q::H0;
  else if (s == "dH1") q = Q::dH1;
  else if (s == "dH2") q = Q::dH2;
  else if (s == "dH_sum") q = Q::dH_sum;
  else return false;
  return true;
}

// Unit check of one column; throws ParseError at (line, column).
Col make_col(Q q, std::string_view unit_text, std::size_t index, std::string name,
             const std::string& file, FileLocation where) {
  units::Unit u;
  try {
    u = units::parse_unit(unit_text);
  } catch (const InvalidArgument& e) {
    throw ParseError(file, where, "column '" + name + "': " + e.what());
  }
  Col c{q, index, u.factor, false, std::move(name)};
  if (q == Q::setpoint) {
    if (u.dimension != units::dim::voltage && u.dimension != units::dim::length &&
        u.dimension != units::dim::force) {
      throw ParseError(file, where,
                       "column '" + c.name + "': unit '" + std::string(unit_text) + "' is " +
                           u.dimension.a_name() + " unit; expected a voltage, length or force unit");
    }
    return c;
  }
  if (u.dimension == units::dim::voltage) {
    c.volts = true;
  } else if (u.dimension != units::dim::length) {
    throw ParseError(file, where,
                     "column '" + c.name + "': unit '" + std::string(unit_text) + "' is " +
                         u.dimension.a_name() + " unit; expected a voltage (V, mV) or length (nm) unit");
  }
  return c;
}

struct KeyLines {
  std::map<std::string, std::size_t> line;
  FileLocation at(const std::string& key) const {
    FileLocation w;
    if (auto it = line.find(key); it != line.end()) w.line = it->second;
    w.entry = "metadata key '" + key + "'";
    return w;
  }
};

std::string fmt_si(double v, double unit, const char* suffix) {
  return fmt::format("{:g} {}", v / unit, suffix);
}

}  // namespace

void ProbeGeometry::validate() const {
  if (!(cantilever_length_m > 0.0) || !std::isfinite(cantilever_length_m)) {
    throw InvalidArgument(fmt::format(
        "friction geometry: cantilever_length = {:g} um; expected a cantilever length Lc > 0",
        cantilever_length_m / units::um));
  }
  if (!(tip_height_m >= 0.0) || !std::isfinite(tip_height_m)) {
    throw InvalidArgument(fmt::format(
        "friction geometry: tip_height = {:g} um; expected a tip height h_t >= 0",
        tip_height_m / units::um));
  }
  if (!(cantilever_angle_rad >= 0.0 && cantilever_angle_rad < 0.5 * kPiD)) {
    throw InvalidArgument(fmt::format(
        "friction geometry: cantilever_angle = {:g} deg is out of range; expected 0 deg <= "
        "theta < 90 deg",
        cantilever_angle_rad / units::deg));
  }
  for (auto [v, name] : {std::pair{cantilever_length_u95_m, "cantilever_length_u95"},
                         {tip_height_u95_m, "tip_height_u95"},
                         {cantilever_angle_u95_rad, "cantilever_angle_u95"}}) {
    if (!(v >= 0.0) || !std::isfinite(v)) {
      throw InvalidArgument(fmt::format("friction geometry: {} = {:g}; expected >= 0", name, v));
    }
  }
}

void SetpointSeries::validate() const {
  if (!(spring_constant_N_per_m > 0.0) || !std::isfinite(spring_constant_N_per_m)) {
    throw InvalidArgument(fmt::format(
        "friction setpoint: spring constant k = {:g} N/m; expected k > 0", spring_constant_N_per_m));
  }
  if (!(spring_constant_u95_N_per_m >= 0.0)) {
    throw InvalidArgument("friction setpoint: spring_constant_u95 must be >= 0");
  }
  geometry.validate();
  if (H0_in_volts || dH_in_volts) {
    if (!z_sensitivity_m_per_V) {
      throw MissingMetadata("z sensitivity (H0 or dH is in volts)", "--z-sensitivity", source);
    }
    if (!(*z_sensitivity_m_per_V > 0.0)) {
      throw InvalidArgument(fmt::format(
          "friction setpoint: z sensitivity = {:g} nm/V; expected > 0", *z_sensitivity_m_per_V / units::nm));
    }
  }
  if (readings.empty()) throw InvalidArgument("friction setpoint: the series has no readings");
}

double geometry_factor(const ProbeGeometry& g) {
  g.validate();
  const double l = g.cantilever_length_m * std::sin(g.cantilever_angle_rad) +
                   g.tip_height_m * std::cos(g.cantilever_angle_rad);
  if (!(l > 0.0)) {
    throw InvalidArgument(
        "friction geometry: l = Lc sin(theta) + h_t cos(theta) is 0 (theta = 0 and h_t = 0); "
        "expected l > 0");
  }
  return detail::ruan_bhushan_geometry_factor(g.cantilever_length_m, g.tip_height_m,
                                              g.cantilever_angle_rad);
}

namespace {

/// One --columns entry: name:quantity:unit (the name may be a 1-based column number).
struct MapEntry {
  std::string name;
  Q q;
  std::string unit;
};

/// The --columns mapping; all entries numbered (no names) maps by position, without a header.
struct ColumnMapping {
  std::vector<MapEntry> entries;
  bool by_index = false;
};

MapEntry parse_map_entry(std::string_view item) {
  const auto c2 = item.rfind(':');
  const auto c1 = c2 == std::string_view::npos || c2 == 0 ? std::string_view::npos
                                                          : item.rfind(':', c2 - 1);
  if (c1 == std::string_view::npos) {
    throw InvalidArgument("--columns: expected name:quantity:unit entries (quantity setpoint, "
                          "H0, dH1, dH2 or dH_sum), found '" + std::string(item) + "'");
  }
  MapEntry e{std::string(trim(item.substr(0, c1))), Q::setpoint,
             std::string(trim(item.substr(c2 + 1)))};
  const std::string_view qn = trim(item.substr(c1 + 1, c2 - c1 - 1));
  if (!parse_quantity_name(qn, e.q)) {
    throw InvalidArgument("--columns: unknown quantity '" + std::string(qn) +
                          "' (expected setpoint, H0, dH1, dH2 or dH_sum)");
  }
  return e;
}

ColumnMapping parse_column_mapping(std::string_view columns) {
  ColumnMapping m;
  if (columns.empty()) return m;
  std::string_view rest = columns;
  bool any_named = false;
  while (!rest.empty()) {
    const auto comma = rest.find(',');
    std::string_view item = trim(rest.substr(0, comma));
    rest = comma == std::string_view::npos ? std::string_view{} : rest.substr(comma + 1);
    if (item.empty()) continue;
    MapEntry e = parse_map_entry(item);
    double idx = 0;
    if (text::parse_double(e.name, idx)) {
      if (idx < 1 || idx != std::floor(idx) || idx > 1000) {
        throw InvalidArgument("--columns: column number '" + e.name + "' must be 1..1000");
      }
    } else {
      any_named = true;
    }
    m.entries.push_back(std::move(e));
  }
  m.by_index = !any_named;
  return m;
}

/// The calibration and geometry keys of the file's metadata (SI).
struct SetpointKeys {
  std::optional<double> k, k_u, zs, zs_u, Lc, Lc_u, ht, ht_u, th, th_u;
};

/// Reads a set-point series line by line: metadata comments, the header row (or the
/// --columns mapping), then the readings.
class SetpointParser {
 public:
  SetpointParser(const std::string& file, const SetpointReadOptions& o)
      : file_(file), o_(o), mapping_(parse_column_mapping(o.columns)) {
    s_.source = file;
  }

  SetpointSeries parse(std::string_view text) {
    LineCursor cur(text);
    std::string_view line;
    while (cur.next(line)) {
      std::string_view t = trim(line);
      if (t.empty()) continue;
      if (t.front() == '#') {
        read_meta_line(t, cur.line_number());
        continue;
      }
      first_content_ = false;
      if (!magic_ && mapping_.entries.empty()) {
        FileLocation w;
        w.line = cur.line_number();
        throw ParseError(file_, w,
                         "friction set-point reader: expected the first line '# afm-friction-setpoint: 1' "
                         "(or give --columns for another layout), found '" +
                             std::string(t).substr(0, 60) + "'");
      }
      if (!have_layout_) {
        if (!mapping_.by_index) {
          layout_from_header(t, cur.line_number());
          continue;
        }
        layout_by_index(t, cur.line_number());  // this line is data too
      }
      read_row(t, cur.line_number());
    }
    if (!magic_ && mapping_.entries.empty()) {
      throw ParseError(file_, {}, "friction set-point reader: empty file (expected '# afm-friction-setpoint: 1')");
    }
    if (!have_layout_) {
      throw ParseError(file_, {}, "friction set-point reader: no header row and no readings");
    }
    apply_calibration();
    replace_invalid_utf8();
    return std::move(s_);
  }

 private:
  const std::string& file_;
  const SetpointReadOptions& o_;
  ColumnMapping mapping_;
  SetpointSeries s_;
  KeyLines keys_;
  SetpointKeys v_;
  bool magic_ = false;
  bool first_content_ = true;
  std::vector<std::string_view> cells_;
  std::vector<Col> cols_;
  char delim_ = ',';
  std::size_t width_ = 0;
  bool have_layout_ = false;

  /// "# key: value ..." pairs: the version, then calibration, geometry and labels.
  void read_meta_line(std::string_view t, std::size_t ln) {
    for (auto& [key, value] : detail::split_meta_pairs(t.substr(1))) {
      if (first_content_ && key == kMagic) {
        if (trim(value) != "1") {
          FileLocation w;
          w.line = ln;
          throw ParseError(file_, w, "friction set-point reader: version '" + value +
                                         "' not supported (expected 1)");
        }
        magic_ = true;
        continue;
      }
      keys_.line[key] = ln;
      read_key(key, value);
    }
    first_content_ = false;
  }

  void read_key(const std::string& key, const std::string& value) {
    auto q = [&](const units::Dimension& d, std::string_view def = {}) {
      try {
        return units::parse_quantity(value, d, key, def);
      } catch (const InvalidArgument& e) {
        throw ParseError(file_, keys_.at(key), e.what());
      }
    };
    if (key == "spring_constant") v_.k = q(units::dim::stiffness);
    else if (key == "spring_constant_u95") v_.k_u = q(units::dim::stiffness);
    else if (key == "z_sensitivity") v_.zs = q(units::dim::sensitivity);
    else if (key == "z_sensitivity_u95") v_.zs_u = q(units::dim::sensitivity);
    else if (key == "cantilever_length") v_.Lc = q(units::dim::length);
    else if (key == "cantilever_length_u95") v_.Lc_u = q(units::dim::length);
    else if (key == "tip_height") v_.ht = q(units::dim::length);
    else if (key == "tip_height_u95") v_.ht_u = q(units::dim::length);
    else if (key == "cantilever_angle") v_.th = q(units::dim::angle, "deg");
    else if (key == "cantilever_angle_u95") v_.th_u = q(units::dim::angle, "deg");
    else if (key == "probe") s_.probe = value;
    else if (key == "sample") s_.sample = value;
    else if (key == "environment") s_.environment = value;
    // other keys are kept by nobody: comments
  }

  /// Checks the columns found and records their units in the series.
  void finish_layout(const FileLocation& where) {
    bool have[5] = {false, false, false, false, false};
    for (const auto& c : cols_) have[static_cast<int>(c.q)] = true;
    auto missing = [&](const char* what) {
      throw ParseError(file_, where, std::string("friction set-point reader: ") + what);
    };
    if (!have[0]) missing("no set-point column (expected setpoint_<unit>, e.g. setpoint_V)");
    if (!have[1]) missing("no H0 column (expected H0_<unit>, e.g. H0_V or H0_nm)");
    const bool split = have[2] || have[3];
    if (split && have[4]) missing("both dH1/dH2 and dH_sum columns; give one or the other");
    if (split && !(have[2] && have[3])) missing(have[2] ? "dH1 without dH2" : "dH2 without dH1");
    if (!split && !have[4]) missing("no dH columns (expected dH1_<unit> and dH2_<unit>, or dH_sum_<unit>)");
    s_.dH_split = split;
    std::optional<bool> dh_volts;
    for (const auto& c : cols_) {
      if (c.q == Q::setpoint) {
        s_.setpoint_unit_factor = c.factor;
        const auto us = c.name.rfind('_');
        s_.setpoint_unit = us == std::string::npos ? "V" : c.name.substr(us + 1);
      } else if (c.q == Q::H0) {
        s_.H0_in_volts = c.volts;
      } else {
        if (dh_volts && *dh_volts != c.volts) {
          missing("dH1 and dH2 must both be in volts or both in lengths");
        }
        dh_volts = c.volts;
      }
    }
    s_.dH_in_volts = dh_volts.value_or(true);
    have_layout_ = true;
  }

  /// --columns by column number: the first data row fixes the width.
  void layout_by_index(std::string_view t, std::size_t line_no) {
    delim_ = detail::detect_delimiter(t);
    split_cells(t, delim_, cells_);
    width_ = cells_.size();
    FileLocation where;
    where.line = line_no;
    for (const auto& e : mapping_.entries) {
      const auto idx = static_cast<std::size_t>(std::stod(e.name)) - 1;
      where.column = idx + 1;
      if (idx >= width_) {
        throw ParseError(file_, where, fmt::format("--columns names column {}, the row has {} cells",
                                                   idx + 1, width_));
      }
      cols_.push_back(make_col(e.q, e.unit, idx, std::string(quantity_name(e.q)) + "_" + e.unit,
                               file_, where));
    }
    where.column.reset();
    finish_layout(where);
  }

  void layout_from_header(std::string_view t, std::size_t line_no) {
    delim_ = detail::detect_delimiter(t);
    split_cells(t, delim_, cells_);
    width_ = cells_.size();
    FileLocation where;
    where.line = line_no;
    for (std::size_t i = 0; i < cells_.size(); ++i) {
      where.column = i + 1;
      const std::string name(cells_[i]);
      if (!mapping_.entries.empty()) mapped_column(name, i, where);
      else named_column(name, i, where);
    }
    where.column.reset();
    if (!mapping_.entries.empty()) check_mapping_found(where);
    finish_layout(where);
  }

  /// A header cell under --columns by name: a column when the mapping names it.
  void mapped_column(const std::string& name, std::size_t i, const FileLocation& where) {
    for (const auto& e : mapping_.entries) {
      if (e.name != name) continue;
      for (const auto& c : cols_) {
        if (c.q == e.q) throw ParseError(file_, where, "duplicate column for " + std::string(quantity_name(e.q)));
      }
      cols_.push_back(make_col(e.q, e.unit, i, name, file_, where));
    }
  }

  /// A header cell of the native layout: quantity_<unit>.
  void named_column(const std::string& name, std::size_t i, const FileLocation& where) {
    struct P {
      std::string_view prefix;
      Q q;
    };
    static constexpr P prefixes[] = {{"setpoint_", Q::setpoint}, {"H0_", Q::H0},
                                     {"dH_sum_", Q::dH_sum},     {"dH1_", Q::dH1},
                                     {"dH2_", Q::dH2}};
    for (const auto& p : prefixes) {
      if (!name.starts_with(p.prefix) || name.size() == p.prefix.size()) continue;
      for (const auto& c : cols_) {
        if (c.q == p.q) throw ParseError(file_, where, "duplicate column '" + name + "'");
      }
      cols_.push_back(make_col(p.q, std::string_view(name).substr(p.prefix.size()), i, name, file_, where));
      return;
    }
    throw ParseError(file_, where,
                     "unknown column '" + name +
                         "' (expected setpoint_<unit>, H0_<unit>, dH1_<unit>, dH2_<unit> or "
                         "dH_sum_<unit>; use --columns for other layouts)");
  }

  void check_mapping_found(const FileLocation& where) const {
    for (const auto& e : mapping_.entries) {
      bool found = false;
      for (const auto& c : cols_) found = found || c.name == e.name;
      if (!found) {
        throw ParseError(file_, where, "--columns names column '" + e.name +
                                           "', which the header row does not have");
      }
    }
  }

  void read_row(std::string_view t, std::size_t line_no) {
    split_cells(t, delim_, cells_);
    FileLocation where;
    where.line = line_no;
    if (cells_.size() != width_) {
      throw ParseError(file_, where,
                       fmt::format("friction set-point reader: expected {} cells as in the header, found {}",
                                   width_, cells_.size()));
    }
    SetpointReading r;
    r.line = line_no;
    double dh1 = 0.0, dh2 = 0.0;
    for (const auto& c : cols_) {
      const double v = number_cell(cells_[c.index], file_, r.line, c.index + 1, c.name) * c.factor;
      switch (c.q) {
        case Q::setpoint: r.setpoint = v; break;
        case Q::H0: r.H0 = v; break;
        case Q::dH1: dh1 = v; r.dH1 = v; break;
        case Q::dH2: dh2 = v; r.dH2 = v; break;
        case Q::dH_sum: r.dH_sum = v; break;
      }
    }
    if (s_.dH_split) r.dH_sum = dh1 + dh2;
    s_.readings.push_back(r);
  }

  /// Overrides, then required keys and their domains (ParseError at the key's line).
  void apply_calibration() {
    auto pick = [](const std::optional<double>& over, const std::optional<double>& file_v) {
      return over ? over : file_v;
    };
    SetpointKeys v;
    v.k = pick(o_.spring_constant_N_per_m, v_.k);
    v.k_u = pick(o_.spring_constant_u95_N_per_m, v_.k_u);
    v.zs = pick(o_.z_sensitivity_m_per_V, v_.zs);
    v.zs_u = pick(o_.z_sensitivity_u95_m_per_V, v_.zs_u);
    v.Lc = pick(o_.cantilever_length_m, v_.Lc);
    v.Lc_u = pick(o_.cantilever_length_u95_m, v_.Lc_u);
    v.ht = pick(o_.tip_height_m, v_.ht);
    v.ht_u = pick(o_.tip_height_u95_m, v_.ht_u);
    v.th = pick(o_.cantilever_angle_rad, v_.th);
    v.th_u = pick(o_.cantilever_angle_u95_rad, v_.th_u);
    check_required(v);
    s_.spring_constant_N_per_m = *v.k;
    s_.spring_constant_u95_N_per_m = v.k_u.value_or(0.0);
    s_.z_sensitivity_m_per_V = v.zs;
    s_.z_sensitivity_u95_m_per_V = v.zs_u.value_or(0.0);
    s_.geometry.cantilever_length_m = *v.Lc;
    s_.geometry.cantilever_length_u95_m = v.Lc_u.value_or(0.0);
    s_.geometry.tip_height_m = *v.ht;
    s_.geometry.tip_height_u95_m = v.ht_u.value_or(0.0);
    s_.geometry.cantilever_angle_rad = *v.th;
    s_.geometry.cantilever_angle_u95_rad = v.th_u.value_or(0.0);
    try {
      s_.validate();
    } catch (const MissingMetadata&) {
      throw;
    } catch (const InvalidArgument& e) {
      throw ParseError(file_, {}, e.what());
    }
  }

  void check_required(const SetpointKeys& v) const {
    if (!v.k) throw MissingMetadata("spring constant", "--spring-constant", file_);
    if (!v.Lc) throw MissingMetadata("cantilever length", "--cantilever-length", file_);
    if (!v.ht) throw MissingMetadata("tip height", "--tip-height", file_);
    if (!v.th) throw MissingMetadata("cantilever angle", "--cantilever-angle", file_);
    if (!(*v.k > 0.0)) {
      const std::string msg = "expected a spring constant k > 0, found " + fmt_si(*v.k, 1.0, "N/m");
      if (o_.spring_constant_N_per_m) throw InvalidArgument("--spring-constant: " + msg);
      throw ParseError(file_, keys_.at("spring_constant"), msg);
    }
    if (!(*v.th >= 0.0 && *v.th < 0.5 * kPiD)) {
      const std::string msg = "cantilever angle " + fmt_si(*v.th, units::deg, "deg") +
                              " is out of range; expected 0 deg <= theta < 90 deg";
      if (o_.cantilever_angle_rad) throw InvalidArgument("--cantilever-angle: " + msg);
      throw ParseError(file_, keys_.at("cantilever_angle"), msg);
    }
  }

  /// Text that reaches JSON must be UTF-8 (the format is UTF-8: invalid bytes are replaced).
  void replace_invalid_utf8() {
    for (auto [name, v] : {std::pair{"probe", &s_.probe}, {"sample", &s_.sample},
                           {"environment", &s_.environment}, {"set-point unit", &s_.setpoint_unit}}) {
      if (const std::size_t bad = first_invalid_utf8(*v); bad != std::string::npos) {
        s_.warnings.push_back(fmt::format("{}: {} is not valid UTF-8 (byte 0x{:02X} at offset {}): invalid bytes "
                                          "replaced by U+FFFD",
                                          file_, name, static_cast<unsigned char>((*v)[bad]), bad));
        *v = to_valid_utf8(*v);
      }
    }
  }
};

}  // namespace

SetpointSeries parse_setpoint_series(std::string_view text, const std::string& file,
                                     const SetpointReadOptions& o) {
  text::require_text(text, file, "friction set-point reader");
  return SetpointParser(file, o).parse(text);
}

SetpointSeries read_setpoint_series(const std::filesystem::path& path,
                                    const SetpointReadOptions& options) {
  const std::string text = text::load_text(path.string(), "friction set-point reader");
  return parse_setpoint_series(text, path.string(), options);
}

void write_setpoint_series(const SetpointSeries& s, std::ostream& out) {
  out << "# afm-friction-setpoint: 1\n";
  out << fmt::format("# spring_constant: {:.6g} N/m\n", s.spring_constant_N_per_m);
  out << fmt::format("# spring_constant_u95: {:.6g} N/m\n", s.spring_constant_u95_N_per_m);
  out << fmt::format("# cantilever_length: {:.6g} um\n", s.geometry.cantilever_length_m / units::um);
  out << fmt::format("# cantilever_length_u95: {:.6g} um\n", s.geometry.cantilever_length_u95_m / units::um);
  out << fmt::format("# tip_height: {:.6g} um\n", s.geometry.tip_height_m / units::um);
  out << fmt::format("# tip_height_u95: {:.6g} um\n", s.geometry.tip_height_u95_m / units::um);
  out << fmt::format("# cantilever_angle: {:.6g} deg\n", s.geometry.cantilever_angle_rad / units::deg);
  out << fmt::format("# cantilever_angle_u95: {:.6g} deg\n", s.geometry.cantilever_angle_u95_rad / units::deg);
  if (s.z_sensitivity_m_per_V) {
    out << fmt::format("# z_sensitivity: {:.6g} nm/V\n", *s.z_sensitivity_m_per_V / units::nm);
    out << fmt::format("# z_sensitivity_u95: {:.6g} nm/V\n", s.z_sensitivity_u95_m_per_V / units::nm);
  }
  if (!s.probe.empty() || !s.sample.empty() || !s.environment.empty()) {
    out << "# probe: " << (s.probe.empty() ? "-" : s.probe) << "   sample: "
        << (s.sample.empty() ? "-" : s.sample) << "   environment: "
        << (s.environment.empty() ? "-" : s.environment) << "\n";
  }
  const char* hu = s.H0_in_volts ? "V" : "nm";
  const char* du = s.dH_in_volts ? "V" : "nm";
  const double hf = s.H0_in_volts ? 1.0 : 1.0 / units::nm;
  const double df = s.dH_in_volts ? 1.0 : 1.0 / units::nm;
  const std::string sp = "setpoint_" + s.setpoint_unit;
  if (s.dH_split) out << fmt::format("{},H0_{},dH1_{},dH2_{}\n", sp, hu, du, du);
  else out << fmt::format("{},H0_{},dH_sum_{}\n", sp, hu, du);
  for (const auto& r : s.readings) {
    const double spv = r.setpoint / s.setpoint_unit_factor;
    if (s.dH_split) {
      out << fmt::format("{:.6g},{:.6g},{:.6g},{:.6g}\n", spv, r.H0 * hf, r.dH1.value_or(0.0) * df,
                         r.dH2.value_or(0.0) * df);
    } else {
      out << fmt::format("{:.6g},{:.6g},{:.6g}\n", spv, r.H0 * hf, r.dH_sum * df);
    }
  }
}

}  // namespace afm::friction
