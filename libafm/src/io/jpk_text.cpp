// JPK Data Processing "TEXT EXPORT" (docs/formats.md, section jpk-text).
//
//   # TEXT EXPORT
//   # data-description.instrument: JPK01466-CellHesion-200      <- "# key: value" header
//   # force-settings.extend-scan-time: 3.0
//   ...
//   # segmentIndex: 0                                           <- one block per segment
//   # segment: extend
//   # columns: smoothedMeasuredHeight vDeflection height ... seriesTime time
//   # sensitivity: 6.086E-8
//   # springConstant: 0.061000000000000006
//   # calibrationSlots: nominal force nominal calibrated ... elapsed elapsed
//   # units: m N m m m m m s s
//   #
//   4.7402853E-5 1.12304654E-8 5.1662635E-5 ...                  <- space-separated rows
//
// Each segment brings its own column set (a pause segment has fewer). Columns are chosen
// by name; their unit comes from the `# units:` line (or, without it, from the slot in
// `# calibrationSlots:`). JPK's height grows away from the sample, so z = -height and
// height_measured = -measuredHeight; vDeflection is already positive in repulsion.
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <map>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <ostream>
#include <vector>
#include <optional>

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

constexpr std::string_view kReader = "JPK text reader";
// Prefix of the metadata lines libafm's writer adds (what JPK has no field for).
constexpr std::string_view kLibafmPrefix = "libafm.";

// Candidate columns per quantity, best first. z is the piezo ("height"); without it, a
// measured height stands in.
constexpr std::array<std::string_view, 7> kZ = {
    "height", "measuredHeight", "strainGaugeHeight", "capacitiveSensorHeight",
    "smoothedMeasuredHeight", "smoothedStrainGaugeHeight", "smoothedCapacitiveSensorHeight"};
constexpr std::array<std::string_view, 6> kMeasured = {
    "measuredHeight", "strainGaugeHeight", "capacitiveSensorHeight",
    "smoothedMeasuredHeight", "smoothedStrainGaugeHeight", "smoothedCapacitiveSensorHeight"};
constexpr std::array<std::string_view, 2> kDeflection = {"vDeflection", "smoothedVDeflection"};
constexpr std::array<std::string_view, 2> kTime = {"seriesTime", "time"};
constexpr std::array<std::string_view, 2> kLateral = {"hDeflection", "smoothedHDeflection"};

// Keys that describe one segment's block, not the curve.
bool is_segment_key(std::string_view k) {
  return k == "segmentIndex" || k == "segment" || k == "direction" || k == "columns" || k == "fancyNames" ||
         k == "units" || k == "calibrationSlots" || k == "recorded-num-points" ||
         k == "sensitivity" || k == "springConstant";
}

struct KeyValue {
  std::string key, value;
  std::size_t line = 0;
};

// The '#' lines that precede one segment's rows.
struct Block {
  std::vector<KeyValue> keys;
  std::size_t first_line = 0;
  const KeyValue* find(std::string_view k) const {
    for (const auto& kv : keys)
      if (kv.key == k) return &kv;
    return nullptr;
  }
};

enum class Role { none, z, deflection, time, height_measured, lateral };

struct ColumnMap {
  std::vector<Role> roles;     // per file column
  std::vector<double> factor;  // per file column, to SI with our sign
  DeflectionUnit deflection_unit = DeflectionUnit::newton;
  std::string lateral_unit;
  std::size_t ncols = 0;
};

std::vector<std::string> words(std::string_view s) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && is_blank(s[i])) ++i;
    if (i >= s.size()) break;
    std::size_t j = i;
    while (j < s.size() && !is_blank(s[j])) ++j;
    out.emplace_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

std::string lowercase(std::string_view s) {
  std::string out(s);
  for (char& ch : out) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return out;
}

std::string unit_for_slot(std::string_view slot) {
  if (slot == "volts") return "V";
  if (slot == "force") return "N";
  if (slot == "elapsed") return "s";
  if (slot == "distance" || slot == "nominal" || slot == "calibrated" || slot == "absolute")
    return "m";
  return {};
}

double header_number(const KeyValue& kv, const std::string& file) {
  try {
    return units::parse_number(kv.value, kv.key);
  } catch (const InvalidArgument& e) {
    FileLocation where;
    where.line = kv.line;
    throw ParseError(file, where, std::string(kReader) + ": " + e.what());
  }
}

