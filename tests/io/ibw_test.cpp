// Asylum IBW reader: the real files' oracles (SOURCES.md), hand-decoded samples, the
// per-point force-map export, synthetic waves (other numeric types, big-endian) and
// corrupt inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <numeric>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "io_test_util.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using afm::test::slurp;
using afm::SegmentKind;

namespace {

float f32_at(const std::string& b, std::size_t off) {
  float f;
  std::memcpy(&f, b.data() + off, 4);
  return f;
}

const fs::path kU3 = "ibw/fmt-igor-fd_U3_3_p10004.ibw";
const fs::path kSiN = "ibw/fmt-igor-fd_SiN_FD_plot.ibw";
const fs::path kArdf = "ibw/IgorIBWReader_ForceCurve.ibw";
const fs::path kMap = "ibw-forcemap-export";

afm::ForceCurve only(const fs::path& p) {
  auto v = afm::io::read_all(p);
  EXPECT_EQ(v.size(), 1u);
  return v.at(0);
}

double slope(const std::vector<double>& t, const std::vector<double>& z, std::size_t a, std::size_t b) {
  double mt = 0, mz = 0;
  for (std::size_t i = a; i < b; ++i) mt += t[i], mz += z[i];
  mt /= static_cast<double>(b - a);
  mz /= static_cast<double>(b - a);
  double num = 0, den = 0;
  for (std::size_t i = a; i < b; ++i) num += (t[i] - mt) * (z[i] - mz), den += (t[i] - mt) * (t[i] - mt);
  return num / den;
}

// A synthetic IBW v5 wave (column-major values), checksum set.
struct Synth {
  bool big = false;
  int type = 2;
  std::uint32_t rows = 0, cols = 0;
  std::vector<double> values;
  std::vector<std::string> labels;  // column labels (dimension 1)
  std::string note;
  std::string units = "m";
};

template <class T>
void put(std::string& b, std::size_t off, T v, bool big) {
  char tmp[sizeof(T)];
  std::memcpy(tmp, &v, sizeof(T));
  if (big) std::reverse(tmp, tmp + sizeof(T));
  std::memcpy(b.data() + off, tmp, sizeof(T));
}

void fix_checksum(std::string& b, bool big) {
  put<std::int16_t>(b, 2, 0, big);
  std::uint16_t sum = 0;
  for (std::size_t i = 0; i < 384; i += 2) {
    unsigned char x = static_cast<unsigned char>(b[i]), y = static_cast<unsigned char>(b[i + 1]);
    sum = static_cast<std::uint16_t>(sum + (big ? (x << 8 | y) : (y << 8 | x)));
  }
  put<std::uint16_t>(b, 2, static_cast<std::uint16_t>(-sum), big);
}

std::string make_ibw(const Synth& s) {
  std::size_t es = s.type == 4 ? 8 : s.type == 0x10 ? 2 : s.type == 0x20 ? 4 : 4;
  const std::size_t n = s.values.size();
  std::string data(n * es, '\0');
  for (std::size_t i = 0; i < n; ++i) {
    if (s.type == 2) put<float>(data, i * es, static_cast<float>(s.values[i]), s.big);
    if (s.type == 4) put<double>(data, i * es, s.values[i], s.big);
    if (s.type == 0x10) put<std::int16_t>(data, i * es, static_cast<std::int16_t>(s.values[i]), s.big);
    if (s.type == 0x20) put<std::int32_t>(data, i * es, static_cast<std::int32_t>(s.values[i]), s.big);
  }
  std::string labels;
  if (!s.labels.empty()) {
    labels.assign(32 * (s.labels.size() + 1), '\0');
    for (std::size_t i = 0; i < s.labels.size(); ++i) std::memcpy(labels.data() + 32 * (i + 1), s.labels[i].data(), s.labels[i].size());
  }
  std::string b(384, '\0');
  put<std::int16_t>(b, 0, 5, s.big);
  put<std::int32_t>(b, 4, static_cast<std::int32_t>(320 + data.size()), s.big);
  put<std::int32_t>(b, 12, static_cast<std::int32_t>(s.note.size()), s.big);
  put<std::int32_t>(b, 36 + 4, static_cast<std::int32_t>(labels.size()), s.big);
  put<std::int32_t>(b, 64 + 12, static_cast<std::int32_t>(n), s.big);
  put<std::int16_t>(b, 64 + 16, static_cast<std::int16_t>(s.type), s.big);
  std::memcpy(b.data() + 64 + 28, "synth", 5);
  put<std::int32_t>(b, 64 + 68, static_cast<std::int32_t>(s.rows), s.big);
  put<std::int32_t>(b, 64 + 72, static_cast<std::int32_t>(s.cols), s.big);
  put<double>(b, 64 + 84, 0.001, s.big);
  std::memcpy(b.data() + 64 + 148, s.units.data(), std::min<std::size_t>(4, s.units.size()));
  std::memcpy(b.data() + 64 + 152, "s", 1);
  fix_checksum(b, s.big);
  return b + data + s.note + labels;
}

Synth basic_synth() {
  Synth s;
  s.rows = 6;
  s.cols = 3;
  // Raw, Defl, ZSnsr: z up 0..3 then down; deflection rises in contact.
  s.values = {0, 1, 2, 3, 2, 1, /*Defl*/ 0, 0, 5, 9, 4, -2, /*ZSnsr*/ 10, 11, 12, 13, 12, 11};
  s.labels = {"Raw", "Defl", "ZSnsr"};
  s.note = "SpringConstant: 0.5\rInvOLS: 5e-08\rIndexes: 0,3,5,\rDirection: Nan,1,-1,\rTime:12:00:01 AM\r";
  return s;
}

fs::path write_tmp(const std::string& name, const std::string& bytes) {
  auto dir = afm::test::temp_dir("ibw");
  auto p = dir / name;
  afm::test::write_file(p, bytes);
  return p;
}

/// The ParseError thrown by reading `p` as IBW; fails the test when none is thrown.
afm::ParseError parse_error(const fs::path& p) {
  try {
    afm::io::ReadOptions ro;
    ro.format = "ibw";  // corrupt headers defeat detection; the reader must still explain
    (void)afm::io::read_all(p, ro);
  } catch (const afm::ParseError& e) {
    return e;
  }
  ADD_FAILURE() << "no ParseError for " << p;
  return afm::ParseError("", {}, "");
}

}  // namespace

