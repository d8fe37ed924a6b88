// Park Systems spectroscopy TIFF (SmartScan / XEI). The TIFF itself is a preview; the
// force data sit in Park's private tags:
//   50432  LONG       magic 0x0E031301 (identifies a Park TIFF)
//   50435  UNDEFINED  image header (int32 type: 2 = spectroscopy; UTF-16 source name, mode)
//   50438  UNDEFINED  spectroscopy header
//   50439  BYTE       spectroscopy data: points x channels x resolution float32, stored per
//                     point, then per channel
// Spectroscopy header (layout as read by nanoAFMr, checked against the sample file):
//   8 channel entries of 96 bytes: name UTF-16 (32 units), unit UTF-16 (8 units), gain
//   float64, x-axis flag int32, y-axis flag int32; then at byte 768: channel count,
//   averaging, resolution, point count, driving-source channel index (int32 each), forward
//   and backward (float32), forward and backward speed (float32, um/s), volume-image flag.
// Each channel's 'resolution' samples hold the forward ramp from sample 0 and the backward
// ramp from sample resolution/2, each padded by repeating its last sample; the padding is
// dropped (a sample equal to the previous one in every channel, time stamp included) and
// the curve is split at the z turning point.
// Signs: Park's "Z Scan" decreases as the tip moves toward the sample, so z = -Z Scan (and
// height_measured = -Z Detector). Deflection is the "Force" channel (nN) when present.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "afm/utf8.hpp"
#include "io/byte_reader.hpp"
#include "io/format.hpp"
#include "io/text.hpp"