ColumnMap map_columns(const Block& b, std::size_t seg_no, const std::string& label,
                      const std::string& file) {
  const KeyValue* cols_kv = b.find("columns");
  if (cols_kv == nullptr) {
    FileLocation where;
    where.line = b.first_line;
    throw ParseError(file, where,
                     fmt::format("{}: segment {} ({}) has no '# columns:' line before its data",
                                 kReader, seg_no, label));
  }
  const auto names = words(cols_kv->value);
  const KeyValue* units_kv = b.find("units");
  const KeyValue* slots_kv = b.find("calibrationSlots");
  const auto unit_words = units_kv ? words(units_kv->value) : std::vector<std::string>{};
  const auto slot_words = slots_kv ? words(slots_kv->value) : std::vector<std::string>{};
  auto count_check = [&](const KeyValue* kv, std::size_t n, const char* what) {
    if (kv != nullptr && n != names.size()) {
      FileLocation where;
      where.line = kv->line;
      throw ParseError(file, where,
                       fmt::format("{}: '# {}:' lists {} entries for {} columns", kReader, what, n,
                                   names.size()));
    }
  };
  count_check(units_kv, unit_words.size(), "units");
  count_check(slots_kv, slot_words.size(), "calibrationSlots");
  for (std::size_t i = 0; i < names.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (names[i] == names[j]) {
        FileLocation where;
        where.line = cols_kv->line;
        where.column = i + 1;
        throw ParseError(file, where,
                         fmt::format("{}: duplicate column '{}' in '# columns:'", kReader, names[i]));
      }
    }
  }
  auto find = [&](auto const& candidates) -> std::optional<std::size_t> {
    for (auto c : candidates)
      for (std::size_t i = 0; i < names.size(); ++i)
        if (names[i] == c) return i;
    return std::nullopt;
  };
  ColumnMap m;
  m.ncols = names.size();
  m.roles.assign(names.size(), Role::none);
  m.factor.assign(names.size(), 1.0);
  const auto iz = find(kZ), id = find(kDeflection);
  if (!iz || !id) {
    FileLocation where;
    where.line = cols_kv->line;
    throw ParseError(file, where,
                     fmt::format("{}: segment {} ({}) has no {} column (columns: {})", kReader,
                                 seg_no, label, !iz ? "height" : "vDeflection", cols_kv->value));
  }
  auto hm = find(kMeasured);
  if (hm == iz) hm.reset();  // a measured height already used as z is not repeated
  struct Want {
    std::optional<std::size_t> col;
    Role role;
  };
  const Want wants[] = {{iz, Role::z},          {id, Role::deflection},      {find(kTime), Role::time},
                        {hm, Role::height_measured}, {find(kLateral), Role::lateral}};
  for (const auto& w : wants) {
    if (!w.col) continue;
    const std::size_t i = *w.col;
    std::string unit_text = i < unit_words.size() ? unit_words[i] : std::string();
    if (unit_text.empty() && i < slot_words.size()) unit_text = unit_for_slot(slot_words[i]);
    FileLocation where;
    where.line = units_kv ? units_kv->line : (slots_kv ? slots_kv->line : cols_kv->line);
    where.column = i + 1;
    if (unit_text.empty()) {
      throw ParseError(file, where,
                       fmt::format("{}: column '{}' has no unit (no '# units:' line and no known "
                                   "calibration slot)",
                                   kReader, names[i]));
    }
    units::Unit u;
    try {
      u = units::parse_unit(unit_text);
    } catch (const InvalidArgument& e) {
      throw ParseError(file, where, fmt::format("{}: column '{}': {}", kReader, names[i], e.what()));
    }
    auto need = [&](bool ok, const char* expected) {
      if (!ok) {
        throw ParseError(file, where,
                         fmt::format("{}: column '{}' has unit '{}', {} unit; expected {}", kReader,
                                     names[i], unit_text, u.dimension.a_name(), expected));
      }
    };
    namespace d = units::dim;
    double f = u.factor;
    switch (w.role) {
      case Role::z:
      case Role::height_measured:
        need(u.dimension == d::length, "a length unit");
        f = -f;  // JPK heights grow away from the sample
        break;
      case Role::deflection:
        need(u.dimension == d::force || u.dimension == d::length || u.dimension == d::voltage,
             "a force, length or voltage unit");
        m.deflection_unit = u.dimension == d::force    ? DeflectionUnit::newton
                            : u.dimension == d::length ? DeflectionUnit::metre
                                                       : DeflectionUnit::volt;
        break;
      case Role::time: need(u.dimension == d::time, "a time unit"); break;
      case Role::lateral:
        need(u.dimension == d::force || u.dimension == d::length || u.dimension == d::voltage,
             "a force, length or voltage unit");
        m.lateral_unit = u.dimension == d::force ? "N" : u.dimension == d::length ? "m" : "V";
        break;
      case Role::none: break;
    }
    m.roles[i] = w.role;
    m.factor[i] = f;
  }
  return m;
}

// "Wed Jun 30 12:04:16 BST 2021" -> ("2021-06-30", "12:04:16").
bool parse_java_date(const std::string& s, std::string& date, std::string& time) {
  const auto w = words(s);
  if (w.size() < 5) return false;
  static constexpr std::array<std::string_view, 12> months = {
      "Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec"};
  int month = 0;
  for (std::size_t i = 0; i < months.size(); ++i)
    if (w[1] == months[i]) month = static_cast<int>(i) + 1;
  const std::string& year = w.back();
  if (month == 0 || year.size() != 4 || w[3].size() != 8 || w[2].empty() || w[2].size() > 2)
    return false;
  date = fmt::format("{}-{:02d}-{:0>2}", year, month, w[2]);
  time = w[3];
  return true;
}

