// Park Systems TIFF reader: the real file's oracles (nanoAFMr, SOURCES.md), values
// decoded by hand from the raw float32 bytes of tag 50439, a synthetic big-endian file,
// and corrupt inputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <fstream>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "io_test_util.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using afm::test::slurp;
using afm::SegmentKind;

namespace {

const char* kPark = "park-tiff/ForceCurve_009.tiff";

template <class T>
T get(const std::string& b, std::size_t off, bool big = false) {
  char tmp[sizeof(T)];
  std::memcpy(tmp, b.data() + off, sizeof(T));
  if (big) std::reverse(tmp, tmp + sizeof(T));
  T v;
  std::memcpy(&v, tmp, sizeof(T));
  return v;
}
template <class T>
void put(std::string& b, std::size_t off, T v, bool big) {
  char tmp[sizeof(T)];
  std::memcpy(tmp, &v, sizeof(T));
  if (big) std::reverse(tmp, tmp + sizeof(T));
  std::memcpy(b.data() + off, tmp, sizeof(T));
}

/// Offset of a tag's value in a little-endian TIFF (first IFD), found independently of
/// the reader; also its IFD entry offset.
std::pair<std::size_t, std::size_t> tag_offset(const std::string& b, std::uint16_t tag) {
  const auto ifd = get<std::uint32_t>(b, 4);
  const auto n = get<std::uint16_t>(b, ifd);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t e = ifd + 2 + 12 * i;
    if (get<std::uint16_t>(b, e) == tag) return {get<std::uint32_t>(b, e + 8), e};
  }
  ADD_FAILURE() << "no tag " << tag;
  return {0, 0};
}

fs::path write_tmp(const std::string& name, const std::string& bytes) {
  auto p = afm::test::temp_dir("park") / name;
  afm::test::write_file(p, bytes);
  return p;
}

void put_utf16(std::string& b, std::size_t off, const std::string& s, bool big) {
  for (std::size_t i = 0; i < s.size(); ++i) put<std::uint16_t>(b, off + 2 * i, static_cast<unsigned char>(s[i]), big);
}

/// A minimal Park spectroscopy TIFF: 1 point, 3 channels (Force nN, Z Scan um, Time Stamp
/// usec), resolution 8 (forward in 0..3, backward in 4..7, each padded).
std::string make_park(bool big) {
  std::string head(2972, '\0');
  const char* names[3] = {"Force", "Z Scan", "Time Stamp"};
  const char* units[3] = {"nN", "um", "usec"};
  for (std::size_t c = 0; c < 3; ++c) {
    put_utf16(head, 96 * c, names[c], big);
    put_utf16(head, 96 * c + 64, units[c], big);
    put<double>(head, 96 * c + 80, 1.0, big);
  }
  put<std::int32_t>(head, 768, 3, big);
  put<std::int32_t>(head, 776, 8, big);
  put<std::int32_t>(head, 780, 1, big);
  put<std::int32_t>(head, 784, 1, big);
  put<float>(head, 796, 0.5f, big);
  put<float>(head, 800, 0.25f, big);
  const float force[8] = {0, 1, 10, 10, 9, 2, -1, -1};
  const float zscan[8] = {-1, -2, -3, -3, -3, -2, -1, -1};
  const float time[8] = {0, 10, 20, 20, 30, 40, 50, 50};
  std::string data(3 * 8 * 4, '\0');
  for (int i = 0; i < 8; ++i) {
    put<float>(data, 4 * i, force[i], big);
    put<float>(data, 32 + 4 * i, zscan[i], big);
    put<float>(data, 64 + 4 * i, time[i], big);
  }
  // Header 8 B, IFD at 8: 3 entries (50432, 50438, 50439) + next-IFD 0 = 2 + 36 + 4 = 42.
  std::string b(8 + 42, '\0');
  b[0] = b[1] = big ? 'M' : 'I';
  put<std::uint16_t>(b, 2, 42, big);
  put<std::uint32_t>(b, 4, 8, big);
  put<std::uint16_t>(b, 8, 3, big);
  const std::uint32_t head_at = static_cast<std::uint32_t>(b.size());
  const std::uint32_t data_at = head_at + static_cast<std::uint32_t>(head.size());
  auto entry = [&](int i, std::uint16_t tag, std::uint16_t type, std::uint32_t count, std::uint32_t value) {
    const std::size_t e = 10 + 12 * static_cast<std::size_t>(i);
    put<std::uint16_t>(b, e, tag, big);
    put<std::uint16_t>(b, e + 2, type, big);
    put<std::uint32_t>(b, e + 4, count, big);
    put<std::uint32_t>(b, e + 8, value, big);
  };
  entry(0, 50432, 4, 1, 0x0E031301);
  entry(1, 50438, 7, static_cast<std::uint32_t>(head.size()), head_at);
  entry(2, 50439, 1, static_cast<std::uint32_t>(data.size()), data_at);
  return b + head + data;
}

}  // namespace

