// The native afm-curve text format (docs/formats.md):
//   # afm-curve: 1
//   # spring_constant: 0.485 N/m        <- "# key: value [unit]" metadata lines
//   segment,z_nm,deflection_nm          <- header row: segment + quantity_unit columns
//   approach,0.0,0.012
// Comma- or tab-separated. Values are converted to SI with the column's unit; deflection
// stays in the stored physical quantity (V, m or N) so no calibration is needed to read.
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <ostream>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "afm/units.hpp"
#include "io/format.hpp"
#include "io/metadata_keys.hpp"
#include "io/text.hpp"
#include "io/text_rows.hpp"

namespace afm::io::detail {

namespace {

constexpr std::string_view kMagic = "# afm-curve:";

enum class Column { segment, z, deflection, force, time, height_measured, lateral };

struct ColumnSpec {
  Column kind;
  double factor = 1.0;  // to SI
  DeflectionUnit deflection_unit = DeflectionUnit::metre;
  std::string unit_text;
  std::string name;
};

ColumnSpec parse_column(std::string_view name, const std::string& file, std::size_t line,
                        std::size_t col) {
  ColumnSpec spec;
  spec.name = std::string(name);
  FileLocation where;
  where.line = line;
  where.column = col;
  if (name == "segment") {
    spec.kind = Column::segment;
    return spec;
  }
  struct Q {
    std::string_view prefix;
    Column kind;
  };
  static constexpr Q quantities[] = {{"height_measured_", Column::height_measured},
                                     {"deflection_", Column::deflection},
                                     {"force_", Column::force},
                                     {"time_", Column::time},
                                     {"lateral_", Column::lateral},
                                     {"z_", Column::z}};
  for (const auto& q : quantities) {
    if (!name.starts_with(q.prefix)) continue;
    spec.kind = q.kind;
    spec.unit_text = std::string(name.substr(q.prefix.size()));
    units::Unit u;
    try {
      u = units::parse_unit(spec.unit_text);
    } catch (const InvalidArgument& e) {
      throw ParseError(file, where, "column '" + spec.name + "': " + e.what());
    }
    auto need = [&](bool ok, const char* expected) {
      if (!ok) {
        throw ParseError(file, where,
                         "column '" + spec.name + "': unit '" + spec.unit_text + "' is " +
                             u.dimension.a_name() + " unit; expected " + expected);
      }
    };
    spec.factor = u.factor;
    switch (q.kind) {
      case Column::z:
      case Column::height_measured:
        need(u.dimension == units::dim::length, "a length unit (m, mm, um, nm, pm)");
        break;
      case Column::deflection:
        need(u.dimension == units::dim::length || u.dimension == units::dim::voltage,
             "a length or voltage unit (nm, V, mV)");
        spec.deflection_unit = u.dimension == units::dim::voltage ? DeflectionUnit::volt
                                                                  : DeflectionUnit::metre;
        break;
      case Column::force:
        need(u.dimension == units::dim::force, "a force unit (N, mN, uN, nN, pN)");
        spec.deflection_unit = DeflectionUnit::newton;
        break;
      case Column::time:
        need(u.dimension == units::dim::time, "a time unit (s, ms)");
        break;
      case Column::lateral:
        need(u.dimension == units::dim::voltage || u.dimension == units::dim::force,
             "a voltage or force unit (V, mV, N, nN)");
        spec.unit_text = u.dimension == units::dim::voltage ? "V" : "N";
        break;
      case Column::segment: break;
    }
    return spec;
  }
  throw ParseError(file, where,
                   "unknown column '" + spec.name +
                       "' (expected segment, z_<unit>, deflection_<unit> or force_<unit>, "
                       "time_<unit>, height_measured_<unit>, lateral_<unit>)");
}

double key_quantity(const std::string& value, const units::Dimension& d, const std::string& key,
                    const std::string& file, std::size_t line, std::string_view default_unit = {}) {
  try {
    return units::parse_quantity(value, d, key, default_unit);
  } catch (const InvalidArgument& e) {
    FileLocation where;
    where.line = line;
    where.entry = "metadata key '" + key + "'";
    throw ParseError(file, where, e.what());
  }
}

void apply_key(Metadata& m, const std::string& key, const std::string& value,
               const std::string& file, std::size_t line) {
  namespace d = units::dim;
  auto q = [&](const units::Dimension& dim, std::string_view def = {}) {
    return key_quantity(value, dim, key, file, line, def);
  };
  if (key == "afm-curve") return;
  if (const QuantityKey* k = find_quantity_key(key)) {
    const double v = q(k->dimension, k->default_unit);
    if (const auto expected = check_failure(*k, v); !expected.empty()) {
      FileLocation where;
      where.line = line;
      where.entry = "metadata key '" + key + "'";
      throw ParseError(file, where, "expected " + std::string(expected) + ", found '" + value + "'");
    }
    m.*(k->member) = v;
  } else if (const TextKey* t = find_text_key(key)) {
    m.*(t->member) = value;
  } else if (key == "grid_index" || key == "grid_ix" || key == "grid_iy" || key == "grid_nx" ||
           key == "grid_ny") {
    // Force-map position, as write_native writes it (round trip).
    const double v = q(d::none);
    if (!is_grid_index(v)) {
      FileLocation where;
      where.line = line;
      where.entry = "metadata key '" + key + "'";
      throw ParseError(file, where, "expected a grid index (integer >= 0), found '" + value + "'");
    }
    if (!m.grid) m.grid = GridPosition{};
    const auto n = static_cast<std::size_t>(v);
    if (key == "grid_index") m.grid->index = n;
    else if (key == "grid_ix") m.grid->ix = n;
    else if (key == "grid_iy") m.grid->iy = n;
    else if (key == "grid_nx") m.grid->nx = n;
    else m.grid->ny = n;
  } else if (key == "position_x" || key == "position_y") {
    if (!m.grid) m.grid = GridPosition{};
    (key == "position_x" ? m.grid->x_m : m.grid->y_m) = q(d::length, "um");
  } else m.extra[key] = value;
}

// "probe: PC   sample: PC" style lines hold several keys; split on "  key:" runs.
void parse_meta_line(std::string_view body, Metadata& m, const std::string& file,
                     std::size_t line) {
  body = trim(body);
  while (!body.empty()) {
    const auto colon = body.find(':');
    if (colon == std::string_view::npos) {
      m.extra["comment." + std::to_string(line)] = std::string(body);
      return;
    }
    const std::string key(trim(body.substr(0, colon)));
    std::string_view rest = trim(body.substr(colon + 1));
    // Another "   key:" after three or more blanks starts a new pair.
    const std::size_t cut = next_meta_pair_start(rest);
    const std::string value(trim(rest.substr(0, cut)));
    if (!key.empty()) apply_key(m, key, value, file, line);
    if (cut == std::string_view::npos) return;
    body = trim(rest.substr(cut));
  }
}

// Where each column of a data row goes.
struct Target {
  std::vector<double> Segment::*vec = nullptr;  // nullptr for the segment column
  double factor = 1.0;
};

/// Reads a native afm-curve file: metadata comments, the header row, then the rows
/// (a fast in-place path, the careful path for anything unusual).
class NativeParser {
 public:
  explicit NativeParser(const FileData& fd) : file_(fd.display), cur_(without_bom(fd.view())) {
    curve_.meta.format = "native";
    curve_.meta.source_file = file_;
  }

