// Internal: the text primitives every reader of text shares (io's instrument readers,
// contact's thesis tables and scans, friction's series and tables): trimming, line
// iteration over \n, \r\n and \r line ends with line numbers, cell splitting, fast number
// parsing (fast_float) that reports the file, line and column of a bad cell, lower case,
// the text check, and file loading with gzip.
#pragma once

#include <cctype>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <fast_float/fast_float.h>

#include "afm/error.hpp"

namespace afm::text {

inline std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r'))
    s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

/// The text without a leading UTF-8 byte-order mark.
inline std::string_view without_bom(std::string_view s) {
  return s.size() >= 3 && s.substr(0, 3) == "\xEF\xBB\xBF" ? s.substr(3) : s;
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

/// In the value part of a "key: value   key2: value2" comment, the position of the run of
/// three or more blanks that starts the next "key:" pair (a key is one word followed by a
/// colon), or npos when the value runs to the end.
inline std::size_t next_meta_pair_start(std::string_view rest) {
  for (std::size_t i = rest.find("   "); i != std::string_view::npos; i = rest.find("   ", i + 1)) {
    std::size_t j = i;
    while (j < rest.size() && rest[j] == ' ') ++j;
    const auto c2 = rest.find(':', j);
    const auto sp = rest.find(' ', j);
    if (c2 != std::string_view::npos && (sp == std::string_view::npos || c2 < sp)) return i;
  }
  return std::string_view::npos;
}

/// The error of a data row with the wrong number of cells: "<reader>: expected <n>
/// <cells>, found <m>" ("expected ..." alone when `reader` is empty), with the hint
/// " (truncated last row?)" when the row is short and the last of the file.
inline ParseError cell_count_error(const std::string& file, FileLocation where, std::string_view reader,
                                   std::size_t expected, std::string_view cells, std::size_t found,
                                   bool last_row) {
  std::string msg = reader.empty() ? std::string() : std::string(reader) + ": ";
  msg += "expected " + std::to_string(expected) + " " + std::string(cells) + ", found " + std::to_string(found);
  if (found < expected && last_row) msg += " (truncated last row?)";
  return ParseError(file, std::move(where), msg);
}

/// Location of a line and column, inside an archive also of its entry ("entry NAME").
inline FileLocation entry_location(const std::string& entry, std::optional<std::size_t> line,
                                   std::optional<std::size_t> column = std::nullopt) {
  FileLocation w;
  if (!entry.empty()) w.entry = "entry " + entry;
  w.line = line;
  w.column = column;
  return w;
}

/// ASCII lower case.
inline std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

/// "256 MiB", "1.5 GiB", "4096 bytes": a byte count for messages (afm::io::describe_bytes).
std::string describe_bytes(std::uint64_t bytes);

/// The ParseError for a decompression that would produce more than `limit` bytes.
[[noreturn]] void throw_unpacked_limit(const std::string& file, FileLocation where, const std::string& what,
                                       std::uint64_t limit);

/// A file's bytes as read, gunzipped when they are gzip.
struct FileBytes {
  std::string bytes;
  bool gzip = false;
  bool is_directory = false;  ///< a folder: bytes empty
};

/// Reads a file whole, gunzipping gzip content (at most `max_unpacked` bytes of it);
/// throws ParseError naming `display` (no such file, unreadable, corrupt gzip, too big).
FileBytes read_file(const std::filesystem::path& path, const std::string& display, std::uint64_t max_unpacked);

/// A text file's content (gunzipped) for `reader`; a folder is an error naming the reader.
std::string load_text(const std::string& path, std::string_view reader);

}  // namespace afm::text
