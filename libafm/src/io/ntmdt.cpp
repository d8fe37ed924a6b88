// NT-MDT Nova text export (docs/formats.md, "ntmdt-text"): no header, no metadata, three
// tab-separated columns with decimal commas:
//   height (piezo) [nm] <TAB> DFL approach [nA] <TAB> DFL retract [nA]
//   -7999,9482	1,4726	1,4711
// Rows run from the turnaround (deepest piezo position, most negative height) out to the
// far end: the approach is the first column pair read backwards, the retract read forwards.
// The height axis points away from the sample, so z = -height; DFL grows in repulsion.
// Calibration comes only from the user: DFL is a photodiode current in nA, stored in the
// photodiode-signal slot (DeflectionUnit::volt) so that "--sensitivity 61nm/V" means
// 61 nm/nA.
#include <algorithm>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "afm/units.hpp"
#include "io/format.hpp"
#include "io/text.hpp"

namespace afm::io::detail {

namespace {

constexpr const char* kReader = "NT-MDT text reader";
constexpr const char* kNames[3] = {"height (piezo) [nm]", "DFL approach [nA]", "DFL retract [nA]"};

/// A decimal-comma number: optional sign, digits, one comma, digits (e.g. "-7999,9482").
bool is_comma_number(std::string_view s) {
  s = trim(s);
  if (!s.empty() && (s.front() == '-' || s.front() == '+')) s.remove_prefix(1);
  const auto comma = s.find(',');
  if (comma == std::string_view::npos || comma == 0 || comma + 1 == s.size()) return false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (i == comma) continue;
    if (s[i] < '0' || s[i] > '9') return false;
  }
  return true;
}

/// Index of the first row whose `col` differs from row 0, minus one: rows before it are the
/// export's constant padding (the last padded row is kept, as afmformats does).
std::size_t padding_end(const std::vector<double>& col, const std::string& file, const char* name) {
  for (std::size_t i = 1; i < col.size(); ++i)
    if (col[i] != col[0]) return i - 1;
  throw ParseError(file, {},
                   fmt::format("{}: every value of column '{}' is {} (only padding, no curve)", kReader,
                               name, col.empty() ? 0.0 : col[0]));
}

ForceCurve parse_ntmdt(const FileData& fd) {
  const std::string& file = fd.display;
  require_text(fd.view(), file, kReader);
  LineCursor cur(fd.view());
  std::string_view line;
  std::vector<std::string_view> cells;
  std::vector<double> col[3];
  const std::size_t guess = fd.bytes.size() / 24 + 1;
  for (auto& c : col) c.reserve(guess);
  while (cur.next(line)) {
    const std::string_view t = trim(line);
    if (t.empty()) continue;
    split_cells(t, '\t', cells);
    const std::size_t lineno = cur.line_number();
    if (cells.size() != 3) {
      throw cell_count_error(file, entry_location({}, lineno), kReader, 3,
                             "tab-separated cells (height, DFL approach, DFL retract)", cells.size(),
                             cur.at_end());
    }
    for (std::size_t i = 0; i < 3; ++i)
      col[i].push_back(number_cell(cells[i], file, lineno, i + 1, kNames[i], true));
  }
  if (col[0].size() < 2) {
    FileLocation w;
    w.line = cur.line_number();
    throw ParseError(file, w,
                     fmt::format("{}: {} data row{}; a curve needs at least 2", kReader, col[0].size(),
                                 col[0].size() == 1 ? "" : "s"));
  }
  const std::size_t a0 = padding_end(col[1], file, kNames[1]);
  const std::size_t r0 = padding_end(col[2], file, kNames[2]);
  ForceCurve c;
  c.meta.format = "ntmdt-text";
  c.meta.source_file = file;
  c.meta.instrument = "NT-MDT";
  c.meta.software = "NT-MDT Nova (text export)";
  c.meta.extra["deflection_signal"] =
      "DFL photodiode current in nA, stored in place of volts: --sensitivity X nm/V means X nm/nA";
  c.meta.extra["cropped_padding_rows"] = fmt::format("approach {}, retract {}", a0, r0);
  const std::size_t n = col[0].size();
  Segment ap, re;
  ap.kind = SegmentKind::approach;
  ap.label = "approach";
  re.kind = SegmentKind::retract;
  re.label = "retract";
  ap.deflection_unit = re.deflection_unit = DeflectionUnit::volt;
  for (std::size_t i = n; i-- > a0;) {
    ap.z_m.push_back(-col[0][i] * units::nm);
    ap.deflection.push_back(col[1][i]);
  }
  for (std::size_t i = r0; i < n; ++i) {
    re.z_m.push_back(-col[0][i] * units::nm);
    re.deflection.push_back(col[2][i]);
  }
  c.segments.push_back(std::move(ap));
  c.segments.push_back(std::move(re));
  c.warnings.push_back(
      "NT-MDT text has no calibration: the deflection is DFL in nA, so --sensitivity is read as "
      "nm/nA (write it as nm/V) and --spring-constant is needed for force");
  return c;
}

}  // namespace

int probe_ntmdt_text(const FileData& fd) {
  if (fd.is_directory) return 0;
  // Conservative: the first (up to 20) non-empty lines must each be exactly three
  // tab-separated decimal-comma numbers, and there must be at least 3 such lines.
  LineCursor cur(fd.view().substr(0, std::min<std::size_t>(fd.bytes.size(), 4096)));
  std::string_view line;
  std::vector<std::string_view> cells;
  int good = 0;
  while (good < 20 && cur.next(line)) {
    const std::string_view t = trim(line);
    if (t.empty()) continue;
    if (cur.at_end() && fd.bytes.size() > 4096) break;  // maybe cut by the 4 KiB window
    split_cells(t, '\t', cells);
    if (cells.size() != 3) return 0;
    for (auto cell : cells)
      if (!is_comma_number(cell)) return 0;
    ++good;
  }
  return good >= 3 ? 40 : 0;
}

std::unique_ptr<CurveReader> open_ntmdt_text(std::shared_ptr<const FileData> fd,
                                             const ReadOptions& opts) {
  std::vector<ForceCurve> curves;
  curves.push_back(parse_ntmdt(*fd));
  return std::make_unique<VectorReader>("ntmdt-text", std::move(curves), opts);
}

}  // namespace afm::io::detail