  ForceCurve parse() {
    read_header();
    find_columns();
    make_targets();
    read_rows();
    check_segments(curve_, file_, seg_lines_);
    return std::move(curve_);
  }

 private:
  const std::string& file_;
  FastLines cur_;
  std::string_view line_;
  ForceCurve curve_;
  std::vector<std::string_view> cells_;
  std::vector<ColumnSpec> cols_;
  char delim_ = ',';
  std::size_t header_line_ = 0;
  std::size_t seg_col_ = 0;
  DeflectionUnit dunit_ = DeflectionUnit::metre;
  std::vector<Target> targets_;
  std::string lateral_unit_;
  std::size_t rest_bytes_ = 0;
  std::string current_label_;
  std::vector<std::size_t> seg_lines_;

  /// Metadata lines, then the header row.
  void read_header() {
    while (cur_.next(line_)) {
      std::string_view t = trim(line_);
      if (t.empty()) continue;
      if (t.front() == '#') {
        parse_meta_line(t.substr(1), curve_.meta, file_, cur_.line_number());
        continue;
      }
      delim_ = t.find('\t') != std::string_view::npos ? '\t' : ',';
      split_cells(t, delim_, cells_);
      header_line_ = cur_.line_number();
      read_column_names();
      return;
    }
    throw ParseError(file_, {}, "native reader: no header row (only metadata)");
  }

