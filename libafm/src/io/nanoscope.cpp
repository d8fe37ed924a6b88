// Bruker/Veeco NanoScope force files (.spm, .000-style numeric suffixes): single force
// curves and force volumes.
//
// The file starts with a text header ("\*Force file list" ... "\*File list end", CR/LF
// lines, "\*Section" blocks of "\Key: value" lines). Each "\*Ciao force image list"
// section describes one channel: its "\Data offset" and "\Data length" in the file, the
// samples per segment ("\Samps/line: 1024 1024" = extend, retract), the channel
// ("\@4:Image Data: S [DeflectionError] "Deflection Error"") and its scale
// ("\@4:Z scale: V [Sens. DeflSens] (0.000375 V/LSB) 2.5 V"): value in V = LSB x V/LSB,
// and "[Sens. DeflSens]" names the header value "\@Sens. DeflSens: V 27.39 nm/V" that
// turns volts into nm. Per curve the channel stores the extend (in reverse time order:
// it starts at the turnaround) followed by the retract (in time order, also starting at
// the turnaround). A force volume stores its curves one after the other.
//
// Quirks handled (see docs/formats.md):
//  - "\Bytes/pixel" is wrong for the force data of v9 files: the sample width is
//    Data length / (curves x samples) when that is 2 or 4;
//  - int32 samples whose low byte is 0x00/0xFF everywhere carry 8 fractional bits
//    (the 2020 force volume): they are divided by 256 before the V/LSB scale;
//  - sections disagree on "\Spring Constant": the deflection channel's value is used;
//  - the corrupt "(\Data length V/LSB)" scale in a force-volume ramp line;
//  - key case varies between versions ("Ramp size" vs "Ramp Size").
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "afm/units.hpp"
#include "io/byte_reader.hpp"
#include "io/format.hpp"
#include "io/text.hpp"

namespace afm::io::detail {

namespace {

constexpr const char* kReader = "NanoScope reader";
constexpr std::string_view kForceMagic = "\\*Force file list";
constexpr std::string_view kImageMagic = "\\*File list";
constexpr std::string_view kHeaderEnd = "\\*File list end";

using text::lower;

/// "@4:Z scale" -> "z scale"; "Ramp size" -> "ramp size".
std::string normalise_key(std::string_view key) {
  if (!key.empty() && key.front() == '@') key.remove_prefix(1);
  std::size_t i = 0;
  while (i < key.size() && std::isdigit(static_cast<unsigned char>(key[i]))) ++i;
  if (i > 0 && i < key.size() && key[i] == ':') key.remove_prefix(i + 1);
  return lower(trim(key));
}

struct Entry {
  std::string key;   // normalised
  std::string raw_key;
  std::string value;
  std::size_t line = 0;
};

struct Section {
  std::string name;  // lower case, without "\*"
  std::size_t line = 0;
  std::vector<Entry> entries;
  const Entry* find(std::string_view key) const {
    for (const auto& e : entries)
      if (e.key == key) return &e;
    return nullptr;
  }
};

/// A "V [Sens. X] (a V/LSB) b V" value.
struct Scaled {
  std::string sens;               // "DeflSens", "" when none
  std::optional<double> per_lsb;  // a
  std::string per_lsb_unit;       // "V/LSB"
  std::optional<double> hard;     // b
  std::string hard_unit;          // "V"
  double hard_precision = 0.0;    // half a unit of b's last printed digit, relative to b
};

// Half a unit of the last printed digit of a number, relative to it: "227.2211" -> 0.00005
// / 227.2211. 0 when the text is not a plain decimal number.
double printed_precision(std::string_view num, double value) {
  if (!(std::abs(value) > 0.0)) return 0.0;
  std::size_t i = 0;
  if (i < num.size() && (num[i] == '+' || num[i] == '-')) ++i;
  int decimals = 0;
  bool point = false;
  for (; i < num.size() && (std::isdigit(static_cast<unsigned char>(num[i])) || num[i] == '.'); ++i) {
    if (num[i] == '.') point = true;
    else if (point) ++decimals;
  }
  int exponent = 0;
  if (i < num.size() && (num[i] == 'e' || num[i] == 'E')) exponent = std::atoi(std::string(num.substr(i + 1)).c_str());
  return 0.5 * std::pow(10.0, exponent - decimals) / std::abs(value);
}

std::optional<double> leading_number(std::string_view s, std::string_view* rest = nullptr) {
  s = trim(s);
  std::size_t j = 0;
  while (j < s.size() && s[j] != ' ' && s[j] != '\t') ++j;
  double v = 0.0;
  if (!parse_double(s.substr(0, j), v) || !is_finite_value(v)) return std::nullopt;
  if (rest) *rest = trim(s.substr(j));
  return v;
}

Scaled parse_scaled(std::string_view v) {
  Scaled out;
  v = trim(v);
  // Type letter (V, C, S) first.
  if (!v.empty() && std::isalpha(static_cast<unsigned char>(v.front())) &&
      (v.size() == 1 || v[1] == ' ')) {
    v.remove_prefix(1);
    v = trim(v);
  }
  if (!v.empty() && v.front() == '[') {
    const auto e = v.find(']');
    if (e != std::string_view::npos) {
      std::string_view ref = trim(v.substr(1, e - 1));
      if (ref.starts_with("Sens. ")) ref.remove_prefix(6);
      out.sens = std::string(trim(ref));
      v = trim(v.substr(e + 1));
    }
  }
  if (!v.empty() && v.front() == '(') {
    const auto e = v.find(')');
    if (e != std::string_view::npos) {
      std::string_view inside = v.substr(1, e - 1), unit;
      out.per_lsb = leading_number(inside, &unit);
      out.per_lsb_unit = std::string(unit);
      v = trim(v.substr(e + 1));
    }
  }
  std::string_view unit;
  out.hard = leading_number(v, &unit);
  out.hard_unit = std::string(unit);
  if (out.hard) out.hard_precision = printed_precision(trim(v.substr(0, v.size() - unit.size())), *out.hard);
  return out;
}

/// Factor from a "nm/V"-style sensitivity unit to m/V (nm when no unit is given).
double length_factor(std::string_view unit) {
  unit = trim(unit);
  if (unit.starts_with("nm") || unit.empty()) return 1e-9;
  if (unit.starts_with("um") || unit.starts_with("~m") || unit.starts_with("\xB5m") ||
      unit.starts_with("\xC2\xB5m"))
    return 1e-6;
  if (unit.starts_with("pm")) return 1e-12;
  if (unit.starts_with("m")) return 1.0;
  return 1e-9;
}

struct Header {
  std::vector<Section> sections;
  std::size_t end = 0;  // byte offset just past "\*File list end"

