// Exports of the afmformats Python package (docs/formats.md): "afmformats-tab" and
// "afmformats-h5". Both hold the afmformats columns in SI units:
//   force [N] (repulsion positive), height (piezo) [m], height (measured) [m], time [s],
//   segment (0/False approach, 1/True retract), tip position [m] (derived, not read)
// and the afmformats metadata keys ("spring constant", "sensitivity", ...).
// afmformats heights grow away from the sample (JPK's convention), ours toward it:
// z = -height (piezo), height_measured = -height (measured).
//
// .tab: "# afmformats <version>", a JSON block between "# BEGIN METADATA" and
// "# END METADATA" (each line commented), then the column-name line "# force<TAB>..." and
// tab-separated rows. Quirk: afmformats 0.13 writes no newline after the column names, so
// the first data row is glued to the last name ("...<TAB>time-6.77e-10<TAB>...").
// .h5: root attributes "software" = "afmformats" and "software version"; one group per
// curve ("0", "1", ...) whose attributes are the metadata and whose 1-D datasets are the
// columns. Read in process with the HDF5 C API from the bytes in memory (core driver, file
// image), after io/hdf5_check.cpp has checked the structure (libhdf5 1.10 crashes on some
// corrupt files, found by fuzzing), one file at a time (libhdf5 is not thread-safe).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <mutex>

#include <fmt/format.h>
#include <hdf5.h>
#include <nlohmann/json.hpp>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "afm/units.hpp"
#include "afm/utf8.hpp"
#include "io/format.hpp"
#include "io/hdf5_check.hpp"
#include "io/text.hpp"

