// Internal: fast pieces shared by the table-shaped text readers (native, jpk-text,
// nanoscope-text, delimited). Lines are found with memchr, numbers are parsed in place with
// fast_float, so a data row costs no allocation. Every fast path has a slow twin in
// text.hpp (split_cells, number_cell) that the readers call only to word an error.
#pragma once

#include <cstddef>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include <fast_float/fast_float.h>
#include <fmt/format.h>

#include "afm/curve.hpp"
#include "afm/error.hpp"
#include "io/text.hpp"

namespace afm::io::detail {

/// Lines of a buffer. Splits on '\n' (dropping a '\r' before it); a buffer with no '\n'
/// at all is split on '\r' (old Mac line ends). line_number() is 1-based.
class FastLines {
 public:
  explicit FastLines(std::string_view data)
      : p_(data.data()), end_(data.data() + data.size()),
        sep_(std::memchr(data.data(), '\n', data.size()) != nullptr ? '\n' : '\r') {}
  bool next(std::string_view& line) {
    if (p_ >= end_) return false;
    const char* nl = static_cast<const char*>(std::memchr(p_, sep_, static_cast<std::size_t>(end_ - p_)));
    const char* stop = nl != nullptr ? nl : end_;
    const char* e = stop;
    if (sep_ == '\n' && e > p_ && e[-1] == '\r') --e;
    line = std::string_view(p_, static_cast<std::size_t>(e - p_));
    p_ = nl != nullptr ? nl + 1 : end_;
    ++line_;
    return true;
  }
  std::size_t line_number() const { return line_; }
  bool at_end() const { return p_ >= end_; }
  /// Bytes not yet read.
  std::string_view rest() const { return std::string_view(p_, static_cast<std::size_t>(end_ - p_)); }

 private:
  const char* p_;
  const char* end_;
  char sep_;
  std::size_t line_ = 0;
};

inline bool is_blank(char c) { return c == ' ' || c == '\t'; }

/// Parses a number at p (leading spaces and one '+' allowed; tabs are left alone, as they
/// may be the delimiter) and skips the spaces after it. Returns the position after them,
/// or nullptr when p does not start a finite number. `decimal` is '.' or ','.
inline const char* scan_number(const char* p, const char* end, double& v, char decimal = '.') {
  while (p < end && *p == ' ') ++p;
  if (p < end && *p == '+') ++p;
  fast_float::parse_options opts{fast_float::chars_format::general, decimal};
  auto r = fast_float::from_chars_advanced(p, end, v, opts);
  if (r.ec != std::errc() || r.ptr == p) return nullptr;
  if (v - v != 0.0) return nullptr;  // NaN or infinity: the caller words the error
  p = r.ptr;
  while (p < end && *p == ' ') ++p;
  return p;
}

/// Ends of the cells of one row for a single-character delimiter, without allocating
/// strings. With delim == ' ' runs of blanks separate cells and leading/trailing blanks
/// are ignored. Returns the number of cells written to `cells` (a reused vector).
inline std::size_t cut_cells(std::string_view line, char delim, std::vector<std::string_view>& cells) {
  cells.clear();
  const char* p = line.data();
  const char* end = p + line.size();
  if (delim == ' ') {
    while (true) {
      while (p < end && is_blank(*p)) ++p;
      if (p >= end) break;
      const char* s = p;
      while (p < end && !is_blank(*p)) ++p;
      cells.emplace_back(s, static_cast<std::size_t>(p - s));
    }
    return cells.size();
  }
  while (true) {
    const char* d = static_cast<const char*>(std::memchr(p, delim, static_cast<std::size_t>(end - p)));
    const char* e = d != nullptr ? d : end;
    const char* s = p;
    const char* t = e;
    while (s < t && is_blank(*s)) ++s;
    while (t > s && (is_blank(t[-1]) || t[-1] == '\r')) --t;
    cells.emplace_back(s, static_cast<std::size_t>(t - s));
    if (d == nullptr) break;
    p = d + 1;
  }
  return cells.size();
}

/// Checks every segment of a freshly read curve the same way in each text reader:
/// fewer than `min_points` points is a ParseError at the segment's first line; z running
/// both ways within an approach or retract segment is a warning (the data may still be
/// usable), never an error. `first_lines[i]` is the file line where segment i starts.
inline void check_segments(ForceCurve& curve, const std::string& file,
                           const std::vector<std::size_t>& first_lines,
                           std::size_t min_points = 3) {
  for (std::size_t i = 0; i < curve.segments.size(); ++i) {
    const Segment& s = curve.segments[i];
    const std::size_t line = i < first_lines.size() ? first_lines[i] : 0;
    if (s.size() < min_points) {
      FileLocation where;
      if (line > 0) where.line = line;
      throw ParseError(file, where,
                       fmt::format("segment {} ({}) has {} point{}; at least {} are needed", i,
                                   s.label, s.size(), s.size() == 1 ? "" : "s", min_points));
    }
    if (s.kind != SegmentKind::approach && s.kind != SegmentKind::retract) continue;
    const bool up = s.z_m.back() >= s.z_m.front();
    std::size_t reversals = 0;
    for (std::size_t j = 1; j < s.size(); ++j) {
      if ((up && s.z_m[j] < s.z_m[j - 1]) || (!up && s.z_m[j] > s.z_m[j - 1])) ++reversals;
    }
    if (reversals > 0) {
      curve.warnings.push_back(fmt::format(
          "segment {} ({}): z is not monotonic ({} reversal{} from line {})", i, s.label,
          reversals, reversals == 1 ? "" : "s", line));
    }
  }
}

}  // namespace afm::io::detail