  const Section* section(std::string_view name) const {
    for (const auto& s : sections)
      if (s.name == name) return &s;
    return nullptr;
  }
  const Entry* find(std::string_view section_name, std::string_view key) const {
    for (const auto& s : sections)
      if (s.name == section_name)
        if (auto e = s.find(key)) return e;
    return nullptr;
  }
  const Entry* find_any(std::string_view key) const {
    for (const auto& s : sections)
      if (auto e = s.find(key)) return e;
    return nullptr;
  }
};

Header parse_header(std::string_view bytes, const std::string& file) {
  Header h;
  const auto end = bytes.find(kHeaderEnd);
  if (end == std::string_view::npos) {
    FileLocation where;
    where.byte_offset = bytes.size();
    throw ParseError(file, where,
                     std::string(kReader) + ": no '\\*File list end' line: the text header is "
                                            "truncated (expected the header to close before the data)");
  }
  h.end = end + kHeaderEnd.size();
  LineCursor cur(bytes.substr(0, end));
  std::string_view line;
  while (cur.next(line)) {
    if (line.empty() || line.front() != '\\') continue;
    line.remove_prefix(1);
    if (!line.empty() && line.front() == '*') {
      Section s;
      s.name = lower(trim(line.substr(1)));
      s.line = cur.line_number();
      h.sections.push_back(std::move(s));
      continue;
    }
    if (h.sections.empty()) continue;
    std::size_t skip = 0;  // "@4:" group prefix
    if (!line.empty() && line[0] == '@') {
      std::size_t k = 1;
      while (k < line.size() && std::isdigit(static_cast<unsigned char>(line[k]))) ++k;
      if (k > 1 && k < line.size() && line[k] == ':') skip = k + 1;
    }
    const auto colon = line.find(':', skip);
    if (colon == std::string_view::npos) continue;
    Entry e;
    e.raw_key = text_to_utf8(trim(line.substr(0, colon)));
    e.key = normalise_key(line.substr(0, colon));
    e.value = text_to_utf8(trim(line.substr(colon + 1)));
    e.line = cur.line_number();
    h.sections.back().entries.push_back(std::move(e));
  }
  return h;
}

[[noreturn]] void fail_at(const std::string& file, std::size_t line, const std::string& entry,
                          const std::string& msg) {
  FileLocation where;
  if (line) where.line = line;
  where.entry = entry;
  throw ParseError(file, where, std::string(kReader) + ": " + msg);
}

/// An unsigned integer header value, bounded by `limit`.
std::uint64_t header_uint(const Entry* e, const std::string& file, const std::string& section,
                          std::uint64_t limit) {
  double v = 0.0;
  std::string_view rest;
  auto n = leading_number(e->value, &rest);
  if (!n || *n < 0 || *n != std::floor(*n)) {
    fail_at(file, e->line, section + " \\" + e->raw_key,
            "expected a non-negative integer, found '" + e->value + "'");
  }
  v = *n;
  if (v > static_cast<double>(limit)) {
    fail_at(file, e->line, section + " \\" + e->raw_key,
            "value " + e->value + " exceeds the file size (" + std::to_string(limit) + " bytes)");
  }
  return static_cast<std::uint64_t>(v);
}

/// One "\*Ciao force image list" channel.
struct Channel {
  std::size_t index = 0;  // section ordinal among force image lists
  std::string section_label;
  std::string tag, name;  // [DeflectionError], "Deflection Error"
  std::uint64_t offset = 0, length = 0;
  std::uint64_t bytes_per_sample = 2;
  std::uint64_t n_ext = 0, n_ret = 0;
  std::uint64_t curves = 1;
  double volts_per_lsb = 0.0;
  double fraction = 1.0;  // 1/256 for int32 data with 8 fractional bits
  std::string sens;       // sensitivity name
  std::optional<double> sens_value_m_per_V;  // value of "\@Sens. <sens>" in m/V
  std::optional<double> spring_constant;
  std::optional<double> ramp_V;               // hard ramp size in V
  std::optional<double> ramp_m;               // when the file gives it as a length
  double ramp_precision = 0.0;                // relative, of the printed ramp size
  std::size_t scale_line = 0;
  std::size_t length_line = 0;  // line of \Data length

