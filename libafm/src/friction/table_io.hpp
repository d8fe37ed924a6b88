// Internal: small text-table readers shared by the friction inputs (load series, direct
// shear, line scans, set-point series): unit-suffixed header columns (load_nN), comment
// lines starting with '#', comma / tab / blank delimiters, errors with file, line, column.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "afm/units.hpp"

namespace afm::friction::detail {

/// A wanted column: header cell "<prefix><unit>" whose unit has dimension `dim`.
struct ColumnWant {
  std::string prefix;  ///< "load_"
  units::Dimension dim;
  std::string example;  ///< "load_nN", for messages
};

struct UnitTable {
  std::vector<std::vector<double>> columns;  ///< SI, one per ColumnWant
  std::vector<std::size_t> lines;            ///< source line of each row
};

/// The delimiter of a data line: ',' if it has one, else '\t', else ' ' (blank runs).
char detect_delimiter(std::string_view line);

/// Reads a table whose header row names every wanted column. `reader` names the reader
/// in messages ("friction load series"). Throws ParseError.
UnitTable parse_unit_table(std::string_view text, const std::string& file,
                           const std::vector<ColumnWant>& want, std::string_view reader);

/// Splits a "# key: value   key: value" comment body into (key, value) pairs: a new pair
/// starts after three or more blanks followed by "word:".
std::vector<std::pair<std::string, std::string>> split_meta_pairs(std::string_view body);

}  // namespace afm::friction::detail
