// Generic delimited text (docs/formats.md, section delimited), read only when the user maps
// its columns with --columns (ReadOptions::columns):
//   --columns z:nm,deflection:V            by position: column 1 is z in nm, column 2 ...
//   --columns -,z:um,force:nN,segment      '-' (or 'skip') passes over a column
//   --columns "Height:z:nm,Defl:deflection:V"   name:quantity:unit maps by header name
// Quantities: z, deflection, force, time, height_measured, lateral, segment; a leading '-'
// on a quantity ("-z:nm") flips its sign, for tables whose z grows away from the sample.
// Cells are separated by tabs, semicolons, commas or blanks (found on the first data
// row); decimal commas are accepted when the separator is not a comma. Lines starting with
// '#' are comments; the line just before the first numeric row is the header when it has
// as many cells; lines above it are a preamble and ignored. Segments come from a segment
// column, or else the table is split at the turning point of z.
#include <algorithm>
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

constexpr std::string_view kReader = "delimited reader";

enum class Quantity { z, deflection, force, time, height_measured, lateral, segment, skip };

struct Spec {
  std::string name;  // header name; empty when mapped by position
  Quantity q = Quantity::skip;
  double factor = 1.0;  // to SI, with the sign flip
  DeflectionUnit deflection_unit = DeflectionUnit::metre;
  std::string lateral_unit;
  std::string text;  // the entry as given, for messages
};

std::optional<Quantity> quantity_of(std::string_view s) {
  if (s == "z") return Quantity::z;
  if (s == "deflection") return Quantity::deflection;
  if (s == "force") return Quantity::force;
  if (s == "time") return Quantity::time;
  if (s == "height_measured") return Quantity::height_measured;
  if (s == "lateral") return Quantity::lateral;
  if (s == "segment") return Quantity::segment;
  if (s == "-" || s == "skip") return Quantity::skip;
  return std::nullopt;
}

[[noreturn]] void bad_option(const std::string& msg) {
  throw InvalidArgument("--columns: " + msg +
                        " (expected entries quantity:unit by position or name:quantity:unit by "
                        "header name; quantities z, deflection, force, time, height_measured, "
                        "lateral, segment, '-' to skip; e.g. z:nm,deflection:V)");
}

Spec make_spec(const std::string& entry, std::string name, std::string_view qtext,
               std::string_view unit_text) {
  Spec s;
  s.text = entry;
  s.name = std::move(name);
  bool negate = false;
  if (qtext.size() > 1 && qtext.front() == '-') {
    negate = true;
    qtext.remove_prefix(1);
  }
  const auto q = quantity_of(qtext);
  if (!q) bad_option("unknown quantity '" + std::string(qtext) + "' in '" + entry + "'");
  s.q = *q;
  if (s.q == Quantity::segment || s.q == Quantity::skip) {
    if (!unit_text.empty()) bad_option("'" + entry + "': " + std::string(qtext) + " takes no unit");
    if (negate) bad_option("'" + entry + "': a sign flip needs a numeric quantity");
    return s;
  }
  if (unit_text.empty()) bad_option("'" + entry + "' has no unit");
  units::Unit u;
  try {
    u = units::parse_unit(unit_text);
  } catch (const InvalidArgument& e) {
    bad_option("'" + entry + "': " + e.what());
  }
  namespace d = units::dim;
  auto need = [&](bool ok, const char* expected) {
    if (!ok)
      bad_option("'" + entry + "': unit '" + std::string(unit_text) + "' is " +
                 u.dimension.a_name() + " unit; expected " + expected);
  };
  switch (s.q) {
    case Quantity::z:
    case Quantity::height_measured: need(u.dimension == d::length, "a length unit"); break;
    case Quantity::deflection:
      need(u.dimension == d::length || u.dimension == d::voltage, "a length or voltage unit");
      s.deflection_unit = u.dimension == d::voltage ? DeflectionUnit::volt : DeflectionUnit::metre;
      break;
    case Quantity::force:
      need(u.dimension == d::force, "a force unit");
      s.deflection_unit = DeflectionUnit::newton;
      break;
    case Quantity::time: need(u.dimension == d::time, "a time unit"); break;
    case Quantity::lateral:
      need(u.dimension == d::voltage || u.dimension == d::force, "a voltage or force unit");
      s.lateral_unit = u.dimension == d::voltage ? "V" : "N";
      break;
    case Quantity::segment:
    case Quantity::skip: break;
  }
  s.factor = negate ? -u.factor : u.factor;
  return s;
}