  bool is_deflection() const {
    const auto l = lower(tag + " " + name + " " + sens);
    return l.find("defl") != std::string::npos && l.find("zsens") == std::string::npos;
  }
  bool is_height_sensor() const {
    const auto l = lower(tag + " " + name);
    return l.find("zsensor") != std::string::npos || l.find("height sensor") != std::string::npos;
  }
};

std::optional<double> sensitivity_m_per_V(const Header& h, const std::string& name) {
  if (name.empty()) return std::nullopt;
  const Entry* e = h.find_any("sens. " + lower(name));
  if (!e) return std::nullopt;
  Scaled s = parse_scaled(e->value);
  if (!s.hard) return std::nullopt;
  return *s.hard * length_factor(s.hard_unit);
}

/// Date "10:05:18 AM Fri Sep 04 2020" -> ("2020-09-04", "10:05:18").
std::pair<std::string, std::string> parse_date(const std::string& v) {
  std::vector<std::string> tok;
  std::size_t i = 0;
  while (i < v.size()) {
    while (i < v.size() && v[i] == ' ') ++i;
    std::size_t j = i;
    while (j < v.size() && v[j] != ' ') ++j;
    if (j > i) tok.push_back(v.substr(i, j - i));
    i = j;
  }
  std::string time, date;
  std::size_t k = 0;
  if (!tok.empty()) {
    std::string t = tok[0];
    if (tok.size() > 1 && (lower(tok[1]) == "am" || lower(tok[1]) == "pm")) {
      t += " " + tok[1];
      k = 2;
    } else {
      k = 1;
    }
    time = normalize_clock_time(t);
  }
  static const char* months[] = {"jan", "feb", "mar", "apr", "may", "jun",
                                 "jul", "aug", "sep", "oct", "nov", "dec"};
  // Remaining: weekday month day year.
  if (tok.size() >= k + 4) {
    const std::string mon = lower(tok[k + 1]).substr(0, 3);
    int m = 0;
    for (int q = 0; q < 12; ++q)
      if (mon == months[q]) m = q + 1;
    double d = 0, y = 0;
    if (m && parse_double(tok[k + 2], d) && parse_double(tok[k + 3], y) && d >= 1 && d <= 31 &&
        y >= 1900 && y < 3000) {
      char buf[16];
      std::snprintf(buf, sizeof buf, "%04d-%02d-%02d", static_cast<int>(y) % 10000, m % 100,
                    static_cast<int>(d) % 100);
      date = buf;
    }
  }
  return {date, time};
}

struct FileLayout {
  std::vector<Channel> channels;
  const Channel* deflection = nullptr;
  const Channel* height = nullptr;
  bool force_volume = false;
  std::optional<std::size_t> nx, ny;
  std::optional<double> scan_size_m;
  std::optional<double> zsens_m_per_V;
  std::optional<double> fwd_vel_V_per_s, rev_vel_V_per_s;
  double zsens_precision = 0.0;  // relative, of the printed Zsens
  Metadata base;
  std::vector<std::string> warnings;
};

/// Operating mode, force-volume grid, Zsens and the piezo velocities.
void read_scan_settings(const Header& h, const std::string& file, std::uint64_t size, FileLayout& L) {
  auto find = [&](std::string_view sec, std::string_view key) { return h.find(sec, key); };
  if (auto e = find("ciao scan list", "operating mode")) {
    L.force_volume = lower(e->value).find("force volume") != std::string::npos;
    L.base.extra["Operating mode"] = e->value;
  }
  if (auto e = find("force file list", "start context"); e && lower(e->value) == "fvol")
    L.force_volume = true;
  if (L.force_volume) {
    auto nx = find("ciao scan list", "samps/line");
    auto ny = find("ciao scan list", "lines");
    if (!nx || !ny) {
      fail_at(file, 0, "Ciao scan list",
              "force volume without '\\Samps/line' and '\\Lines' in the scan list (grid size unknown)");
    }
    L.nx = static_cast<std::size_t>(header_uint(nx, file, "Ciao scan list", size));
    L.ny = static_cast<std::size_t>(header_uint(ny, file, "Ciao scan list", size));
    if (*L.nx == 0 || *L.ny == 0) {
      fail_at(file, nx->line, "Ciao scan list", "force volume grid is empty (" + nx->value + " x " + ny->value + ")");
    }
    if (auto s = find("ciao scan list", "scan size")) {
      std::string_view unit;
      if (auto v = leading_number(s->value, &unit); v && *v > 0) L.scan_size_m = *v * length_factor(unit);
    }
  }
  L.zsens_m_per_V = sensitivity_m_per_V(h, "Zsens");
  if (const Entry* e = h.find_any("sens. zsens")) L.zsens_precision = parse_scaled(e->value).hard_precision;
  if (auto e = find("ciao force list", "forward vel.")) {
    if (auto v = leading_number(e->value); v && *v > 0) L.fwd_vel_V_per_s = v;
  }
  if (auto e = find("ciao force list", "reverse vel.")) {
    if (auto v = leading_number(e->value); v && *v > 0) L.rev_vel_V_per_s = v;
  }
}

/// What the force list gives every channel that does not say otherwise.
struct ListDefaults {
  std::optional<double> ramp_V;  ///< "\@4:Ramp size Zsweep", a fall-back ramp
  double ramp_precision = 0.0;
  std::uint64_t n_ext = 0, n_ret = 0;  ///< Samps/line
};

ListDefaults force_list_defaults(const Header& h, std::uint64_t size) {
  ListDefaults d;
  if (auto e = h.find("ciao force list", "ramp size zsweep")) {
    auto s = parse_scaled(e->value);
    if (s.hard && s.hard_unit == "V") {
      d.ramp_V = std::abs(*s.hard);
      d.ramp_precision = s.hard_precision;
    }
  }
  if (auto e = h.find("ciao force list", "samps/line")) {
    std::string_view rest;
    if (auto a = leading_number(e->value, &rest); a && *a > 0 && *a <= static_cast<double>(size)) {
      d.n_ext = static_cast<std::uint64_t>(*a);
      auto b = leading_number(rest);
      d.n_ret = b && *b > 0 && *b <= static_cast<double>(size) ? static_cast<std::uint64_t>(*b) : d.n_ext;
    }
  }
  return d;
}

/// Where a channel's data lie (\Data offset, \Data length) and its samples per segment.
void read_extent(const Section& sec, const Header& h, const std::string& file, std::uint64_t size,
                 const ListDefaults& defaults, Channel& ch) {
  const auto& lbl = ch.section_label;
  const Entry* off = sec.find("data offset");
  const Entry* len = sec.find("data length");
  if (!off || !len) fail_at(file, sec.line, lbl, "channel without '\\Data offset' or '\\Data length'");
  ch.offset = header_uint(off, file, lbl, size);
  ch.length = header_uint(len, file, lbl, size);
  ch.length_line = len->line;
  if (ch.length == 0) {
    fail_at(file, len->line, lbl + " \\Data length", "zero-length force data");
  }
  if (ch.offset > size || ch.length > size - ch.offset) {
    FileLocation where;
    where.line = len->line;
    where.byte_offset = ch.offset;
    where.entry = lbl + " \\Data offset/\\Data length";
    throw ParseError(file, where,
                     std::string(kReader) + ": data at byte " + std::to_string(ch.offset) + " + " +
                         std::to_string(ch.length) + " bytes runs past the end of the file (" +
                         std::to_string(size) + " bytes): truncated file or lying header");
  }
  if (ch.offset < h.end) {
    fail_at(file, off->line, lbl + " \\Data offset",
            "data offset " + std::to_string(ch.offset) + " lies inside the text header (which ends at byte " +
                std::to_string(h.end) + ")");
  }
  ch.n_ext = defaults.n_ext;
  ch.n_ret = defaults.n_ret;
  if (auto e = sec.find("samps/line")) {
    std::string_view rest;
    auto a = leading_number(e->value, &rest);
    if (!a || *a <= 0 || *a != std::floor(*a) || *a > static_cast<double>(size)) {
      fail_at(file, e->line, lbl + " \\Samps/line", "expected a positive sample count, found '" + e->value + "'");
    }
    ch.n_ext = static_cast<std::uint64_t>(*a);
    auto b = leading_number(rest);
    ch.n_ret = (b && *b > 0 && *b == std::floor(*b) && *b <= static_cast<double>(size))
                   ? static_cast<std::uint64_t>(*b) : ch.n_ext;
  }
  if (ch.n_ext == 0) fail_at(file, sec.line, lbl, "no '\\Samps/line' (samples per segment)");
}

/// The channel's name and tag, spring constant, V/LSB scale, sensitivity and ramp.
void read_scale(const Section& sec, const Header& h, const std::string& file, const ListDefaults& defaults,
                Channel& ch) {
  const auto& lbl = ch.section_label;
  if (auto e = sec.find("image data")) {
    const auto& v = e->value;
    if (auto a = v.find('['), b = v.find(']'); a != std::string::npos && b != std::string::npos && b > a)
      ch.tag = v.substr(a + 1, b - a - 1);
    if (auto a = v.find('"'), b = v.rfind('"'); a != std::string::npos && b > a)
      ch.name = v.substr(a + 1, b - a - 1);
  }
  if (auto e = sec.find("spring constant")) {
    if (auto v = leading_number(e->value); v && *v > 0) ch.spring_constant = v;
  }
  const Entry* zs = sec.find("z scale");
  if (!zs) fail_at(file, sec.line, lbl, "channel without '\\@4:Z scale' (V/LSB unknown)");
  ch.scale_line = zs->line;
  Scaled s = parse_scaled(zs->value);
  if (!s.per_lsb || *s.per_lsb == 0.0) {
    fail_at(file, zs->line, lbl + " \\" + zs->raw_key,
            "expected '(<scale> V/LSB)', found '" + zs->value + "'");
  }
  double unit = 1.0;
  if (s.per_lsb_unit.starts_with("mV")) unit = 1e-3;
  ch.volts_per_lsb = *s.per_lsb * unit;
  ch.sens = s.sens;
  ch.sens_value_m_per_V = sensitivity_m_per_V(h, s.sens);
  if (auto e = sec.find("ramp size")) {
    auto r = parse_scaled(e->value);
    if (r.hard && r.hard_unit == "V") ch.ramp_V = std::abs(*r.hard);
    else if (r.hard && !r.hard_unit.empty()) ch.ramp_m = std::abs(*r.hard) * length_factor(r.hard_unit);
    ch.ramp_precision = r.hard_precision;
  }
  if (!ch.ramp_V && !ch.ramp_m) {
    ch.ramp_V = defaults.ramp_V;
    ch.ramp_precision = defaults.ramp_precision;
  }
}

/// Sample width and curve count (\Bytes/pixel lies in v9 files), and int32 samples with
/// 8 fractional bits.
void read_sample_layout(const Section& sec, std::string_view bytes, const std::string& file, FileLayout& L,
                        Channel& ch) {
  const std::uint64_t size = bytes.size();
  const auto& lbl = ch.section_label;
  const std::uint64_t per_curve = ch.n_ext + ch.n_ret;
  std::uint64_t bpp_header = 2;
  if (auto e = sec.find("bytes/pixel")) {
    if (auto v = leading_number(e->value); v && (*v == 2 || *v == 4)) bpp_header = static_cast<std::uint64_t>(*v);
  }
  const std::uint64_t want_curves = L.force_volume ? static_cast<std::uint64_t>(*L.nx) * *L.ny : 1;
  if (want_curves > size || per_curve > size / want_curves) {
    fail_at(file, ch.length_line, lbl, "samples per curve x curves exceeds the file size");
  }
  const std::uint64_t samples = want_curves * per_curve;
  if (ch.length % samples == 0 && (ch.length / samples == 2 || ch.length / samples == 4)) {
    ch.bytes_per_sample = ch.length / samples;
    ch.curves = want_curves;
    if (ch.bytes_per_sample != bpp_header) {
      L.warnings.push_back(lbl + ": \\Bytes/pixel says " + std::to_string(bpp_header) +
                           " but Data length / samples = " + std::to_string(ch.bytes_per_sample) +
                           "; using " + std::to_string(ch.bytes_per_sample) + "-byte samples");
    }
  } else if (ch.length % (bpp_header * per_curve) == 0) {
    ch.bytes_per_sample = bpp_header;
    ch.curves = ch.length / (bpp_header * per_curve);
    L.warnings.push_back(lbl + ": Data length " + std::to_string(ch.length) + " holds " +
                         std::to_string(ch.curves) + " curves of " + std::to_string(per_curve) +
                         " samples, the header promises " + std::to_string(want_curves) +
                         "; reading what is there");
  } else {
    fail_at(file, ch.length_line, lbl + " \\Data length",
            "Data length " + std::to_string(ch.length) + " is not " + std::to_string(samples) +
                " samples (" + std::to_string(want_curves) + " curves x " + std::to_string(ch.n_ext) +
                " + " + std::to_string(ch.n_ret) + ") of 2 or 4 bytes");
  }
  // int32 data with 8 fractional bits: every sample's low byte is 0x00 or 0xFF.
  if (ch.bytes_per_sample == 4) {
    const char* p = bytes.data() + ch.offset;
    bool fractional = true;
    for (std::uint64_t i = 0; i < ch.length; i += 4) {
      const auto lo = static_cast<unsigned char>(p[i]);
      if (lo != 0x00 && lo != 0xFF) {
        fractional = false;
        break;
      }
    }
    if (fractional) {
      ch.fraction = 1.0 / 256.0;
      L.warnings.push_back(lbl + ": int32 samples carry 8 fractional bits (every low byte is 0x00/0xFF); "
                                 "divided by 256 before the V/LSB scale");
    }
  }
}

/// The deflection channel and a usable Height Sensor channel (else z from the ramp).
void choose_channels(const std::string& file, FileLayout& L) {
  if (L.channels.empty()) {
    fail_at(file, 0, "Ciao force image list", "no '\\*Ciao force image list' section: no force data");
  }
  for (const auto& c : L.channels) {
    if (!L.deflection && c.is_deflection()) L.deflection = &c;
    if (!L.height && c.is_height_sensor()) L.height = &c;
  }
  if (!L.deflection) {
    std::string have;
    for (const auto& c : L.channels) have += (have.empty() ? "" : ", ") + ("'" + c.name + "'");
    fail_at(file, 0, "Ciao force image list", "no deflection channel among " + have);
  }
  if (L.height && (L.height->n_ext != L.deflection->n_ext || L.height->n_ret != L.deflection->n_ret ||
                   L.height->curves != L.deflection->curves)) {
    L.warnings.push_back("Height Sensor channel does not match the deflection channel's layout; z from the ramp");
    L.height = nullptr;
  }
  if (L.height && !L.height->sens_value_m_per_V) {
    L.warnings.push_back("Height Sensor channel: no '\\@Sens. " + L.height->sens + "'; z from the ramp");
    L.height = nullptr;
  }
  if (!L.height && !L.deflection->ramp_m && (!L.deflection->ramp_V || !L.zsens_m_per_V)) {
    fail_at(file, L.deflection->scale_line, L.deflection->section_label,
            "z unknown: no Height Sensor channel, and no '\\@4:Ramp size' with '\\@Sens. Zsens'");
  }
}

/// Calibration and speeds shared by every curve.
void shared_calibration(FileLayout& L) {
  Metadata& m = L.base;
  const Channel& d = *L.deflection;
  m.spring_constant_N_per_m = d.spring_constant;
  if (!m.spring_constant_N_per_m) {
    for (const auto& c : L.channels)
      if (c.spring_constant) {
        m.spring_constant_N_per_m = c.spring_constant;
        L.warnings.push_back("spring constant from " + c.section_label + " (the deflection channel has none)");
        break;
      }
  }
  for (const auto& c : L.channels) {
    if (&c != &d && c.spring_constant && d.spring_constant && *c.spring_constant != *d.spring_constant) {
      m.extra["spring_constant_" + c.section_label] = std::to_string(*c.spring_constant);
    }
  }
  m.deflection_sensitivity_m_per_V = d.sens_value_m_per_V;
  if (L.fwd_vel_V_per_s && L.zsens_m_per_V) {
    m.velocity_m_per_s = *L.fwd_vel_V_per_s * *L.zsens_m_per_V;
    if (L.rev_vel_V_per_s && *L.rev_vel_V_per_s != *L.fwd_vel_V_per_s)
      m.retract_velocity_m_per_s = *L.rev_vel_V_per_s * *L.zsens_m_per_V;
  }
}

/// Tip radius, date, instrument, software and the header values worth keeping.
void shared_description(const Header& h, FileLayout& L) {
  auto find = [&](std::string_view sec, std::string_view key) { return h.find(sec, key); };
  Metadata& m = L.base;
  const Channel& d = *L.deflection;
  if (auto e = h.find_any("tip radius")) {
    if (auto v = leading_number(e->value); v && *v > 0) m.tip_radius_m = *v * 1e-9;
  }
  if (auto e = find("force file list", "date")) {
    auto [date, time] = parse_date(e->value);
    m.date = date.empty() ? e->value : date;
    m.time = time;
  }
  if (auto e = find("equipment list", "description")) m.instrument = "Bruker " + e->value;
  else if (auto e2 = find("equipment list", "microscope")) m.instrument = "Bruker " + e2->value;
  else m.instrument = "Bruker";
  if (auto e = find("force file list", "version")) m.software = "NanoScope " + e->value;
  for (const char* k : {"version", "start context"}) {
    if (auto e = find("force file list", k)) m.extra[e->raw_key] = e->value;
  }
  for (const char* k : {"scan rate", "forward vel.", "reverse vel.", "trigger mode", "samps/line",
                        "deflection sensitivity correction", "z direction", "x type"}) {
    if (auto e = find("ciao force list", k)) m.extra[e->raw_key] = e->value;
  }
  for (const char* k : {"scanner file"}) {
    if (auto e = h.find_any(k)) m.extra[e->raw_key] = e->value;
  }
  if (d.ramp_V) m.extra["Ramp size"] = std::to_string(*d.ramp_V) + " V";
  if (L.zsens_m_per_V) m.extra["Sens. Zsens"] = std::to_string(*L.zsens_m_per_V * 1e9) + " nm/V";
  std::string chans;
  for (const auto& c : L.channels) chans += (chans.empty() ? "" : "; ") + c.name;
  m.extra["channels"] = chans;
  m.extra["deflection_channel"] = d.name;
  m.extra["bytes_per_sample"] = std::to_string(d.bytes_per_sample);
}

FileLayout layout(const Header& h, std::string_view bytes, const std::string& file) {
  FileLayout L;
  const std::uint64_t size = bytes.size();
  read_scan_settings(h, file, size, L);
  const ListDefaults defaults = force_list_defaults(h, size);
  std::size_t ordinal = 0;
  for (const auto& sec : h.sections) {
    if (sec.name != "ciao force image list") continue;
    Channel ch;
    ch.index = ordinal++;
    ch.section_label = "Ciao force image list #" + std::to_string(ch.index + 1);
    read_extent(sec, h, file, size, defaults, ch);
    read_scale(sec, h, file, defaults, ch);
    read_sample_layout(sec, bytes, file, L, ch);
    L.channels.push_back(std::move(ch));
  }
  choose_channels(file, L);
  L.base.format = "nanoscope";
  L.base.source_file = file;
  shared_calibration(L);
  shared_description(h, L);
  return L;
}

/// --z-channel: "height-sensor" needs a usable Height Sensor channel, "ramp" builds z from
/// the ramp metadata even when the sensor was recorded; "" keeps the sensor when there is one.
void choose_z_channel(FileLayout& L, const std::string& choice, const std::string& file) {
  if (choice.empty()) return;
  const Channel& d = *L.deflection;
  if (choice == "height-sensor") {
    if (!L.height) {
      throw ParseError(file, {}, std::string(kReader) + ": --z-channel height-sensor: the file has no usable "
                                                        "Height Sensor channel (see the reader's warnings)");
    }
  } else if (choice == "ramp") {
    if (!d.ramp_m && (!d.ramp_V || !L.zsens_m_per_V)) {
      fail_at(file, d.scale_line, d.section_label,
              "--z-channel ramp: no '\\@4:Ramp size' with '\\@Sens. Zsens' to build z from");
    }
    L.height = nullptr;
    L.base.extra["z_channel"] = "ramp";
  } else {
    throw InvalidArgument("--z-channel: expected height-sensor or ramp, found '" + choice + "'");
  }
}

/// Streams the curves (one per next(): a force volume never sits in memory whole).
class NanoscopeReader : public CurveReader {
 public:
  NanoscopeReader(std::shared_ptr<const FileData> fd, FileLayout L, const ReadOptions& opts)
      : fd_(std::move(fd)), L_(std::move(L)), overrides_(opts.overrides) {
    // Re-point the channel pointers into our own copy.
    for (auto& c : L_.channels) {
      if (c.index == defl_index_of(L_)) defl_ = &c;
    }
    for (auto& c : L_.channels) {
      if (L_.height && c.index == L_.height->index) height_ = &c;
    }
  }
  std::optional<ForceCurve> next() override {
    if (pos_ >= defl_->curves) return std::nullopt;
    ForceCurve c = curve(pos_++);
    c.apply(overrides_);
    return c;
  }
  std::optional<std::size_t> size_hint() const override {
    return static_cast<std::size_t>(defl_->curves);
  }
  std::string format() const override { return "nanoscope"; }

