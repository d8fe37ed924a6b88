// JPK Instruments archives: the zip's folders, segment headers and channels (decoding
// through the encoder and JPK's conversion chain). The curve builder is jpk.cpp.
// Layout, conversion chain, sign conventions and quirks: docs/formats.md ("JPK").
#include "io/jpk_archive.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>

#include <fmt/format.h>

#include "afm/error.hpp"

namespace afm::io::detail::jpk {

namespace {

/// Parses the decimal folder number at the start of `s` (at most 9 digits) and the '/'
/// after it; returns the number and the rest after the slash.
std::optional<std::pair<std::size_t, std::string_view>> folder_number(std::string_view s) {
  std::size_t i = 0, n = 0;
  while (i < s.size() && i < 10 && s[i] >= '0' && s[i] <= '9') {
    n = n * 10 + static_cast<std::size_t>(s[i] - '0');
    ++i;
  }
  if (i == 0 || i > 9 || i >= s.size() || s[i] != '/') return std::nullopt;
  return std::make_pair(n, s.substr(i + 1));
}

enum class Element { i16, u16, i32, u32, i64, u64, f32, f64, raster };

std::size_t element_size(Element e) {
  switch (e) {
    case Element::i16:
    case Element::u16: return 2;
    case Element::i32:
    case Element::u32:
    case Element::f32: return 4;
    case Element::i64:
    case Element::u64:
    case Element::f64: return 8;
    case Element::raster: return 0;
  }
  return 0;
}

std::optional<Element> element_from_encoder(std::string_view t) {
  if (t == "signedshort") return Element::i16;
  if (t == "unsignedshort") return Element::u16;
  if (t == "signedinteger" || t == "signedint") return Element::i32;
  if (t == "unsignedinteger" || t == "unsignedint") return Element::u32;
  if (t == "signedlong") return Element::i64;
  if (t == "unsignedlong") return Element::u64;
  if (t == "float") return Element::f32;
  if (t == "double") return Element::f64;
  return std::nullopt;
}

std::optional<Element> element_from_type(std::string_view t) {
  // Old archives: channel.X.data.type=short|integer|...; format 2.0: lcd-info.N.type=short-data|...
  if (t == "short" || t == "short-data" || t == "memoryshort") return Element::i16;
  if (t == "integer" || t == "integer-data" || t == "int" || t == "memoryinteger") return Element::i32;
  if (t == "long" || t == "long-data") return Element::i64;
  if (t == "float" || t == "float-data") return Element::f32;
  if (t == "double" || t == "double-data") return Element::f64;
  if (t == "raster" || t == "raster-data") return Element::raster;
  return std::nullopt;
}

std::uint64_t load_be(const unsigned char* p, std::size_t n) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < n; ++i) v = (v << 8) | p[i];
  return v;
}

/// Big-endian samples of type `e` to doubles (n whole samples).
void decode_be(const std::string& bytes, Element e, std::size_t n, std::vector<double>& out) {
  out.resize(n);
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  switch (e) {
    case Element::i16:
      for (std::size_t i = 0; i < n; ++i)
        out[i] = static_cast<std::int16_t>(static_cast<std::uint16_t>((p[2 * i] << 8) | p[2 * i + 1]));
      break;
    case Element::u16:
      for (std::size_t i = 0; i < n; ++i)
        out[i] = static_cast<std::uint16_t>((p[2 * i] << 8) | p[2 * i + 1]);
      break;
    case Element::i32:
      for (std::size_t i = 0; i < n; ++i)
        out[i] = static_cast<std::int32_t>(static_cast<std::uint32_t>(load_be(p + 4 * i, 4)));
      break;
    case Element::u32:
      for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<double>(load_be(p + 4 * i, 4));
      break;
    case Element::i64:
      for (std::size_t i = 0; i < n; ++i)
        out[i] = static_cast<double>(static_cast<std::int64_t>(load_be(p + 8 * i, 8)));
      break;
    case Element::u64:
      for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<double>(load_be(p + 8 * i, 8));
      break;
    case Element::f32:
      for (std::size_t i = 0; i < n; ++i) {
        const auto bits = static_cast<std::uint32_t>(load_be(p + 4 * i, 4));
        float f;
        std::memcpy(&f, &bits, 4);
        out[i] = f;
      }
      break;
    case Element::f64:
      for (std::size_t i = 0; i < n; ++i) {
        const std::uint64_t bits = load_be(p + 8 * i, 8);
        double d;
        std::memcpy(&d, &bits, 8);
        out[i] = d;
      }
      break;
    case Element::raster: break;
  }
}