namespace afm::io::detail {

namespace {

constexpr const char* kReader = "Park TIFF reader";
constexpr std::uint32_t kParkMagic = 0x0E031301;
constexpr std::uint16_t kTagMagic = 50432;
constexpr std::uint16_t kTagImageHeader = 50435;
constexpr std::uint16_t kTagSpecHeader = 50438;
constexpr std::uint16_t kTagSpecData = 50439;
constexpr std::size_t kChannelEntry = 96;
constexpr std::size_t kMaxChannels = 8;
constexpr std::size_t kSpecFieldsAt = kMaxChannels * kChannelEntry;  // 768

struct Tag {
  std::uint16_t type = 0;
  std::uint32_t count = 0;
  std::uint64_t offset = 0;  // where the value bytes are (inline or pointed to)
  std::uint64_t bytes = 0;
  std::uint64_t entry_at = 0;
};

std::uint64_t type_size(std::uint16_t type) {
  switch (type) {
    case 1: case 2: case 6: case 7: return 1;  // BYTE ASCII SBYTE UNDEFINED
    case 3: case 8: return 2;                  // SHORT SSHORT
    case 4: case 9: case 11: case 13: return 4;  // LONG SLONG FLOAT IFD
    case 5: case 10: case 12: return 8;        // RATIONAL SRATIONAL DOUBLE
    default: return 0;
  }
}

struct Tiff {
  ByteOrder order = ByteOrder::little;
  std::map<std::uint16_t, Tag> tags;  // of the first IFD
};

/// Whether the bytes start with a TIFF header; sets the byte order.
bool tiff_magic(std::string_view b, ByteOrder& order) {
  if (b.size() < 8) return false;
  if (b[0] == 'I' && b[1] == 'I' && b[2] == 42 && b[3] == 0) {
    order = ByteOrder::little;
    return true;
  }
  if (b[0] == 'M' && b[1] == 'M' && b[2] == 0 && b[3] == 42) {
    order = ByteOrder::big;
    return true;
  }
  return false;
}

Tiff parse_tiff(std::string_view bytes, const std::string& file) {
  ByteReader r(bytes, file, kReader);
  Tiff t;
  if (!tiff_magic(bytes, t.order)) {
    r.fail(0, "not a TIFF file (expected 'II*\\0' or 'MM\\0*' at byte 0)");
  }
  r.set_order(t.order);
  const std::uint64_t ifd = r.u32(4, "TIFF header: first IFD offset");
  if (ifd < 8) r.fail_field(4, "first IFD offset", "first IFD offset " + std::to_string(ifd) + " lies inside the TIFF header");
  const std::uint16_t n = r.u16(ifd, "IFD entry count");
  r.require(ifd + 2, std::uint64_t{12} * n, "IFD entries (entry count " + std::to_string(n) + ")");
  for (std::uint16_t i = 0; i < n; ++i) {
    const std::uint64_t e = ifd + 2 + std::uint64_t{12} * i;
    Tag tag;
    const std::uint16_t id = r.u16(e, "IFD entry tag");
    tag.type = r.u16(e + 2, "IFD entry type");
    tag.count = r.u32(e + 4, "IFD entry count");
    tag.entry_at = e;
    const std::uint64_t ts = type_size(tag.type);
    if (ts == 0) continue;  // unknown types are skipped, as TIFF 6.0 asks
    tag.bytes = ts * tag.count;  // < 2^35, no overflow
    tag.offset = tag.bytes <= 4 ? e + 8 : r.u32(e + 8, "IFD entry value offset");
    if (!t.tags.count(id)) t.tags[id] = tag;
  }
  return t;
}

/// UTF-16 (in the file's byte order) to UTF-8, up to the first NUL.
std::string utf16(std::string_view raw, ByteOrder order) {
  std::string out;
  for (std::size_t i = 0; i + 1 < raw.size(); i += 2) {
    std::uint32_t c = ByteReader::decode<std::uint16_t>(raw.data() + i, order);
    if (c == 0) break;
    if (c >= 0xD800 && c <= 0xDBFF && i + 3 < raw.size()) {
      const std::uint32_t lo = ByteReader::decode<std::uint16_t>(raw.data() + i + 2, order);
      if (lo >= 0xDC00 && lo <= 0xDFFF) {
        c = 0x10000 + ((c - 0xD800) << 10) + (lo - 0xDC00);
        i += 2;
      }
    }
    if (c >= 0xD800 && c <= 0xDFFF) c = '?';
    if (c < 0x20) c = '?';
    append_utf8(out, c);
  }
  return out;
}

std::string ascii_tag(const ByteReader& r, const Tiff& t, std::uint16_t id) {
  auto it = t.tags.find(id);
  if (it == t.tags.end() || it->second.type != 2) return {};
  if (!r.fits(it->second.offset, it->second.bytes)) return {};
  std::string s(r.view(it->second.offset, it->second.bytes, "ASCII tag"));
  const auto nul = s.find('\0');
  if (nul != std::string::npos) s.resize(nul);
  return text_to_utf8(s);
}

struct ChannelInfo {
  std::string name, unit;
  double gain = 1.0;
};

/// SI factor of a Park unit string, or 0 when unknown.
double unit_factor(std::string u) {
  if (u == "\xC2\xB5m" || u == "um") return 1e-6;
  if (u == "nm") return 1e-9;
  if (u == "mm") return 1e-3;
  if (u == "m") return 1.0;
  if (u == "nN") return 1e-9;
  if (u == "pN") return 1e-12;
  if (u == "\xC2\xB5N" || u == "uN") return 1e-6;
  if (u == "N") return 1.0;
  if (u == "usec" || u == "us" || u == "\xC2\xB5s" || u == "\xC2\xB5sec") return 1e-6;
  if (u == "msec" || u == "ms") return 1e-3;
  if (u == "sec" || u == "s") return 1.0;
  if (u == "V") return 1.0;
  if (u == "mV") return 1e-3;
  return 0.0;
}

int find_channel(const std::vector<ChannelInfo>& ch, std::initializer_list<const char*> names) {
  for (const char* n : names)
    for (std::size_t i = 0; i < ch.size(); ++i)
      if (ch[i].name == n) return static_cast<int>(i);
  return -1;
}

/// The spectroscopy header's counts and ramp settings (tag 50438).
struct SpecHeader {
  std::int32_t n_channels = 0, resolution = 0, n_points = 0, driving = 0;
  float fwd = 0, bwd = 0, fwd_speed = 0, bwd_speed = 0;
};

/// Which channel is which, with their factors to SI (0 when the unit is unknown).
struct Roles {
  int iz = -1, iforce = -1, iheight = -1, itime = -1, idefl = -1;
  double fz = 0.0, fd = 0.0, ft = 0.0, fh = 0.0;
  DeflectionUnit dunit = DeflectionUnit::volt;
};

class ParkReader {
 public:
  ParkReader(std::string_view bytes, const std::string& file)
      : bytes_(bytes), file_(file), t_(parse_tiff(bytes, file)), r_(bytes, file, kReader) {
    r_.set_order(t_.order);
  }