 private:
  static std::size_t defl_index_of(const FileLayout& L) { return L.deflection->index; }

  /// Segment samples of channel ch, curve i: [first, first + n) of the curve block, as
  /// volts (extend reversed into time order when `reverse`).
  void decode(const Channel& ch, std::uint64_t i, std::uint64_t first, std::uint64_t n, bool reverse,
              std::vector<double>& out) const {
    const std::uint64_t per_curve = ch.n_ext + ch.n_ret;
    const char* p = fd_->bytes.data() + ch.offset + (i * per_curve + first) * ch.bytes_per_sample;
    const double scale = ch.volts_per_lsb * ch.fraction;
    out.resize(static_cast<std::size_t>(n));
    double* o = out.data();
    const auto count = static_cast<std::size_t>(n);
    if (ch.bytes_per_sample == 4) {
      for (std::size_t k = 0; k < count; ++k) {
        const double v = ByteReader::decode<std::int32_t>(p + 4 * k, ByteOrder::little) * scale;
        o[reverse ? count - 1 - k : k] = v;
      }
    } else {
      for (std::size_t k = 0; k < count; ++k) {
        const double v = ByteReader::decode<std::int16_t>(p + 2 * k, ByteOrder::little) * scale;
        o[reverse ? count - 1 - k : k] = v;
      }
    }
  }