std::vector<Spec> parse_columns_option(const std::string& text, bool& by_name) {
  std::vector<Spec> specs;
  std::size_t start = 0;
  int named = 0, positional = 0;
  while (start <= text.size()) {
    std::size_t comma = text.find(',', start);
    if (comma == std::string::npos) comma = text.size();
    const std::string entry(trim(std::string_view(text).substr(start, comma - start)));
    start = comma + 1;
    if (entry.empty()) bad_option("empty entry in '" + text + "'");
    std::vector<std::string> f;
    std::size_t s0 = 0;
    for (std::size_t i = 0; i <= entry.size(); ++i) {
      if (i == entry.size() || entry[i] == ':') {
        f.emplace_back(trim(std::string_view(entry).substr(s0, i - s0)));
        s0 = i + 1;
      }
    }
    if (f.size() == 1) {
      specs.push_back(make_spec(entry, {}, f[0], {}));
      ++positional;
    } else if (f.size() == 2) {
      const std::string_view q = !f[0].empty() && f[0][0] == '-' && f[0].size() > 1
                                     ? std::string_view(f[0]).substr(1)
                                     : std::string_view(f[0]);
      if (quantity_of(q) && f[0] != "segment" && f[0] != "-" && f[0] != "skip") {
        specs.push_back(make_spec(entry, {}, f[0], f[1]));
        ++positional;
      } else if (f[1] == "segment" || f[1] == "-" || f[1] == "skip") {
        if (f[0].empty()) bad_option("'" + entry + "' has an empty column name");
        specs.push_back(make_spec(entry, f[0], f[1], {}));
        ++named;
      } else {
        bad_option("'" + entry + "': '" + f[0] + "' is not a quantity");
      }
    } else if (f.size() == 3) {
      if (f[0].empty()) bad_option("'" + entry + "' has an empty column name");
      specs.push_back(make_spec(entry, f[0], f[1], f[2]));
      ++named;
    } else {
      bad_option("'" + entry + "' has " + std::to_string(f.size()) + " fields");
    }
    if (comma == text.size()) break;
  }
  if (named > 0 && positional > 0)
    bad_option("entries by position and by name are mixed in '" + text + "'");
  by_name = named > 0;
  auto count = [&](Quantity q) {
    return std::count_if(specs.begin(), specs.end(), [q](const Spec& s) { return s.q == q; });
  };
  if (count(Quantity::z) != 1) bad_option(count(Quantity::z) == 0 ? "no z column" : "z given twice");
  const auto nd = count(Quantity::deflection) + count(Quantity::force);
  if (nd != 1)
    bad_option(nd == 0 ? "no deflection or force column" : "deflection/force given twice");
  for (Quantity q : {Quantity::time, Quantity::height_measured, Quantity::lateral, Quantity::segment})
    if (count(q) > 1) bad_option("a quantity is given twice");
  if (by_name) {
    for (std::size_t i = 0; i < specs.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (specs[i].name == specs[j].name) bad_option("column '" + specs[i].name + "' mapped twice");
  }
  return specs;
}

char detect_delim(std::string_view line) {
  if (line.find('\t') != std::string_view::npos) return '\t';
  if (line.find(';') != std::string_view::npos) return ';';
  if (line.find(',') != std::string_view::npos) return ',';
  return ' ';
}

bool numeric_cell(std::string_view c, char decimal) {
  double v = 0.0;
  const char* e = c.data() + c.size();
  const char* q = scan_number(c.data(), e, v, decimal);
  if (q == e) return true;
  // NaN/inf still count as numbers here, so that the row is read and the cell reported.
  return parse_double(c, v, decimal == ',');
}

struct RowInfo {
  char delim = ',';
  char decimal = '.';
};

// True when the line is a data row: every cell numeric, except at most `text_cells` cells
// (a segment column).
bool is_data_row(std::string_view line, std::size_t text_cells, RowInfo& info,
                 std::vector<std::string_view>& cells) {
  info.delim = detect_delim(line);
  cut_cells(line, info.delim, cells);
  if (cells.empty()) return false;
  // The decimal separator that leaves fewer non-numeric cells ('.' on a tie).
  std::size_t best = cells.size() + 1;
  for (char decimal : {'.', ','}) {
    if (decimal == ',' && info.delim == ',') break;
    std::size_t text = 0;
    for (auto c : cells)
      if (!numeric_cell(c, decimal)) ++text;
    if (text < best) {
      best = text;
      info.decimal = decimal;
    }
  }
  return best <= text_cells && best < cells.size();
}

/// Segment boundaries [begin, end) with kinds.
struct Cut {
  std::size_t begin, end;
  SegmentKind kind;
  std::string label;
};

bool equal_ignoring_case(const std::string& a, const std::string& b) {
  return std::equal(a.begin(), a.end(), b.begin(), b.end(), [](char x, char y) {
    return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
  });
}

/// Reads a generic table through the --columns mapping: the first data row, the header,
/// each mapping's column, the rows, then the segments (a segment column or z's turning
/// point).
class DelimitedParser {
 public:
  DelimitedParser(const FileData& fd, const std::string& columns)
      : file_(fd.display), specs_(parse_columns_option(columns, by_name_)), cur_(without_bom(fd.view())) {
    has_segment_col_ =
        std::any_of(specs_.begin(), specs_.end(), [](const Spec& s) { return s.q == Quantity::segment; });
    curve_.meta.format = "delimited";
    curve_.meta.source_file = file_;
    curve_.meta.extra["columns"] = columns;
  }

  ForceCurve parse() {
    find_first_data();
    find_header();
    map_columns();
    name_specs();
    read_rows();
    const std::vector<Cut> cuts = has_segment_col_ ? cuts_by_label() : cuts_by_turning_point();
    make_segments(cuts);
    return std::move(curve_);
  }

 private:
  const std::string& file_;
  bool by_name_ = false;
  std::vector<Spec> specs_;
  bool has_segment_col_ = false;
  ForceCurve curve_;
  FastLines cur_;
  std::string_view line_;
  std::vector<std::string_view> cells_;
  std::string prev_line_, prev_comment_;
  std::size_t prev_no_ = 0, comment_no_ = 0;
  RowInfo info_;
  std::size_t first_data_ = 0, ncells_ = 0;
  std::vector<std::string> header_;
  std::size_t header_line_ = 0;
  std::vector<std::size_t> col_of_;
  // Rows into flat columns first; segments are cut afterwards.
  std::vector<double> z_, defl_, time_, hm_, lat_;
  std::vector<std::string> labels_;
  std::vector<std::size_t> row_lines_;

  /// Skips comments and text lines up to the first numeric row (kept in cells_).
  void find_first_data() {
    while (cur_.next(line_)) {
      std::string_view t = trim(line_);
      if (t.empty()) continue;
      if (t.front() == '#') {
        prev_comment_ = std::string(trim(t.substr(1)));
        comment_no_ = cur_.line_number();
        continue;
      }
      if (is_data_row(t, has_segment_col_ ? 1 : 0, info_, cells_)) {
        first_data_ = cur_.line_number();
        break;
      }
      prev_line_ = std::string(t);
      prev_no_ = cur_.line_number();
    }
    if (first_data_ == 0) {
      throw ParseError(file_, {},
                       std::string(kReader) + (prev_no_ > 0 ? ": no numeric data rows (header only?)"
                                                            : ": no numeric data rows"));
    }
    ncells_ = cells_.size();
  }

  /// The header: the line just above the data when it has as many cells, else a comment.
  void find_header() {
    std::vector<std::string_view> hc;
    for (const auto& [text, no] : {std::pair{prev_line_, prev_no_}, std::pair{prev_comment_, comment_no_}}) {
      if (no == 0 || no > first_data_) continue;
      cut_cells(text, info_.delim, hc);
      if (hc.size() == ncells_) {
        for (auto c : hc) header_.emplace_back(c);
        header_line_ = no;
        break;
      }
    }
    if (header_line_ == 0) return;
    for (std::size_t i = 0; i < header_.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (!header_[i].empty() && header_[i] == header_[j]) {
          FileLocation where;
          where.line = header_line_;
          where.column = i + 1;
          throw ParseError(file_, where,
                           fmt::format("{}: duplicate column '{}' in the header", kReader, header_[i]));
        }
  }

  /// Column index of every spec.
  void map_columns() {
    col_of_.assign(specs_.size(), 0);
    if (by_name_) {
      map_by_name();
      return;
    }
    if (specs_.size() > ncells_) {
      FileLocation where;
      where.line = first_data_;
      throw ParseError(file_, where,
                       fmt::format("{}: --columns maps {} columns, the first data row has {} cells",
                                   kReader, specs_.size(), ncells_));
    }
    for (std::size_t k = 0; k < specs_.size(); ++k) col_of_[k] = k;
  }

  /// By header name: exact first, then ignoring case.
  void map_by_name() {
    if (header_line_ == 0) {
      FileLocation where;
      where.line = first_data_;
      throw ParseError(file_, where,
                       fmt::format("{}: --columns maps by name, but the table has no header row",
                                   kReader));
    }
    for (std::size_t k = 0; k < specs_.size(); ++k) {
      std::optional<std::size_t> found;
      for (int pass = 0; pass < 2 && !found; ++pass) {
        for (std::size_t i = 0; i < header_.size(); ++i) {
          const bool eq = pass == 0 ? header_[i] == specs_[k].name : equal_ignoring_case(header_[i], specs_[k].name);
          if (eq) {
            found = i;
            break;
          }
        }
      }
      if (!found) {
        std::string names;
        for (const auto& h : header_) names += (names.empty() ? "" : ", ") + h;
        FileLocation where;
        where.line = header_line_;
        throw ParseError(file_, where,
                         fmt::format("{}: column '{}' (from --columns) is not in the header ({})",
                                     kReader, specs_[k].name, names));
      }
      col_of_[k] = *found;
    }
  }

  void name_specs() {
    for (std::size_t k = 0; k < specs_.size(); ++k) {
      if (header_line_ > 0 && specs_[k].q != Quantity::skip) {
        specs_[k].name = header_[col_of_[k]].empty() ? specs_[k].name : header_[col_of_[k]];
      } else if (specs_[k].name.empty()) {
        specs_[k].name = fmt::format("column {}", col_of_[k] + 1);
      }
    }
  }

  std::vector<double>* target(Quantity q) {
    switch (q) {
      case Quantity::z: return &z_;
      case Quantity::deflection:
      case Quantity::force: return &defl_;
      case Quantity::time: return &time_;
      case Quantity::height_measured: return &hm_;
      case Quantity::lateral: return &lat_;
      case Quantity::segment:
      case Quantity::skip: break;
    }
    return nullptr;
  }

  void take_row(std::size_t lineno) {
    if (cells_.size() != ncells_) {
      throw cell_count_error(file_, entry_location({}, lineno), kReader, ncells_, "cells", cells_.size(),
                             cur_.at_end());
    }
    for (std::size_t k = 0; k < specs_.size(); ++k) {
      const Spec& s = specs_[k];
      const std::string_view c = cells_[col_of_[k]];
      if (s.q == Quantity::skip) continue;
      if (s.q == Quantity::segment) {
        labels_.emplace_back(c);
        continue;
      }
      double v = 0.0;
      const char* e = c.data() + c.size();
      if (scan_number(c.data(), e, v, info_.decimal) != e)
        v = number_cell(c, file_, lineno, col_of_[k] + 1, s.name, info_.decimal == ',');
      target(s.q)->push_back(v * s.factor);
    }
    row_lines_.push_back(lineno);
  }

  void read_rows() {
    take_row(first_data_);
    while (cur_.next(line_)) {
      std::string_view t = trim(line_);
      if (t.empty() || t.front() == '#') continue;
      cut_cells(t, info_.delim, cells_);
      take_row(cur_.line_number());
    }
  }

  /// Segments from the segment column: a new segment where the label changes.
  std::vector<Cut> cuts_by_label() const {
    const std::size_t n = z_.size();
    std::vector<Cut> cuts;
    for (std::size_t i = 0; i < n; ++i) {
      if (cuts.empty() || labels_[i] != cuts.back().label) {
        if (!cuts.empty()) cuts.back().end = i;
        cuts.push_back({i, n, parse_segment_kind(labels_[i]), labels_[i]});
      }
    }
    // Numeric or boolean labels (0, 1, 2; False, True): first approach, last retract,
    // others dwell.
    const bool numeric = std::all_of(cuts.begin(), cuts.end(), [](const Cut& c) {
      double v = 0.0;
      std::string l;
      for (char ch : c.label) l += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
      return parse_double(c.label, v) || l == "false" || l == "true";
    });
    for (std::size_t k = 0; k < cuts.size(); ++k) {
      if (numeric) {
        cuts[k].kind = k == 0 ? SegmentKind::approach
                       : k + 1 == cuts.size() ? SegmentKind::retract
                                              : SegmentKind::dwell;
      } else if (cuts[k].kind == SegmentKind::unknown) {
        FileLocation where;
        where.line = row_lines_[cuts[k].begin];
        throw ParseError(file_, where,
                         fmt::format("{}: unknown segment name '{}' (expected approach|extend, "
                                     "dwell|pause, retract|withdraw, or segment numbers)",
                                     kReader, cuts[k].label));
      }
    }
    return cuts;
  }

  /// Without a segment column: approach up to z's turning point, retract after it.
  std::vector<Cut> cuts_by_turning_point() {
    auto& z = z_;
    const std::size_t n = z.size();
    std::vector<Cut> cuts;
    const auto [lo, hi] = std::minmax_element(z.begin(), z.end());
    const std::size_t imax = static_cast<std::size_t>(hi - z.begin());
    const std::size_t imin = static_cast<std::size_t>(lo - z.begin());
    if (n >= 2 && imax > 0 && imax + 1 < n) {
      cuts.push_back({0, imax + 1, SegmentKind::approach, "approach"});
      cuts.push_back({imax + 1, n, SegmentKind::retract, "retract"});
    } else if (n >= 2 && imin > 0 && imin + 1 < n) {
      for (double& v : z) v = -v;
      curve_.warnings.push_back(
          "z falls to its turning point: taken as growing away from the sample and negated "
          "(map it as -z:<unit> to say so)");
      cuts.push_back({0, imin + 1, SegmentKind::approach, "approach"});
      cuts.push_back({imin + 1, n, SegmentKind::retract, "retract"});
    } else {
      const bool up = n < 2 || z.back() >= z.front();
      curve_.warnings.push_back(fmt::format(
          "z has no turning point: the table is read as one {} segment (add a segment column to "
          "split it otherwise)",
          up ? "approach" : "retract"));
      cuts.push_back({0, n, up ? SegmentKind::approach : SegmentKind::retract, up ? "approach" : "retract"});
    }
    return cuts;
  }

  void make_segments(const std::vector<Cut>& cuts) {
    DeflectionUnit dunit = DeflectionUnit::metre;
    std::string lateral_unit;
    for (const auto& s : specs_) {
      if (s.q == Quantity::deflection || s.q == Quantity::force) dunit = s.deflection_unit;
      if (s.q == Quantity::lateral) lateral_unit = s.lateral_unit;
    }
    auto slice = [](const std::vector<double>& v, std::size_t b, std::size_t e) {
      return v.empty() ? std::vector<double>{}
                       : std::vector<double>(v.begin() + static_cast<std::ptrdiff_t>(b),
                                             v.begin() + static_cast<std::ptrdiff_t>(e));
    };
    std::vector<std::size_t> first_lines;
    for (const auto& c : cuts) {
      Segment s;
      s.kind = c.kind;
      s.label = c.label;
      s.deflection_unit = dunit;
      s.z_m = slice(z_, c.begin, c.end);
      s.deflection = slice(defl_, c.begin, c.end);
      s.time_s = slice(time_, c.begin, c.end);
      s.height_measured_m = slice(hm_, c.begin, c.end);
      s.lateral = slice(lat_, c.begin, c.end);
      s.lateral_unit = lateral_unit;
      curve_.segments.push_back(std::move(s));
      first_lines.push_back(row_lines_[c.begin]);
    }
    check_segments(curve_, file_, first_lines);
  }
};

ForceCurve parse(const FileData& fd, const std::string& columns) { return DelimitedParser(fd, columns).parse(); }

// Two rows that are numeric tables of at least two cells.
bool looks_like_table(std::string_view head) {
  FastLines cur(head);
  std::string_view line;
  std::vector<std::string_view> cells;
  RowInfo info;
  int rows = 0;
  while (cur.next(line) && rows < 2) {
    std::string_view t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    if (is_data_row(t, 1, info, cells) && cells.size() >= 2) ++rows;
  }
  return rows >= 2;
}

}  // namespace

// Any text file, at the lowest score: the reader of last resort, which needs --columns.
int probe_delimited(const FileData& fd) {
  if (fd.is_directory || fd.bytes.empty()) return 0;
  const std::string_view head = fd.view().substr(0, 1 << 14);
  if (head.find('\0') != std::string_view::npos) return 0;
  std::size_t controls = 0;
  for (char ch : head) {
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x20 && c != '\n' && c != '\r' && c != '\t' && c != '\f') ++controls;
  }
  return controls * 20 > head.size() ? 0 : 1;
}

std::unique_ptr<CurveReader> open_delimited(std::shared_ptr<const FileData> fd,
                                            const ReadOptions& opts) {
  if (fd->is_directory) throw ParseError(fd->display, {}, "is a directory, not a curve file");
  if (opts.columns.empty()) {
    if (!looks_like_table(fd->view().substr(0, 1 << 14))) {
      throw UnsupportedFormat(fd->display +
                              ": format not recognised (no reader matched its content; use "
                              "--format to force one, or --columns for a generic table)");
    }
    throw UnsupportedFormat(fd->display +
                            ": not a known instrument format; it looks like a delimited table: "
                            "map its columns with --columns (e.g. --columns z:nm,deflection:V, or "
                            "name:quantity:unit to map by header name)");
  }
  require_text(fd->view(), fd->display, kReader);
  std::vector<ForceCurve> curves;
  curves.push_back(parse(*fd, opts.columns));
  return std::make_unique<VectorReader>("delimited", std::move(curves), opts);
}

}  // namespace afm::io::detail