struct CurveBuilder {
  ForceCurve curve;
  std::vector<std::size_t> seg_lines;
  std::optional<std::string> index;
  long last_segment_index = -1;
  std::map<std::string, std::string> settings;  // force-settings.* and friends
};

class Parser {
 public:
  explicit Parser(const FileData& fd) : fd_(fd), file_(fd.display) {}

  std::vector<ForceCurve> run() {
    FastLines cur(without_bom(fd_.view()));
    std::string_view line;
    bool in_rows = false;
    while (cur.next(line)) {
      std::string_view t = trim(line);
      if (t.empty()) continue;
      if (t.front() == '#') {
        if (in_rows) {
          end_segment();
          in_rows = false;
          block_ = Block{};
        }
        std::string_view body = trim(t.substr(1));
        if (body.empty() || body == "TEXT EXPORT") continue;
        const auto colon = body.find(':');
        if (colon == std::string_view::npos) continue;  // a comment
        if (block_.keys.empty()) block_.first_line = cur.line_number();
        block_.keys.push_back({std::string(trim(body.substr(0, colon))),
                               std::string(trim(body.substr(colon + 1))), cur.line_number()});
        continue;
      }
      if (!in_rows) {
        begin_segment(cur.line_number());
        in_rows = true;
      }
      row(line, cur.line_number(), cur.at_end());
    }
    if (in_rows) end_segment();
    if (builder_) finish_curve();
    if (curves_.empty()) {
      throw ParseError(file_, {},
                       std::string(kReader) + ": no data rows (only '#' header lines)");
    }
    return std::move(curves_);
  }

 private:
  void begin_segment(std::size_t lineno) {
    const KeyValue* idx = block_.find("index");
    const KeyValue* seg_idx = block_.find("segmentIndex");
    long si = -1;
    if (seg_idx != nullptr) {
      const double v = header_number(*seg_idx, file_);
      if (v >= 0.0 && v < 1e9) si = static_cast<long>(v);
    }
    const bool new_curve =
        !builder_ || (idx != nullptr && builder_->index && *builder_->index != idx->value) ||
        (si >= 0 && builder_->last_segment_index >= 0 && si <= builder_->last_segment_index);
    if (new_curve) {
      if (builder_) finish_curve();
      builder_.emplace();
      builder_->curve.meta.format = "jpk-text";
      builder_->curve.meta.source_file = file_;
      if (idx != nullptr) builder_->index = idx->value;
    }
    CurveBuilder& b = *builder_;
    b.last_segment_index = si;
    const std::size_t seg_no = b.curve.segments.size();
    Segment s;
    // The old SPM export (about 2011) names a block by `# direction: trace|retrace`
    // instead of `# segment:`; resolve_trace_retrace() decides what those blocks are.
    const KeyValue* name = block_.find("segment");
    if (name == nullptr) name = block_.find("direction");
    s.label = name != nullptr ? name->value : fmt::format("segment {}", seg_no);
    s.kind = parse_segment_kind(s.label);
    map_ = map_columns(block_, seg_no, s.label, file_);
    s.deflection_unit = map_.deflection_unit;
    s.lateral_unit = map_.lateral_unit;
    if (const KeyValue* n = block_.find("recorded-num-points")) {
      const double v = header_number(*n, file_);
      // Bounded by the bytes left: a row takes at least two bytes per column.
      const double cap = static_cast<double>(fd_.bytes.size()) / static_cast<double>(2 * map_.ncols);
      if (v > 0 && v <= cap) {
        expected_points_ = static_cast<std::size_t>(v);
        for (auto* vec : {&s.z_m, &s.deflection, &s.time_s, &s.height_measured_m, &s.lateral})
          vec->reserve(*expected_points_);
      }
    } else {
      expected_points_.reset();
    }
    targets_.assign(map_.ncols, nullptr);
    vals_.assign(map_.ncols, 0.0);
    b.curve.segments.push_back(std::move(s));
    Segment& seg = b.curve.segments.back();
    for (std::size_t i = 0; i < map_.ncols; ++i) {
      switch (map_.roles[i]) {
        case Role::z: targets_[i] = &seg.z_m; break;
        case Role::deflection: targets_[i] = &seg.deflection; break;
        case Role::time: targets_[i] = &seg.time_s; break;
        case Role::height_measured: targets_[i] = &seg.height_measured_m; break;
        case Role::lateral: targets_[i] = &seg.lateral; break;
        case Role::none: break;
      }
    }
    b.seg_lines.push_back(lineno);
    apply_block_metadata(b, seg_no);
  }

