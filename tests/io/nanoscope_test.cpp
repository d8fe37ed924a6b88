// NanoScope force reader: header oracles (PyFMReader, SOURCES.md), samples decoded by
// hand from the raw ints at the data offset, the physics of the decoded curves (flat far
// from the surface, a rise of the 1.2 V relative trigger in contact), corrupt inputs.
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

std::int32_t i32_at(const std::string& b, std::size_t off) {
  std::int32_t v;
  std::memcpy(&v, b.data() + off, 4);
  return v;
}
std::int16_t i16_at(const std::string& b, std::size_t off) {
  std::int16_t v;
  std::memcpy(&v, b.data() + off, 2);
  return v;
}

const char* kSingle = "nanoscope/20200904_Egel4-Z1.0_00025.spm";
const char* kVolume = "nanoscope/20200903_Egel2.0_00023.spm";
const char* kSapphire = "nanoscope/BrukerReader_ForceCurve_Sapphire_TAP525.001";

constexpr double kVperLSB = 0.000375;   // \@4:Z scale: V [Sens. DeflSens] (0.0003750000 V/LSB)
constexpr double kDeflSens = 27.39e-9;  // \@Sens. DeflSens: V 27.39000 (nm/V)
constexpr double kZsens = 13.203e-9;    // \@Sens. Zsens: V 13.20300 nm/V

double mean(const std::vector<double>& v, std::size_t a, std::size_t b) {
  return std::accumulate(v.begin() + static_cast<long>(a), v.begin() + static_cast<long>(b), 0.0) /
         static_cast<double>(b - a);
}
double stdev(const std::vector<double>& v, std::size_t a, std::size_t b) {
  const double m = mean(v, a, b);
  double s = 0;
  for (std::size_t i = a; i < b; ++i) s += (v[i] - m) * (v[i] - m);
  return std::sqrt(s / static_cast<double>(b - a));
}

fs::path write_tmp(const std::string& name, const std::string& bytes) {
  auto p = afm::test::temp_dir("nanoscope") / name;
  afm::test::write_file(p, bytes);
  return p;
}

/// Replaces the first occurrence of `from` (which must exist) by `to`.
std::string edit(std::string b, const std::string& from, const std::string& to) {
  const auto at = b.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) b.replace(at, from.size(), to);
  return b;
}

}  // namespace

