#include <gtest/gtest.h>

#include "afm/curve.hpp"
#include "afm/error.hpp"

namespace {
afm::ForceCurve volts_curve() {
  afm::ForceCurve c;
  afm::Segment s;
  s.kind = afm::SegmentKind::approach;
  s.z_m = {0.0, 1e-9, 2e-9};
  s.deflection = {0.1, 0.2, -0.4};
  s.deflection_unit = afm::DeflectionUnit::volt;
  c.segments.push_back(s);
  return c;
}
}  // namespace

TEST(ForceCurve, VoltsToMetresToNewtons) {
  auto c = volts_curve();
  c.meta.deflection_sensitivity_m_per_V = 50e-9;
  c.meta.spring_constant_N_per_m = 0.2;
  const auto d = c.deflection_m(0);
  const auto f = c.force_N(0);
  EXPECT_DOUBLE_EQ(d[2], -0.4 * 50e-9);
  EXPECT_DOUBLE_EQ(f[1], 0.2 * 50e-9 * 0.2);
}

TEST(ForceCurve, MissingCalibrationNamesTheOverride) {
  auto c = volts_curve();
  c.meta.source_file = "x.csv";
  try {
    (void)c.force_N(0);
    FAIL();
  } catch (const afm::MissingMetadata& e) {
    EXPECT_STREQ(e.what(), "x.csv: missing metadata: sensitivity (give it with --sensitivity)");
  }
  c.meta.deflection_sensitivity_m_per_V = 5e-8;
  try {
    (void)c.force_N(0);
    FAIL();
  } catch (const afm::MissingMetadata& e) {
    EXPECT_STREQ(e.what(), "x.csv: missing metadata: spring constant (give it with --spring-constant)");
  }
}

TEST(ForceCurve, OverridesRescaleDerivedForces) {
  afm::ForceCurve c;
  afm::Segment s;
  s.z_m = {0, 1, 2};
  s.deflection = {1e-9, 2e-9, 3e-9};
  s.deflection_unit = afm::DeflectionUnit::newton;
  c.segments.push_back(s);
  c.meta.spring_constant_N_per_m = 0.1;
  c.meta.deflection_sensitivity_m_per_V = 1e-8;
  afm::CalibrationOverrides o;
  o.spring_constant_N_per_m = 0.2;
  c.apply(o);
  EXPECT_DOUBLE_EQ(c.force_N(0)[2], 6e-9);  // force scales with k (afmformats convention)
  afm::CalibrationOverrides o2;
  o2.deflection_sensitivity_m_per_V = 2e-8;
  c.apply(o2);
  EXPECT_DOUBLE_EQ(c.force_N(0)[2], 12e-9);
  EXPECT_DOUBLE_EQ(c.deflection_m(0)[2], 12e-9 / 0.2);
}

TEST(ForceCurve, SegmentNames) {
  EXPECT_EQ(afm::parse_segment_kind("extend"), afm::SegmentKind::approach);
  EXPECT_EQ(afm::parse_segment_kind("Pause"), afm::SegmentKind::dwell);
  EXPECT_EQ(afm::parse_segment_kind("withdraw"), afm::SegmentKind::retract);
  EXPECT_EQ(afm::parse_segment_kind("sideways"), afm::SegmentKind::unknown);
}