  void apply_block_metadata(CurveBuilder& b, std::size_t seg_no) {
    Metadata& m = b.curve.meta;
    for (const KeyValue& kv : block_.keys) {
      const std::string& k = kv.key;
      if (k == "springConstant" || k == "sensitivity") {
        const double v = header_number(kv, file_);
        if (!(v > 0.0)) {
          FileLocation where;
          where.line = kv.line;
          throw ParseError(file_, where,
                           fmt::format("{}: {} must be positive, found '{}'", kReader, k, kv.value));
        }
        auto& slot = k == "springConstant" ? m.spring_constant_N_per_m : m.deflection_sensitivity_m_per_V;
        if (!slot) {
          slot = v;
        } else if (std::abs(*slot - v) > 1e-12 * std::abs(*slot)) {
          b.curve.warnings.push_back(fmt::format(
              "segment {}: {} {} differs from {} of an earlier segment; the first is used", seg_no,
              k, kv.value, *slot));
        }
        continue;
      }
      if (seg_no > 0 || is_segment_key(k)) continue;
      if (k == "data-description.instrument") {
        m.instrument = kv.value;
      } else if (k == "data-description.source-software") {
        m.software = kv.value.empty() ? std::string() : "JPK SPM " + kv.value;
      } else if (k == "date") {
        if (!parse_java_date(kv.value, m.date, m.time)) m.date = kv.value;
      } else if (k == "xPosition" || k == "yPosition" || k == "index") {
        if (!m.grid) m.grid.emplace();
        const double v = header_number(kv, file_);
        if (k == "xPosition") m.grid->x_m = v;
        else if (k == "yPosition") m.grid->y_m = v;
        else if (v >= 0 && v < 1e9) m.grid->index = static_cast<std::size_t>(v);
      } else if (k.starts_with(kLibafmPrefix) && apply_libafm_key(m, kv)) {
        continue;
      } else {
        m.extra.emplace(k, kv.value);
        b.settings.emplace(k, kv.value);
      }
    }
  }

  // A `# libafm.<key>: value` line the writer puts where JPK has no field: back onto the
  // typed metadata through the table native uses (io/metadata_keys.hpp), values in SI.
  // False for a key the table does not know (kept in extra).
  bool apply_libafm_key(Metadata& m, const KeyValue& kv) {
    const std::string_view key = std::string_view(kv.key).substr(kLibafmPrefix.size());
    auto fail = [&](std::string_view expected) {
      FileLocation where;
      where.line = kv.line;
      where.entry = "metadata key '" + kv.key + "'";
      return ParseError(file_, where,
                        fmt::format("{}: {}: expected {}, found '{}'", kReader, kv.key, expected, kv.value));
    };
    if (const QuantityKey* q = find_quantity_key(key); q != nullptr && !q->jpk_field) {
      double v = 0.0;
      if (!parse_double(kv.value, v) || !std::isfinite(v)) {
        throw fail(q->si_unit.empty() ? std::string("a finite number")
                                      : fmt::format("a finite number in {}", q->si_unit));
      }
      if (const auto expected = check_failure(*q, v); !expected.empty()) throw fail(expected);
      m.*(q->member) = v;
      return true;
    }
    if (const TextKey* t = find_text_key(key); t != nullptr && !t->jpk_field) {
      m.*(t->member) = kv.value;
      return true;
    }
    if (key == "time") {  // written only when the date line cannot carry it
      m.time = kv.value;
      return true;
    }
    if (key == "grid_ix" || key == "grid_iy") {
      double v = 0.0;
      if (!parse_double(kv.value, v) || !is_grid_index(v)) throw fail("a grid index (integer >= 0)");
      if (!m.grid) m.grid.emplace();
      (key == "grid_ix" ? m.grid->ix : m.grid->iy) = static_cast<std::size_t>(v);
      return true;
    }
    return false;
  }

  // One data row. The fast path parses the used cells in place and skips the others;
  // the careful path (split + number_cell) runs only to word an error.
  void row(std::string_view line, std::size_t lineno, bool last_row) {
    const char* p = line.data();
    const char* end = p + line.size();
    const std::size_t n = map_.ncols;
    bool ok = true;
    for (std::size_t i = 0; i < n; ++i) {
      while (p < end && is_blank(*p)) ++p;
      if (p >= end) {
        ok = false;
        break;
      }
      if (targets_[i] == nullptr) {
        while (p < end && !is_blank(*p)) ++p;
        continue;
      }
      double v = 0.0;
      auto r = fast_float::from_chars(p, end, v);
      if (r.ec != std::errc() || r.ptr == p || (r.ptr < end && !is_blank(*r.ptr)) || v - v != 0.0) {
        ok = false;
        break;
      }
      vals_[i] = v;
      p = r.ptr;
    }
    if (ok) {
      while (p < end && is_blank(*p)) ++p;
      ok = p == end;
    }
    if (!ok) careful_row(line, lineno, last_row);
    for (std::size_t i = 0; i < n; ++i)
      if (targets_[i] != nullptr) targets_[i]->push_back(vals_[i] * map_.factor[i]);
  }

  void careful_row(std::string_view line, std::size_t lineno, bool last_row) {
    cut_cells(line, ' ', cells_);
    const std::size_t n = map_.ncols;
    if (cells_.size() != n)
      throw cell_count_error(file_, entry_location({}, lineno), kReader, n, "cells", cells_.size(), last_row);
    const KeyValue* cols = block_.find("columns");
    const auto names = words(cols != nullptr ? cols->value : std::string());
    for (std::size_t i = 0; i < n; ++i) {
      if (targets_[i] == nullptr) continue;
      vals_[i] = number_cell(cells_[i], file_, lineno, i + 1, i < names.size() ? names[i] : "?");
    }
  }

