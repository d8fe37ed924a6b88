// Quasi-static simulator (afm/simulate.hpp): closed forms for pull-off, jump-in and each
// effect's signature, the closed loop back to A, and the native metadata.
#include <cmath>
#include <numeric>
#include <sstream>

#include <gtest/gtest.h>

#include "afm/error.hpp"
#include "afm/forces.hpp"
#include "afm/io.hpp"
#include "afm/simulate.hpp"

using namespace afm;
using sim::SimulationParameters;

namespace {

double slope(const std::vector<double>& x, const std::vector<double>& y, std::size_t from, std::size_t to) {
  const double n = double(to - from);
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = from; i < to; ++i) {
    sx += x[i];
    sy += y[i];
    sxx += x[i] * x[i];
    sxy += x[i] * y[i];
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

SimulationParameters thesis() {
  SimulationParameters p;  // defaults: k = 0.31 N/m, R = 10 um, A = 0.111e-20 J, D0 = 0.165 nm
  return p;
}

}  // namespace

TEST(Simulate, SmoothPulloffIsDmt) {
  const auto p = thesis();
  const auto r = sim::simulate(p);
  const double F = p.hamaker_J * p.tip_radius_m / (6 * p.cutoff_distance_m * p.cutoff_distance_m);  // 67.952 nN
  EXPECT_NEAR(r.pulloff_deflection_m * p.spring_constant_N_per_m / F, 1.0, 0.005);
  const auto simple = sim::simple_pulloff(r.curve);
  EXPECT_NEAR(simple.pulloff_deflection_m * p.spring_constant_N_per_m / F, 1.0, 0.005);
  EXPECT_NEAR(F, 2 * forces::kPi * p.tip_radius_m * forces::work_of_adhesion(p.hamaker_J, p.cutoff_distance_m), 1e-15);
}

TEST(Simulate, AsperityBracketFactor) {
  const auto p = thesis();
  const std::vector<sim::Effect> rough{sim::Asperity{}};  // a = 0.332 R, bracket
  const double smooth = sim::simulate(p).pulloff_deflection_m;
  const double r = sim::simulate(p, rough).pulloff_deflection_m;
  EXPECT_NEAR(r / smooth, 0.249, 0.001);
  sim::Asperity frac;
  frac.model = sim::RoughnessModel::radius_fraction;
  const std::vector<sim::Effect> f{frac};
  EXPECT_NEAR(sim::simulate(p, f).pulloff_deflection_m / smooth, 0.332, 0.001);
}

TEST(Simulate, JumpInDistance) {
  // Instability where A R/(3 D^3) = k: D_j = (A R/(3k))^(1/3) = 2.290 nm; there the
  // deflection is -A R/(6 k D_j^2) = -D_j/2, so the jump happens at undeflected gap 1.5 D_j.
  // A R/(3k) = 1.11e-26/0.93 = 1.19355e-26 m^3 -> D_j = 2.28532 nm.
  auto p = thesis();
  p.points = 50000;
  const double Dj = std::cbrt(p.hamaker_J * p.tip_radius_m / (3 * p.spring_constant_N_per_m));
  EXPECT_NEAR(Dj, 2.28532e-9, 1e-14);
  const auto r = sim::simulate(p);
  ASSERT_TRUE(r.snap_in_z_m.has_value());
  const auto& app = r.curve.segments[0];
  const double dz = app.z_m[1] - app.z_m[0];
  const double free_gap_last = p.start_gap_m - *r.snap_in_z_m;
  EXPECT_GE(free_gap_last, 1.5 * Dj);
  EXPECT_LT(free_gap_last - dz, 1.5 * Dj);
  // The gap at the last stable point is at or above D_j, by at most what the square-root
  // fold allows within one z step: D - D_j <= sqrt(2 D_j dz / 3).
  std::size_t i = 0;
  while (app.z_m[i] < *r.snap_in_z_m) ++i;
  const double gap = free_gap_last + app.deflection[i];
  EXPECT_GE(gap, Dj * (1 - 1e-9));
  EXPECT_LE(gap - Dj, std::sqrt(2 * Dj * dz / 3));

  // An outer cut-off below D_j: the tip jumps as soon as it feels the force, at D_out.
  p.outer_cutoff_m = 1e-9;
  const auto r2 = sim::simulate(p);
  ASSERT_TRUE(r2.snap_in_z_m.has_value());
  const double g2 = p.start_gap_m - *r2.snap_in_z_m;
  EXPECT_GE(g2, 1e-9);
  EXPECT_LT(g2 - dz, 1e-9);
}

TEST(Simulate, ClosedLoopRecoversHamaker) {
  auto p = thesis();
  p.hamaker_J = 4.2e-20;
  p.tip_radius_m = 35e-9;
  p.spring_constant_N_per_m = 0.12;
  p.baseline_offset_m = 3e-9;  // the simple analysis subtracts the baseline
  const auto r = sim::simulate(p);
  const double delta = sim::simple_pulloff(r.curve).pulloff_deflection_m;
  // DMT inversion, thesis eq. 3.5 with c = 2: A = 12 D0^2 k delta / (2 R). Written out here
  // only for the test; the library's inversion lives in contact.hpp (contact issue).
  const double D0 = p.cutoff_distance_m;
  const double A = 12 * D0 * D0 * p.spring_constant_N_per_m * delta / (2 * p.tip_radius_m);
  EXPECT_NEAR(A / p.hamaker_J, 1.0, 0.005);
  // Through the native file as another tool would read it.
  std::stringstream ss;
  io::write_native(r.curve, ss);
  EXPECT_NE(ss.str().find("# hamaker: 4.2e-20 J"), std::string::npos);
}

TEST(Simulate, DoubleLayerDecaysWithDebyeLength) {
  auto p = thesis();
  p.hamaker_J = 0;  // isolate the double layer
  p.start_gap_m = 60e-9;
  p.press_travel_m = 5e-9;
  sim::DoubleLayer dl;
  dl.ionic_strength_mol_per_L = 0.004;  // Debye length 0.304/sqrt(0.004) = 4.807 nm
  dl.tip_potential_V = dl.sample_potential_V = -0.03;
  const std::vector<sim::Effect> e{dl};
  const auto r = sim::simulate(p, e);
  const auto& a = r.curve.segments[0];
  std::vector<double> gap, logd;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double D = p.start_gap_m - a.z_m[i] + a.deflection[i];
    if (D > 20e-9 && D < 50e-9 && a.deflection[i] > 0) {
      gap.push_back(D);
      logd.push_back(std::log(a.deflection[i]));
    }
  }
  ASSERT_GT(gap.size(), 50u);
  const double decay = -1.0 / slope(gap, logd, 0, gap.size());
  EXPECT_NEAR(decay / forces::debye_length_m(0.004), 1.0, 0.01);
  EXPECT_GT(*std::max_element(a.deflection.begin(), a.deflection.end()), 0.0);
  EXPECT_EQ(r.curve.meta.ionic_strength_mol_per_m3.value_or(0), 0.0);  // metadata only when given
}