TEST(IbwReader, U3OraclesFromAfmformats) {
  const auto path = afm::test::real_file(kU3.string());
  EXPECT_EQ(afm::io::detect_format(path), "ibw");
  const auto c = only(path);
  EXPECT_DOUBLE_EQ(*c.meta.spring_constant_N_per_m, 0.31451);
  EXPECT_DOUBLE_EQ(*c.meta.deflection_sensitivity_m_per_V, 2.0364e-07);
  EXPECT_EQ(c.total_points(), 10097u);
  EXPECT_EQ(c.meta.time, "18:18:49");  // "6:18:49 PM" in the note
  EXPECT_EQ(c.meta.date, "2018-05-01");
  ASSERT_EQ(c.segments.size(), 2u);  // Indexes 0,5057,10096; Direction NaN,1,-1,
  EXPECT_EQ(c.segments[0].kind, SegmentKind::approach);
  EXPECT_EQ(c.segments[1].kind, SegmentKind::retract);
  EXPECT_EQ(c.segments[0].size(), 5057u);
  EXPECT_EQ(c.segments[1].size(), 5040u);
  double fmax = -1e9, hmax = -1e9;
  for (std::size_t s = 0; s < 2; ++s) {
    for (double f : c.force_N(s)) fmax = std::max(fmax, f);
    for (double h : c.segments[s].height_measured_m) hmax = std::max(hmax, h);
  }
  EXPECT_NEAR(fmax, 1.778407e-07, 1e-7 * 1.778407e-07);
  // afmformats' "height (measured)" is -ZSnsr (height falls toward the sample); ours grows
  // toward the sample, so its minimum -1.0322237e-06 m is our maximum.
  EXPECT_NEAR(hmax, 1.0322237e-06, 1e-7 * 1.0322237e-06);
  EXPECT_DOUBLE_EQ(*c.meta.velocity_m_per_s, 1.9841e-06);
  // Time from sfA = 0.0005 s: segment 1 starts at point 5057.
  EXPECT_NEAR(c.segments[1].time_s.front(), 5057 * 0.0005, 1e-12);

  // Hand decode: column-major float32 after the 384-byte headers (Raw, Defl, ZSnsr).
  const std::string b = slurp(path);
  const std::size_t n = 10097;
  EXPECT_EQ(c.segments[0].deflection[0], static_cast<double>(f32_at(b, 384 + 4 * (n + 0))));
  EXPECT_EQ(c.segments[0].z_m[0], static_cast<double>(f32_at(b, 384 + 4 * (2 * n + 0))));
  EXPECT_EQ(c.segments[1].deflection.back(), static_cast<double>(f32_at(b, 384 + 4 * (2 * n - 1))));
  EXPECT_EQ(c.segments[1].z_m[0], static_cast<double>(f32_at(b, 384 + 4 * (2 * n + 5057))));
  // Sign: ZSnsr grows over the approach (toward the sample), as our z does.
  EXPECT_GT(c.segments[0].z_m.back(), c.segments[0].z_m.front() + 5e-6);
}