namespace afm::io::detail {

namespace {

/// The afmformats columns libafm knows, and where each goes.
enum class Col { force, height_piezo, height_measured, time, segment, tip_position };
struct KnownColumn {
  std::string_view name;
  Col col;
};
constexpr KnownColumn kColumns[] = {{"height (measured)", Col::height_measured},
                                    {"height (piezo)", Col::height_piezo},
                                    {"tip position", Col::tip_position},
                                    {"segment", Col::segment},
                                    {"force", Col::force},
                                    {"time", Col::time}};

const KnownColumn* known_column(std::string_view name) {
  for (const auto& k : kColumns)
    if (k.name == name) return &k;
  return nullptr;
}

/// Column data of one curve, in the file's units (SI) and signs.
struct Columns {
  std::vector<double> force, height_piezo, height_measured, time, segment;
  std::vector<double>& of(Col c) {
    switch (c) {
      case Col::force: return force;
      case Col::height_piezo: return height_piezo;
      case Col::height_measured: return height_measured;
      case Col::time: return time;
      case Col::segment: return segment;
      case Col::tip_position: break;
    }
    return force;  // not reached: tip position is never stored
  }
};

std::string json_text(const nlohmann::json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

/// Applies one afmformats metadata key to our metadata.
void apply_meta(Metadata& m, const std::string& key, const nlohmann::json& v) {
  auto number = [&](std::optional<double>& dst) {
    if (v.is_number() && std::isfinite(v.get<double>()) && v.get<double>() > 0.0) dst = v.get<double>();
  };
  if (key == "spring constant") {
    number(m.spring_constant_N_per_m);
  } else if (key == "sensitivity") {
    number(m.deflection_sensitivity_m_per_V);
  } else if (key == "speed approach") {
    number(m.velocity_m_per_s);
  } else if (key == "speed retract") {
    number(m.retract_velocity_m_per_s);
  } else if (key == "instrument" && v.is_string()) {
    m.instrument = v.get<std::string>();
  } else if (key == "date" && v.is_string()) {
    m.date = v.get<std::string>();
  } else if (key == "time" && v.is_string()) {
    m.time = v.get<std::string>();
  } else if ((key == "position x" || key == "position y") && v.is_number()) {
    if (!m.grid) m.grid = GridPosition{};
    (key == "position x" ? m.grid->x_m : m.grid->y_m) = v.get<double>();
  } else if ((key == "grid index x" || key == "grid index y" || key == "grid shape x" ||
              key == "grid shape y") &&
             v.is_number_integer() && v.get<long long>() >= 0) {
    if (!m.grid) m.grid = GridPosition{};
    const auto n = static_cast<std::size_t>(v.get<long long>());
    if (key == "grid index x") m.grid->ix = n;
    if (key == "grid index y") m.grid->iy = n;
    if (key == "grid shape x") m.grid->nx = n;
    if (key == "grid shape y") m.grid->ny = n;
  }
  // Prefixed, so that afmformats' names ("sensitivity", "date") never collide with the
  // native format's keys when the curve is written out again.
  m.extra["afmformats." + key] = json_text(v);
}

void finish_meta(Metadata& m) {
  auto get = [&](const char* k) {
    auto it = m.extra.find(std::string("afmformats.") + k);
    return it == m.extra.end() ? std::string() : it->second;
  };
  const std::string sw = get("software"), ver = get("software version");
  if (!sw.empty()) m.software = ver.empty() ? sw : sw + " " + ver;
  if (m.grid) {
    const std::string e = get("enum");
    double idx = 0.0;
    if (parse_double(e, idx) && idx >= 0 && idx < 1e9) m.grid->index = static_cast<std::size_t>(idx);
  }
}

/// Builds the curve from its columns. `where` locates errors (a line, or an HDF5 group).
ForceCurve build_curve(Columns& c, Metadata meta, const std::string& file, const FileLocation& where,
                       const char* reader) {
  ForceCurve curve;
  curve.meta = std::move(meta);
  if (c.force.empty()) throw ParseError(file, where, std::string(reader) + ": no 'force' column");
  const bool piezo = !c.height_piezo.empty();
  if (!piezo && c.height_measured.empty()) {
    throw ParseError(file, where,
                     std::string(reader) + ": no 'height (piezo)' or 'height (measured)' column");
  }
  if (!piezo) curve.warnings.push_back("no 'height (piezo)' column: z is the measured height");
  const std::size_t n = c.force.size();
  for (Col k : {Col::height_piezo, Col::height_measured, Col::time, Col::segment}) {
    const auto& v = c.of(k);
    if (!v.empty() && v.size() != n) {
      throw ParseError(file, where,
                       fmt::format("{}: columns differ in length (force {}, other {})", reader, n, v.size()));
    }
  }
  if (c.segment.empty()) {
    curve.warnings.push_back("no 'segment' column: the whole curve is one approach segment");
    c.segment.assign(n, 0.0);
  }
  double max_seg = 0.0;
  for (double s : c.segment) {
    if (s < 0.0 || s > 1000.0 || s != std::floor(s)) {
      throw ParseError(file, where, fmt::format("{}: segment value {} is not a small whole number", reader, s));
    }
    max_seg = std::max(max_seg, s);
  }
  auto kind_of = [&](double s) {
    if (s == 0.0) return SegmentKind::approach;
    if (s == max_seg) return SegmentKind::retract;
    return max_seg == 2.0 ? SegmentKind::dwell : SegmentKind::unknown;
  };
  const std::vector<double>& zsrc = piezo ? c.height_piezo : c.height_measured;
  for (std::size_t i = 0; i < n; ++i) {
    if (curve.segments.empty() || c.segment[i] != c.segment[i - 1]) {
      Segment s;
      s.kind = kind_of(c.segment[i]);
      s.label = fmt::format("segment {}", c.segment[i]);
      s.deflection_unit = DeflectionUnit::newton;
      curve.segments.push_back(std::move(s));
    }
    Segment& s = curve.segments.back();
    s.z_m.push_back(-zsrc[i]);
    s.deflection.push_back(c.force[i]);
    if (!c.height_measured.empty()) s.height_measured_m.push_back(-c.height_measured[i]);
    if (!c.time.empty()) s.time_s.push_back(c.time[i]);
  }
  return curve;
}

// ---------------------------------------------------------------------------------------
// .tab

constexpr const char* kTab = "afmformats .tab reader";

FileLocation line_at(std::size_t line, std::optional<std::size_t> column = std::nullopt) {
  FileLocation w;
  w.line = line;
  w.column = column;
  return w;
}

/// A cell of a bool-or-number column ("True", "False", "1", "0.5").
double tab_value(std::string_view cell, Col col, const std::string& file, std::size_t line,
                 std::size_t column, std::string_view name) {
  if (col == Col::segment) {
    const std::string_view t = trim(cell);
    if (t == "True" || t == "true") return 1.0;
    if (t == "False" || t == "false") return 0.0;
  }
  return number_cell(cell, file, line, column, name);
}

/// Deepest nesting of arrays and objects the .tab metadata may have. afmformats writes a
/// flat object (depth 1); the limit keeps a hostile file (60,000 levels) from exhausting
/// the stack in a recursive JSON routine (nlohmann's dump and destructor recurse).
constexpr std::size_t kMaxJsonDepth = 64;

/// Throws ParseError when the JSON text nests deeper than kMaxJsonDepth (scanned before
/// parsing: brackets inside strings do not count). `first_line` is the block's first line.
void check_json_depth(std::string_view text, const std::string& file, std::size_t first_line) {
  std::size_t depth = 0, line = first_line;
  bool in_string = false, escaped = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') ++line;
    if (in_string) {
      if (escaped) escaped = false;
      else if (c == '\\') escaped = true;
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth) {
        throw ParseError(file, line_at(line),
                         fmt::format("{}: the metadata JSON nests deeper than {} levels (arrays/objects); "
                                     "expected afmformats' flat metadata object",
                                     kTab, kMaxJsonDepth));
      }
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
}

ForceCurve parse_tab(const FileData& fd) {
  const std::string& file = fd.display;
  require_text(fd.view(), file, kTab);
  LineCursor cur(fd.view());
  std::string_view line;
  std::string json_text_block;
  bool in_json = false, json_done = false;
  std::size_t json_line = 0;
  std::string_view header;
  std::size_t header_line = 0;
  std::optional<std::string_view> first_data;
  std::size_t first_data_line = 0;
  std::string exporter;
  while (cur.next(line)) {
    const std::string_view t = trim(line);
    if (t.empty()) continue;
    if (t.front() != '#') {
      first_data = t;
      first_data_line = cur.line_number();
      break;
    }
    const std::string_view body = trim(t.substr(1));
    if (body.starts_with("BEGIN METADATA")) {
      in_json = true;
      json_line = cur.line_number();
      continue;
    }
    if (body.starts_with("END METADATA")) {
      in_json = false;
      json_done = true;
      continue;
    }
    if (in_json) {
      json_text_block.append(body);
      json_text_block.push_back('\n');
      continue;
    }
    if (!json_done && body.starts_with("afmformats")) exporter = std::string(body);
    if (!body.empty()) {
      header = body;
      header_line = cur.line_number();
    }
  }
  if (in_json) throw ParseError(file, line_at(json_line), std::string(kTab) + ": '# BEGIN METADATA' without '# END METADATA'");
  if (header_line == 0) throw ParseError(file, line_at(cur.line_number()), std::string(kTab) + ": no column-name line ('# force<TAB>...')");
  Metadata meta;
  meta.format = "afmformats-tab";
  meta.source_file = file;
  std::vector<std::string> warnings;
  if (!json_text_block.empty()) {
    check_json_depth(json_text_block, file, json_line + 1);
    if (const std::size_t bad = first_invalid_utf8(json_text_block); bad != std::string::npos) {
      warnings.push_back(fmt::format("the metadata JSON is not valid UTF-8 (byte 0x{:02X} at offset {} of the "
                                     "block): invalid bytes replaced by U+FFFD",
                                     static_cast<unsigned char>(json_text_block[bad]), bad));
      json_text_block = to_valid_utf8(json_text_block);
    }
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(json_text_block);
    } catch (const nlohmann::json::exception& e) {
      throw ParseError(file, line_at(json_line), std::string(kTab) + ": the metadata block is not valid JSON (" + e.what() + ")");
    }
    if (!j.is_object()) throw ParseError(file, line_at(json_line), std::string(kTab) + ": the metadata block is not a JSON object");
    for (auto it = j.begin(); it != j.end(); ++it) apply_meta(meta, it.key(), it.value());
  }
  finish_meta(meta);
  if (!exporter.empty()) meta.extra["exported_by"] = exporter;

  // Column names, and the first data row when it is glued to the last name.
  std::vector<std::string_view> cells;
  split_cells(header, '\t', cells);
  std::vector<std::string> names;
  std::vector<std::string> glued;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const std::string_view cell = cells[i];
    if (known_column(cell) != nullptr || cell.empty()) {
      names.emplace_back(cell);
      continue;
    }
    const KnownColumn* prefix = nullptr;
    for (const auto& k : kColumns) {
      double v = 0.0;
      if (cell.starts_with(k.name) && cell.size() > k.name.size() &&
          parse_double(cell.substr(k.name.size()), v)) {
        prefix = &k;
        break;
      }
    }
    if (prefix == nullptr) {
      names.emplace_back(cell);  // a column we do not know: skipped below
      continue;
    }
    names.emplace_back(prefix->name);
    glued.emplace_back(cell.substr(prefix->name.size()));
    for (std::size_t j = i + 1; j < cells.size(); ++j) glued.emplace_back(cells[j]);
    break;
  }
  std::vector<const KnownColumn*> cols;
  for (const auto& nm : names) {
    cols.push_back(known_column(nm));
    if (cols.back() == nullptr) meta.extra["ignored column"] = nm;
  }
  Columns data;
  const std::size_t ncols = names.size();
  const std::size_t guess = fd.bytes.size() / 60 + 1;
  for (const auto* k : cols)
    if (k && k->col != Col::tip_position) data.of(k->col).reserve(guess);
  auto add_row = [&](const std::vector<std::string_view>& row, std::size_t lineno, bool at_end) {
    if (row.size() != ncols) {
      throw cell_count_error(file, line_at(lineno), kTab, ncols, "tab-separated cells", row.size(), at_end);
    }
    for (std::size_t i = 0; i < ncols; ++i) {
      if (cols[i] == nullptr || cols[i]->col == Col::tip_position) continue;
      data.of(cols[i]->col).push_back(tab_value(row[i], cols[i]->col, file, lineno, i + 1, names[i]));
    }
  };
  if (!glued.empty()) {
    std::vector<std::string_view> row(glued.begin(), glued.end());
    add_row(row, header_line, false);
  }
  if (first_data) {
    split_cells(*first_data, '\t', cells);
    add_row(cells, first_data_line, cur.at_end());
    while (cur.next(line)) {
      const std::string_view t = trim(line);
      if (t.empty() || t.front() == '#') continue;
      split_cells(t, '\t', cells);
      add_row(cells, cur.line_number(), cur.at_end());
    }
  }
  if (data.force.empty() && data.height_piezo.empty() && data.height_measured.empty()) {
    throw ParseError(file, line_at(header_line), std::string(kTab) + ": no data rows after the column names");
  }
  ForceCurve curve = build_curve(data, std::move(meta), file, line_at(header_line), kTab);
  curve.warnings.insert(curve.warnings.begin(), warnings.begin(), warnings.end());
  return curve;
}

// ---------------------------------------------------------------------------------------
// .h5

constexpr const char* kH5 = "afmformats HDF5 reader";
constexpr unsigned char kHdf5Magic[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};

/// Offset of the HDF5 superblock signature (0, 512, 1024, ... with a user block), or npos.
std::size_t hdf5_signature(std::string_view b) {
  for (std::size_t off = 0; off + 8 <= b.size() && off <= (1u << 20); off = off == 0 ? 512 : off * 2) {
    if (std::memcmp(b.data() + off, kHdf5Magic, 8) == 0) return off;
  }
  return std::string_view::npos;
}

/// One HDF5 identifier, closed with its own function.
class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      close_ = o.close_;
      o.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  ~Handle() { reset(); }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  void reset() {
    if (id_ >= 0 && close_ != nullptr) close_(id_);
    id_ = H5I_INVALID_HID;
  }
  hid_t id_ = H5I_INVALID_HID;
  herr_t (*close_)(hid_t) = nullptr;
};