TEST(Simulate, CapillaryAddsMeniscusForce) {
  auto p = thesis();
  p.tip_radius_m = 20e-9;
  sim::Capillary c;  // water, theta = 0
  const std::vector<sim::Effect> e{c};
  const auto r = sim::simulate(p, e);
  const double vdw = p.hamaker_J * p.tip_radius_m / (6 * p.cutoff_distance_m * p.cutoff_distance_m);
  const double men = 4 * forces::kPi * p.tip_radius_m * 0.072;  // 18.096 nN
  EXPECT_NEAR(r.pulloff_deflection_m * p.spring_constant_N_per_m / (vdw + men), 1.0, 0.005);
}

TEST(Simulate, ContactComplianceLowersContactSlope) {
  auto p = thesis();
  p.press_travel_m = 40e-9;
  const auto rigid = sim::simulate(p);
  const auto& ra = rigid.curve.segments[0];
  const std::size_t n = ra.size();
  EXPECT_NEAR((ra.deflection[n - 1] - ra.deflection[n - 2]) / (ra.z_m[n - 1] - ra.z_m[n - 2]), 1.0, 1e-9);
  sim::ContactCompliance cc{2e5};  // E* = 0.2 MPa: soft
  const std::vector<sim::Effect> e{cc};
  const auto soft = sim::simulate(p, e);
  const auto& sa = soft.curve.segments[0];
  const double s = (sa.deflection[n - 1] - sa.deflection[n - 2]) / (sa.z_m[n - 1] - sa.z_m[n - 2]);
  // Expected: Hertz overlap from k d = hertz(delta) - F_adh, slope = k_h/(k + k_h).
  const double k = p.spring_constant_N_per_m, R = p.tip_radius_m;
  const double Fadh = p.hamaker_J * R / (6 * p.cutoff_distance_m * p.cutoff_distance_m);
  const double dmid = 0.5 * (sa.deflection[n - 1] + sa.deflection[n - 2]);
  const double delta = std::pow(3 * (k * dmid + Fadh) / (4 * 2e5 * std::sqrt(R)), 2.0 / 3.0);
  const double kh = 2 * 2e5 * std::sqrt(R * delta);
  EXPECT_LT(s, 0.99);
  EXPECT_NEAR(s / (kh / (k + kh)), 1.0, 0.01);
}