TEST(IbwReader, SiNTimeCalibrationAndVelocity) {
  const auto c = only(afm::test::real_file(kSiN.string()));
  EXPECT_EQ(c.meta.time, "10:47:31");
  EXPECT_DOUBLE_EQ(*c.meta.spring_constant_N_per_m, 1.1841);
  EXPECT_DOUBLE_EQ(*c.meta.deflection_sensitivity_m_per_V, 4.499e-08);
  ASSERT_EQ(c.segments.size(), 2u);
  EXPECT_EQ(c.segments[0].size(), 1008u);
  EXPECT_EQ(c.segments[1].size(), 1008u);
  // The note lists ApproachVelocity 1.1981e-07 and RetractVelocity 5e-07, but with
  // VelocitySynch 1 the ramp ran at Velocity = 3.9683e-07 both ways: the ZSnsr slopes
  // over the middle half of each segment say so.
  EXPECT_EQ(c.meta.extra.at("ApproachVelocity"), "1.1981e-07");
  EXPECT_EQ(c.meta.extra.at("RetractVelocity"), "5e-07");
  EXPECT_DOUBLE_EQ(*c.meta.velocity_m_per_s, 3.9683e-07);
  EXPECT_FALSE(c.meta.retract_velocity_m_per_s.has_value());
  const auto& a = c.segments[0];
  const auto& r = c.segments[1];
  const double va = slope(a.time_s, a.z_m, 252, 756);
  const double vr = -slope(r.time_s, r.z_m, 252, 756);
  EXPECT_NEAR(va, 3.9683e-07, 0.1 * 3.9683e-07);
  EXPECT_NEAR(vr, 3.9683e-07, 0.1 * 3.9683e-07);
  EXPECT_GT(std::abs(va - 1.1981e-07), 2 * 1.1981e-07);
  EXPECT_GT(std::abs(vr - 5e-07), 0.2 * 5e-07);
}

TEST(IbwReader, ArdfCurveThreeSegmentsAndGrid) {
  const auto c = only(afm::test::real_file(kArdf.string()));
  EXPECT_EQ(c.total_points(), 1261u);
  ASSERT_EQ(c.segments.size(), 3u);  // Indexes '0,224,1232,1260,', Direction 'Nan,1,-1,0,'
  EXPECT_EQ(c.segments[0].size(), 224u);
  EXPECT_EQ(c.segments[1].size(), 1008u);
  EXPECT_EQ(c.segments[2].size(), 29u);
  EXPECT_EQ(c.segments[0].kind, SegmentKind::approach);
  EXPECT_EQ(c.segments[1].kind, SegmentKind::retract);
  EXPECT_EQ(c.segments[2].kind, SegmentKind::dwell);
  EXPECT_DOUBLE_EQ(*c.meta.spring_constant_N_per_m, 0.018189);
  EXPECT_DOUBLE_EQ(*c.meta.deflection_sensitivity_m_per_V, 1e-07);
  EXPECT_EQ(c.meta.extra.at("NumOfSegments"), "3");
  EXPECT_EQ(c.meta.extra.at("wave_name"), "Line0010Point0025");
  ASSERT_TRUE(c.meta.grid.has_value());
  EXPECT_EQ(*c.meta.grid->ix, 25u);
  EXPECT_EQ(*c.meta.grid->iy, 10u);
  EXPECT_EQ(*c.meta.grid->nx, 32u);
  // XLVDT appears twice: the map's header (-2.283e-06) and the point's own block after
  // Indexes (3.1665e-06); the later value is this point's.
  EXPECT_DOUBLE_EQ(*c.meta.grid->x_m, 3.1665e-06);
}

