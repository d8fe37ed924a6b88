// Optics11 Chiaro indentation text (docs/formats.md, "chiaro"), alone or zipped (one curve
// per .txt entry). Latin-1 text ('µ' is the single byte 0xB5), CRLF and LF line ends mixed.
// A free-form header of "key<TAB>value" pairs (several per line), "Key: value" lines and the
// instrument's own Hertz fit, then a tab-separated table:
//   Time (s)  Load (uN)  Indentation (nm)  Cantilever (nm)  Piezo (nm)  Auxiliary
// Piezo grows toward the sample and Load is positive in repulsion: our signs already.
// The approach ends at the sample of maximum load (the "Peak Load Poking" turnaround);
// everything after it is the retract.
#include <algorithm>
#include <cctype>
#include <cmath>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "afm/units.hpp"
#include "afm/utf8.hpp"
#include "io/format.hpp"
#include "io/text.hpp"
#include "io/zip.hpp"

namespace afm::io::detail {

namespace {

constexpr const char* kReader = "Chiaro reader";
constexpr std::string_view kDevice = "Device:\tChiaro";

// Latin-1 (the header's '\xB5' is 0xB5) is decoded with afm::latin1_to_utf8.

/// Lower case, runs of blanks collapsed, 'µ' (Latin-1 or UTF-8) written 'u': for matching keys.
std::string normal_key(std::string_view s) {
  std::string out;
  bool blank = false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c == ' ' || c == '\t') {
      blank = !out.empty();
      continue;
    }
    if (blank) out.push_back(' ');
    blank = false;
    if (c == 0xB5) {
      out.push_back('u');
    } else if (c == 0xC2 && i + 1 < s.size() && static_cast<unsigned char>(s[i + 1]) == 0xB5) {
      out.push_back('u');
      ++i;
    } else {
      out.push_back(static_cast<char>(std::tolower(c)));
    }
  }
  return out;
}

/// "Piezo speed  (\xB5m/s)" -> "um/s" (case kept, 'µ' written 'u'); empty without parentheses.
std::string unit_of(std::string_view key) {
  const auto open = key.rfind('(');
  const auto close = key.rfind(')');
  if (open == std::string_view::npos || close == std::string_view::npos || close < open) return {};
  std::string out;
  const std::string_view u = key.substr(open + 1, close - open - 1);
  for (std::size_t i = 0; i < u.size(); ++i) {
    const auto c = static_cast<unsigned char>(u[i]);
    if (c == 0xB5) {
      out.push_back('u');
    } else if (c == 0xC2 && i + 1 < u.size() && static_cast<unsigned char>(u[i + 1]) == 0xB5) {
      out.push_back('u');
      ++i;
    } else {
      out.push_back(u[i]);
    }
  }
  return std::string(trim(out));
}

struct HeaderContext {
  const std::string& file;
  const std::string& entry;
  std::size_t line;
};

double quantity(const std::string& key, std::string_view value, const units::Dimension& dim,
                const HeaderContext& h) {
  const std::string unit = unit_of(key);
  double v = 0.0;
  if (!parse_double(value, v) || !std::isfinite(v)) {
    throw ParseError(h.file, entry_location(h.entry, h.line),
                     fmt::format("{}: header key '{}': expected a number, found '{}'", kReader,
                                 latin1_to_utf8(key), latin1_to_utf8(trim(value)).substr(0, 40)));
  }
  units::Unit u;
  try {
    u = units::parse_unit(unit);
  } catch (const InvalidArgument& e) {
    throw ParseError(h.file, entry_location(h.entry, h.line),
                     fmt::format("{}: header key '{}': {}", kReader, latin1_to_utf8(key), e.what()));
  }
  if (!(u.dimension == dim)) {
    throw ParseError(h.file, entry_location(h.entry, h.line),
                     fmt::format("{}: header key '{}': unit '{}' is not {} unit", kReader,
                                 latin1_to_utf8(key), unit, dim.a_name()));
  }
  return v * u.factor;
}

void apply_pair(ForceCurve& c, std::string_view raw_key, std::string_view raw_value, bool in_fit,
                const HeaderContext& h) {
  Metadata& m = c.meta;
  std::string key(trim(raw_key));
  if (!key.empty() && key.back() == ':') key.pop_back();
  key = std::string(trim(key));
  const std::string_view value = trim(raw_value);
  if (key.empty()) return;
  const std::string nk = normal_key(key);
  auto positive = [&](double v) {
    if (!(v > 0.0)) {
      throw ParseError(h.file, entry_location(h.entry, h.line),
                       fmt::format("{}: header key '{}' must be positive, found '{}'", kReader,
                                   latin1_to_utf8(key), latin1_to_utf8(value)));
    }
    return v;
  };
  if (nk == "k (n/m)") {
    m.spring_constant_N_per_m = positive(quantity(key, value, units::dim::stiffness, h));
  } else if (nk.starts_with("tip radius (")) {
    m.tip_radius_m = positive(quantity(key, value, units::dim::length, h));
  } else if (nk.starts_with("piezo speed (")) {
    m.velocity_m_per_s = positive(quantity(key, value, units::dim::velocity, h));
  } else if (nk == "device") {
    m.instrument = "Optics11 " + latin1_to_utf8(value);
  } else if (nk == "software version") {
    m.software = latin1_to_utf8(value);
  } else if (nk == "date" && m.date.empty()) {
    m.date = latin1_to_utf8(value);  // as written: the file does not say D/M or M/D
  } else if (nk == "time" && m.time.empty()) {
    m.time = latin1_to_utf8(value);
  }
  m.extra[(in_fit ? "instrument_fit." : "") + latin1_to_utf8(key)] = latin1_to_utf8(value);
}