// JKR contact (Johnson, Kendall & Roberts 1971) on a soft sample: under a soft lever the
// tip separates at the JKR adhesion force 1.5 pi R W (DMT: 2 pi R W), W = A / (12 pi D0^2);
// the neck holds the retract in contact beyond the approach's contact point (negative
// depth down to the least JKR depth, a^3 = pi W R^2 / (8 E*)).
TEST(Simulate, JkrContactPullsOffAtThreeQuartersOfDmt) {
  SimulationParameters p;
  p.tip_radius_m = 1e-6;
  p.hamaker_J = 1e-19;
  p.spring_constant_N_per_m = 0.05;
  p.start_gap_m = 20e-9;
  p.press_travel_m = 200e-9;
  p.points = 4000;
  const double E = 1e6, R = p.tip_radius_m;
  const double W = p.hamaker_J / (12 * forces::kPi * p.cutoff_distance_m * p.cutoff_distance_m);
  sim::ContactCompliance jkr{E, sim::ContactLaw::jkr}, dmt{E, sim::ContactLaw::dmt};
  const auto rj = sim::simulate(p, std::vector<sim::Effect>{jkr});
  const auto rd = sim::simulate(p, std::vector<sim::Effect>{dmt});
  const double k = p.spring_constant_N_per_m;
  EXPECT_NEAR(rj.pulloff_deflection_m * k / (1.5 * forces::kPi * R * W), 1.0, 0.01);
  EXPECT_NEAR(rd.pulloff_deflection_m * k / (2.0 * forces::kPi * R * W), 1.0, 0.01);
  // The neck: the last retract sample in contact lies at a smaller z (farther out) than
  // where the approach made contact, by up to the least JKR depth (|delta_min|).
  const double a_min = std::cbrt(forces::kPi * W * R * R / (8 * E));
  const double depth_min = a_min * a_min / R - std::sqrt(2 * forces::kPi * W * a_min / E);
  EXPECT_LT(depth_min, 0.0);
  const auto& ret = rj.curve.segments[1];
  std::size_t i_off = 0;
  for (std::size_t i = 1; i < ret.size(); ++i)
    if (ret.deflection[i] - ret.deflection[i - 1] > 0.2 * rj.pulloff_deflection_m) i_off = i - 1;
  ASSERT_GT(i_off, 0u);
  // Gap at separation: undeflected gap start_gap - z plus the deflection.
  const double gap_off = p.start_gap_m - ret.z_m[i_off] + ret.deflection[i_off];
  EXPECT_GT(gap_off, 0.0);                        // out beyond the approach's contact (D = 0)
  EXPECT_LE(gap_off, -depth_min * (1 + 1e-6));    // not beyond the end of the JKR branch
  EXPECT_THROW((void)sim::simulate(p, std::vector<sim::Effect>{jkr, dmt}), InvalidArgument);
}

