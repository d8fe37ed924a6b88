// Internal: helpers shared by the text readers. Line iteration over \n, \r\n and \r line
// ends with line numbers, cell splitting, and fast number parsing (fast_float) that
// reports the file, line and column of a bad cell.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include <fast_float/fast_float.h>

#include "afm/error.hpp"

namespace afm::io::detail {

inline std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r'))
    s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

inline bool starts_with(std::string_view s, std::string_view p) {
  return s.size() >= p.size() && s.substr(0, p.size()) == p;
}

/// Iterates over the lines of a buffer. line_number() is 1-based, of the last line read.
class LineCursor {
 public:
  explicit LineCursor(std::string_view data) : data_(data) {}
  bool next(std::string_view& line) {
    if (pos_ >= data_.size()) return false;
    const char* begin = data_.data() + pos_;
    const char* end = data_.data() + data_.size();
    const char* p = begin;
    while (p < end && *p != '\n' && *p != '\r') ++p;
    line = std::string_view(begin, static_cast<std::size_t>(p - begin));
    if (p < end && *p == '\r') ++p;
    if (p < end && *p == '\n' && (p == begin || p[-1] != '\n')) ++p;
    line_start_ = pos_;
    pos_ = static_cast<std::size_t>(p - data_.data());
    ++line_;
    return true;
  }
  std::size_t line_number() const { return line_; }
  std::size_t line_offset() const { return line_start_; }
  std::size_t offset() const { return pos_; }
  bool at_end() const { return pos_ >= data_.size(); }

 private:
  std::string_view data_;
  std::size_t pos_ = 0;
  std::size_t line_start_ = 0;
  std::size_t line_ = 0;
};

/// Splits a line into cells. delim == ' ' splits on runs of blanks (spaces and tabs).
inline void split_cells(std::string_view line, char delim, std::vector<std::string_view>& out) {
  out.clear();
  if (delim == ' ') {
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
      if (i >= line.size()) break;
      std::size_t j = i;
      while (j < line.size() && line[j] != ' ' && line[j] != '\t') ++j;
      out.push_back(line.substr(i, j - i));
      i = j;
    }
    return;
  }
  std::size_t start = 0;
  for (std::size_t i = 0; i <= line.size(); ++i) {
    if (i == line.size() || line[i] == delim) {
      out.push_back(trim(line.substr(start, i - start)));
      start = i + 1;
    }
  }
}

/// Parses a whole cell as a double; false when it is not a number. Accepts a leading '+'.
/// With decimal_comma, ',' is the decimal separator.
inline bool parse_double(std::string_view cell, double& v, bool decimal_comma = false) {
  cell = trim(cell);
  if (!cell.empty() && cell.front() == '+') cell.remove_prefix(1);
  if (cell.empty()) return false;
  fast_float::parse_options opts{fast_float::chars_format::general, decimal_comma ? ',' : '.'};
  auto r = fast_float::from_chars_advanced(cell.data(), cell.data() + cell.size(), v, opts);
  return r.ec == std::errc() && r.ptr == cell.data() + cell.size();
}

/// A numeric cell that must be finite; throws ParseError with line and column otherwise.
inline double number_cell(std::string_view cell, const std::string& file, std::size_t line,
                          std::size_t column, std::string_view column_name,
                          bool decimal_comma = false) {
  double v = 0.0;
  if (!parse_double(cell, v, decimal_comma)) {
    FileLocation where;
    where.line = line;
    where.column = column;
    throw ParseError(file, where,
                     "column '" + std::string(column_name) + "': expected a number, found '" +
                         std::string(trim(cell)).substr(0, 40) + "'");
  }
  if (!(v == v) || v - v != 0.0) {
    FileLocation where;
    where.line = line;
    where.column = column;
    throw ParseError(file, where,
                     "column '" + std::string(column_name) + "': non-finite value '" +
                         std::string(trim(cell)) + "' (NaN and infinity are not accepted)");
  }
  return v;
}

/// Throws ParseError when the buffer holds a NUL byte or is mostly non-text, naming the
/// first offending byte offset.
void require_text(std::string_view data, const std::string& file, std::string_view reader);

}  // namespace afm::io::detail
