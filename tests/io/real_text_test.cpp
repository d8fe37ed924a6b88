// The text-export readers on real instrument files (../shared/data/real, SOURCES.md).
// Oracles: SOURCES.md values, and values read off the files' own rows (quoted in comments).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "afm/io.hpp"
#include "test_support.hpp"

using afm::SegmentKind;
using afm::test::real_file;

namespace {
afm::ForceCurve read_one(const std::string& rel, const std::string& format = {}) {
  afm::io::ReadOptions ro;
  ro.format = format;
  auto curves = afm::io::read_all(real_file(rel), ro);
  EXPECT_EQ(curves.size(), 1u);
  return curves.empty() ? afm::ForceCurve{} : curves.front();
}
double rel_diff(double a, double b) { return std::abs(a - b) / std::max(std::abs(a), std::abs(b)); }
}  // namespace

TEST(JpkTextReal, AfmToolkitExport2h) {
  EXPECT_EQ(afm::io::detect_format(real_file("jpk-txt/force-save-JPK-2h.txt.gz")), "jpk-text");
  const auto c = read_one("jpk-txt/force-save-JPK-2h.txt.gz");
  ASSERT_EQ(c.segments.size(), 2u);
  // SOURCES.md says 615 + 614; the file holds 614 + 614 rows (1228 11-cell rows, and the
  // header's force-settings.extend-k-length and retract-k-length are both 614).
  EXPECT_EQ(c.segments[0].size(), 614u);
  EXPECT_EQ(c.segments[1].size(), 614u);
  EXPECT_EQ(c.segments[0].kind, SegmentKind::approach);
  EXPECT_EQ(c.segments[0].label, "extend");
  EXPECT_EQ(c.segments[1].kind, SegmentKind::retract);
  EXPECT_DOUBLE_EQ(*c.meta.spring_constant_N_per_m, 0.16003071228781848);
  EXPECT_DOUBLE_EQ(*c.meta.deflection_sensitivity_m_per_V, 4.3512632404291356e-8);
  EXPECT_EQ(c.meta.instrument, "A0076");
  EXPECT_EQ(c.meta.software, "JPK SPM 4.2.53");
  EXPECT_EQ(c.meta.date, "2013-08-21");
  EXPECT_EQ(c.meta.time, "14:19:09");
  // Speed: relative-z-start 1.2E-7 m over extend-scan-time 0.2998046875 s.
  EXPECT_DOUBLE_EQ(*c.meta.velocity_m_per_s, 1.2e-7 / 0.2998046875);
  EXPECT_DOUBLE_EQ(*c.segments[0].duration_s, 0.2998046875);
  // First extend row: 6.4778797E-6 -1.7059095E-8 6.4780556E-6 7.677612E-6 4.3238835
  // 4.994475 5.011988 0.0 -0.08365505 2.4414062E-4 2.4414062E-4
  const auto& e = c.segments[0];
  EXPECT_EQ(e.deflection_unit, afm::DeflectionUnit::newton);
  EXPECT_DOUBLE_EQ(e.deflection[0], -1.7059095e-8);
  EXPECT_DOUBLE_EQ(c.force_N(0)[0], -1.7059095e-8);
  EXPECT_DOUBLE_EQ(e.z_m[0], -7.677612e-6);                // z = -height
  EXPECT_DOUBLE_EQ(e.height_measured_m[0], -6.4780556e-6);  // -strainGaugeHeight
  EXPECT_DOUBLE_EQ(e.lateral[0], -0.08365505);             // hDeflection, V
  EXPECT_EQ(e.lateral_unit, "V");
  EXPECT_DOUBLE_EQ(e.time_s[0], 2.4414062e-4);
  // The approach moves toward the sample: z grows (height 7.677612E-6 -> 7.557678E-6).
  EXPECT_DOUBLE_EQ(e.z_m.back(), -7.557678e-6);
  EXPECT_GT(e.z_m.back(), e.z_m.front());
  // Deflection in contact is repulsive, so positive relative to the free baseline.
  EXPECT_GT(e.deflection.back(), e.deflection.front());
  // First retract row: ... -1.5493653E-8 ... 7.557907E-6 ... 0.30004883 2.4414062E-4:
  // seriesTime (time since the start) is the time channel.
  const auto& r = c.segments[1];
  EXPECT_DOUBLE_EQ(r.deflection[0], -1.5493653e-8);
  EXPECT_DOUBLE_EQ(r.z_m[0], -7.557907e-6);
  EXPECT_DOUBLE_EQ(r.time_s[0], 0.30004883);
  EXPECT_LT(r.z_m.back(), r.z_m.front());
  EXPECT_TRUE(c.warnings.empty()) << c.warnings.front();
}