TEST(Simulate, HydrodynamicDragOffsetsBaselinesOppositeAndScalesWithSpeed) {
  auto p = thesis();
  p.hamaker_J = 0;
  p.speed_m_per_s = 100e-6;
  p.retract_beyond_m = 50e-9;
  sim::HydrodynamicDrag h;
  h.wall_term = false;
  const std::vector<sim::Effect> e{h};
  const double b = 6 * forces::kPi * 1e-3 * p.tip_radius_m;  // 1.885e-7 N s/m
  // (The piezo starts from rest: the offset builds up over the overdamped time b/k, so it
  // is read after 100 points.)
  auto r = sim::simulate(p, e);
  const double expect = b * p.speed_m_per_s / p.spring_constant_N_per_m;  // 60.8 pm
  EXPECT_NEAR(r.curve.segments[0].deflection[100] / expect, 1.0, 0.01);
  EXPECT_NEAR(r.curve.segments[1].deflection.back() / -expect, 1.0, 0.01);
  p.speed_m_per_s = 200e-6;
  r = sim::simulate(p, e);
  EXPECT_NEAR(r.curve.segments[0].deflection[100] / (2 * expect), 1.0, 0.01);
}

TEST(Simulate, VirtualDeflectionAndThermalDrift) {
  auto p = thesis();
  p.hamaker_J = 0;
  p.start_gap_m = 100e-9;
  p.press_travel_m = 0;
  p.retract_beyond_m = 0;
  sim::VirtualDeflection vd;
  vd.slope = 0.01;
  std::vector<sim::Effect> e{vd};
  auto r = sim::simulate(p, e);
  for (const auto& s : r.curve.segments)
    EXPECT_NEAR(slope(s.z_m, s.deflection, 0, s.size() - 1), 0.01, 1e-9);  // same on both segments
  sim::ThermalDrift td;
  td.deflection_rate_m_per_s = 2e-9;  // 2 nm/s at 1 um/s: slope 2e-3 vs z, opposite signs
  e = {td};
  r = sim::simulate(p, e);
  EXPECT_NEAR(slope(r.curve.segments[0].z_m, r.curve.segments[0].deflection, 0, r.curve.segments[0].size()), 2e-3, 1e-9);
  EXPECT_NEAR(slope(r.curve.segments[1].z_m, r.curve.segments[1].deflection, 0, r.curve.segments[1].size()), -2e-3, 1e-9);
}