void parse_header_line(ForceCurve& c, std::string_view t, bool& in_fit, const HeaderContext& h) {
  std::vector<std::string_view> cells;
  split_cells(t, '\t', cells);
  const bool had_tab = cells.size() >= 2;
  while (!cells.empty() && cells.back().empty()) cells.pop_back();
  if (cells.empty()) return;
  const std::string first = normal_key(cells[0]);
  if (first.starts_with("model")) in_fit = true;   // the instrument's own fit starts here
  if (first.starts_with("comment")) in_fit = false;
  if (cells.size() >= 2 && cells.size() % 2 == 0) {  // key<TAB>value[<TAB>key<TAB>value...]
    for (std::size_t i = 0; i + 1 < cells.size(); i += 2) apply_pair(c, cells[i], cells[i + 1], in_fit, h);
    return;
  }
  if (cells.size() == 1) {
    const std::string_view s = cells[0];
    const auto colon = s.find(':');
    if (colon != std::string_view::npos) {  // "Software version: V3.5.0", "Profile:"
      apply_pair(c, s.substr(0, colon), s.substr(colon + 1), in_fit, h);
      return;
    }
    const auto sp = s.rfind(' ');
    double v = 0.0;
    if (sp != std::string_view::npos && parse_double(s.substr(sp + 1), v)) {  // "SMDuration (s) 0.000"
      apply_pair(c, s.substr(0, sp), s.substr(sp + 1), in_fit, h);
      return;
    }
    if (!had_tab && s.find('(') == std::string_view::npos && !c.meta.extra.count("label")) {
      c.meta.extra["label"] = latin1_to_utf8(s);  // e.g. the sample name on line 2
    } else {
      apply_pair(c, s, {}, in_fit, h);  // a key with no value ("Step absolute end times (s)")
    }
    return;
  }
  // An odd number of cells: keep the pairs, the last cell as a note.
  for (std::size_t i = 0; i + 1 < cells.size(); i += 2) apply_pair(c, cells[i], cells[i + 1], in_fit, h);
  c.meta.extra[fmt::format("line {}", h.line)] = latin1_to_utf8(cells.back());
}

bool is_table_header(std::string_view t) {
  return t.starts_with("Time (s)\t") && t.find("Load") != std::string_view::npos;
}

