// Minimal Nanosurf NID reader for lateral-force images: one line of the forward and
// backward frames of a channel (e.g. "Friction force") as a trace/retrace pair.
// Layout (NID Version=2): an INI header ending with "#!", then the binary frames in the
// order the [DataSet] section lists them (Gr0-Ch0, Gr0-Ch1, ..., Gr1-Ch0, ...). Each frame
// section gives Points, Lines, Dim0Range (x), Dim2Min, Dim2Range, SaveBits (16 or 32),
// SaveSign and SaveOrder (Intel = little-endian). Value = Dim2Min + (raw - rawmin) *
// Dim2Range / 2^bits for signed data. The backward frame holds x in the same order as the
// forward one (checked on SBS-PMMA.nid: the Z-axis lines correlate +0.58 as stored, -0.35
// reversed).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstring>
#include <map>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/friction.hpp"
#include "friction/table_io.hpp"
#include "core/text.hpp"

namespace afm::friction {

namespace {

using text::LineCursor;
using text::trim;

using Section = std::map<std::string, std::string>;

struct Frame {
  std::string section;  // "DataSet-0:3"
  int group = 0;
};

}  // namespace

LineScan read_nid_lateral_line(const std::filesystem::path& path, std::size_t line,
                               const std::string& channel) {
  const std::string file = path.string();
  const std::string bytes = text::load_text(file, "NID reader");
  const auto marker = bytes.find("\r\n#!");
  const auto marker2 = marker == std::string::npos ? bytes.find("\n#!") : marker;
  if (marker2 == std::string::npos) {
    throw ParseError(file, {}, "NID reader: no '#!' marker ending the header (not a Nanosurf NID file?)");
  }
  const std::size_t header_end = bytes.find("#!", marker2);
  const std::size_t data_start = header_end + 2;
  std::map<std::string, Section> sections;
  std::string current;
  LineCursor cur(std::string_view(bytes).substr(0, header_end));
  std::string_view ln;
  while (cur.next(ln)) {
    const auto t = trim(ln);
    if (t.empty()) continue;
    if (t.front() == '[' && t.back() == ']') {
      current = std::string(t.substr(1, t.size() - 2));
      continue;
    }
    const auto eq = t.find('=');
    if (eq == std::string_view::npos) continue;
    sections[current][std::string(trim(t.substr(0, eq)))] = std::string(trim(t.substr(eq + 1)));
  }
  if (!sections.count("DataSet")) throw ParseError(file, {}, "NID reader: no [DataSet] section");
  // Frames in file order: Gr<g>-Ch<c> keys, by group then channel number.
  std::vector<std::pair<std::pair<int, int>, std::string>> keyed;
  for (const auto& [k, v] : sections["DataSet"]) {
    int g = 0, c = 0;
    if (std::sscanf(k.c_str(), "Gr%d-Ch%d", &g, &c) == 2) keyed.push_back({{g, c}, v});
  }
  std::sort(keyed.begin(), keyed.end());
  auto num = [&](const Section& s, const char* key, const std::string& sec) {
    auto it = s.find(key);
    FileLocation w;
    w.entry = "[" + sec + "] " + key;
    if (it == s.end()) throw ParseError(file, w, "NID reader: missing key");
    double v = 0.0;
    if (!text::parse_double(it->second, v)) throw ParseError(file, w, "NID reader: not a number: '" + it->second + "'");
    return v;
  };
  std::uint64_t offset = data_start;
  struct Found {
    std::uint64_t offset = 0;
    double min = 0, range = 0;
    std::size_t points = 0, lines = 0, bits = 0;
    double x_range = 0;
    std::string unit;
    bool found = false;
  } fwd, bwd;
  for (const auto& [gc, sec] : keyed) {
    auto it = sections.find(sec);
    if (it == sections.end()) {
      FileLocation w;
      w.entry = "[DataSet] Gr" + std::to_string(gc.first) + "-Ch" + std::to_string(gc.second);
      throw ParseError(file, w, "NID reader: names section [" + sec + "], which the header lacks");
    }
    const Section& s = it->second;
    const double points = num(s, "Points", sec), lines = num(s, "Lines", sec), bits = num(s, "SaveBits", sec);
    if (!(points >= 1 && points <= 65536 && lines >= 1 && lines <= 65536 && (bits == 16 || bits == 32))) {
      FileLocation w;
      w.entry = "[" + sec + "]";
      throw ParseError(file, w, fmt::format("NID reader: Points {} Lines {} SaveBits {}; expected 1..65536 and 16 or 32 bits",
                                            points, lines, bits));
    }
    const std::uint64_t size = static_cast<std::uint64_t>(points) * static_cast<std::uint64_t>(lines) *
                               static_cast<std::uint64_t>(bits / 8);
    auto name = s.find("Dim2Name");
    if (name != s.end() && name->second == channel && (gc.first == 0 || gc.first == 1)) {
      Found& f = gc.first == 0 ? fwd : bwd;
      f.offset = offset;
      f.min = num(s, "Dim2Min", sec);
      f.range = num(s, "Dim2Range", sec);
      f.points = static_cast<std::size_t>(points);
      f.lines = static_cast<std::size_t>(lines);
      f.bits = static_cast<std::size_t>(bits);
      f.x_range = s.count("Dim0Range") ? num(s, "Dim0Range", sec) : points;
      f.found = true;
      f.unit = s.count("Dim2Unit") ? s.at("Dim2Unit") : "";
      auto sign = s.find("SaveSign");
      auto order = s.find("SaveOrder");
      if ((sign != s.end() && sign->second != "Signed") || (order != s.end() && order->second != "Intel")) {
        FileLocation w;
        w.entry = "[" + sec + "]";
        throw ParseError(file, w, "NID reader: only signed little-endian (Intel) data are supported");
      }
    }
    offset += size;
  }
  if (offset > bytes.size()) {
    FileLocation w;
    w.byte_offset = bytes.size();
    throw ParseError(file, w, fmt::format("NID reader: the header describes {} bytes of data, the file holds {}",
                                          offset - data_start, bytes.size() - data_start));
  }
  if (!fwd.found || !bwd.found) {
    throw ParseError(file, {}, "NID reader: no channel '" + channel + "' in both the forward (Gr0) and backward (Gr1) groups");
  }
  if (line >= fwd.lines || fwd.points != bwd.points || fwd.lines != bwd.lines) {
    throw InvalidArgument(fmt::format("NID reader: line {} out of range (the image has {} lines, 0-based)", line, fwd.lines));
  }
  LineScan s;
  s.source = file + fmt::format(" line {}", line);
  if (fwd.unit != "V" && fwd.unit != "N") {
    throw ParseError(file, {}, "NID reader: channel '" + channel + "' is in '" + fwd.unit + "'; expected V or N");
  }
  s.unit = fwd.unit;
  auto value = [&](const Found& f, std::size_t i) {
    const std::size_t k = (line * f.points + i) * (f.bits / 8);
    const unsigned char* p = reinterpret_cast<const unsigned char*>(bytes.data() + f.offset + k);
    double raw = 0.0, full = 0.0;
    if (f.bits == 32) {
      const std::uint32_t u = static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
                              (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
      std::int32_t v;
      std::memcpy(&v, &u, 4);
      raw = static_cast<double>(v) + 2147483648.0;
      full = 4294967296.0;
    } else {
      const std::uint16_t u = static_cast<std::uint16_t>(p[0] | (p[1] << 8));
      std::int16_t v;
      std::memcpy(&v, &u, 2);
      raw = static_cast<double>(v) + 32768.0;
      full = 65536.0;
    }
    return f.min + raw * f.range / full;
  };
  for (std::size_t i = 0; i < fwd.points; ++i) {
    s.position_m.push_back(fwd.x_range * static_cast<double>(i) / static_cast<double>(fwd.points));
    s.trace.push_back(value(fwd, i));
    s.retrace.push_back(value(bwd, i));
  }
  return s;
}

}  // namespace afm::friction