TEST(ParkTiffReader, SevenCurvesChannelsAndHandDecodedValues) {
  const auto path = afm::test::real_file(kPark);
  EXPECT_EQ(afm::io::detect_format(path), "park-tiff");
  const auto curves = afm::io::read_all(path);
  ASSERT_EQ(curves.size(), 7u);
  const auto& c = curves[0];
  EXPECT_EQ(c.meta.extra.at("channels"),
            "Vertical (A-B) [V]; Force [nN]; Z Scan [um]; Z Detector [um]; Time Stamp [usec]");
  EXPECT_EQ(c.meta.extra.at("resolution"), "1024");
  EXPECT_EQ(c.meta.extra.at("driving_source"), "Z Scan");
  EXPECT_EQ(c.meta.extra.at("source_name"), "Topography");
  EXPECT_EQ(c.meta.date, "2022-11-30");
  EXPECT_EQ(c.meta.time, "15:26:47");
  EXPECT_DOUBLE_EQ(*c.meta.velocity_m_per_s, static_cast<double>(0.02f) * 1e-6);

  // Tag 50439: 7 points x 5 channels x 1024 float32, per point then per channel.
  const std::string b = slurp(path);
  const auto [data, entry] = tag_offset(b, 50439);
  EXPECT_EQ(get<std::uint32_t>(b, entry + 4), 7u * 5u * 1024u * 4u);
  auto raw = [&](std::size_t point, std::size_t channel, std::size_t i) {
    return static_cast<double>(get<float>(b, data + 4 * ((point * 5 + channel) * 1024 + i)));
  };
  for (std::size_t p = 0; p < 7; ++p) {
    const auto& cp = curves[p];
    ASSERT_EQ(cp.segments.size(), 2u);
    const auto& a = cp.segments[0];
    const auto& r = cp.segments[1];
    EXPECT_EQ(a.kind, SegmentKind::approach);
    EXPECT_EQ(r.kind, SegmentKind::retract);
    EXPECT_EQ(a.deflection_unit, afm::DeflectionUnit::newton);
    // First samples: Force (nN), Z Scan (um, z = -Z Scan), Time Stamp (us).
    EXPECT_DOUBLE_EQ(a.deflection[0], raw(p, 1, 0) * 1e-9);
    EXPECT_DOUBLE_EQ(a.z_m[0], -raw(p, 2, 0) * 1e-6);
    EXPECT_DOUBLE_EQ(a.time_s[0], raw(p, 4, 0) * 1e-6);
    // The backward ramp starts at sample 512 (resolution / 2).
    EXPECT_DOUBLE_EQ(r.deflection[0], raw(p, 1, 512) * 1e-9);
    EXPECT_DOUBLE_EQ(r.time_s[0], raw(p, 4, 512) * 1e-6);
    // z turning point: the approach ends at the maximum z, the retract moves away.
    EXPECT_DOUBLE_EQ(a.z_m.back(), *std::max_element(a.z_m.begin(), a.z_m.end()));
    EXPECT_LT(r.z_m.back(), r.z_m.front());
    EXPECT_GT(a.deflection.back(), 1.3e-6);  // ~1.5 uN peak force in contact
    EXPECT_EQ(a.size() + r.size(), p == 2 ? 86u : p == 3 ? 92u : (p == 4 || p == 5) ? 90u : 94u);
  }
  EXPECT_DOUBLE_EQ(raw(0, 4, 0), 120.0);  // the first time stamp, 120 us
  EXPECT_EQ(curves[0].segments[0].size(), 47u);
  EXPECT_EQ(curves[0].segments[1].size(), 47u);
  // Force needs no spring constant (stored in newtons); deflection does.
  EXPECT_DOUBLE_EQ(c.force_N(0)[0], raw(0, 1, 0) * 1e-9);
  EXPECT_THROW((void)c.deflection_m(0), afm::MissingMetadata);
}