/// Silences HDF5's own error printing while alive, and restores it after.
class QuietErrors {
 public:
  QuietErrors() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietErrors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  QuietErrors(const QuietErrors&) = delete;
  QuietErrors& operator=(const QuietErrors&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

/// The innermost message on HDF5's error stack (then clears it).
std::string hdf5_message() {
  std::string msg;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned, const H5E_error2_t* e, void* out) -> herr_t {
        auto* s = static_cast<std::string*>(out);
        if (s->empty() && e != nullptr && e->desc != nullptr) *s = e->desc;
        return 0;
      },
      &msg);
  H5Eclear2(H5E_DEFAULT);
  return msg.empty() ? "unknown HDF5 error" : msg;
}

FileLocation h5_at(const std::string& what) {
  FileLocation w;
  w.entry = what;
  return w;
}

[[noreturn]] void h5_fail(const std::string& file, const std::string& what, const std::string& msg) {
  throw ParseError(file, h5_at(what), std::string(kH5) + ": " + msg + " (HDF5: " + hdf5_message() + ")");
}

/// A scalar attribute as JSON (number or string); nullopt for types we do not read.
std::optional<nlohmann::json> read_attribute(hid_t obj, const char* name, const std::string& file,
                                             const std::string& what) {
  Handle a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  if (!a.valid()) h5_fail(file, what, std::string("cannot open attribute '") + name + "'");
  Handle type(H5Aget_type(a.get()), H5Tclose);
  Handle space(H5Aget_space(a.get()), H5Sclose);
  if (!type.valid() || !space.valid()) h5_fail(file, what, std::string("cannot read attribute '") + name + "'");
  if (H5Sget_simple_extent_npoints(space.get()) != 1) return std::nullopt;
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls == H5T_INTEGER) {
    long long v = 0;
    if (H5Aread(a.get(), H5T_NATIVE_LLONG, &v) < 0) h5_fail(file, what, std::string("cannot read attribute '") + name + "'");
    return nlohmann::json(v);
  }
  if (cls == H5T_FLOAT) {
    double v = 0.0;
    if (H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v) < 0) h5_fail(file, what, std::string("cannot read attribute '") + name + "'");
    return nlohmann::json(v);
  }
  if (cls != H5T_STRING) return std::nullopt;
  Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_cset(mem.get(), H5Tget_cset(type.get()));
  std::string out;
  if (H5Tis_variable_str(type.get()) > 0) {
    H5Tset_size(mem.get(), H5T_VARIABLE);
    char* p = nullptr;
    if (H5Aread(a.get(), mem.get(), &p) < 0) h5_fail(file, what, std::string("cannot read attribute '") + name + "'");
    if (p != nullptr) {
      out = std::string(p, strnlen(p, 1u << 20));
      H5free_memory(p);
    }
  } else {
    const std::size_t n = H5Tget_size(type.get());
    if (n == 0 || n > (1u << 20)) return std::nullopt;
    H5Tset_size(mem.get(), n + 1);
    H5Tset_strpad(mem.get(), H5T_STR_NULLTERM);
    std::string buf(n + 1, '\0');
    if (H5Aread(a.get(), mem.get(), buf.data()) < 0) h5_fail(file, what, std::string("cannot read attribute '") + name + "'");
    out = std::string(buf.c_str());
  }
  return nlohmann::json(out);
}