  std::vector<ForceCurve> read() {
    check_magic();
    const Tag& head = require_tag(kTagSpecHeader, "spectroscopy header");
    const Tag& data = require_tag(kTagSpecData, "spectroscopy data");
    read_spec_header(head);
    check_data_size(data);
    read_channels(head.offset);
    choose_roles();
    base_metadata();
    std::vector<std::string> warnings;
    if (data.bytes > need_) {
      warnings.push_back("spectroscopy data has " + std::to_string(data.bytes - need_) +
                         " bytes more than the header describes; ignored");
    }
    std::vector<ForceCurve> curves;
    std::vector<std::vector<double>> v(static_cast<std::size_t>(h_.n_channels),
                                       std::vector<double>(static_cast<std::size_t>(h_.resolution)));
    for (std::size_t p = 0; p < static_cast<std::size_t>(h_.n_points); ++p) {
      read_point(data, p, v);
      curves.push_back(curve_of_point(p, v, warnings));
    }
    return curves;
  }

 private:
  std::string_view bytes_;
  const std::string& file_;
  const Tiff t_;
  ByteReader r_;
  SpecHeader h_;
  std::uint64_t need_ = 0;
  std::vector<ChannelInfo> ch_;
  Roles ro_;
  Metadata base_;

  const ChannelInfo& channel(int i) const { return ch_[static_cast<std::size_t>(i)]; }

  const Tag& require_tag(std::uint16_t id, const char* what) const {
    auto it = t_.tags.find(id);
    if (it == t_.tags.end()) {
      FileLocation where;
      where.entry = "TIFF tag " + std::to_string(id);
      throw ParseError(file_, where,
                       std::string(kReader) + ": no TIFF tag " + std::to_string(id) + " (" + what +
                           "): not a Park spectroscopy file (a Park image has no force data)");
    }
    const Tag& tag = it->second;
    if (!r_.fits(tag.offset, tag.bytes)) {
      FileLocation where;
      where.byte_offset = tag.offset;
      where.entry = "TIFF tag " + std::to_string(id);
      throw ParseError(file_, where,
                       std::string(kReader) + ": tag " + std::to_string(id) + " (" + what + ") claims " +
                           std::to_string(tag.bytes) + " bytes at byte " + std::to_string(tag.offset) +
                           ", past the end of the file (" + std::to_string(bytes_.size()) + " bytes)");
    }
    return tag;
  }

  void check_magic() const {
    const Tag& magic = require_tag(kTagMagic, "Park magic number");
    if (magic.type != 4 || magic.count != 1 || r_.u32(magic.offset, "tag 50432") != kParkMagic) {
      r_.fail_field(magic.entry_at, "TIFF tag 50432", "tag 50432 is not Park's magic number 0x0E031301");
    }
  }