  void read_column_names() {
    std::map<Column, std::string> seen;
    for (std::size_t i = 0; i < cells_.size(); ++i) {
      auto spec = parse_column(cells_[i], file_, header_line_, i + 1);
      FileLocation where;
      where.line = header_line_;
      where.column = i + 1;
      for (const auto& c : cols_) {
        if (c.name == spec.name) throw ParseError(file_, where, "duplicate column '" + spec.name + "'");
      }
      Column key = spec.kind == Column::force ? Column::deflection : spec.kind;
      if (auto it = seen.find(key); it != seen.end()) {
        throw ParseError(file_, where,
                         "duplicate column: '" + spec.name + "' and '" + it->second +
                             "' give the same quantity");
      }
      seen[key] = spec.name;
      cols_.push_back(std::move(spec));
    }
  }

  int find_col(Column k) const {
    for (std::size_t i = 0; i < cols_.size(); ++i)
      if (cols_[i].kind == k || (k == Column::deflection && cols_[i].kind == Column::force))
        return static_cast<int>(i);
    return -1;
  }

  /// The segment, z and deflection (or force) columns are required.
  void find_columns() {
    const int ci_seg = find_col(Column::segment), ci_z = find_col(Column::z),
              ci_d = find_col(Column::deflection);
    FileLocation where;
    where.line = header_line_;
    if (ci_seg < 0) throw ParseError(file_, where, "header has no 'segment' column");
    if (ci_z < 0) throw ParseError(file_, where, "header has no z_<unit> column (e.g. z_nm)");
    if (ci_d < 0)
      throw ParseError(file_, where,
                       "header has no deflection_<unit> or force_<unit> column");
    dunit_ = cols_[static_cast<std::size_t>(ci_d)].deflection_unit;
    seg_col_ = static_cast<std::size_t>(ci_seg);
  }

  void make_targets() {
    const std::size_t ncols = cols_.size();
    targets_.resize(ncols);
    for (std::size_t i = 0; i < ncols; ++i) {
      targets_[i].factor = cols_[i].factor;
      switch (cols_[i].kind) {
        case Column::z: targets_[i].vec = &Segment::z_m; break;
        case Column::deflection:
        case Column::force: targets_[i].vec = &Segment::deflection; break;
        case Column::time: targets_[i].vec = &Segment::time_s; break;
        case Column::height_measured: targets_[i].vec = &Segment::height_measured_m; break;
        case Column::lateral:
          targets_[i].vec = &Segment::lateral;
          lateral_unit_ = cols_[i].unit_text;
          break;
        case Column::segment: break;
      }
    }
    // A rough row count (from the length of the rest) sizes the first segment's vectors,
    // so that a large file is not copied again and again as they grow.
    rest_bytes_ = cur_.rest().size();
  }

  void start_segment(std::string_view label, std::size_t lineno) {
    const std::size_t ncols = cols_.size();
    Segment s;
    s.label = std::string(label);
    s.kind = parse_segment_kind(s.label);
    s.deflection_unit = dunit_;
    if (s.kind == SegmentKind::unknown) {
      FileLocation where;
      where.line = lineno;
      where.column = seg_col_ + 1;
      throw ParseError(file_, where,
                       "unknown segment name '" + s.label +
                           "' (expected approach|extend, dwell|pause, retract|withdraw)");
    }
    if (!lateral_unit_.empty()) s.lateral_unit = lateral_unit_;
    if (curve_.segments.empty() && rest_bytes_ > 0) {
      // Each row is at least (label + 2 * (ncols - 1)) bytes; assume two segments.
      const std::size_t est = rest_bytes_ / (label.size() + 1 + 8 * (ncols - 1)) / 2 + 16;
      for (std::size_t i = 0; i < ncols; ++i)
        if (targets_[i].vec != nullptr) (s.*targets_[i].vec).reserve(est);
    } else if (!curve_.segments.empty()) {
      const std::size_t prev = curve_.segments.back().size();
      for (std::size_t i = 0; i < ncols; ++i)
        if (targets_[i].vec != nullptr) (s.*targets_[i].vec).reserve(prev);
    }
    curve_.segments.push_back(std::move(s));
    current_label_ = std::string(label);
    seg_lines_.push_back(lineno);
  }