  void end_segment() {
    if (!builder_ || builder_->curve.segments.empty()) return;
    Segment& s = builder_->curve.segments.back();
    if (expected_points_ && *expected_points_ != s.size()) {
      builder_->curve.warnings.push_back(
          fmt::format("segment {} ({}): {} rows, the header says recorded-num-points {}",
                      builder_->curve.segments.size() - 1, s.label, s.size(), *expected_points_));
    }
  }

  // The old SPM text export stores a force curve as a `trace` block (the approach) and a
  // `retrace` block (the retract) written in reverse time order. The same words name the
  // two lines of a lateral (friction) scan, so they become approach and retract only when
  // the data are a force ramp: the trace moves z towards the sample over most of its z
  // range and the retrace, in time order, moves it back. A block is in reverse time
  // order when its time column falls, or (without time) when its last row, not its first,
  // joins the end of the trace. Otherwise the kinds stay unknown, with a warning.
  void resolve_trace_retrace(ForceCurve& c) {
    auto named = [](const Segment& s, std::string_view w) { return lowercase(s.label) == w; };
    Segment* trace = nullptr;
    Segment* retrace = nullptr;
    std::size_t i_trace = 0, i_ret = 0;
    for (std::size_t i = 0; i < c.segments.size(); ++i) {
      Segment& s = c.segments[i];
      if (!trace && named(s, "trace")) {
        trace = &s;
        i_trace = i;
      } else if (!retrace && named(s, "retrace")) {
        retrace = &s;
        i_ret = i;
      }
    }
    if (!trace && !retrace) return;
    for (Segment* s : {trace, retrace}) {
      if (s == nullptr || s->size() < 2) continue;
      bool reversed = s->time_s.size() == s->size() && s->time_s.front() > s->time_s.back();
      if (s == retrace && trace != nullptr && s->time_s.size() != s->size() && !trace->z_m.empty())
        reversed = std::abs(s->z_m.back() - trace->z_m.back()) < std::abs(s->z_m.front() - trace->z_m.back());
      if (!reversed) continue;
      for (auto* v : {&s->z_m, &s->deflection, &s->time_s, &s->height_measured_m, &s->lateral})
        std::reverse(v->begin(), v->end());
      c.warnings.push_back(fmt::format("segment {} ({}) is stored in reverse time order; reversed",
                                       s == retrace ? i_ret : i_trace, s->label));
    }
    // Net z change over at least half the z range, in the expected direction.
    auto ramp = [](const Segment* s, double sign) {
      if (s == nullptr || s->size() < 3) return false;
      const auto [lo, hi] = std::minmax_element(s->z_m.begin(), s->z_m.end());
      const double net = sign * (s->z_m.back() - s->z_m.front());
      return *hi > *lo && net >= 0.5 * (*hi - *lo);
    };
    if (trace && retrace && ramp(trace, 1.0) && ramp(retrace, -1.0)) {
      trace->kind = SegmentKind::approach;
      retrace->kind = SegmentKind::retract;
      return;
    }
    c.warnings.push_back("trace/retrace blocks that are not a force ramp (z does not run towards the "
                         "sample and back): a scan line, not a force curve; segment kinds left unknown");
  }

  std::optional<double> setting(const CurveBuilder& b, const std::string& key) {
    auto it = b.settings.find(key);
    if (it == b.settings.end()) return std::nullopt;
    double v = 0.0;
    if (!parse_double(it->second, v) || !(v == v) || v - v != 0.0) return std::nullopt;
    return v;
  }

  void finish_curve() {
    CurveBuilder& b = *builder_;
    ForceCurve& c = b.curve;
    // Degenerate pause segments (fewer than 3 points) are dropped with a warning;
    // approach and retract segments that short are an error (check_segments).
    for (std::size_t i = 0; i < c.segments.size();) {
      const Segment& s = c.segments[i];
      if (s.size() < 3 && s.kind != SegmentKind::approach && s.kind != SegmentKind::retract) {
        c.warnings.push_back(fmt::format("segment {} ({}) has only {} point{}; dropped", i, s.label,
                                         s.size(), s.size() == 1 ? "" : "s"));
        c.segments.erase(c.segments.begin() + static_cast<std::ptrdiff_t>(i));
        b.seg_lines.erase(b.seg_lines.begin() + static_cast<std::ptrdiff_t>(i));
        continue;
      }
      ++i;
    }
    resolve_trace_retrace(c);
    check_segments(c, file_, b.seg_lines);
    // Durations and speed from the force settings the export carries.
    const auto z_len = setting(b, "force-settings.relative-z-start");
    const auto t_ext = setting(b, "force-settings.extend-scan-time");
    const auto t_ret = setting(b, "force-settings.retract-scan-time");
    const auto t_ext_pause = setting(b, "force-settings.extended-pause-time");
    const auto t_ret_pause = setting(b, "force-settings.retracted-pause-time");
    SegmentKind prev = SegmentKind::unknown;
    for (auto& s : c.segments) {
      std::optional<double> d;
      if (s.kind == SegmentKind::approach) d = t_ext;
      else if (s.kind == SegmentKind::retract) d = t_ret;
      else if (s.kind == SegmentKind::dwell)
        d = prev == SegmentKind::retract ? t_ret_pause : t_ext_pause;
      if (d && *d > 0.0) s.duration_s = *d;
      prev = s.kind;
    }
    if (z_len && *z_len > 0.0 && t_ext && *t_ext > 0.0) {
      c.meta.velocity_m_per_s = *z_len / *t_ext;
      if (t_ret && *t_ret > 0.0 && std::abs(*t_ret - *t_ext) > 1e-9 * *t_ext)
        c.meta.retract_velocity_m_per_s = *z_len / *t_ret;
    } else if (const Segment* a = c.find(SegmentKind::approach);
               a != nullptr && a->time_s.size() == a->size() && a->time_s.back() > a->time_s.front()) {
      // No settings: the mean speed of the approach segment.
      c.meta.velocity_m_per_s =
          std::abs(a->z_m.back() - a->z_m.front()) / (a->time_s.back() - a->time_s.front());
    }
    curves_.push_back(std::move(c));
    builder_.reset();
  }