  void read_spec_header(const Tag& head) {
    const std::uint64_t H = head.offset;
    if (head.bytes < kSpecFieldsAt + 40) {
      r_.fail_field(head.offset, "TIFF tag 50438",
                    "spectroscopy header has " + std::to_string(head.bytes) + " bytes; expected at least " +
                        std::to_string(kSpecFieldsAt + 40));
    }
    h_.n_channels = r_.i32(H + 768, "spectroscopy header: channel count");
    h_.resolution = r_.i32(H + 776, "spectroscopy header: resolution");
    h_.n_points = r_.i32(H + 780, "spectroscopy header: point count");
    h_.driving = r_.i32(H + 784, "spectroscopy header: driving source index");
    h_.fwd = r_.f32(H + 788, "spectroscopy header: forward");
    h_.bwd = r_.f32(H + 792, "spectroscopy header: backward");
    h_.fwd_speed = r_.f32(H + 796, "spectroscopy header: forward speed");
    h_.bwd_speed = r_.f32(H + 800, "spectroscopy header: backward speed");
    if (h_.n_channels < 1 || h_.n_channels > static_cast<std::int32_t>(kMaxChannels)) {
      r_.fail_field(H + 768, "spectroscopy header: channel count",
                    "channel count " + std::to_string(h_.n_channels) + " (expected 1 to 8)");
    }
    if (h_.resolution < 1 || h_.n_points < 1) {
      r_.fail_field(H + 776, "spectroscopy header: resolution/points",
                    "resolution " + std::to_string(h_.resolution) + " and point count " +
                        std::to_string(h_.n_points) + " must be positive");
    }
  }

  void check_data_size(const Tag& data) {
    need_ = std::uint64_t{4} * static_cast<std::uint64_t>(h_.n_channels) *
            static_cast<std::uint64_t>(h_.resolution) * static_cast<std::uint64_t>(h_.n_points);
    if (data.bytes < need_) {
      FileLocation where;
      where.byte_offset = data.offset;
      where.entry = "TIFF tag 50439";
      throw ParseError(file_, where,
                       std::string(kReader) + ": spectroscopy data has " + std::to_string(data.bytes) +
                           " bytes; the header promises " + std::to_string(h_.n_points) + " points x " +
                           std::to_string(h_.n_channels) + " channels x " + std::to_string(h_.resolution) +
                           " float32 = " + std::to_string(need_));
    }
  }

  void read_channels(std::uint64_t H) {
    ch_.resize(static_cast<std::size_t>(h_.n_channels));
    for (std::size_t c = 0; c < ch_.size(); ++c) {
      const std::uint64_t e = H + c * kChannelEntry;
      ch_[c].name = utf16(r_.view(e, 64, "channel name"), t_.order);
      ch_[c].unit = utf16(r_.view(e + 64, 16, "channel unit"), t_.order);
      ch_[c].gain = r_.f64(e + 80, "channel gain");
      if (!is_finite_value(ch_[c].gain) || ch_[c].gain == 0.0) ch_[c].gain = 1.0;
    }
  }

  void choose_roles() {
    Roles& ro = ro_;
    ro.iz = find_channel(ch_, {"Z Scan", "Z Height", "Z"});
    if (ro.iz < 0 && h_.driving >= 0 && h_.driving < h_.n_channels) ro.iz = h_.driving;
    ro.iforce = find_channel(ch_, {"Force"});
    const int ivolt = find_channel(ch_, {"Vertical (A-B)", "A-B", "Deflection"});
    ro.iheight = find_channel(ch_, {"Z Detector"});
    ro.itime = find_channel(ch_, {"Time Stamp", "Time"});
    ro.idefl = ro.iforce >= 0 ? ro.iforce : ivolt;
    if (ro.iz < 0 || ro.idefl < 0) {
      std::string have;
      for (const auto& c : ch_) have += (have.empty() ? "" : ", ") + ("'" + c.name + "' " + c.unit);
      FileLocation where;
      where.entry = "TIFF tag 50438";
      throw ParseError(file_, where,
                       std::string(kReader) + ": expected a 'Z Scan' and a 'Force' or 'Vertical (A-B)' channel; found " + have);
    }
    ro.fz = unit_factor(channel(ro.iz).unit);
    ro.fd = unit_factor(channel(ro.idefl).unit);
    if (ro.fz == 0.0 || ro.fd == 0.0) {
      const ChannelInfo& bad = ro.fz == 0.0 ? channel(ro.iz) : channel(ro.idefl);
      FileLocation where;
      where.entry = "TIFF tag 50438";
      throw ParseError(file_, where,
                       std::string(kReader) + ": unknown unit '" + bad.unit + "' of channel '" + bad.name + "'");
    }
    ro.dunit = ro.iforce >= 0 ? DeflectionUnit::newton : DeflectionUnit::volt;
    ro.ft = ro.itime >= 0 ? unit_factor(channel(ro.itime).unit) : 0.0;
    ro.fh = ro.iheight >= 0 ? unit_factor(channel(ro.iheight).unit) : 0.0;
  }