bool finite(double x) { return std::isfinite(x); }

}  // namespace

std::vector<std::string> split_blank(std::string_view s) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    const std::size_t b = i;
    while (i < s.size() && s[i] != ' ' && s[i] != '\t') ++i;
    if (i > b) out.emplace_back(s.substr(b, i - b));
  }
  return out;
}

Linear compose(const std::vector<Step>& steps, std::size_t from, std::size_t to) {
  Linear l;
  for (std::size_t i = from; i < steps.size() && i < to; ++i) {
    l.a *= steps[i].multiplier;
    l.b = l.b * steps[i].multiplier + steps[i].offset;
  }
  return l;
}

void ArchiveImpl::fail(const std::string& entry, const std::string& msg) const {
  FileLocation where;
  if (!entry.empty()) where.entry = "entry " + entry;
  throw ParseError(file, where, std::string(kReader) + msg);
}

JavaProperties ArchiveImpl::parse_entry(const std::string& entry, const std::string& text) const {
  return JavaProperties::parse(text, file, entry);
}

std::unique_ptr<SegmentHeader> ArchiveImpl::load_segment(const CurveInfo& ci, std::size_t number) const {
  auto sg = std::make_unique<SegmentHeader>();
  sg->number = number;
  sg->dir = ci.prefix + "segments/" + std::to_string(number) + "/";
  sg->header_entry = sg->dir + "segment-header.properties";
  auto text = zip->read_optional(sg->header_entry);
  if (!text) {
    fail(sg->header_entry, "segment folder " + sg->dir +
                               " has no segment-header.properties (expected the segment's "
                               "header with its channel list and calibration)");
  }
  sg->props = parse_entry(sg->header_entry, *text);
  sg->view = PropertyView(&sg->props, shared_ptr());
  if (const auto* list = sg->view.find("channels.list")) {
    sg->channels = split_blank(*list);
  } else {
    // No list: take the .dat entries in the segment's channels/ folder.
    const std::string cdir = sg->dir + "channels/";
    for (const auto& n : zip->names()) {
      if (n.starts_with(cdir) && n.size() > cdir.size() + 4 &&
          n.compare(n.size() - 4, 4, ".dat") == 0) {
        sg->channels.push_back(n.substr(cdir.size(), n.size() - cdir.size() - 4));
      }
    }
  }
  sg->channel_set.insert(sg->channels.begin(), sg->channels.end());
  return sg;
}

bool ArchiveImpl::listed(const SegmentHeader& sg, std::string_view name) const {
  return sg.channel_set.count(std::string(name)) > 0;
}

std::string ArchiveImpl::data_entry(const SegmentHeader& sg, const std::string& name) const {
  std::string f = sg.view.text("channel." + name + ".data.file.name");
  if (f.empty()) f = "channels/" + name + ".dat";
  return sg.dir + f;
}

bool ArchiveImpl::present(const SegmentHeader& sg, const std::string& name) const {
  if (!listed(sg, name)) return false;
  const std::string p = "channel." + name + ".";
  std::string dtype = sg.view.text(p + "data.type");
  if (dtype.empty()) dtype = sg.view.text(p + "type");
  if (dtype == "raster-data" || dtype == "raster") return true;
  return zip->contains(data_entry(sg, name));
}

std::string ArchiveImpl::base_slot(const SegmentHeader& sg, const std::string& name) const {
  std::string b = sg.view.text("channel." + name + ".conversion-set.conversions.base");
  return b.empty() ? std::string("volts") : b;
}