  const FileData& fd_;
  const std::string& file_;
  Block block_;
  ColumnMap map_;
  std::vector<std::vector<double>*> targets_;
  std::vector<double> vals_;
  std::vector<std::string_view> cells_;
  std::optional<std::size_t> expected_points_;
  std::optional<CurveBuilder> builder_;
  std::vector<ForceCurve> curves_;
};

}  // namespace

int probe_jpk_text(const FileData& fd) {
  if (fd.is_directory) return 0;
  std::string_view v = fd.view();
  if (v.starts_with("\xEF\xBB\xBF")) v.remove_prefix(3);
  if (v.starts_with("# TEXT EXPORT")) return 100;
  const std::string_view head = v.substr(0, 1 << 16);
  if (head.find("\n# segmentIndex:") != std::string_view::npos &&
      head.find("\n# columns:") != std::string_view::npos &&
      head.find("\n# calibrationSlots:") != std::string_view::npos)
    return 60;
  // The old SPM export (about 2011): `# direction: trace|retrace` blocks with `# columns:`
  // and `# units:` but no `# TEXT EXPORT` line and no `# segmentIndex:`.
  const bool direction = head.starts_with("# direction:") || head.find("\n# direction:") != std::string_view::npos;
  if (direction && head.find("\n# columns:") != std::string_view::npos &&
      head.find("\n# units:") != std::string_view::npos)
    return 60;
  return 0;
}

std::unique_ptr<CurveReader> open_jpk_text(std::shared_ptr<const FileData> fd,
                                           const ReadOptions& opts) {
  if (fd->is_directory) throw ParseError(fd->display, {}, "is a directory, not a curve file");
  require_text(fd->view(), fd->display, kReader);
  Parser p(*fd);
  return std::make_unique<VectorReader>("jpk-text", p.run(), opts);
}

}  // namespace afm::io::detail

// --- writer --------------------------------------------------------------------------
//
// The layout of JPK's own exports (see the header comment and docs/formats.md): the curve
// header, then per segment the header again plus the segment keys and its rows. Written
// so that the reader above gets back every value it maps: z, deflection (unit kept),
// measured height, time, lateral; spring constant, sensitivity, speed (retract speed when
// it differs), instrument, date and time, grid index and position. Everything else the
// Metadata holds goes into `libafm.*` keys (SI values), read back into Metadata::extra.