TEST(ParkTiffReader, SyntheticLittleAndBigEndian) {
  for (bool big : {false, true}) {
    const auto p = write_tmp(big ? "be.tiff" : "le.tiff", make_park(big));
    const auto curves = afm::io::read_all(p);
    ASSERT_EQ(curves.size(), 1u);
    const auto& c = curves[0];
    ASSERT_EQ(c.segments.size(), 2u);
    // Padding (3 = 2, 7 = 6) dropped; turning point at z = 3 um.
    EXPECT_EQ(c.segments[0].z_m, (std::vector<double>{1.0 * 1e-6, 2.0 * 1e-6, 3.0 * 1e-6}));
    EXPECT_EQ(c.segments[1].z_m, (std::vector<double>{3.0 * 1e-6, 2.0 * 1e-6, 1.0 * 1e-6}));
    EXPECT_EQ(c.segments[0].deflection, (std::vector<double>{0.0 * 1e-9, 1.0 * 1e-9, 10.0 * 1e-9}));
    EXPECT_EQ(c.segments[1].deflection, (std::vector<double>{9.0 * 1e-9, 2.0 * 1e-9, -1.0 * 1e-9}));
    EXPECT_DOUBLE_EQ(c.segments[1].time_s[0], 30.0 * 1e-6);
    EXPECT_DOUBLE_EQ(*c.meta.velocity_m_per_s, 0.5e-6);
    EXPECT_DOUBLE_EQ(*c.meta.retract_velocity_m_per_s, 0.25e-6);
    fs::remove_all(p.parent_path());
  }
}

TEST(ParkTiffReader, CorruptInputsGiveParseErrors) {
  const std::string real = slurp(afm::test::real_file(kPark));
  auto check = [](const std::string& bytes, const std::string& what, const char* name) {
    const auto p = write_tmp(name, bytes);
    try {
      (void)afm::io::read_all(p, {});
      ADD_FAILURE() << "no error for " << name;
    } catch (const afm::ParseError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
      EXPECT_TRUE(e.where().byte_offset || !e.where().entry.empty()) << msg;
    }
    fs::remove_all(p.parent_path());
  };
  check(real.substr(0, 300000), "past the end of the file", "truncated.tiff");
  check(real.substr(0, 100), "IFD entries", "short.tiff");
  const std::string synth = make_park(false);
  {  // lying channel count
    std::string b = synth;
    put<std::int32_t>(b, 50 + 768, 9, false);
    check(b, "channel count 9", "channels.tiff");
  }
  {  // resolution larger than the data
    std::string b = synth;
    put<std::int32_t>(b, 50 + 776, 1 << 20, false);
    check(b, "the header promises", "resolution.tiff");
  }
  {  // zero-length data
    std::string b = synth;
    put<std::uint32_t>(b, 10 + 24 + 4, 0, false);
    check(b, "spectroscopy data has 0 bytes", "empty.tiff");
  }
  {  // no spectroscopy header tag
    std::string b = synth;
    put<std::uint16_t>(b, 10 + 12, 50437, false);
    check(b, "no TIFF tag 50438", "notag.tiff");
  }
  {  // IFD offset past the end
    std::string b = synth;
    put<std::uint32_t>(b, 4, 0x7FFFFFF0u, false);
    check(b, "IFD entry count", "ifd.tiff");
  }
}

TEST(ParkTiffReader, InspectCli) {
  const auto r = afm::test::run_afm("inspect '" + afm::test::real_file(kPark).string() + "'");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("format: park-tiff"), std::string::npos);
  EXPECT_NE(r.out.find("curves: 7"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("47 points"), std::string::npos) << r.out;
}