std::optional<std::vector<Step>> ArchiveImpl::chain(const SegmentHeader& sg, const std::string& name,
                                                    const std::string& target) const {
  const std::string p = "channel." + name + ".conversion-set.conversion.";
  const std::string base = base_slot(sg, name);
  std::vector<Step> rev;
  std::string cur = target;
  std::set<std::string> seen;
  while (cur != base) {
    if (!seen.insert(cur).second || seen.size() > 32) {
      fail(sg.header_entry, "the conversion chain of channel " + name + " from slot '" +
                                target + "' loops at slot '" + cur +
                                "' (expected base-calibration-slot links down to '" + base +
                                "')");
    }
    const std::string cs = p + cur + ".";
    if (sg.view.text(cs + "defined") != "true") return std::nullopt;
    const std::string from = sg.view.text(cs + "base-calibration-slot");
    if (from.empty()) {
      fail(sg.header_entry, "channel " + name + ", slot '" + cur +
                                "': no base-calibration-slot (expected the slot it converts from)");
    }
    const std::string stype = sg.view.text(cs + "scaling.type");
    const std::string style = sg.view.text(cs + "scaling.style");
    if ((!stype.empty() && stype != "linear") ||
        (!style.empty() && style != "offsetmultiplier")) {
      fail(sg.header_entry, "channel " + name + ", slot '" + cur + "': scaling '" + stype +
                                "/" + style + "' is not supported (expected linear/offsetmultiplier)");
    }
    const auto m = sg.view.number(cs + "scaling.multiplier");
    const auto o = sg.view.number(cs + "scaling.offset");
    if (!m || !finite(*m) || (o && !finite(*o))) {
      fail(sg.header_entry, "channel " + name + ", slot '" + cur +
                                "': scaling multiplier/offset missing or not a finite number");
    }
    rev.push_back({cur, *m, o.value_or(0.0), sg.view.text(cs + "scaling.unit.unit")});
    cur = from;
  }
  std::reverse(rev.begin(), rev.end());
  return rev;
}