TEST(NanoscopeReader, SingleCurveHeaderAndHandDecodedSamples) {
  const auto path = afm::test::real_file(kSingle);
  EXPECT_EQ(afm::io::detect_format(path), "nanoscope");
  auto curves = afm::io::read_all(path);
  ASSERT_EQ(curves.size(), 1u);
  const auto& c = curves[0];
  EXPECT_DOUBLE_EQ(*c.meta.spring_constant_N_per_m, 0.1332);
  EXPECT_DOUBLE_EQ(*c.meta.deflection_sensitivity_m_per_V, kDeflSens);
  EXPECT_DOUBLE_EQ(*c.meta.velocity_m_per_s, 462.282 * kZsens);  // \Forward vel. in V/s
  EXPECT_FALSE(c.meta.retract_velocity_m_per_s.has_value());
  EXPECT_DOUBLE_EQ(*c.meta.tip_radius_m, 20e-9);
  EXPECT_EQ(c.meta.date, "2020-09-04");
  EXPECT_EQ(c.meta.time, "10:05:18");
  EXPECT_EQ(c.meta.software, "NanoScope 0x0920B046");
  EXPECT_EQ(c.meta.instrument, "Bruker MultiMode 8");
  ASSERT_EQ(c.segments.size(), 2u);
  const auto& ext = c.segments[0];
  const auto& ret = c.segments[1];
  EXPECT_EQ(ext.kind, SegmentKind::approach);
  EXPECT_EQ(ret.kind, SegmentKind::retract);
  ASSERT_EQ(ext.size(), 1024u);
  ASSERT_EQ(ret.size(), 1024u);
  // Ramp 227.2211 V x 13.203 nm/V = 3000 nm; the extend runs from 0 to the turnaround.
  EXPECT_DOUBLE_EQ(ext.z_m.back(), 227.2211 * kZsens);
  EXPECT_NEAR(ext.z_m.back(), 3000e-9, 0.01e-9);
  EXPECT_DOUBLE_EQ(ext.z_m.front(), 0.0);
  EXPECT_DOUBLE_EQ(ret.z_m.front(), 227.2211 * kZsens);
  // \Bytes/pixel says 2, but 8192 bytes / 2048 samples = 4: int32 at \Data offset 80960.
  // The extend is stored in reverse time order, the retract in time order.
  const std::string b = slurp(path);
  const std::size_t off = 80960;
  const std::int32_t raw0 = i32_at(b, off), raw1023 = i32_at(b, off + 4 * 1023),
                     raw1024 = i32_at(b, off + 4 * 1024), raw2047 = i32_at(b, off + 4 * 2047);
  EXPECT_EQ(raw0, 4264);  // the turnaround, in contact
  EXPECT_DOUBLE_EQ(ext.deflection.back(), raw0 * kVperLSB);
  EXPECT_DOUBLE_EQ(ext.deflection.front(), raw1023 * kVperLSB);
  EXPECT_DOUBLE_EQ(ret.deflection.front(), raw1024 * kVperLSB);
  EXPECT_DOUBLE_EQ(ret.deflection.back(), raw2047 * kVperLSB);
  EXPECT_DOUBLE_EQ(c.force_N(0).back(), raw0 * kVperLSB * kDeflSens * 0.1332);
  EXPECT_DOUBLE_EQ(c.deflection_m(1).front(), raw1024 * kVperLSB * kDeflSens);
  // Relative trigger at 1.2 V: the contact rises about that much above the far baseline.
  const double rise = ext.deflection.back() - mean(ext.deflection, 0, 100);
  EXPECT_GT(rise, 1.0);
  EXPECT_LT(rise, 1.4);
  // Time: ramp / velocity per segment; the retract follows the extend.
  EXPECT_DOUBLE_EQ(*ext.duration_s, 227.2211 / 462.282);
  EXPECT_DOUBLE_EQ(ret.time_s.front(), 227.2211 / 462.282);
  bool warned = false;
  for (const auto& w : c.warnings) warned = warned || w.find("Bytes/pixel says 2") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(NanoscopeReader, ForceVolumeStreams256CurvesOnA16x16Grid) {
  const auto path = afm::test::real_file(kVolume);
  auto reader = afm::io::open(path);
  EXPECT_EQ(reader->format(), "nanoscope");
  EXPECT_EQ(reader->size_hint().value_or(0), 256u);
  const std::string b = slurp(path);
  std::size_t n = 0;
  while (auto c = reader->next()) {
    ASSERT_EQ(c->segments.size(), 2u);
    const auto& ext = c->segments[0];
    const auto& ret = c->segments[1];
    ASSERT_EQ(ext.size(), 1024u);
    ASSERT_EQ(ret.size(), 1024u);
    ASSERT_TRUE(c->meta.grid.has_value());
    EXPECT_EQ(*c->meta.grid->ix, n % 16);
    EXPECT_EQ(*c->meta.grid->iy, n / 16);
    EXPECT_EQ(*c->meta.grid->nx, 16u);
    EXPECT_EQ(*c->meta.grid->ny, 16u);
    EXPECT_DOUBLE_EQ(ext.z_m.back(), 151.4807 * kZsens);  // ramp 2000 nm
    EXPECT_NEAR(ext.z_m.back(), 2000e-9, 0.05e-9);
    EXPECT_DOUBLE_EQ(*c->meta.velocity_m_per_s, 308.188 * kZsens);
    // Hand decode: curve n at 80960 + 8192 n; these int32 carry 8 fractional bits.
    const std::size_t off = 80960 + 8192 * n;
    EXPECT_DOUBLE_EQ(ext.deflection.back(), i32_at(b, off) / 256.0 * kVperLSB);
    EXPECT_DOUBLE_EQ(ext.deflection.front(), i32_at(b, off + 4 * 1023) / 256.0 * kVperLSB);
    EXPECT_DOUBLE_EQ(ret.deflection.front(), i32_at(b, off + 4 * 1024) / 256.0 * kVperLSB);
    // Physics: flat far from the surface, then the 1.2 V relative trigger in contact.
    const double base = mean(ext.deflection, 0, 600);
    const double rise = ext.deflection.back() - base;
    EXPECT_GT(rise, 1.1) << n;
    EXPECT_LT(rise, 1.35) << n;
    EXPECT_LT(stdev(ext.deflection, 0, 600), 0.05 * rise) << n;
    ++n;
  }
  EXPECT_EQ(n, 256u);
}

TEST(NanoscopeReader, SapphireTwoChannelsHeightSensorAndDeflectionSpringConstant) {
  const auto path = afm::test::real_file(kSapphire);
  auto curves = afm::io::read_all(path);
  ASSERT_EQ(curves.size(), 1u);
  const auto& c = curves[0];
  // Two force image sections with k = 90 and 0.0677954: the deflection channel's wins.
  EXPECT_DOUBLE_EQ(*c.meta.spring_constant_N_per_m, 90.0);
  EXPECT_DOUBLE_EQ(*c.meta.deflection_sensitivity_m_per_V, 72.76923e-9);
  EXPECT_EQ(c.meta.extra.at("channels"), "Deflection Error; Height Sensor");
  EXPECT_EQ(c.meta.time, "15:04:58");
  ASSERT_EQ(c.segments.size(), 2u);
  ASSERT_EQ(c.segments[0].size(), 512u);
  ASSERT_EQ(c.segments[1].size(), 512u);
  // int16 (2048 B / 1024 samples). z from the Height Sensor: LSB x 0.000375 V/LSB x
  // ZsensSens 960.1708 nm/V; it grows toward the sample like our z.
  const std::string b = slurp(path);
  EXPECT_DOUBLE_EQ(c.segments[0].deflection.back(), i16_at(b, 40960) * 0.000375);
  EXPECT_DOUBLE_EQ(c.segments[1].deflection.front(), i16_at(b, 40960 + 2 * 512) * 0.000375);
  EXPECT_DOUBLE_EQ(c.segments[0].z_m.back(), i16_at(b, 43008) * 0.000375 * 960.1708e-9);
  EXPECT_DOUBLE_EQ(c.segments[0].z_m.front(), i16_at(b, 43008 + 2 * 511) * 0.000375 * 960.1708e-9);
  EXPECT_GT(c.segments[0].z_m.back() - c.segments[0].z_m.front(), 550e-9);  // ramp 600 nm
  EXPECT_EQ(c.segments[0].height_measured_m.size(), 512u);
}

TEST(NanoscopeReader, CorruptInputsGiveParseErrors) {
  const std::string single = slurp(afm::test::real_file(kSingle));
  auto check = [](const std::string& bytes, const std::string& what, const char* name) {
    const auto p = write_tmp(name, bytes);
    try {
      (void)afm::io::read_all(p);
      ADD_FAILURE() << "no error for " << name;
    } catch (const afm::ParseError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
      EXPECT_TRUE(e.where().byte_offset || e.where().line || !e.where().entry.empty()) << msg;
    }
    fs::remove_all(p.parent_path());
  };
  check(single.substr(0, 85000), "runs past the end of the file", "truncated.spm");
  check(single.substr(0, 20000), "File list end", "header.spm");
  check(edit(single, "\\Data length: 8192", "\\Data length: 8000"), "is not 2048 samples", "len.spm");
  check(edit(single, "\\Data length: 8192", "\\Data length: 0000"), "zero-length", "zero.spm");
  check(edit(single, "\\Data offset: 80960", "\\Data offset: 88960"), "runs past the end", "off.spm");
  check(edit(single, "\\Data offset: 80960", "\\Data offset: 00960"), "inside the text header", "hdr.spm");
  check(edit(single, "(0.0003750000 V/LSB) 2.500000 V", "(garbage      V/LSB) 2.500000 V"), "V/LSB",
        "scale.spm");
  check(edit(single, "\\Samps/line: 1024 1024\r\n\\Scan Line", "\\Samps/line: 99999999999 1\r\n\\Scan Line"),
        "Samps/line", "samps.spm");
}

TEST(NanoscopeReader, InspectCli) {
  const auto r = afm::test::run_afm("inspect '" + afm::test::real_file(kVolume).string() + "'");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("format: nanoscope"), std::string::npos);
  EXPECT_NE(r.out.find("curves: 256"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("spring constant 0.1332 N/m, sensitivity 27.39 nm/V"), std::string::npos) << r.out;
}