  ForceCurve curve(std::uint64_t i) const {
    const Channel& d = *defl_;
    ForceCurve c;
    c.meta = L_.base;
    c.warnings = L_.warnings;
    if (L_.force_volume && L_.nx) {
      GridPosition g;
      g.index = static_cast<std::size_t>(i);
      g.nx = L_.nx;
      g.ny = L_.ny;
      g.ix = static_cast<std::size_t>(i % *L_.nx);
      g.iy = static_cast<std::size_t>(i / *L_.nx);
      if (L_.scan_size_m) {
        g.x_m = (static_cast<double>(*g.ix) + 0.5) * *L_.scan_size_m / static_cast<double>(*L_.nx);
        g.y_m = (static_cast<double>(*g.iy) + 0.5) * *L_.scan_size_m / static_cast<double>(*L_.ny);
      }
      c.meta.grid = g;
    }
    Segment ext, ret;
    ext.kind = SegmentKind::approach;
    ext.label = "extend";
    ret.kind = SegmentKind::retract;
    ret.label = "retract";
    ext.deflection_unit = ret.deflection_unit = DeflectionUnit::volt;
    decode(d, i, 0, d.n_ext, true, ext.deflection);
    decode(d, i, d.n_ext, d.n_ret, false, ret.deflection);
    if (height_) {
      const double f = *height_->sens_value_m_per_V;
      decode(*height_, i, 0, height_->n_ext, true, ext.z_m);
      decode(*height_, i, height_->n_ext, height_->n_ret, false, ret.z_m);
      for (double& z : ext.z_m) z *= f;
      for (double& z : ret.z_m) z *= f;
      ext.height_measured_m = ext.z_m;
      ret.height_measured_m = ret.z_m;
      check_against_ramp(ext.z_m, c);
    } else {
      const double ramp = d.ramp_m ? *d.ramp_m : *d.ramp_V * *L_.zsens_m_per_V;
      // Extend: from the far end (0) to the turnaround (ramp); retract: back again.
      ext.z_m.resize(static_cast<std::size_t>(d.n_ext));
      ret.z_m.resize(static_cast<std::size_t>(d.n_ret));
      const double se = d.n_ext > 1 ? ramp / static_cast<double>(d.n_ext - 1) : 0.0;
      const double sr = d.n_ret > 1 ? ramp / static_cast<double>(d.n_ret - 1) : 0.0;
      for (std::size_t k = 0; k < ext.z_m.size(); ++k) ext.z_m[k] = d.n_ext > 1 ? se * static_cast<double>(k) : ramp;
      ext.z_m.back() = ramp;
      for (std::size_t k = 0; k < ret.z_m.size(); ++k) ret.z_m[k] = ramp - sr * static_cast<double>(k);
      ret.z_m.back() = d.n_ret > 1 ? 0.0 : ramp;
    }
    // Time from the ramp duration (ramp size / velocity, both in V and V/s).
    if (d.ramp_V && L_.fwd_vel_V_per_s) {
      const double t_ext = *d.ramp_V / *L_.fwd_vel_V_per_s;
      const double t_ret = *d.ramp_V / (L_.rev_vel_V_per_s ? *L_.rev_vel_V_per_s : *L_.fwd_vel_V_per_s);
      ext.duration_s = t_ext;
      ret.duration_s = t_ret;
      ext.time_s.resize(ext.deflection.size());
      ret.time_s.resize(ret.deflection.size());
      const double de = t_ext / static_cast<double>(ext.time_s.size());
      const double dr = t_ret / static_cast<double>(ret.time_s.size());
      for (std::size_t k = 0; k < ext.time_s.size(); ++k) ext.time_s[k] = de * static_cast<double>(k);
      for (std::size_t k = 0; k < ret.time_s.size(); ++k) ret.time_s[k] = t_ext + dr * static_cast<double>(k);
    }
    c.segments.push_back(std::move(ext));
    c.segments.push_back(std::move(ret));
    return c;
  }