TEST(IbwReader, ForceMapExportReadAsOneMap) {
  const auto dir = afm::test::real_file(kMap.string());
  EXPECT_EQ(afm::io::detect_format(dir), "ibw");
  auto reader = afm::io::open(dir);
  EXPECT_EQ(reader->size_hint().value_or(0), 20u);
  std::vector<afm::ForceCurve> curves;
  while (auto c = reader->next()) curves.push_back(std::move(*c));
  ASSERT_EQ(curves.size(), 20u);
  for (std::size_t i = 0; i < curves.size(); ++i) {
    const auto& c = curves[i];
    EXPECT_DOUBLE_EQ(*c.meta.spring_constant_N_per_m, 15.904);  // only in the image's note
    EXPECT_DOUBLE_EQ(*c.meta.deflection_sensitivity_m_per_V, 2.8222e-08);
    ASSERT_TRUE(c.meta.grid.has_value());
    EXPECT_EQ(*c.meta.grid->ix, i);
    EXPECT_EQ(*c.meta.grid->iy, 0u);
    EXPECT_EQ(*c.meta.grid->nx, 20u);
    EXPECT_EQ(*c.meta.grid->ny, 20u);
    // Point lengths differ (2106 .. 2113): each equals its Defl file's npnts.
    const auto defl_file = dir / "fdc_data_2" / "Line0000" /
                           ("Line0000Point" + std::string(i < 10 ? "000" : "00") + std::to_string(i) + "Defl.ibw");
    std::int32_t npnts = 0;
    const std::string hdr = slurp(defl_file);
    std::memcpy(&npnts, hdr.data() + 64 + 12, 4);
    EXPECT_EQ(c.total_points(), static_cast<std::size_t>(npnts)) << i;
    EXPECT_EQ(c.meta.date, "2019-06-17");
  }
  // Point 0: Indexes 0,995,2003,2107 -> 995 + 1008 + 105; no Direction, so kinds from z.
  const auto& c0 = curves[0];
  EXPECT_EQ(c0.total_points(), 2108u);
  ASSERT_EQ(c0.segments.size(), 3u);
  EXPECT_EQ(c0.segments[0].size(), 995u);
  EXPECT_EQ(c0.segments[1].size(), 1008u);
  EXPECT_EQ(c0.segments[2].size(), 105u);
  EXPECT_EQ(c0.segments[0].kind, SegmentKind::approach);
  EXPECT_EQ(c0.segments[1].kind, SegmentKind::retract);
  EXPECT_EQ(c0.segments[2].kind, SegmentKind::dwell);
  EXPECT_DOUBLE_EQ(*c0.meta.grid->x_m, -1.57738873114458e-05);
  // Hand decode of the 1-D point files.
  const auto pdir = dir / "fdc_data_2" / "Line0000";
  const std::string defl = slurp(pdir / "Line0000Point0000Defl.ibw");
  const std::string z = slurp(pdir / "Line0000Point0000ZSnsr.ibw");
  EXPECT_EQ(c0.segments[0].deflection[0], static_cast<double>(f32_at(defl, 384)));
  EXPECT_EQ(c0.segments[1].deflection[0], static_cast<double>(f32_at(defl, 384 + 4 * 995)));
  EXPECT_EQ(c0.segments[2].z_m.back(), static_cast<double>(f32_at(z, 384 + 4 * 2107)));
  EXPECT_NEAR(c0.segments[1].time_s[0], 995 * 0.0005, 1e-12);
  // Any file of the export opens the same map.
  for (const auto& p : {dir / "fdc_image_2.ibw", pdir / "Line0000Point0007ZSnsr.ibw", dir / "fdc_data_2"}) {
    auto v = afm::io::read_all(p);
    ASSERT_EQ(v.size(), 20u) << p;
    EXPECT_EQ(v[7].segments[0].deflection, curves[7].segments[0].deflection) << p;
  }
}