Channel ArchiveImpl::decode(const SegmentHeader& sg, const std::string& name, const std::string& slot) const {
  const std::string p = "channel." + name + ".";
  const PropertyView& v = sg.view;
  Channel ch;
  ch.name = name;
  ch.entry = data_entry(sg, name);
  if (!listed(sg, name)) {
    fail(sg.header_entry, "channel " + name + " is not in channels.list");
  }
  std::string dtype = v.text(p + "data.type");
  if (dtype.empty()) dtype = v.text(p + "type");
  const bool old_style_encoder = v.find(p + "data.encoder.type") != nullptr;
  const std::string enc = old_style_encoder ? p + "data.encoder." : p + "encoder.";
  const std::string enc_type = v.text(enc + "type");
  std::optional<Element> el;
  if (!enc_type.empty()) el = element_from_encoder(enc_type);
  if (!el && !dtype.empty()) el = element_from_type(dtype);
  if (!el) {
    fail(sg.header_entry, "channel " + name + ": data type '" + dtype + "' / encoder '" +
                              enc_type + "' not supported (expected short, integer, long, "
                              "float, double or raster data)");
  }
  auto declared = v.integer(p + "data.num-points");
  if (!declared) declared = v.integer("force-segment-header.num-points");
  ch.declared_points = declared ? static_cast<std::size_t>(*declared) : 0;

  if (*el == Element::raster) {
    const auto start = v.number(p + "data.start");
    const auto step = v.number(p + "data.step");
    if (!start || !step || !finite(*start) || !finite(*step) || !declared) {
      fail(sg.header_entry, "raster channel " + name + ": data.start, data.step or "
                                "data.num-points missing or not finite");
    }
    if (*declared > static_cast<long long>(data->bytes.size())) {
      fail(sg.header_entry, "raster channel " + name + " claims " + std::to_string(*declared) +
                                " points, more than the archive's " +
                                std::to_string(data->bytes.size()) + " bytes could describe");
    }
    ch.values.resize(static_cast<std::size_t>(*declared));
    for (std::size_t i = 0; i < ch.values.size(); ++i)
      ch.values[i] = *start + static_cast<double>(i) * *step;
    ch.entry = sg.header_entry;
  } else {
    const std::string fmt_name = v.text(p + "data.file.format");
    if (!fmt_name.empty() && fmt_name != "raw") {
      fail(ch.entry, "channel " + name + ": file format '" + fmt_name +
                         "' not supported (expected raw)");
    }
    const std::size_t es = element_size(*el);
    // Unpack only what the header promises, with a margin (a channel a few samples longer
    // than stated is read as before); a channel bomb's excess is never unpacked.
    std::uint64_t cap = static_cast<std::uint64_t>(-1);
    if (declared && *declared > 0 && *declared < (1LL << 40)) cap = static_cast<std::uint64_t>(*declared) * es * 2 + 65536;
    auto prefix = zip->read_prefix(ch.entry, cap);
    if (!prefix) {
      fail(ch.entry, "channel " + name + " is listed in " + sg.header_entry +
                         " but its data entry is missing");
    }
    ch.unread_bytes = prefix->stated_size - prefix->bytes.size();
    const std::string* bytes = &prefix->bytes;
    const std::size_t n = bytes->size() / es;
    if (n == 0) {
      fail(ch.entry, "channel " + name + " has no samples (" + std::to_string(bytes->size()) +
                         " bytes; " + std::to_string(es) + " per sample" +
                         (declared ? ", header says " + std::to_string(*declared) + " points"
                                   : std::string()) +
                         ")");
    }
    ch.trailing_bytes = bytes->size() % es;
    decode_be(*bytes, *el, n, ch.values);
  }
  if (slot == "raw") {
    ch.slot = "raw";
    return ch;
  }
  // Encoder: raw -> base slot (volts for most channels).
  double em = 1.0, eo = 0.0;
  if (!enc_type.empty()) {
    const std::string style = v.text(enc + "scaling.style");
    const std::string stype = v.text(enc + "scaling.type");
    if ((!style.empty() && style != "offsetmultiplier") || (!stype.empty() && stype != "linear")) {
      fail(sg.header_entry, "channel " + name + ": encoder scaling '" + stype + "/" + style +
                                "' not supported (expected linear/offsetmultiplier)");
    }
    const auto m = v.number(enc + "scaling.multiplier");
    const auto o = v.number(enc + "scaling.offset");
    if (!m || !finite(*m) || (o && !finite(*o))) {
      fail(sg.header_entry, "channel " + name +
                                ": encoder multiplier/offset missing or not a finite number");
    }
    em = *m;
    eo = o.value_or(0.0);
  } else if (*el != Element::f32 && *el != Element::f64 && *el != Element::raster) {
    fail(sg.header_entry, "channel " + name + " stores integers but has no encoder "
                              "(expected " + enc + "scaling.multiplier)");
  }
  const std::string base = base_slot(sg, name);
  std::string target = slot;
  if (target.empty()) target = v.text(p + "conversion-set.conversions.default");
  if (target.empty()) target = base;
  auto steps = chain(sg, name, target);
  if (!steps) {
    fail(sg.header_entry, "channel " + name + " has no calibration slot '" + target +
                              "' (not defined in its conversion set)");
  }
  ch.slot = target;
  ch.unit = steps->empty() ? v.text(enc + "scaling.unit.unit") : steps->back().unit;
  if (ch.unit.empty() && steps->empty()) ch.unit = v.text(p + "unit.unit");
  for (std::size_t i = 0; i < ch.values.size(); ++i) {
    const double raw = ch.values[i];
    double y = raw * em + eo;
    if (!(std::fabs(y) <= kMaxSiMagnitude)) overflow(sg, ch, i, raw, "the encoder (raw -> " + base + ")", em, eo);
    for (const auto& s : *steps) {
      y = y * s.multiplier + s.offset;
      if (!(std::fabs(y) <= kMaxSiMagnitude))
        overflow(sg, ch, i, raw, "the conversion to '" + s.slot + "'", s.multiplier, s.offset);
    }
    ch.values[i] = y;
  }
  return ch;
}

void ArchiveImpl::overflow(const SegmentHeader& sg, const Channel& ch, std::size_t i, double raw,
                           const std::string& conversion, double multiplier, double offset) const {
  fail(sg.header_entry, fmt::format("channel {}: sample {} (raw value {}) overflows in {} (multiplier {}, "
                                    "offset {}); expected a scaling that gives finite values",
                                    ch.name, i, raw, conversion, multiplier, offset));
}

std::string ArchiveImpl::length_slot(const SegmentHeader& sg, const std::string& name,
                                     std::initializer_list<const char*> prefs) const {
  auto metres = [&](const std::string& slot) {
    auto st = chain(sg, name, slot);
    if (!st) return false;
    if (st->empty()) {
      const std::string p = "channel." + name + ".";
      std::string u = sg.view.text(p + "data.encoder.scaling.unit.unit");
      if (u.empty()) u = sg.view.text(p + "encoder.scaling.unit.unit");
      return u == "m";
    }
    return st->back().unit == "m";
  };
  for (const char* s : prefs) {
    if (metres(s)) return s;
  }
  const std::string d = sg.view.text("channel." + name + ".conversion-set.conversions.default");
  if (!d.empty() && metres(d)) return d;
  const std::string b = base_slot(sg, name);
  if (metres(b)) return b;
  return {};
}