  /// Fast path: the cells of `line` parsed in place; false on anything unusual.
  bool scan_row(std::string_view line, std::vector<double>& vals, std::string_view& label) const {
    const std::size_t ncols = cols_.size();
    const char* p = line.data();
    const char* end = p + line.size();
    for (std::size_t i = 0; i < ncols; ++i) {
      const bool last = i + 1 == ncols;
      if (i == seg_col_) {
        const char* d = last ? end : static_cast<const char*>(std::memchr(p, delim_, static_cast<std::size_t>(end - p)));
        if (d == nullptr) return false;
        label = trim(std::string_view(p, static_cast<std::size_t>(d - p)));
        p = last ? end : d + 1;
        continue;
      }
      const char* q = scan_number(p, end, vals[i]);
      if (q == nullptr) return false;
      if (last) return q == end;
      if (q < end && *q == delim_) p = q + 1;
      else return false;
    }
    return true;
  }

  /// The careful path, which also words the error; false for a blank or comment line.
  bool careful_row(std::string_view line, std::size_t lineno, std::vector<double>& vals,
                   std::string_view& label) {
    const std::size_t ncols = cols_.size();
    std::string_view t = trim(line);
    if (t.empty() || t.front() == '#') return false;
    split_cells(t, delim_, cells_);
    if (cells_.size() != ncols) {
      throw cell_count_error(file_, entry_location({}, lineno), {}, ncols, "cells", cells_.size(), cur_.at_end());
    }
    for (std::size_t i = 0; i < ncols; ++i) {
      if (i == seg_col_) continue;
      vals[i] = number_cell(cells_[i], file_, lineno, i + 1, cols_[i].name);
    }
    label = cells_[seg_col_];
    return true;
  }

  void append_row(const std::vector<double>& vals, std::size_t lineno) {
    Segment& s = curve_.segments.back();
    for (std::size_t i = 0; i < vals.size(); ++i) {
      if (targets_[i].vec == nullptr) continue;
      const double v = vals[i] * targets_[i].factor;
      if (!(std::fabs(v) <= kMaxSiMagnitude)) {
        FileLocation where;
        where.line = lineno;
        where.column = i + 1;
        throw ParseError(file_, where,
                         fmt::format("column '{}': {} overflows in a unit conversion (in SI it must stay "
                                     "within +-{:.3g} to be finite in every unit down to femto)",
                                     cols_[i].name, vals[i], kMaxSiMagnitude));
      }
      (s.*targets_[i].vec).push_back(v);
    }
  }

  void read_rows() {
    std::vector<double> vals(cols_.size());
    std::string_view label;
    std::size_t rows = 0;
    while (cur_.next(line_)) {
      const bool ok = scan_row(line_, vals, label);
      const std::size_t lineno = cur_.line_number();
      if (!ok || label.empty() || label.front() == '#') {
        if (!careful_row(line_, lineno, vals, label)) continue;
      }
      if (curve_.segments.empty() || label != current_label_) start_segment(label, lineno);
      append_row(vals, lineno);
      ++rows;
    }
    if (rows == 0) {
      FileLocation where;
      where.line = header_line_;
      throw ParseError(file_, where, "no data rows after the header");
    }
  }
};

ForceCurve parse_native(const FileData& fd) {
  const std::string& file = fd.display;
  if (fd.is_directory) throw ParseError(file, {}, "is a directory, not a curve file");
  require_text(fd.view(), file, "native reader");
  return NativeParser(fd).parse();
}

// Metadata are written with the shortest digits that read back to the same double.
std::string fmt_num(double v) { return fmt::format("{}", v); }

}  // namespace

int probe_native(const FileData& fd) {
  if (fd.is_directory) return 0;
  std::string_view v = fd.view();
  return without_bom(v).starts_with(kMagic) ? 100 : 0;
}

std::unique_ptr<CurveReader> open_native(std::shared_ptr<const FileData> fd,
                                         const ReadOptions& opts) {
  std::vector<ForceCurve> curves;
  curves.push_back(parse_native(*fd));
  return std::make_unique<VectorReader>("native", std::move(curves), opts);
}

}  // namespace afm::io::detail

