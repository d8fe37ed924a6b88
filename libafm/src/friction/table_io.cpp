#include "friction/table_io.hpp"

#include "afm/error.hpp"
#include "core/text.hpp"

namespace afm::friction::detail {

using text::LineCursor;
using text::number_cell;
using text::split_cells;
using text::trim;

char detect_delimiter(std::string_view line) {
  if (line.find(',') != std::string_view::npos) return ',';
  if (line.find('\t') != std::string_view::npos) return '\t';
  return ' ';
}

UnitTable parse_unit_table(std::string_view text, const std::string& file,
                           const std::vector<ColumnWant>& want, std::string_view reader) {
  text::require_text(text, file, reader);
  LineCursor cur(text);
  std::string_view line;
  std::vector<std::string_view> cells;
  std::vector<std::size_t> index(want.size(), static_cast<std::size_t>(-1));
  std::vector<double> factor(want.size(), 1.0);
  std::vector<std::string> names(want.size());
  char delim = ',';
  bool have_header = false;
  UnitTable t;
  t.columns.resize(want.size());
  std::size_t width = 0;
  while (cur.next(line)) {
    std::string_view s = trim(line);
    if (s.empty() || s.front() == '#') continue;
    FileLocation where;
    where.line = cur.line_number();
    if (!have_header) {
      delim = detect_delimiter(s);
      split_cells(s, delim, cells);
      width = cells.size();
      for (std::size_t c = 0; c < cells.size(); ++c) {
        for (std::size_t w = 0; w < want.size(); ++w) {
          const std::string_view cell = cells[c];
          if (cell.size() <= want[w].prefix.size() ||
              cell.substr(0, want[w].prefix.size()) != want[w].prefix)
            continue;
          where.column = c + 1;
          if (index[w] != static_cast<std::size_t>(-1)) {
            throw ParseError(file, where, std::string(reader) + ": duplicate column '" +
                                              std::string(cell) + "'");
          }
          const std::string unit(cell.substr(want[w].prefix.size()));
          units::Unit u;
          try {
            u = units::parse_unit(unit);
          } catch (const InvalidArgument& e) {
            throw ParseError(file, where, std::string(reader) + ": column '" +
                                              std::string(cell) + "': " + e.what());
          }
          if (u.dimension != want[w].dim) {
            throw ParseError(file, where,
                             std::string(reader) + ": column '" + std::string(cell) +
                                 "': unit '" + unit + "' is " + u.dimension.a_name() +
                                 " unit; expected " + want[w].dim.a_name() + " unit");
          }
          index[w] = c;
          factor[w] = u.factor;
          names[w] = std::string(cell);
        }
      }
      for (std::size_t w = 0; w < want.size(); ++w) {
        if (index[w] == static_cast<std::size_t>(-1)) {
          std::string expected;
          for (const auto& x : want) expected += (expected.empty() ? "" : ", ") + x.example;
          throw ParseError(file, where,
                           std::string(reader) + ": header row has no '" + want[w].prefix +
                               "<unit>' column (expected columns " + expected + ", found '" +
                               std::string(s).substr(0, 80) + "')");
        }
      }
      have_header = true;
      continue;
    }
    split_cells(s, delim, cells);
    if (cells.size() != width) {
      throw ParseError(file, where,
                       std::string(reader) + ": expected " + std::to_string(width) +
                           " cells as in the header, found " + std::to_string(cells.size()));
    }
    for (std::size_t w = 0; w < want.size(); ++w) {
      t.columns[w].push_back(
          number_cell(cells[index[w]], file, cur.line_number(), index[w] + 1, names[w]) *
          factor[w]);
    }
    t.lines.push_back(cur.line_number());
  }
  if (!have_header) {
    throw ParseError(file, {}, std::string(reader) + ": no header row (the file is empty or only comments)");
  }
  return t;
}

std::vector<std::pair<std::string, std::string>> split_meta_pairs(std::string_view body) {
  std::vector<std::pair<std::string, std::string>> out;
  body = trim(body);
  while (!body.empty()) {
    const auto colon = body.find(':');
    if (colon == std::string_view::npos) return out;
    const std::string key(trim(body.substr(0, colon)));
    std::string_view rest = trim(body.substr(colon + 1));
    const std::size_t cut = text::next_meta_pair_start(rest);
    out.emplace_back(key, std::string(trim(rest.substr(0, cut))));
    if (cut == std::string_view::npos) return out;
    body = trim(rest.substr(cut));
  }
  return out;
}


}  // namespace afm::friction::detail