std::vector<std::string> attribute_names(hid_t obj, const std::string& file, const std::string& what) {
  std::vector<std::string> names;
  hsize_t idx = 0;
  const herr_t rc = H5Aiterate2(
      obj, H5_INDEX_NAME, H5_ITER_INC, &idx,
      [](hid_t, const char* name, const H5A_info_t*, void* out) -> herr_t {
        static_cast<std::vector<std::string>*>(out)->emplace_back(name);
        return 0;
      },
      &names);
  if (rc < 0) h5_fail(file, what, "cannot list attributes");
  return names;
}

/// One curve group of an afmformats HDF5 file, as read by libhdf5.
struct H5Curve {
  std::string group;
  std::map<std::string, nlohmann::json> attrs;  ///< scalar number and string attributes
  std::vector<std::string> unread;              ///< attributes of other types
  std::map<std::string, std::vector<double>> columns;
};

struct H5Content {
  std::string exporter;
  std::vector<H5Curve> curves;
};

/// libhdf5 (Debian's build) is not thread-safe: every call into it from this reader holds
/// this lock. A function-local static, created on first use, holding no data.
std::mutex& hdf5_lock() {
  static std::mutex m;
  return m;
}

/// Reads everything libafm uses from an afmformats HDF5 image, with libhdf5 (the caller
/// holds hdf5_lock() and has checked the structure). Throws ParseError.
H5Content h5_extract(const FileData& fd) {
  const std::string& file = fd.display;
  QuietErrors quiet;
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  if (!fapl.valid() || H5Pset_fapl_core(fapl.get(), 1 << 16, 0) < 0 ||
      H5Pset_file_image(fapl.get(), const_cast<char*>(fd.bytes.data()), fd.bytes.size()) < 0) {
    h5_fail(file, "", "cannot set up the in-memory file");
  }
  Handle h5(H5Fopen("afm-in-memory.h5", H5F_ACC_RDONLY, fapl.get()), H5Fclose);
  if (!h5.valid()) h5_fail(file, "", "not a readable HDF5 file (truncated or corrupt?)");
  const hid_t root = h5.get();
  std::map<std::string, nlohmann::json> root_attrs;
  for (const auto& n : attribute_names(root, file, "root attributes"))
    if (auto v = read_attribute(root, n.c_str(), file, "root attribute '" + n + "'")) root_attrs[n] = *v;
  auto sw = root_attrs.find("software");
  if (sw == root_attrs.end() || !sw->second.is_string()) {
    throw ParseError(file, h5_at("root attributes"),
                     std::string(kH5) + ": no root attribute 'software'; this HDF5 file is not an afmformats export");
  }
  if (sw->second.get<std::string>() != "afmformats") {
    throw ParseError(file, h5_at("root attribute 'software'"),
                     std::string(kH5) + ": expected 'afmformats', found '" + sw->second.get<std::string>() + "'");
  }
  H5Content out;
  out.exporter = "afmformats";
  if (auto v = root_attrs.find("software version"); v != root_attrs.end()) out.exporter += " " + json_text(v->second);
  // The curve groups: names that are whole numbers, in numeric order.
  std::vector<std::string> names, groups;
  hsize_t idx = 0;
  if (H5Literate(root, H5_INDEX_NAME, H5_ITER_INC, &idx,
                 [](hid_t, const char* name, const H5L_info_t*, void* o) -> herr_t {
                   static_cast<std::vector<std::string>*>(o)->emplace_back(name);
                   return 0;
                 },
                 &names) < 0) {
    h5_fail(file, "root group", "cannot list the groups");
  }
  for (const auto& n : names) {
    if (n.empty() || n.size() > 9 || !std::all_of(n.begin(), n.end(), [](char c) { return c >= '0' && c <= '9'; }))
      continue;
    groups.push_back(n);
  }
  std::sort(groups.begin(), groups.end(), [](const std::string& a, const std::string& b) {
    return a.size() != b.size() ? a.size() < b.size() : a < b;
  });
  if (groups.empty()) throw ParseError(file, h5_at("root group"), std::string(kH5) + ": no curve groups ('0', '1', ...)");
  // Deflate cannot expand more than ~1032:1: no dataset can hold more doubles than that.
  const std::uint64_t max_values = static_cast<std::uint64_t>(fd.bytes.size()) * 1032u + 4096u;
  for (const auto& name : groups) {
    const std::string what = "group /" + name;
    Handle g(H5Gopen2(root, name.c_str(), H5P_DEFAULT), H5Gclose);
    if (!g.valid()) h5_fail(file, what, "cannot open the group");
    H5Curve cj;
    cj.group = name;
    for (const auto& n : attribute_names(g.get(), file, what)) {
      if (auto v = read_attribute(g.get(), n.c_str(), file, what + ", attribute '" + n + "'")) cj.attrs[n] = std::move(*v);
      else cj.unread.push_back(n);
    }
    for (const auto& k : kColumns) {
      if (k.col == Col::tip_position) continue;
      const std::string dname(k.name);
      if (H5Lexists(g.get(), dname.c_str(), H5P_DEFAULT) <= 0) {
        H5Eclear2(H5E_DEFAULT);
        continue;
      }
      const std::string dwhat = what + ", dataset '" + dname + "'";
      Handle d(H5Dopen2(g.get(), dname.c_str(), H5P_DEFAULT), H5Dclose);
      if (!d.valid()) h5_fail(file, dwhat, "cannot open the dataset");
      Handle space(H5Dget_space(d.get()), H5Sclose);
      Handle type(H5Dget_type(d.get()), H5Tclose);
      if (!space.valid() || !type.valid()) h5_fail(file, dwhat, "cannot read the dataset's shape");
      const int nd = H5Sget_simple_extent_ndims(space.get());
      hsize_t dims[1] = {0};
      if (nd != 1 || H5Sget_simple_extent_dims(space.get(), dims, nullptr) != 1) {
        throw ParseError(file, h5_at(dwhat), fmt::format("{}: expected a 1-D dataset, found {} dimensions", kH5, nd));
      }
      const H5T_class_t cls = H5Tget_class(type.get());
      if (cls != H5T_INTEGER && cls != H5T_FLOAT) {
        throw ParseError(file, h5_at(dwhat), std::string(kH5) + ": expected a numeric dataset (integer or float)");
      }
      if (dims[0] > max_values) {
        throw ParseError(file, h5_at(dwhat),
                         fmt::format("{}: the dataset claims {} values, more than a {}-byte file can hold", kH5,
                                     dims[0], fd.bytes.size()));
      }
      if (dims[0] > fd.max_unpacked / sizeof(double)) {
        throw_unpacked_limit(file, h5_at(dwhat), fmt::format("{}: the dataset's {} values unpack to", kH5, dims[0]),
                             fd.max_unpacked);
      }
      std::vector<double> v(static_cast<std::size_t>(dims[0]));
      if (!v.empty() && H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0) {
        h5_fail(file, dwhat, "cannot read the data (truncated or corrupt?)");
      }
      cj.columns[dname] = std::move(v);
    }
    out.curves.push_back(std::move(cj));
  }
  return out;
}