namespace afm::io {

void write_native(const ForceCurve& c, std::ostream& out) {
  const Metadata& m = c.meta;
  out << "# afm-curve: 1\n";
  auto line = [&out](std::string_view key, const std::string& v) {
    if (!v.empty()) out << "# " << key << ": " << v << "\n";
  };
  auto q = [&](const char* key, const std::optional<double>& v, double unit, const char* u) {
    if (v) out << "# " << key << ": " << detail::fmt_num(*v / unit) << " " << u << "\n";
  };
  // The numeric keys, from the table the readers share (io/metadata_keys.hpp).
  for (std::size_t i = 0; i < detail::kWrittenQuantityKeys; ++i) {
    const auto& k = detail::qk::kQuantityKeys[i];
    if (const auto& v = m.*(k.member))
      out << "# " << k.key << ": " << detail::fmt_num(*v / k.native_unit) << " " << k.native_unit_text << "\n";
  }
  for (const auto& k : detail::kTextKeys) line(k.key, m.*(k.member));
  if (!m.format.empty() && m.format != "native") line("source_format", m.format);
  if (!m.source_file.empty() && m.format != "native") line("source_file", m.source_file);
  if (m.grid) {
    out << "# grid_index: " << m.grid->index << "\n";
    if (m.grid->ix) out << "# grid_ix: " << *m.grid->ix << "\n";
    if (m.grid->iy) out << "# grid_iy: " << *m.grid->iy << "\n";
    if (m.grid->nx) out << "# grid_nx: " << *m.grid->nx << "\n";
    if (m.grid->ny) out << "# grid_ny: " << *m.grid->ny << "\n";
    q("position_x", m.grid->x_m, 1e-6, "um");
    q("position_y", m.grid->y_m, 1e-6, "um");
  }
  for (const auto& [k, v] : m.extra) {
    if (k.find(':') == std::string::npos && v.find('\n') == std::string::npos) line(k, v);
  }
  if (c.segments.empty()) throw InvalidArgument("write_native: the curve has no segments");
  const DeflectionUnit du = c.segments.front().deflection_unit;
  bool has_time = true, has_height = true, has_lateral = true;
  for (const auto& s : c.segments) {
    if (s.deflection_unit != du)
      throw InvalidArgument("write_native: segments store deflection in different units");
    has_time = has_time && s.time_s.size() == s.size();
    has_height = has_height && s.height_measured_m.size() == s.size();
    has_lateral = has_lateral && s.lateral.size() == s.size();
  }
  const std::string lat_unit = has_lateral ? c.segments.front().lateral_unit : "";
  const double dscale = du == DeflectionUnit::metre ? 1e9 : du == DeflectionUnit::newton ? 1e9 : 1.0;
  out << "segment,z_nm,"
      << (du == DeflectionUnit::metre ? "deflection_nm" : du == DeflectionUnit::newton ? "force_nN" : "deflection_V");
  if (has_time) out << ",time_s";
  if (has_height) out << ",height_measured_nm";
  if (has_lateral) out << ",lateral_" << (lat_unit.empty() ? "V" : lat_unit);
  out << "\n";
  fmt::memory_buffer buf;
  for (const auto& s : c.segments) {
    const char* label = to_string(s.kind);
    for (std::size_t i = 0; i < s.size(); ++i) {
      fmt::format_to(std::back_inserter(buf), "{},{:.10g},{:.10g}", label, s.z_m[i] * 1e9,
                     s.deflection[i] * dscale);
      if (has_time) fmt::format_to(std::back_inserter(buf), ",{:.10g}", s.time_s[i]);
      if (has_height) fmt::format_to(std::back_inserter(buf), ",{:.10g}", s.height_measured_m[i] * 1e9);
      if (has_lateral) fmt::format_to(std::back_inserter(buf), ",{:.10g}", s.lateral[i]);
      buf.push_back('\n');
    }
    out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
    buf.clear();
  }
}

void write_native(const ForceCurve& curve, const std::filesystem::path& path) {
  detail::write_file(path, [&](std::ostream& out) { write_native(curve, out); });
}

}  // namespace afm::io