TEST(JpkTextReal, BrainCreepComplianceExport) {
  const auto c = read_one("jpk-txt/force-save-2021.06.30-12.04.16.071.txt");
  ASSERT_EQ(c.segments.size(), 3u);
  const SegmentKind kinds[] = {SegmentKind::approach, SegmentKind::dwell, SegmentKind::retract};
  const char* labels[] = {"extend", "pause", "retract"};
  // SOURCES.md oracles: vDeflection[0] per segment.
  const double f0[] = {1.12304654e-08, 2.1118243e-08, 2.1077833e-08};
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& s = c.segments[i];
    EXPECT_EQ(s.size(), 3000u) << i;
    EXPECT_EQ(s.kind, kinds[i]);
    EXPECT_EQ(s.label, labels[i]);
    EXPECT_DOUBLE_EQ(c.force_N(i)[0], f0[i]) << i;
    EXPECT_DOUBLE_EQ(*s.duration_s, 3.0);  // extend/retract-scan-time, extended-pause-time
  }
  EXPECT_DOUBLE_EQ(*c.meta.spring_constant_N_per_m, 0.061000000000000006);
  EXPECT_DOUBLE_EQ(*c.meta.deflection_sensitivity_m_per_V, 6.086e-8);
  EXPECT_DOUBLE_EQ(*c.meta.velocity_m_per_s, 2.9999999999999997e-5 / 3.0);
  EXPECT_EQ(c.meta.instrument, "JPK01466-CellHesion-200");
  EXPECT_EQ(c.meta.date, "2021-06-30");
  EXPECT_EQ(c.meta.time, "12:04:16");
  ASSERT_TRUE(c.meta.grid.has_value());
  EXPECT_DOUBLE_EQ(*c.meta.grid->x_m, -1.666666666666667e-4);
  // Extend row 1: height 5.1662635E-5, measuredHeight 4.7403348E-5, seriesTime 5.0E-4.
  EXPECT_DOUBLE_EQ(c.segments[0].z_m[0], -5.1662635e-5);
  EXPECT_DOUBLE_EQ(c.segments[0].height_measured_m[0], -4.7403348e-5);
  EXPECT_DOUBLE_EQ(c.segments[0].time_s[0], 5.0e-4);
  // The pause segment has its own, smaller column set (6 columns, no lateral here at all):
  // pause row 1: 1.7297036E-5 2.1118243E-8 2.6067772E-5 1.739894E-5 3.0005 5.0E-4.
  EXPECT_DOUBLE_EQ(c.segments[1].z_m[0], -2.6067772e-5);
  EXPECT_DOUBLE_EQ(c.segments[1].height_measured_m[0], -1.739894e-5);
  EXPECT_DOUBLE_EQ(c.segments[1].time_s[0], 3.0005);
  // Heights per segment (extend 2.6072556E-5 .. 5.1662635E-5).
  const auto [lo, hi] = std::minmax_element(c.segments[0].z_m.begin(), c.segments[0].z_m.end());
  EXPECT_DOUBLE_EQ(*lo, -5.1662635e-5);
  EXPECT_DOUBLE_EQ(*hi, -2.6072556e-5);
}

TEST(JpkTextReal, PolymergelExport) {
  const auto c = read_one("jpk-txt/force-save-2021.06.30-13.48.08.425.txt");
  ASSERT_EQ(c.segments.size(), 3u);
  for (const auto& s : c.segments) EXPECT_EQ(s.size(), 3000u);
  EXPECT_DOUBLE_EQ(c.force_N(0)[0], 4.0199438e-10);
  EXPECT_DOUBLE_EQ(c.segments[0].z_m[0], -5.6301164e-5);
}

TEST(JpkTextReal, NoLibafmLinesLeaveTheTypedFieldsJpkLacksEmpty) {
  // JPK's own exports have no `# libafm.*` lines: tip radius, Hamaker constant, D0, sample
  // stay unknown (analyses ask for them) and nothing libafm-specific appears in extra,
  // while the JPK fields still read (k of the 2h export: SOURCES.md oracle, as above).
  for (const char* rel : {"jpk-txt/force-save-JPK-2h.txt.gz", "jpk-txt/force-save-2021.06.30-12.04.16.071.txt",
                          "jpk-txt/force-save-2021.06.30-13.48.08.425.txt"}) {
    const auto c = read_one(rel);
    EXPECT_FALSE(c.meta.tip_radius_m || c.meta.hamaker_J || c.meta.cutoff_distance_m || c.meta.humidity) << rel;
    EXPECT_TRUE(c.meta.sample.empty() && c.meta.environment.empty()) << rel;
    for (const auto& [k, v] : c.meta.extra) EXPECT_NE(k.rfind("libafm.", 0), 0u) << rel << ": " << k;
    EXPECT_FALSE(c.meta.extra.empty()) << rel;  // the JPK header keys are still kept
    ASSERT_TRUE(c.meta.spring_constant_N_per_m.has_value()) << rel;
  }
  EXPECT_DOUBLE_EQ(*read_one("jpk-txt/force-save-JPK-2h.txt.gz").meta.spring_constant_N_per_m, 0.16003071228781848);
}