ForceCurve parse_chiaro(std::string_view text, const std::string& file, const std::string& entry) {
  require_text(text, file, kReader);
  ForceCurve c;
  c.meta.format = "chiaro";
  c.meta.source_file = entry.empty() ? file : file + ":" + entry;
  LineCursor cur(text);
  std::string_view line;
  bool in_fit = false, device = false;
  std::size_t header_line = 0;
  while (cur.next(line)) {
    const std::string_view t = trim(line);
    if (t.empty()) continue;
    if (is_table_header(t)) {
      header_line = cur.line_number();
      break;
    }
    if (t.starts_with(kDevice)) device = true;
    parse_header_line(c, t, in_fit, HeaderContext{file, entry, cur.line_number()});
  }
  if (!device) {
    throw ParseError(file, entry_location(entry, std::nullopt),
                     std::string(kReader) + ": no 'Device:<TAB>Chiaro' line in the header");
  }
  if (header_line == 0) {
    throw ParseError(file, entry_location(entry, cur.line_number()),
                     std::string(kReader) + ": file ends before the table header 'Time (s)<TAB>Load (uN)...'");
  }
  std::vector<std::string_view> cells;
  split_cells(trim(line), '\t', cells);
  const std::size_t ncols = cells.size();
  struct Col {
    int index = -1;
    double factor = 1.0;
  };
  Col time, load, piezo;
  auto find = [&](std::string_view prefix, Col& col, const units::Dimension& dim) {
    for (std::size_t i = 0; i < ncols; ++i) {
      const std::string nk = normal_key(cells[i]);
      if (!nk.starts_with(prefix)) continue;
      units::Unit u;
      const std::string unit = unit_of(cells[i]);
      try {
        u = units::parse_unit(unit);
      } catch (const InvalidArgument& e) {
        throw ParseError(file, entry_location(entry, header_line, i + 1),
                         fmt::format("{}: column '{}': {}", kReader, latin1_to_utf8(cells[i]), e.what()));
      }
      if (!(u.dimension == dim)) {
        throw ParseError(file, entry_location(entry, header_line, i + 1),
                         fmt::format("{}: column '{}': unit '{}' is not {} unit", kReader,
                                     latin1_to_utf8(cells[i]), unit, dim.a_name()));
      }
      col.index = static_cast<int>(i);
      col.factor = u.factor;
      return;
    }
    throw ParseError(file, entry_location(entry, header_line),
                     fmt::format("{}: the table header has no '{}' column", kReader, prefix));
  };
  find("time (", time, units::dim::time);
  find("load (", load, units::dim::force);
  find("piezo (", piezo, units::dim::length);
  std::vector<double> t_s, f_N, z_m;
  const std::size_t guess = (text.size() - std::min(text.size(), cur.offset())) / 60 + 1;
  t_s.reserve(guess);
  f_N.reserve(guess);
  z_m.reserve(guess);
  const char* col_names[3] = {"Time", "Load", "Piezo"};
  const Col* wanted[3] = {&time, &load, &piezo};
  std::vector<double>* dest[3] = {&t_s, &f_N, &z_m};
  while (cur.next(line)) {
    const std::string_view t = trim(line);
    if (t.empty()) continue;
    split_cells(t, '\t', cells);
    const std::size_t lineno = cur.line_number();
    if (cells.size() != ncols) {
      throw cell_count_error(file, entry_location(entry, lineno), kReader, ncols, "tab-separated cells",
                             cells.size(), cur.at_end());
    }
    for (int q = 0; q < 3; ++q) {
      const auto i = static_cast<std::size_t>(wanted[q]->index);
      double v = 0.0;
      try {
        v = number_cell(cells[i], file, lineno, i + 1, col_names[q]);
      } catch (const ParseError& e) {
        if (entry.empty()) throw;
        FileLocation w = e.where();
        w.entry = "entry " + entry;
        throw ParseError(file, w, e.message());
      }
      dest[q]->push_back(v * wanted[q]->factor);
    }
  }
  if (f_N.size() < 2) {
    throw ParseError(file, entry_location(entry, cur.line_number()),
                     fmt::format("{}: {} data row{}; a curve needs at least 2", kReader, f_N.size(),
                                 f_N.size() == 1 ? "" : "s"));
  }
  // Approach up to and including the maximum load (the first one, if it repeats).
  const auto peak = static_cast<std::size_t>(std::max_element(f_N.begin(), f_N.end()) - f_N.begin());
  auto make = [&](SegmentKind kind, const char* label, std::size_t from, std::size_t to) {
    Segment s;
    s.kind = kind;
    s.label = label;
    s.deflection_unit = DeflectionUnit::newton;
    s.z_m.assign(z_m.begin() + static_cast<std::ptrdiff_t>(from), z_m.begin() + static_cast<std::ptrdiff_t>(to));
    s.deflection.assign(f_N.begin() + static_cast<std::ptrdiff_t>(from), f_N.begin() + static_cast<std::ptrdiff_t>(to));
    s.time_s.assign(t_s.begin() + static_cast<std::ptrdiff_t>(from), t_s.begin() + static_cast<std::ptrdiff_t>(to));
    return s;
  };
  c.segments.push_back(make(SegmentKind::approach, "approach", 0, peak + 1));
  if (peak + 1 < f_N.size()) {
    c.segments.push_back(make(SegmentKind::retract, "retract", peak + 1, f_N.size()));
  } else {
    c.warnings.push_back("the maximum load is the last sample: no retract segment");
  }
  if (c.meta.velocity_m_per_s) c.meta.retract_velocity_m_per_s = c.meta.velocity_m_per_s;
  return c;
}

bool is_txt_entry(const std::string& name) { return is_zip_file_entry(name, ".txt"); }

bool looks_like_chiaro(std::string_view v) {
  return v.substr(0, std::min<std::size_t>(v.size(), 8192)).find(kDevice) != std::string_view::npos;
}

}  // namespace

int probe_chiaro(const FileData& fd) {
  if (fd.is_directory) return 0;
  if (!ZipArchive::looks_like_zip(fd.view())) return looks_like_chiaro(fd.view()) ? 100 : 0;
  return probe_zip_by_first_entry(fd.view(), fd.display, ".txt", 256u << 20, looks_like_chiaro, 95, 20);
}

std::unique_ptr<CurveReader> open_chiaro(std::shared_ptr<const FileData> fd, const ReadOptions& opts) {
  std::vector<ForceCurve> curves;
  if (!ZipArchive::looks_like_zip(fd->view())) {
    curves.push_back(parse_chiaro(fd->view(), fd->display, {}));
  } else {
    ZipArchive zip(fd->view(), fd->display, fd->max_unpacked);
    for (const auto& name : zip.names()) {
      if (is_txt_entry(name)) curves.push_back(parse_chiaro(zip.read(name), fd->display, name));
    }
    if (curves.empty()) throw ParseError(fd->display, {}, std::string(kReader) + ": the zip holds no .txt entry");
  }
  return std::make_unique<VectorReader>("chiaro", std::move(curves), opts);
}

}  // namespace afm::io::detail