  // The Height Sensor's travel over the extend against the ramp metadata (ramp size x
  // Zsens). With the Z closed loop off the piezo runs open loop and the two can disagree
  // by tens of per cent (issue 15, item 10); the sensor is what moved, so it is kept as z
  // and the speed follows it, with a warning that names both. They disagree when
  // |S - R| > R p + 3.29 se(S): p the precision of the printed ramp size and Zsens (half a
  // unit of their last digits), se(S) the standard error of the sensor's travel from a
  // straight-line fit of z against the sample index (S = slope (n - 1)); 3.29 is the
  // two-sided normal quantile of a 1e-3 false-alarm rate per curve.
  void check_against_ramp(const std::vector<double>& z, ForceCurve& c) const {
    const Channel& d = *defl_;
    if (z.size() < 4 || !(d.ramp_m || (d.ramp_V && L_.zsens_m_per_V))) return;
    const double R = d.ramp_m ? *d.ramp_m : *d.ramp_V * *L_.zsens_m_per_V;
    const double p = d.ramp_precision + (d.ramp_m ? 0.0 : L_.zsens_precision);
    const double n = static_cast<double>(z.size());
    double mk = 0.0, mz = 0.0;
    for (std::size_t k = 0; k < z.size(); ++k) {
      mk += static_cast<double>(k);
      mz += z[k];
    }
    mk /= n;
    mz /= n;
    double skk = 0.0, skz = 0.0;
    for (std::size_t k = 0; k < z.size(); ++k) {
      skk += (static_cast<double>(k) - mk) * (static_cast<double>(k) - mk);
      skz += (static_cast<double>(k) - mk) * (z[k] - mz);
    }
    const double b = skz / skk;
    double ss = 0.0;
    for (std::size_t k = 0; k < z.size(); ++k) {
      const double r = z[k] - mz - b * (static_cast<double>(k) - mk);
      ss += r * r;
    }
    const double S = std::abs(b) * (n - 1.0);
    const double se = std::sqrt(ss / (n - 2.0) / skk) * (n - 1.0);
    c.meta.extra["z_channel"] = "height-sensor";
    c.meta.extra["z_travel_over_ramp"] = fmt::format("{:.6g}", S / R);
    if (!(std::abs(S - R) > R * p + 3.29 * se)) return;
    std::string speed;
    if (c.meta.velocity_m_per_s) {
      const double v_data = *c.meta.velocity_m_per_s * S / R;
      speed = fmt::format("; the speed from the metadata ({:.4g} um/s) disagrees with the z(t) slope "
                          "({:.4g} um/s), which is used",
                          *c.meta.velocity_m_per_s * 1e6, v_data * 1e6);
      c.meta.extra["velocity_from_metadata_m_per_s"] = fmt::format("{:.9g}", *c.meta.velocity_m_per_s);
      c.meta.velocity_m_per_s = v_data;
      if (c.meta.retract_velocity_m_per_s) *c.meta.retract_velocity_m_per_s *= S / R;
    }
    c.warnings.push_back(fmt::format(
        "z channel: the Height Sensor travels {:.4g} um over the extend, the ramp metadata say {:.4g} um "
        "(ramp size x Zsens), {:+.1f} %{}; z is the Height Sensor (--z-channel ramp uses the ramp)",
        S * 1e6, R * 1e6, 100.0 * (S / R - 1.0), speed));
  }