namespace afm::io {

namespace {

std::string jpk_num(double v) { return fmt::format("{}", v); }

// "2021-06-30" + "12:04:16" -> "Wed Jun 30 12:04:16 UTC 2021" (java.util.Date's toString,
// as JPK writes `# date:`); empty when the date or time is not in that form.
std::string java_date(const std::string& date, const std::string& time) {
  int y = 0, mo = 0, d = 0;
  if (date.size() != 10 || time.size() != 8 || date[4] != '-' || date[7] != '-' || time[2] != ':' ||
      time[5] != ':' || std::sscanf(date.c_str(), "%4d-%2d-%2d", &y, &mo, &d) != 3 || mo < 1 || mo > 12 || d < 1 ||
      d > 31 || y < 1000)
    return {};
  static constexpr std::array<const char*, 12> months = {"Jan", "Feb", "Mar", "Apr", "May", "Jun",
                                                         "Jul", "Aug", "Sep", "Oct", "Nov", "Dec"};
  static constexpr std::array<const char*, 7> days = {"Sun", "Mon", "Tue", "Wed", "Thu", "Fri", "Sat"};
  // Sakamoto's day-of-week rule (Gregorian calendar).
  static constexpr std::array<int, 12> t = {0, 3, 2, 5, 0, 3, 5, 1, 4, 6, 2, 4};
  const int yy = mo < 3 ? y - 1 : y;
  const int wd = (yy + yy / 4 - yy / 100 + yy / 400 + t[static_cast<std::size_t>(mo - 1)] + d) % 7;
  return fmt::format("{} {} {:02d} {} UTC {}", days[static_cast<std::size_t>(wd)],
                     months[static_cast<std::size_t>(mo - 1)], d, time, y);
}

const char* jpk_segment_name(const Segment& s) {
  switch (s.kind) {
    case SegmentKind::approach: return "extend";
    case SegmentKind::retract: return "retract";
    case SegmentKind::dwell: return "pause";
    case SegmentKind::modulation: return "modulation";
    case SegmentKind::unknown: break;
  }
  return nullptr;
}

struct Unit {
  const char* slot;
  std::string unit;
};

Unit deflection_column_unit(DeflectionUnit u) {
  switch (u) {
    case DeflectionUnit::newton: return {"force", "N"};
    case DeflectionUnit::metre: return {"distance", "m"};
    case DeflectionUnit::volt: return {"volts", "V"};
  }
  return {"volts", "V"};
}

Unit lateral_column_unit(const std::string& u) {
  if (u == "N") return {"force", "N"};
  if (u == "m") return {"distance", "m"};
  return {"volts", u.empty() ? std::string("V") : u};
}

// Time a segment took: its duration, else its time span, else |dz| / speed.
std::optional<double> segment_time(const Segment& s, std::optional<double> speed) {
  if (s.duration_s && *s.duration_s > 0) return s.duration_s;
  if (s.time_s.size() == s.size() && s.size() >= 2 && s.time_s.back() > s.time_s.front())
    return s.time_s.back() - s.time_s.front();
  if (speed && *speed > 0 && s.size() >= 2 && s.z_m.back() != s.z_m.front())
    return std::abs(s.z_m.back() - s.z_m.front()) / *speed;
  return std::nullopt;
}

}  // namespace

void write_jpk_text(const ForceCurve& c, std::ostream& out) {
  if (c.segments.empty()) throw InvalidArgument("write_jpk_text: the curve has no segments");
  const Metadata& m = c.meta;
  bool has_time = true, has_height = true, has_lateral = true;
  for (const auto& s : c.segments) {
    if (s.empty()) throw InvalidArgument(fmt::format("write_jpk_text: segment '{}' has no points", s.label));
    has_time = has_time && s.time_s.size() == s.size();
    has_height = has_height && s.height_measured_m.size() == s.size();
    has_lateral = has_lateral && s.lateral.size() == s.size();
  }

  // The curve header (repeated before each segment, as JPK does).
  std::vector<std::pair<std::string, std::string>> header;
  std::map<std::string, bool> written;
  auto put = [&](const std::string& k, const std::string& v) {
    header.emplace_back(k, v);
    written[k] = true;
  };
  put("data-description.name", m.source_file.empty() ? std::string() : m.source_file);
  put("data-description.probe", m.probe);
  put("data-description.instrument", m.instrument);
  // The reader turns source-software "x" into "JPK SPM x"; other software is kept verbatim
  // as the modification software.
  constexpr std::string_view kJpkSpm = "JPK SPM ";
  if (m.software.compare(0, kJpkSpm.size(), kJpkSpm) == 0) {
    put("data-description.source-software", m.software.substr(kJpkSpm.size()));
  } else {
    put("data-description.source-software", "");
    put("data-description.modification-software", m.software);
  }
  if (m.grid) {
    put("index", std::to_string(m.grid->index));
    if (m.grid->x_m) put("xPosition", jpk_num(*m.grid->x_m));
    if (m.grid->y_m) put("yPosition", jpk_num(*m.grid->y_m));
  }
  // Speeds: the reader takes v = relative-z-start / extend-scan-time and a retract speed
  // only when retract-scan-time differs, so both times refer to the same z length.
  const Segment* app = c.find(SegmentKind::approach);
  const Segment* ret = c.find(SegmentKind::retract);
  const std::optional<double> t_ext = app ? segment_time(*app, m.velocity_m_per_s) : std::nullopt;
  if (t_ext) put("force-settings.extend-scan-time", jpk_num(*t_ext));
  if (m.velocity_m_per_s && *m.velocity_m_per_s > 0 && t_ext) {
    const double z_len = *m.velocity_m_per_s * *t_ext;
    const double v_ret = m.retract_velocity_m_per_s.value_or(*m.velocity_m_per_s);
    put("force-settings.retract-scan-time", jpk_num(v_ret == *m.velocity_m_per_s ? *t_ext : z_len / v_ret));
    put("force-settings.relative-z-start", jpk_num(z_len));
    put("force-settings.relative-z-end", "0.0");
  } else if (ret) {
    if (auto t = segment_time(*ret, m.retract_velocity_m_per_s)) put("force-settings.retract-scan-time", jpk_num(*t));
  }
  // Pause durations (the reader maps a pause after the retract to retracted-pause-time).
  SegmentKind prev = SegmentKind::unknown;
  for (const auto& s : c.segments) {
    if (s.kind == SegmentKind::dwell && s.duration_s) {
      const char* k = prev == SegmentKind::retract ? "force-settings.retracted-pause-time" : "force-settings.extended-pause-time";
      if (!written.count(k)) put(k, jpk_num(*s.duration_s));
    }
    prev = s.kind;
  }
  const std::string jd = java_date(m.date, m.time);
  if (!jd.empty()) {
    put("date", jd);
  } else {
    if (!m.date.empty()) put("date", m.date);
    if (!m.time.empty()) put(std::string(detail::kLibafmPrefix) + "time", m.time);
  }
  // What JPK has no field for: the native keys, SI values.
  // (io/metadata_keys.hpp: the table the native format and the jpk-text reader share).
  const std::string prefix(detail::kLibafmPrefix);
  for (std::size_t i = 0; i < detail::kWrittenQuantityKeys; ++i) {
    const auto& k = detail::qk::kQuantityKeys[i];
    if (const auto& v = m.*(k.member); v && !k.jpk_field) put(prefix + std::string(k.key), jpk_num(*v));
  }
  for (const auto& k : detail::kTextKeys) {
    const std::string& v = m.*(k.member);
    if (!k.jpk_field && !v.empty() && v.find('\n') == std::string::npos) put(prefix + std::string(k.key), v);
  }
  if (m.grid && m.grid->ix) put(prefix + "grid_ix", std::to_string(*m.grid->ix));
  if (m.grid && m.grid->iy) put(prefix + "grid_iy", std::to_string(*m.grid->iy));
  if (!m.format.empty() && m.format != "jpk-text" && m.format != "native") put(prefix + "source_format", m.format);
  for (const auto& [k, v] : m.extra) {
    if (written.count(k) || detail::is_segment_key(k) || k.empty() || k.find(':') != std::string::npos ||
        v.find('\n') != std::string::npos || k.find('\n') != std::string::npos)
      continue;
    put(k, v);
  }

  fmt::memory_buffer buf;
  auto out_buf = std::back_inserter(buf);
  fmt::format_to(out_buf, "# TEXT EXPORT\n");
  for (std::size_t si = 0; si < c.segments.size(); ++si) {
    const Segment& s = c.segments[si];
    for (const auto& [k, v] : header) fmt::format_to(out_buf, "# {}: {}\n", k, v);
    fmt::format_to(out_buf, "#\n# segmentIndex: {}\n# recorded-num-points: {}\n", si, s.size());
    const char* jpk_name = jpk_segment_name(s);
    const bool label_ok = !s.label.empty() && parse_segment_kind(s.label) == s.kind &&
                          s.label.find('\n') == std::string::npos;
    fmt::format_to(out_buf, "# segment: {}\n",
                   label_ok ? s.label : (jpk_name ? std::string(jpk_name) : fmt::format("segment-{}", si)));
    const Unit du = deflection_column_unit(s.deflection_unit);
    std::string cols = "height vDeflection", fancy = "\"Height\" \"Vertical Deflection\"",
                slots = std::string("calibrated ") + du.slot, units = "m " + du.unit;
    if (has_height) {
      cols += " measuredHeight";
      fancy += " \"Height (measured)\"";
      slots += " nominal";
      units += " m";
    }
    if (has_time) {
      cols += " seriesTime";
      fancy += " \"Series Time\"";
      slots += " elapsed";
      units += " s";
    }
    const Unit lu = lateral_column_unit(s.lateral_unit);
    if (has_lateral) {
      cols += " hDeflection";
      fancy += " \"Horizontal Deflection\"";
      slots += std::string(" ") + lu.slot;
      units += " " + lu.unit;
    }
    fmt::format_to(out_buf, "# columns: {}\n# fancyNames: {}\n", cols, fancy);
    if (m.deflection_sensitivity_m_per_V) fmt::format_to(out_buf, "# sensitivity: {}\n", jpk_num(*m.deflection_sensitivity_m_per_V));
    if (m.spring_constant_N_per_m) fmt::format_to(out_buf, "# springConstant: {}\n", jpk_num(*m.spring_constant_N_per_m));
    fmt::format_to(out_buf, "# calibrationSlots: {}\n# units: {}\n#\n", slots, units);
    auto finite = [&](double v, std::size_t i, const char* what) {
      if (!std::isfinite(v))
        throw InvalidArgument(fmt::format("write_jpk_text: segment {} ({}), point {}: {} = {}; expected a finite number",
                                          si, s.label, i, what, v));
      return v;
    };
    for (std::size_t i = 0; i < s.size(); ++i) {
      // JPK's height grows away from the sample: height = -z (the reader's z = -height).
      fmt::format_to(out_buf, "{:.10g} {:.10g}", -finite(s.z_m[i], i, "z"), finite(s.deflection[i], i, "deflection"));
      if (has_height) fmt::format_to(out_buf, " {:.10g}", -finite(s.height_measured_m[i], i, "height_measured"));
      if (has_time) fmt::format_to(out_buf, " {:.10g}", finite(s.time_s[i], i, "time"));
      if (has_lateral) fmt::format_to(out_buf, " {:.10g}", finite(s.lateral[i], i, "lateral"));
      buf.push_back('\n');
    }
    out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
    buf.clear();
  }
}

void write_jpk_text(const ForceCurve& curve, const std::filesystem::path& path) {
  detail::write_file(path, [&](std::ostream& out) { write_jpk_text(curve, out); });
}

}  // namespace afm::io