class H5Reader : public CurveReader {
 public:
  H5Reader(std::shared_ptr<const FileData> fd, const ReadOptions& opts) : fd_(std::move(fd)), opts_(opts) {
    const std::string& file = fd_->display;
    const std::size_t off = hdf5_signature(fd_->view());
    if (off == std::string_view::npos) throw ParseError(file, {}, std::string(kH5) + ": no HDF5 signature");
    // libhdf5 1.10 crashes on some corrupt files (found by fuzzing): their structure is
    // checked first, so that libhdf5 only sees images whose sizes and addresses fit.
    check_hdf5_structure(fd_->view(), off, file);
    std::lock_guard<std::mutex> lock(hdf5_lock());
    data_ = h5_extract(*fd_);
  }

  std::optional<ForceCurve> next() override {
    if (pos_ >= data_.curves.size()) return std::nullopt;
    ForceCurve c = build(data_.curves[pos_++]);
    c.apply(opts_.overrides);
    return c;
  }
  std::optional<std::size_t> size_hint() const override { return data_.curves.size(); }
  bool can_continue() const override { return pos_ < data_.curves.size(); }
  std::string format() const override { return "afmformats-h5"; }

 private:
  ForceCurve build(H5Curve& cj) const {
    const std::string& file = fd_->display;
    const std::string what = "group /" + cj.group;
    Metadata meta;
    meta.format = "afmformats-h5";
    meta.source_file = file;
    for (const auto& [k, v] : cj.attrs) apply_meta(meta, k, v);
    for (const auto& n : cj.unread) meta.extra[n] = "(attribute type not read)";
    finish_meta(meta);
    meta.extra["exported_by"] = data_.exporter;
    Columns data;
    for (auto& [name, values] : cj.columns) {
      const KnownColumn* k = known_column(name);
      if (k == nullptr || k->col == Col::tip_position) continue;
      for (std::size_t i = 0; i < values.size(); ++i) {
        if (!std::isfinite(values[i])) {
          throw ParseError(file, h5_at(fmt::format("{}, dataset '{}', index {}", what, name, i)),
                           std::string(kH5) + ": non-finite value (NaN and infinity are not accepted)");
        }
      }
      data.of(k->col) = std::move(values);
    }
    return build_curve(data, std::move(meta), file, h5_at(what), kH5);
  }

