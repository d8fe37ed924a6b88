// io::write_jpk_text: a curve written as a JPK TEXT EXPORT and read back by the jpk-text
// reader gives the same values and metadata (within the 10 significant digits written).
#include <cmath>
#include <filesystem>
#include <sstream>
#include <vector>

#include <gtest/gtest.h>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "afm/simulate.hpp"
#include "test_support.hpp"

namespace {

void expect_rel(double a, double b, double tol, const char* what) {
  EXPECT_LE(std::abs(a - b), tol * std::max(std::abs(b), 1e-300)) << what << ": " << a << " vs " << b;
}

// A hand-made curve: approach, pause, retract; deflection in volts, every optional column.
afm::ForceCurve hand_curve() {
  afm::ForceCurve c;
  auto& m = c.meta;
  m.spring_constant_N_per_m = 0.061000000000000006;
  m.deflection_sensitivity_m_per_V = 6.086e-8;
  m.tip_radius_m = 2.5e-6;
  m.velocity_m_per_s = 2e-6;
  m.retract_velocity_m_per_s = 4e-6;
  m.hamaker_J = 1.11e-21;
  m.cutoff_distance_m = 0.165e-9;
  m.humidity = 0.45;
  m.probe = "PC particle";
  m.sample = "PC";
  m.environment = "air";
  m.instrument = "simulation";
  m.software = "libafm test";
  m.date = "2021-06-30";
  m.time = "12:04:16";
  m.extra["simulation.effects"] = "asperity";
  afm::Segment a, p, r;
  a.kind = afm::SegmentKind::approach;
  a.label = "extend";
  p.kind = afm::SegmentKind::dwell;
  p.label = "pause";
  p.duration_s = 0.5;
  r.kind = afm::SegmentKind::retract;
  r.label = "retract";
  for (auto* s : {&a, &p, &r}) s->deflection_unit = afm::DeflectionUnit::volt;
  // approach: 10 nm in 5 ms at 2 um/s; retract at 4 um/s
  double t = 0;
  for (int i = 0; i <= 10; ++i, t += 0.5e-3) {
    a.z_m.push_back(i * 1e-9);
    a.deflection.push_back(-0.01 + 0.0123456789 * i);
    a.time_s.push_back(t);
    a.height_measured_m.push_back(i * 1.01e-9);
    a.lateral.push_back(0.1 * i);
  }
  for (int i = 0; i < 5; ++i, t += 0.1) {
    p.z_m.push_back(10e-9);
    p.deflection.push_back(0.11);
    p.time_s.push_back(t);
    p.height_measured_m.push_back(10.1e-9);
    p.lateral.push_back(1.0);
  }
  for (int i = 0; i <= 10; ++i, t += 0.25e-3) {
    r.z_m.push_back((10 - i) * 1e-9);
    r.deflection.push_back(0.11 - 0.0234567891 * i);
    r.time_s.push_back(t);
    r.height_measured_m.push_back((10 - i) * 1.01e-9);
    r.lateral.push_back(-0.1 * i);
  }
  a.lateral_unit = p.lateral_unit = r.lateral_unit = "V";
  c.segments = {a, p, r};
  return c;
}

afm::ForceCurve round_trip(const afm::ForceCurve& c, const std::string& name) {
  const auto path = afm::test::temp_dir("jpk_text_writer") / name;
  afm::io::write_jpk_text(c, path);
  EXPECT_EQ(afm::io::detect_format(path), "jpk-text");
  auto all = afm::io::read_all(path);
  EXPECT_EQ(all.size(), 1u);
  return all.empty() ? afm::ForceCurve{} : all.front();
}

}  // namespace