  std::shared_ptr<const FileData> fd_;
  FileLayout L_;
  const Channel* defl_ = nullptr;
  const Channel* height_ = nullptr;
  CalibrationOverrides overrides_;
  std::uint64_t pos_ = 0;
};

}  // namespace

int probe_nanoscope(const FileData& fd) {
  if (fd.is_directory) return 0;
  const auto v = fd.view();
  if (v.starts_with(kForceMagic)) return 100;
  if (v.starts_with(kImageMagic)) return 40;  // an image file: the opener says so
  return 0;
}

std::unique_ptr<CurveReader> open_nanoscope(std::shared_ptr<const FileData> fd, const ReadOptions& opts) {
  const auto v = fd->view();
  if (!v.starts_with(kForceMagic)) {
    if (v.starts_with(kImageMagic)) {
      throw UnsupportedFormat(fd->display + ": a NanoScope image file ('\\*File list'), not a force "
                                            "curve file ('\\*Force file list')");
    }
    FileLocation where;
    where.byte_offset = 0;
    throw ParseError(fd->display, where,
                     std::string(kReader) + ": expected the file to start with '\\*Force file list'");
  }
  const Header h = parse_header(v, fd->display);
  FileLayout L = layout(h, v, fd->display);
  choose_z_channel(L, opts.z_channel, fd->display);
  return std::make_unique<NanoscopeReader>(fd, std::move(L), opts);
}

}  // namespace afm::io::detail