TEST(Simulate, DriftSettlingAndRipplePhase) {
  auto p = thesis();
  p.hamaker_J = 0;
  p.start_gap_m = 100e-9;
  p.press_travel_m = 0;
  p.retract_beyond_m = 0;
  // Settling A (1 - e^(-t/tau)) with t the sample time: A = 3 nm, tau = 0.05 s.
  sim::ThermalDrift td;
  td.settling_amplitude_m = 3e-9;
  td.settling_time_s = 0.05;
  std::vector<sim::Effect> e{td};
  auto r = sim::simulate(p, e);
  for (const auto& s : r.curve.segments)
    for (std::size_t i = 0; i < s.size(); i += 97)
      EXPECT_NEAR(s.deflection[i], 3e-9 * (1.0 - std::exp(-s.time_s[i] / 0.05)), 1e-14) << i;
  // Interference ripple with a phase: 0.5 nm sin(2 pi z / 320 nm + 1 rad).
  sim::VirtualDeflection vd;
  vd.amplitude_m = 0.5e-9;
  vd.period_m = 320e-9;
  vd.phase_rad = 1.0;
  e = {vd};
  r = sim::simulate(p, e);
  for (const auto& s : r.curve.segments)
    for (std::size_t i = 0; i < s.size(); i += 97)
      EXPECT_NEAR(s.deflection[i], 0.5e-9 * std::sin(2.0 * 3.14159265358979323846 * s.z_m[i] / 320e-9 + 1.0), 1e-14) << i;
  td.settling_time_s = 0.0;  // refused: no settling time
  e = {td};
  EXPECT_THROW(sim::simulate(p, e), InvalidArgument);
}

TEST(Simulate, SeededNoise) {
  auto p = thesis();
  p.noise_m = 0.5e-9;
  p.seed = 42;
  const auto a = sim::simulate(p), b = sim::simulate(p);
  EXPECT_EQ(a.curve.segments[1].deflection, b.curve.segments[1].deflection);
  p.seed = 43;
  const auto c = sim::simulate(p);
  EXPECT_NE(a.curve.segments[1].deflection, c.curve.segments[1].deflection);
  // Residual standard deviation against the noiseless curve: sigma within 3/sqrt(2n).
  p.noise_m = 0;
  const auto clean = sim::simulate(p);
  double ss = 0;
  std::size_t n = 0;
  for (std::size_t s = 0; s < 2; ++s)
    for (std::size_t i = 0; i < clean.curve.segments[s].size(); ++i, ++n) {
      const double d = a.curve.segments[s].deflection[i] - clean.curve.segments[s].deflection[i];
      ss += d * d;
    }
  EXPECT_NEAR(std::sqrt(ss / double(n)) / 0.5e-9, 1.0, 3.0 / std::sqrt(2.0 * double(n)));
}

TEST(Simulate, CheapEnoughForFitLoops) {
  // Deterministic cost measure (timing lives in the bench): force evaluations per point.
  const std::vector<sim::Effect> e{sim::Asperity{}};
  const auto r = sim::simulate(thesis(), e);
  EXPECT_LT(double(r.force_evaluations) / 2000.0, 40.0);
}

TEST(Simulate, MetadataAndValidation) {
  auto p = thesis();
  p.environment = "water";
  p.ph = 7.0;
  p.ionic_strength_mol_per_L = 0.01;
  const auto r = sim::simulate(p);
  const Metadata& m = r.curve.meta;
  EXPECT_EQ(m.spring_constant_N_per_m.value_or(0), 0.31);
  EXPECT_EQ(m.tip_radius_m.value_or(0), 10e-6);
  EXPECT_EQ(m.hamaker_J.value_or(0), 0.111e-20);
  EXPECT_EQ(m.cutoff_distance_m.value_or(0), 0.165e-9);
  EXPECT_EQ(m.velocity_m_per_s.value_or(0), 1e-6);
  EXPECT_EQ(m.environment, "water");
  EXPECT_EQ(m.ph.value_or(0), 7.0);
  EXPECT_NEAR(m.ionic_strength_mol_per_m3.value_or(0), 10.0, 1e-12);
  // z increases toward the sample and contact pushes the deflection positive.
  const auto& app = r.curve.segments[0];
  EXPECT_GT(app.z_m.back(), app.z_m.front());
  EXPECT_GT(app.deflection.back(), 0.0);
  p.tip_radius_m = -1;
  try {
    sim::simulate(p);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("SimulationParameters::tip_radius_m = -1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("Violated constraint"), std::string::npos);
  }
  p = thesis();
  p.outer_cutoff_m = 0.1e-9;
  EXPECT_THROW(sim::simulate(p), InvalidArgument);
}