  void base_metadata() {
    Metadata& base = base_;
    base.format = "park-tiff";
    base.source_file = file_;
    base.instrument = "Park Systems";
    base.software = ascii_tag(r_, t_, 305);
    const std::string dt = ascii_tag(r_, t_, 306);  // "2022:11:30 15:26:47"
    if (dt.size() >= 19 && dt[4] == ':' && dt[7] == ':' && dt[10] == ' ') {
      base.date = dt.substr(0, 4) + "-" + dt.substr(5, 2) + "-" + dt.substr(8, 2);
      base.time = dt.substr(11, 8);
    } else if (!dt.empty()) {
      base.date = dt;
    }
    if (is_finite_value(h_.fwd_speed) && h_.fwd_speed > 0) {
      base.velocity_m_per_s = static_cast<double>(h_.fwd_speed) * 1e-6;
      if (is_finite_value(h_.bwd_speed) && h_.bwd_speed > 0 && h_.bwd_speed != h_.fwd_speed)
        base.retract_velocity_m_per_s = static_cast<double>(h_.bwd_speed) * 1e-6;
    }
    std::string names;
    for (const auto& c : ch_) names += (names.empty() ? "" : "; ") + c.name + " [" + c.unit + "]";
    base.extra["channels"] = names;
    if (h_.driving >= 0 && h_.driving < h_.n_channels) base.extra["driving_source"] = channel(h_.driving).name;
    base.extra["spectroscopy_forward"] = std::to_string(h_.fwd);
    base.extra["spectroscopy_backward"] = std::to_string(h_.bwd);
    base.extra["resolution"] = std::to_string(h_.resolution);
    if (auto it = t_.tags.find(kTagImageHeader); it != t_.tags.end() && it->second.bytes >= 84 &&
                                                 r_.fits(it->second.offset, it->second.bytes)) {
      const std::uint64_t o = it->second.offset;
      base.extra["image_type"] = std::to_string(r_.i32(o, "image header"));
      base.extra["source_name"] = utf16(r_.view(o + 4, 64, "image header"), t_.order);
      base.extra["image_mode"] = utf16(r_.view(o + 68, 16, "image header"), t_.order);
    }
  }

  /// Point p's samples of every channel, times the channel gain.
  void read_point(const Tag& data, std::size_t p, std::vector<std::vector<double>>& v) const {
    const std::size_t nc = v.size();
    const std::size_t res = v.front().size();
    for (std::size_t c = 0; c < nc; ++c) {
      const std::uint64_t at = data.offset + 4 * (p * nc + c) * res;
      for (std::size_t i = 0; i < res; ++i) {
        const float x = ByteReader::decode<float>(bytes_.data() + at + 4 * i, t_.order);
        if (!is_finite_value(x)) {
          FileLocation where;
          where.byte_offset = at + 4 * i;
          where.entry = "TIFF tag 50439";
          throw ParseError(file_, where,
                           std::string(kReader) + ": point " + std::to_string(p) + ", channel '" + ch_[c].name +
                               "', sample " + std::to_string(i) + " is not finite");
        }
        v[c][i] = static_cast<double>(x) * ch_[c].gain;
      }
    }
  }