Archive::Archive(std::shared_ptr<const FileData> data) : impl_(std::make_unique<ArchiveImpl>()) {
  ArchiveImpl& m = *impl_;
  m.data = std::move(data);
  m.file = m.data->display;
  m.zip = std::make_unique<ZipArchive>(m.data->view(), m.file, m.data->max_unpacked);
  auto head = m.zip->read_optional("header.properties");
  if (!head) {
    FileLocation where;
    where.entry = "entry header.properties";
    throw ParseError(m.file, where,
                     std::string(kReader) +
                         "not a JPK archive: the zip has no top-level header.properties");
  }
  m.main = m.parse_entry("header.properties", *head);
  if (const auto* t = m.main.find("type")) m.type = *t;
  if (auto sh = m.zip->read_optional("shared-data/header.properties")) {
    m.shared = m.parse_entry("shared-data/header.properties", *sh);
  }

  // Curves and segments from the entry names (index/<i>/segments/<s>/...).
  std::map<std::size_t, CurveInfo> indexed;
  std::set<std::size_t> single;
  for (const auto& name : m.zip->names()) {
    std::string_view n(name);
    if (n.starts_with("index/")) {
      auto f = folder_number(n.substr(6));
      if (!f) continue;
      auto& ci = indexed[f->first];
      ci.number = f->first;
      ci.indexed = true;
      if (f->second.starts_with("segments/")) {
        if (auto s = folder_number(f->second.substr(9))) ci.segments.push_back(s->first);
      }
    } else if (n.starts_with("segments/")) {
      if (auto s = folder_number(n.substr(9))) single.insert(s->first);
    }
  }
  const bool map_type = m.type == "force-scan-map" || m.type == "quantitative-imaging-map";
  if (m.type.empty()) {
    m.type = indexed.empty() ? "force-scan-series" : "force-scan-map";
    m.archive_warnings.push_back("header.properties has no type=; assumed " + m.type +
                                 " from the archive's folders");
  }
  const bool use_index = map_type || (single.empty() && !indexed.empty());
  if (use_index) {
    m.curves.reserve(indexed.size());
    for (auto& [num, ci] : indexed) {
      ci.prefix = "index/" + std::to_string(num) + "/";
      std::sort(ci.segments.begin(), ci.segments.end());
      ci.segments.erase(std::unique(ci.segments.begin(), ci.segments.end()), ci.segments.end());
      m.curves.push_back(std::move(ci));
    }
    if (m.curves.empty()) {
      FileLocation where;
      where.entry = "entry index/";
      throw ParseError(m.file, where,
                       std::string(kReader) + "force map (type=" + m.type +
                           ") with no curves: no index/<i>/ folders in the archive");
    }
  } else {
    if (single.empty()) {
      FileLocation where;
      where.entry = "entry segments/";
      throw ParseError(m.file, where,
                       std::string(kReader) + "no segments: expected segments/<n>/ folders "
                                              "(type=" + m.type + ")");
    }
    CurveInfo ci;
    ci.segments.assign(single.begin(), single.end());
    m.curves.push_back(std::move(ci));
  }
}

Archive::~Archive() = default;

const std::string& Archive::type() const { return impl_->type; }
bool Archive::is_map() const { return !impl_->curves.empty() && impl_->curves[0].indexed; }
std::size_t Archive::curve_count() const { return impl_->curves.size(); }
std::size_t Archive::curve_number(std::size_t i) const { return impl_->curves.at(i).number; }
std::size_t Archive::segment_count(std::size_t curve) const {
  return impl_->curves.at(curve).segments.size();
}

std::vector<std::string> Archive::channel_names(std::size_t curve, std::size_t segment) const {
  const auto& ci = impl_->curves.at(curve);
  return impl_->load_segment(ci, ci.segments.at(segment))->channels;
}

Channel Archive::channel(std::size_t curve, std::size_t segment, const std::string& name,
                         const std::string& slot) const {
  const auto& ci = impl_->curves.at(curve);
  auto sg = impl_->load_segment(ci, ci.segments.at(segment));
  return impl_->decode(*sg, name, slot);
}

ForceCurve Archive::curve(std::size_t i) const { return build_curve(*impl_, i); }

}  // namespace afm::io::detail::jpk