TEST(NanoscopeTextReal, VeecoExport) {
  EXPECT_EQ(afm::io::detect_format(real_file("nanoscope-txt/veeco_file.txt.gz")), "nanoscope-text");
  const auto c = read_one("nanoscope-txt/veeco_file.txt.gz");
  ASSERT_EQ(c.segments.size(), 2u);
  EXPECT_EQ(c.segments[0].size(), 6656u);
  EXPECT_EQ(c.segments[1].size(), 6656u);
  EXPECT_EQ(c.segments[0].kind, SegmentKind::approach);
  EXPECT_EQ(c.segments[1].kind, SegmentKind::retract);
  EXPECT_DOUBLE_EQ(*c.meta.spring_constant_N_per_m, 0.07444);
  EXPECT_DOUBLE_EQ(*c.meta.deflection_sensitivity_m_per_V, 36.35e-9);
  // Forward vel. 70.1722 V/s x Zsens 6.68 nm/V = 468.75 nm/s, the ramp's 540 nm in 1.152 s.
  EXPECT_NEAR(*c.meta.velocity_m_per_s, 70.1722 * 6.68e-9, 1e-18);
  EXPECT_EQ(c.meta.instrument, "MultiMode V");
  EXPECT_EQ(c.meta.date, "2015-07-10");
  EXPECT_EQ(c.meta.time, "19:32:42");
  // Row 1: Time 0 / 1.151999, ramp 0 / 539.9999 nm, Defl -24.39994 / 21.60553 nm,
  // Defl_pN -1816.331 / 1608.316.
  const auto& e = c.segments[0];
  EXPECT_EQ(e.deflection_unit, afm::DeflectionUnit::metre);
  EXPECT_DOUBLE_EQ(e.deflection[0], -24.39994e-9);
  EXPECT_DOUBLE_EQ(e.z_m[0], 0.0);
  EXPECT_NEAR(c.force_N(0)[0], -1816.331e-12, 1e-6 * 1816.331e-12);  // nm x k x 1000 = pN
  EXPECT_NEAR(c.force_N(1)[0], 1608.316e-12, 1e-6 * 1608.316e-12);
  EXPECT_NEAR(c.segments[1].z_m[0], 539.9999e-9, 1e-18);
  EXPECT_DOUBLE_EQ(c.segments[1].time_s[0], 1.151999);
  // The extend ramp runs toward the sample (0 -> 540 nm) and ends in repulsive contact.
  EXPECT_GT(e.z_m.back(), 539e-9);
  EXPECT_GT(e.deflection.back() - e.deflection.front(), 40e-9);
  // Every row's Defl_pN agrees with Defl_nm x k: the reader warns otherwise.
  EXPECT_TRUE(c.warnings.empty()) << c.warnings.front();
}

TEST(NanoscopeTextReal, ForceColumnMatchesDeflectionTimesK) {
  // The same bytes through the generic reader, mapping the export's own pN columns.
  afm::io::ReadOptions ro;
  ro.format = "delimited";
  ro.columns = "Calc_Ramp_Ex_nm:z:nm,Defl_pN_Ex:force:pN";
  const auto pn = afm::io::read_all(real_file("nanoscope-txt/veeco_file.txt.gz"), ro);
  ASSERT_EQ(pn.size(), 1u);
  ASSERT_EQ(pn[0].segments.size(), 1u);  // the extend ramp alone has no turning point
  const auto c = read_one("nanoscope-txt/veeco_file.txt.gz");
  const auto f = c.force_N(0);
  ASSERT_EQ(pn[0].segments[0].size(), f.size());
  std::size_t worst = 0;
  double worst_rel = 0.0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const double want = pn[0].segments[0].deflection[i];  // pN as printed, 7 digits
    if (std::abs(want) < 1e-12) continue;
    const double d = rel_diff(f[i], want);
    if (d > worst_rel) {
      worst_rel = d;
      worst = i;
    }
  }
  EXPECT_LT(worst_rel, 2e-6) << "row " << worst;
}