  /// The curve of point p: padding dropped, cut at the z turning point.
  ForceCurve curve_of_point(std::size_t p, const std::vector<std::vector<double>>& v,
                            const std::vector<std::string>& warnings) const {
    const Roles& ro = ro_;
    const std::size_t nc = v.size();
    const std::size_t res = v.front().size();
    // Drop the padding: samples equal to the previous kept one in every channel.
    std::vector<std::size_t> keep;
    keep.reserve(res);
    for (std::size_t i = 0; i < res; ++i) {
      bool same = !keep.empty();
      for (std::size_t c = 0; same && c < nc; ++c) same = v[c][i] == v[c][keep.back()];
      if (!same) keep.push_back(i);
    }
    const auto& vz = v[static_cast<std::size_t>(ro.iz)];
    std::vector<double> z(keep.size());
    for (std::size_t k = 0; k < keep.size(); ++k) z[k] = -vz[keep[k]] * ro.fz;
    const std::size_t turn = static_cast<std::size_t>(std::max_element(z.begin(), z.end()) - z.begin());
    const std::vector<double>* vh = ro.iheight >= 0 ? &v[static_cast<std::size_t>(ro.iheight)] : nullptr;
    const bool height_constant =
        vh && ro.fh != 0.0 &&
        std::all_of(keep.begin(), keep.end(), [&](std::size_t i) { return (*vh)[i] == (*vh)[keep.front()]; });
    ForceCurve c;
    c.meta = base_;
    c.warnings = warnings;
    if (height_constant) {
      c.warnings.push_back("channel 'Z Detector' is constant (" + std::to_string((*vh)[keep.front()]) + " " +
                           channel(ro.iheight).unit + "): sensor not recorded; not used");
    }
    GridPosition g;
    g.index = p;
    c.meta.grid = g;
    for (int s = 0; s < 2; ++s) {
      const std::size_t a = s == 0 ? 0 : turn + 1;
      const std::size_t b = s == 0 ? turn + 1 : keep.size();
      if (b <= a) continue;
      Segment seg;
      seg.kind = s == 0 ? SegmentKind::approach : SegmentKind::retract;
      seg.label = s == 0 ? "forward" : "backward";
      seg.deflection_unit = ro.dunit;
      for (std::size_t k = a; k < b; ++k) {
        const std::size_t i = keep[k];
        seg.z_m.push_back(z[k]);
        seg.deflection.push_back(v[static_cast<std::size_t>(ro.idefl)][i] * ro.fd);
        if (ro.itime >= 0 && ro.ft != 0.0) seg.time_s.push_back(v[static_cast<std::size_t>(ro.itime)][i] * ro.ft);
        if (vh && ro.fh != 0.0 && !height_constant) seg.height_measured_m.push_back(-(*vh)[i] * ro.fh);
      }
      c.segments.push_back(std::move(seg));
    }
    return c;
  }
};

std::vector<ForceCurve> read_park(std::string_view bytes, const std::string& file) {
  return ParkReader(bytes, file).read();
}

}  // namespace

int probe_park_tiff(const FileData& fd) {
  if (fd.is_directory) return 0;
  ByteOrder order;
  if (!tiff_magic(fd.view(), order)) return 0;
  try {
    const Tiff t = parse_tiff(fd.view(), fd.display);
    auto it = t.tags.find(kTagMagic);
    if (it == t.tags.end()) return 0;
    ByteReader r(fd.view(), fd.display, kReader);
    r.set_order(order);
    if (r.fits(it->second.offset, 4) && r.u32(it->second.offset, "magic") == kParkMagic) return 100;
    return 50;
  } catch (const ParseError&) {
    return 10;  // a broken TIFF: the opener reports what is wrong
  }
}

std::unique_ptr<CurveReader> open_park_tiff(std::shared_ptr<const FileData> fd, const ReadOptions& opts) {
  return std::make_unique<VectorReader>("park-tiff", read_park(fd->view(), fd->display), opts);
}

}  // namespace afm::io::detail