  std::shared_ptr<const FileData> fd_;
  ReadOptions opts_;
  H5Content data_;
  std::size_t pos_ = 0;
};

}  // namespace

int probe_afmformats_tab(const FileData& fd) {
  if (fd.is_directory) return 0;
  const std::string_view head = fd.view().substr(0, std::min<std::size_t>(fd.bytes.size(), 16384));
  if (!head.starts_with("#")) return 0;
  const bool begin = head.find("# BEGIN METADATA") != std::string_view::npos;
  const bool end = head.find("# END METADATA") != std::string_view::npos;
  const bool named = head.starts_with("# afmformats");
  if (begin && end && (named || head.find("\n# force\t") != std::string_view::npos)) return 90;
  return 0;
}

std::unique_ptr<CurveReader> open_afmformats_tab(std::shared_ptr<const FileData> fd, const ReadOptions& opts) {
  std::vector<ForceCurve> curves;
  curves.push_back(parse_tab(*fd));
  return std::make_unique<VectorReader>("afmformats-tab", std::move(curves), opts);
}

int probe_afmformats_h5(const FileData& fd) {
  if (fd.is_directory) return 0;
  return hdf5_signature(fd.view()) != std::string_view::npos ? 90 : 0;
}

std::unique_ptr<CurveReader> open_afmformats_h5(std::shared_ptr<const FileData> fd, const ReadOptions& opts) {
  return std::make_unique<H5Reader>(std::move(fd), opts);
}

}  // namespace afm::io::detail