TEST(IbwReader, SyntheticWavesOtherTypesAndBigEndian) {
  for (bool big : {false, true}) {
    for (int type : {2, 4, 0x10, 0x20}) {
      Synth s = basic_synth();
      s.big = big;
      s.type = type;
      const auto p = write_tmp("w.ibw", make_ibw(s));
      const auto c = only(p);
      ASSERT_EQ(c.segments.size(), 2u) << big << " " << type;
      EXPECT_EQ(c.segments[0].size(), 3u);  // [0,3)
      EXPECT_EQ(c.segments[1].size(), 3u);  // [3,6)
      EXPECT_EQ(c.segments[0].deflection, (std::vector<double>{0, 0, 5}));
      EXPECT_EQ(c.segments[1].z_m, (std::vector<double>{13, 12, 11}));
      EXPECT_DOUBLE_EQ(c.segments[1].time_s[0], 0.003);
      EXPECT_DOUBLE_EQ(c.force_N(0)[2], 5 * 0.5);
      EXPECT_EQ(c.meta.time, "00:00:01");  // 12 AM
      fs::remove_all(p.parent_path());
    }
  }
  // Volts: data units "V" store the deflection in volts, converted by InvOLS.
  Synth s = basic_synth();
  s.units = "V";
  const auto p = write_tmp("v.ibw", make_ibw(s));
  const auto c = only(p);
  EXPECT_EQ(c.segments[0].deflection_unit, afm::DeflectionUnit::volt);
  EXPECT_DOUBLE_EQ(c.deflection_m(0)[2], 5 * 5e-08);
  fs::remove_all(p.parent_path());
}

TEST(IbwReader, CorruptInputsGiveParseErrorsNamingFileAndField) {
  const std::string u3 = slurp(afm::test::real_file(kU3.string()));
  auto check = [](const std::string& bytes, const std::string& what, const char* name) {
    const auto p = write_tmp(name, bytes);
    const auto e = parse_error(p);
    const std::string msg = e.what();
    EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
    EXPECT_TRUE(e.where().byte_offset.has_value() || !e.where().entry.empty()) << msg;
    fs::remove_all(p.parent_path());
  };
  check(u3.substr(0, 10000), "truncated", "truncated.ibw");
  check(u3.substr(0, 200), "at least 384", "short.ibw");
  {  // lying note size (header checksum fixed so the lie gets through)
    std::string b = u3;
    put<std::int32_t>(b, 12, 900000, false);
    fix_checksum(b, false);
    check(b, "noteSize", "note.ibw");
  }
  {  // wfmSize smaller than the data
    std::string b = u3;
    put<std::int32_t>(b, 4, 1000, false);
    fix_checksum(b, false);
    check(b, "wfmSize", "wfm.ibw");
  }
  {  // npnts disagrees with the dimensions
    std::string b = u3;
    put<std::int32_t>(b, 64 + 12, 30000, false);
    fix_checksum(b, false);
    check(b, "npnts", "npnts.ibw");
  }
  {  // corrupt header byte
    std::string b = u3;
    b[64 + 70] ^= 0x11;
    check(b, "checksum", "checksum.ibw");
  }
  {  // old version
    std::string b = u3;
    put<std::int16_t>(b, 0, 2, false);
    check(b, "version 2 is not supported", "v2.ibw");
  }
  {  // zero-length data
    Synth s = basic_synth();
    s.rows = 0;
    s.cols = 0;
    s.values.clear();
    check(make_ibw(s), "no data points", "empty.ibw");
  }
  {  // a NaN sample
    Synth s = basic_synth();
    s.values[7] = std::nan("");
    check(make_ibw(s), "not finite", "nan.ibw");
  }
  {  // Indexes past the end
    Synth s = basic_synth();
    s.note = "Indexes: 0,3,9,\r";
    check(make_ibw(s), "Indexes", "idx.ibw");
  }
  {  // a lone 1-D wave is not a force curve
    Synth s = basic_synth();
    s.cols = 0;
    s.values.resize(6);
    s.labels = {"Defl"};
    check(make_ibw(s), "1-D", "oned.ibw");
  }
}

TEST(IbwReader, InspectCli) {
  const auto r = afm::test::run_afm("inspect '" + afm::test::real_file(kU3.string()).string() + "'");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("format: ibw"), std::string::npos);
  EXPECT_NE(r.out.find("spring constant 0.31451 N/m, sensitivity 203.64 nm/V"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("5057 points"), std::string::npos);
  const auto m = afm::test::run_afm("inspect '" + afm::test::real_file(kMap.string()).string() + "'");
  EXPECT_EQ(m.exit_code, 0) << m.err;
  EXPECT_NE(m.out.find("curves: 20"), std::string::npos) << m.out;
  EXPECT_NE(m.out.find("spring constant 15.904 N/m, sensitivity 28.222 nm/V"), std::string::npos) << m.out;
}