TEST(JpkTextWriter, HandCurveRoundTrip) {
  const auto c = hand_curve();
  const auto b = round_trip(c, "hand.txt");
  ASSERT_EQ(b.segments.size(), 3u);
  EXPECT_TRUE(b.warnings.empty());
  for (std::size_t s = 0; s < 3; ++s) {
    const auto& x = c.segments[s];
    const auto& y = b.segments[s];
    EXPECT_EQ(y.kind, x.kind);
    EXPECT_EQ(y.label, x.label);
    EXPECT_EQ(y.deflection_unit, afm::DeflectionUnit::volt);
    EXPECT_EQ(y.lateral_unit, "V");
    ASSERT_EQ(y.size(), x.size());
    ASSERT_EQ(y.time_s.size(), x.size());
    ASSERT_EQ(y.height_measured_m.size(), x.size());
    ASSERT_EQ(y.lateral.size(), x.size());
    for (std::size_t i = 0; i < x.size(); ++i) {
      EXPECT_NEAR(y.z_m[i], x.z_m[i], 1e-10 * 1e-8);
      EXPECT_NEAR(y.deflection[i], x.deflection[i], 1e-10 * 0.2);
      EXPECT_NEAR(y.time_s[i], x.time_s[i], 1e-10 * 1.0);
      EXPECT_NEAR(y.height_measured_m[i], x.height_measured_m[i], 1e-10 * 1e-8);
      EXPECT_NEAR(y.lateral[i], x.lateral[i], 1e-10 * 1.0);
    }
  }
  const auto& m = b.meta;
  EXPECT_EQ(m.format, "jpk-text");
  ASSERT_TRUE(m.spring_constant_N_per_m && m.deflection_sensitivity_m_per_V && m.velocity_m_per_s &&
              m.retract_velocity_m_per_s);
  EXPECT_EQ(*m.spring_constant_N_per_m, 0.061000000000000006);  // shortest round-trip digits
  EXPECT_EQ(*m.deflection_sensitivity_m_per_V, 6.086e-8);
  expect_rel(*m.velocity_m_per_s, 2e-6, 1e-15, "velocity");
  expect_rel(*m.retract_velocity_m_per_s, 4e-6, 1e-15, "retract velocity");
  // approach duration from its time span (5 ms); the pause's duration as given
  ASSERT_TRUE(b.segments[0].duration_s && b.segments[1].duration_s);
  expect_rel(*b.segments[0].duration_s, 5e-3, 1e-12, "extend-scan-time");
  EXPECT_EQ(*b.segments[1].duration_s, 0.5);
  EXPECT_EQ(m.instrument, "simulation");
  EXPECT_EQ(m.date, "2021-06-30");
  EXPECT_EQ(m.time, "12:04:16");
  // What JPK has no field for goes under libafm.* keys (SI, shortest round-trip digits)
  // and comes back onto the typed metadata, exactly.
  ASSERT_TRUE(m.tip_radius_m && m.hamaker_J && m.cutoff_distance_m && m.humidity);
  EXPECT_EQ(*m.tip_radius_m, 2.5e-6);
  EXPECT_EQ(*m.hamaker_J, 1.11e-21);
  EXPECT_EQ(*m.cutoff_distance_m, 0.165e-9);
  EXPECT_EQ(*m.humidity, 0.45);
  EXPECT_EQ(m.sample, "PC");
  EXPECT_EQ(m.environment, "air");
  EXPECT_EQ(m.extra.count("libafm.tip_radius"), 0u);
  EXPECT_EQ(m.extra.count("libafm.sample"), 0u);
  EXPECT_EQ(m.extra.at("data-description.probe"), "PC particle");
  EXPECT_EQ(m.extra.at("data-description.modification-software"), "libafm test");
  EXPECT_EQ(m.extra.at("simulation.effects"), "asperity");
}

TEST(JpkTextWriter, JavaDateLineAndHeaderPerSegment) {
  std::ostringstream os;
  afm::io::write_jpk_text(hand_curve(), os);
  const std::string t = os.str();
  EXPECT_EQ(t.rfind("# TEXT EXPORT\n", 0), 0u);
  // 30 June 2021 was a Wednesday.
  EXPECT_NE(t.find("# date: Wed Jun 30 12:04:16 UTC 2021\n"), std::string::npos);
  // JPK repeats the curve header before every segment block.
  std::size_t n = 0;
  for (std::size_t p = t.find("# force-settings.extend-scan-time:"); p != std::string::npos;
       p = t.find("# force-settings.extend-scan-time:", p + 1))
    ++n;
  EXPECT_EQ(n, 3u);
  EXPECT_NE(t.find("# columns: height vDeflection measuredHeight seriesTime hDeflection\n"), std::string::npos);
  EXPECT_NE(t.find("# units: m V m s V\n"), std::string::npos);
  EXPECT_NE(t.find("# calibrationSlots: calibrated volts nominal elapsed volts\n"), std::string::npos);
  // relative-z-start = v x extend-scan-time = 2 um/s x 5 ms = 10 nm; height = -z
  const auto zs = t.find("# force-settings.relative-z-start: ");
  ASSERT_NE(zs, std::string::npos);
  expect_rel(std::stod(t.substr(zs + 35, 30)), 10e-9, 1e-12, "relative-z-start");
  EXPECT_NE(t.find("\n-1e-09 0.0023456789 -1.01e-09 0.0005 0.1\n"), std::string::npos);
}

TEST(JpkTextWriter, SimulatedCurveAnalysesTheSame) {
  // The simulator's curve (deflection in metres) through both writers: same pull-off.
  afm::sim::SimulationParameters p;
  p.points = 1000;
  const std::vector<afm::sim::Effect> effects{afm::sim::Asperity{}};
  const auto r = afm::sim::simulate(p, effects);
  const auto b = round_trip(r.curve, "sim.txt");
  ASSERT_EQ(b.segments.size(), 2u);
  EXPECT_EQ(b.segments[0].deflection_unit, afm::DeflectionUnit::metre);
  ASSERT_EQ(b.segments[1].size(), r.curve.segments[1].size());
  const double po0 = afm::sim::simple_pulloff(r.curve).pulloff_deflection_m;
  const double po1 = afm::sim::simple_pulloff(b).pulloff_deflection_m;
  expect_rel(po1, po0, 1e-9, "pull-off");
  ASSERT_TRUE(b.meta.spring_constant_N_per_m && b.meta.velocity_m_per_s);
  EXPECT_EQ(*b.meta.spring_constant_N_per_m, *r.curve.meta.spring_constant_N_per_m);
  expect_rel(*b.meta.velocity_m_per_s, *r.curve.meta.velocity_m_per_s, 1e-15, "velocity");
  EXPECT_FALSE(b.meta.retract_velocity_m_per_s.has_value());
}

TEST(JpkTextWriter, RejectsEmptyAndNonFinite) {
  std::ostringstream os;
  EXPECT_THROW(afm::io::write_jpk_text(afm::ForceCurve{}, os), afm::InvalidArgument);
  auto c = hand_curve();
  c.segments[2].deflection[3] = std::nan("");
  try {
    afm::io::write_jpk_text(c, os);
    ADD_FAILURE() << "no throw";
  } catch (const afm::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("segment 2 (retract), point 3: deflection"), std::string::npos) << e.what();
  }
}
