// Per-curve adhesion chain on synthetic curves with a known pull-off, tilt and noise.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <utility>
#include <vector>

#include "afm/adhesion.hpp"
#include "afm/error.hpp"
#include "afm/simulate.hpp"

namespace ad = afm::adhesion;

namespace {

bool has_flag(const ad::PulloffResult& r, std::uint32_t f) { return (r.flags & f) != 0; }

ad::SyntheticCurveSpec spec_with(double delta_m, double tilt, double noise_m) {
  ad::SyntheticCurveSpec s;
  s.pulloff_deflection_m = delta_m;
  s.tilt = tilt;
  s.noise_m = noise_m;
  s.offset_m = 12e-9;
  s.retract_offset_m = 0.3e-9;
  return s;
}

}  // namespace

TEST(Pulloff, NoiseFreeCurveGivesTheExactPulloffForceAndSlope) {
  auto s = spec_with(30e-9, 0.0, 0.0);
  s.snap_in_deflection_m = 0.0;
  auto c = ad::synthetic_curve(s, 1);
  auto r = ad::analyze_pulloff(c);
  ASSERT_TRUE(r.ok()) << ad::flag_names(r.flags).size();
  ASSERT_TRUE(r.pulloff_deflection_m);
  EXPECT_NEAR(*r.pulloff_deflection_m, 30e-9, 1e-15);
  EXPECT_NEAR(*r.pulloff_force_N, 0.485 * 30e-9, 1e-18);  // thesis eq. 3.1, F = k delta
  EXPECT_NEAR(*r.contact_slope, 1.0, 1e-9);
  // The contact point is the zero of the contact line.
  EXPECT_NEAR(r.contact.z_m, ad::synthetic_contact_z(s), 2e-9);
}

TEST(Pulloff, RecoversKnownPulloffWithTiltAndNoise) {
  // 20 curves, delta 10..48 nm, tilt 2 %, noise 0.2 nm: within 1 % or 2 sigma of noise.
  for (int i = 0; i < 20; ++i) {
    const double delta = (10.0 + 2.0 * i) * 1e-9, noise = 0.2e-9;
    auto s = spec_with(delta, 0.02, noise);
    auto c = ad::synthetic_curve(s, 100 + i);
    auto r = ad::analyze_pulloff(c);
    ASSERT_TRUE(r.ok()) << "curve " << i;
    const double tol = std::max(0.01 * delta, 2.0 * noise);
    EXPECT_NEAR(*r.pulloff_deflection_m, delta, tol) << "curve " << i;
    EXPECT_NEAR(r.retract_baseline.noise_rms, noise, 0.25 * noise);
    EXPECT_NEAR(r.retract_baseline.slope, 0.02, 1e-3);
  }
}

TEST(Pulloff, VirtualDeflectionDoesNotBiasThePulloff) {
  // A large virtual deflection (8 % of z, the same on both segments): fitting the tilt
  // against z removes it. Noise-free so any bias would show.
  auto s = spec_with(25e-9, 0.08, 0.0);
  auto c = ad::synthetic_curve(s, 3);
  auto r = ad::analyze_pulloff(c);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(*r.pulloff_deflection_m, 25e-9, 1e-14);
  // Offset only (no tilt) would be biased by the tilt times the z distance from the
  // baseline region centre to the snap-off: the check can fail.
  ad::PulloffOptions flat;
  flat.baseline.tilt = false;
  auto rf = ad::analyze_pulloff(c, flat);
  // Either biased, or (issue 15) the misfit line's residual spread leaves the dip below its
  // significance bound and no value is reported.
  EXPECT_TRUE(!rf.pulloff_deflection_m || std::abs(*rf.pulloff_deflection_m - 25e-9) > 2e-9);
}

TEST(Pulloff, SnapInForceAndDistance) {
  auto s = spec_with(30e-9, 0.01, 0.05e-9);
  s.snap_in_deflection_m = 6e-9;
  auto c = ad::synthetic_curve(s, 9);
  auto r = ad::analyze_pulloff(c);
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(r.snap_in_deflection_m);
  // The first contact sample lies within one z step above the jump: -6 nm + [0, dz).
  const double dz = c.segments[0].z_m[1] - c.segments[0].z_m[0];
  EXPECT_LE(*r.snap_in_deflection_m, 6e-9 + 0.3e-9);
  EXPECT_GE(*r.snap_in_deflection_m, 6e-9 - dz - 0.3e-9);
  EXPECT_NEAR(*r.snap_in_force_N, 0.485 * *r.snap_in_deflection_m, 1e-20);
  // The jump starts from about 6 nm of tip-sample separation (rigid contact, slope 1).
  ASSERT_TRUE(r.snap_in_distance_m);
  EXPECT_NEAR(*r.snap_in_distance_m, 6e-9, dz + 0.5e-9);
  // The contact point is on the contact line's zero, not at the jump.
  EXPECT_NEAR(r.contact.z_m, ad::synthetic_contact_z(s), 0.5e-9);
}

TEST(Pulloff, AdhesionWorkIsTheAttractiveAreaAgainstSeparation) {
  // Noise-free rigid contact: along the contact line the separation stays 0, so the area
  // is the trapezoid across the snap-off jump: from (s = 0, F = -k delta) to the first
  // baseline sample at s = delta + dz (F = 0): W = k delta (delta + dz) / 2.
  auto s = spec_with(40e-9, 0.0, 0.0);
  s.snap_in_deflection_m = 0.0;
  auto c = ad::synthetic_curve(s, 5);
  auto r = ad::analyze_pulloff(c);
  ASSERT_TRUE(r.ok());
  const double dz = c.segments[1].z_m[0] - c.segments[1].z_m[1];
  const double expected = 0.485 * 40e-9 * (40e-9 + dz) / 2.0;
  ASSERT_TRUE(r.adhesion_work_J);
  EXPECT_NEAR(*r.adhesion_work_J, expected, 1e-4 * expected);
}

TEST(Pulloff, SeparationIsZeroInRigidContact) {
  std::vector<double> z{0, 1e-9, 2e-9, 3e-9}, d{-3e-9, -2e-9, -1e-9, 0};
  auto s = ad::tip_sample_separation(z, d, 3e-9);
  for (double v : s) EXPECT_NEAR(v, 0.0, 1e-20);
  std::vector<double> d0{0, 0, 0, 0};
  auto s0 = ad::tip_sample_separation(z, d0, 3e-9);
  EXPECT_NEAR(s0[0], 3e-9, 1e-20);
}

TEST(ContactPoint, BothMethodsFindTheOnsetOfASoftContact) {
  // No snap-in, slope 0.4 (compliant sample), noise 0.1 nm.
  auto s = spec_with(20e-9, 0.01, 0.1e-9);
  s.snap_in_deflection_m = 0.0;
  s.contact_slope = 0.4;
  auto c = ad::synthetic_curve(s, 21);
  const double zc = ad::synthetic_contact_z(s);
  const double dz = c.segments[0].z_m[1] - c.segments[0].z_m[0];
  for (auto m : {ad::ContactMethod::piecewise, ad::ContactMethod::ratio_of_variances}) {
    ad::PulloffOptions o;
    o.contact.method = m;
    auto r = ad::analyze_pulloff(c, o);
    ASSERT_TRUE(r.contact.found) << ad::to_string(m);
    EXPECT_NEAR(r.contact.z_m, zc, 4 * dz) << ad::to_string(m);
    EXPECT_NEAR(*r.contact_slope, 0.4, 0.02) << ad::to_string(m);
  }
}

TEST(Flags, NoAdhesion) {
  auto s = spec_with(0.0, 0.01, 0.1e-9);
  s.snap_in_deflection_m = 0.0;
  auto r = ad::analyze_pulloff(ad::synthetic_curve(s, 31));
  EXPECT_TRUE(has_flag(r, ad::kNoAdhesion));
  EXPECT_FALSE(r.ok());
  EXPECT_FALSE(r.pulloff_deflection_m);
  EXPECT_EQ(ad::flag_names(r.flags).front(), "no_adhesion");
}

TEST(Flags, NoContact) {
  // Only the far 60 % of a curve: the piezo never reaches the surface.
  auto s = spec_with(30e-9, 0.01, 0.1e-9);
  auto c = ad::synthetic_curve(s, 32);
  for (auto& seg : c.segments) {
    std::vector<double> z, d;
    for (std::size_t i = 0; i < seg.size(); ++i)
      if (seg.z_m[i] < 150e-9) {
        z.push_back(seg.z_m[i]);
        d.push_back(seg.deflection[i]);
      }
    seg.z_m = z;
    seg.deflection = d;
  }
  auto r = ad::analyze_pulloff(c);
  EXPECT_TRUE(has_flag(r, ad::kNoContact));
  EXPECT_TRUE(has_flag(r, ad::kNoAdhesion));
  EXPECT_FALSE(r.ok());
}

TEST(Flags, BaselineTooShort) {
  // The snap-off 3 nm from the far end: the baseline region holds a handful of points.
  auto s = spec_with(30e-9, 0.01, 0.1e-9);
  s.baseline_length_m = 3e-9;
  auto r = ad::analyze_pulloff(ad::synthetic_curve(s, 33));
  EXPECT_TRUE(has_flag(r, ad::kBaselineTooShort));
  EXPECT_LT(r.retract_baseline.points, 30u);
}

TEST(Flags, NoisyPulloffIsNotSignificant) {
  // A clean 3 nm snap-off on a compliant line, plus a +-1.4 nm alternating ripple on every
  // sample: baseline rms 1.4 nm, so the pull-off (3 +- 1.4 nm) is below 3 sigma = 4.2 nm.
  auto s = spec_with(3e-9, 0.0, 0.0);
  s.snap_in_deflection_m = 0.0;
  s.contact_slope = 0.2;
  auto c = ad::synthetic_curve(s, 40);
  for (auto& seg : c.segments)
    for (std::size_t i = 0; i < seg.size(); ++i) seg.deflection[i] += (i % 2 ? 1.4e-9 : -1.4e-9);
  auto r = ad::analyze_pulloff(c);
  EXPECT_NEAR(r.retract_baseline.noise_rms, 1.4e-9, 0.05e-9);
  // Issue 15: the deepest sample, 3 + 1.4 = 4.4 nm, is below the max-of-N bound for the
  // dip (robust sigma of the +-1.4 nm ripple = 1.4826 x 1.4 = 2.08 nm, times at least
  // Q^-1(1e-3) = 3.09): no significant adhesion, no value reported.
  EXPECT_TRUE(has_flag(r, ad::kNoAdhesion)) << (r.flags);
  EXPECT_FALSE(r.pulloff_deflection_m);
  EXPECT_FALSE(r.ok());
}

TEST(Flags, PulloffLostInRandomNoiseIsAlwaysFlagged) {
  // Pull-off 0.6 nm under 0.4 nm Gaussian noise: flagged (noisy or no adhesion), never ok.
  auto s = spec_with(0.6e-9, 0.0, 0.4e-9);
  s.snap_in_deflection_m = 0.0;
  s.contact_slope = 0.1;
  for (int i = 0; i < 10; ++i) {
    auto r = ad::analyze_pulloff(ad::synthetic_curve(s, 40 + i));
    EXPECT_FALSE(r.ok()) << i << " delta " << r.pulloff_deflection_m.value_or(0);
    EXPECT_TRUE(has_flag(r, ad::kNoisyBaseline) || has_flag(r, ad::kNoAdhesion));
  }
}

TEST(Flags, SegmentMissing) {
  auto s = spec_with(30e-9, 0.0, 0.1e-9);
  s.retract = false;
  auto r = ad::analyze_pulloff(ad::synthetic_curve(s, 34));
  EXPECT_TRUE(has_flag(r, ad::kSegmentMissing));
  EXPECT_FALSE(r.pulloff_deflection_m);
  EXPECT_TRUE(r.contact.found);  // the approach is still analysed
}

TEST(Flags, MissingSpringConstantIsANoteNotAFlag) {
  auto c = ad::synthetic_curve(spec_with(30e-9, 0.0, 0.1e-9), 35);
  c.meta.spring_constant_N_per_m.reset();
  auto r = ad::analyze_pulloff(c);
  EXPECT_TRUE(r.ok());
  EXPECT_TRUE(r.pulloff_deflection_m);
  EXPECT_FALSE(r.pulloff_force_N);
  EXPECT_FALSE(r.notes.empty());
}

TEST(Options, ValidateNamesFieldAndRule) {
  ad::PulloffOptions o;
  o.baseline.fraction = 1.5;
  try {
    o.validate();
    FAIL() << "no throw";
  } catch (const afm::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("fraction = 1.5"), std::string::npos) << e.what();
  }
  ad::PulloffOptions p;
  p.contact.rov_window_fraction = 0.0;
  EXPECT_THROW(p.validate(), afm::InvalidArgument);
  EXPECT_THROW(ad::parse_contact_method("magic"), afm::InvalidArgument);
}

TEST(Options, FixedBaselineWindow) {
  auto s = spec_with(30e-9, 0.02, 0.1e-9);
  auto c = ad::synthetic_curve(s, 36);
  ad::PulloffOptions o;
  o.baseline.region = afm::baseline::Region::fixed;
  o.baseline.z_from_m = 0.0;
  o.baseline.z_to_m = 100e-9;
  auto r = ad::analyze_pulloff(c, o);
  ASSERT_TRUE(r.ok());
  EXPECT_LE(r.retract_baseline.z_hi_m, 100e-9);
  EXPECT_NEAR(*r.pulloff_deflection_m, 30e-9, 0.3e-9);
}

// Issue 15 item 7: baseline extrapolation. A test-local closed-form curve (no libafm
// generator): rigid contact at z_s, a tilted baseline b z near the surface, and far from it
// a smooth bump (an interference-like hump) that no line fits. The retract sticks to the
// contact line down to -delta and snaps off to the baseline; one z sample sits exactly on
// the snap-off. A window reaching into the bump fails the lack-of-fit test; a line fitted
// there and extrapolated to the snap-off biases the pull-off. The baseline must be fitted
// on data next to where it is used (at most a quarter of its window's length away).
namespace {

struct BumpyCurve {
  std::vector<double> az, ad, rz, rd;
  double delta = 0.0, tilt = 0.0, z_surface = 0.0, noise = 0.0;
};

// Standard normal from two mt19937_64 draws (Box-Muller), the same on every platform.
double box_muller(std::mt19937_64& g) {
  constexpr double two_pi = 6.283185307179586;
  const double u1 = (static_cast<double>(g() >> 11) + 0.5) * 0x1.0p-53;
  const double u2 = (static_cast<double>(g() >> 11) + 0.5) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(two_pi * u2);
}

BumpyCurve bumpy_curve(double bump_m, std::uint64_t seed) {
  BumpyCurve c;
  c.delta = 4e-9;
  c.tilt = 0.01;  // 1 % virtual deflection: 20 nm over the 2 um baseline
  c.z_surface = 2.0e-6;
  c.noise = 0.1e-9;
  const double h = 1e-9;  // z step
  const double z_snap = c.z_surface - c.delta;
  // Far-end bump: a Gaussian hump 0.3 um from the far end, 0.1 um wide (1/e half width).
  auto base = [&](double z) {
    const double u = (z - 0.3e-6) / 0.1e-6;
    return 3e-9 + c.tilt * z + bump_m * std::exp(-u * u);
  };
  std::mt19937_64 g(seed);
  // Grid z_k = z_snap + k h, from the far end (z >= 0) to 60 nm past the surface.
  const long k0 = -static_cast<long>(std::floor(z_snap / h)), k1 = static_cast<long>(std::floor((c.z_surface + 60e-9 - z_snap) / h));
  for (long k = k0; k <= k1; ++k) {
    const double z = z_snap + static_cast<double>(k) * h;
    const double contact = z > c.z_surface ? z - c.z_surface : 0.0;
    c.az.push_back(z);
    c.ad.push_back(base(z) + contact + c.noise * box_muller(g));
  }
  for (long k = k1; k >= k0; --k) {
    const double z = z_snap + static_cast<double>(k) * h;
    const double stuck = z >= z_snap ? z - c.z_surface : 0.0;  // contact line down to -delta
    c.rz.push_back(z);
    c.rd.push_back(base(z) + stuck + c.noise * box_muller(g));
  }
  return c;
}

}  // namespace

TEST(Pulloff, BaselineIsNotExtrapolatedFromABumpyFarWindow) {
  // Measured on the same curves (a Python copy of this generator) before the change: the
  // 2 nm hump failed every far window and the far 60 % was used, 0.8 um (0.67 of its
  // length) from the contact and the snap-off; the retract pull-off came out 3.28 nm for 4.
  // (A 3 nm hump passes the far 0.9 window's lack-of-fit test, whose fallback effective
  // count uses the window's own, misfit-inflated correlation: open, baseline.cpp.)
  for (std::uint64_t seed : {71u, 72u, 73u}) {
    const BumpyCurve c = bumpy_curve(2e-9, seed);
    const auto r = ad::analyze_pulloff(c.az, c.ad, c.rz, c.rd, 0.5, {});
    // Approach: a window that leaves the hump out, within a quarter of its length of the
    // contact, and the tilt found; the contact at z_s within a sixth of the
    // ratio-of-variances window (3 % of the 2061 approach samples = 61 samples of 1 nm).
    const auto& a = r.approach_baseline;
    EXPECT_LE(a.extrapolation_m, 0.25 * (a.z_hi_m - a.z_lo_m)) << "seed " << seed;
    EXPECT_GT(a.z_lo_m, 0.3e-6 + 0.2e-6) << "seed " << seed;  // past the hump (2 widths)
    EXPECT_TRUE(a.tilted) << "seed " << seed;
    EXPECT_NEAR(a.slope, c.tilt, 1e-3) << "seed " << seed;
    EXPECT_FALSE(r.flags & ad::kBaselineExtrapolated) << "seed " << seed;
    EXPECT_NEAR(r.contact.z_m, c.z_surface, 10e-9) << "seed " << seed;
    // Retract: NOT fixed (issue 15 item 7 open for the retract, pulloff.cpp auto_baseline:
    // windows next to the snap-off take real curves' adhesive tails for baseline). What
    // holds: the distance is reported and, past a quarter of the window, noted.
    ASSERT_TRUE(r.retract_baseline.valid);
    const auto& b = r.retract_baseline;
    EXPECT_GT(b.extrapolation_m, 0.0) << "seed " << seed;
    if (b.extrapolation_m > 0.25 * (b.z_hi_m - b.z_lo_m)) {
      bool noted = false;
      for (const auto& n : r.notes) noted = noted || n.rfind("retract baseline used", 0) == 0;
      EXPECT_TRUE(noted) << "seed " << seed;
    }
  }
}

TEST(Pulloff, TiltedBaselineChosenOverFlatByTheFTest) {
  // Without the bump the whole far range is one tilted line: the widest window fits,
  // and the tilt is kept because the flat model's residual is significantly larger.
  const BumpyCurve c = bumpy_curve(0.0, 74);
  const auto r = ad::analyze_pulloff(c.az, c.ad, c.rz, c.rd, 0.5, {});
  ASSERT_TRUE(r.pulloff_deflection_m);
  EXPECT_NEAR(*r.pulloff_deflection_m, c.delta, 5.0 * c.noise);
  EXPECT_TRUE(r.retract_baseline.tilted);
  EXPECT_NEAR(r.retract_baseline.slope, c.tilt, 2e-4);
  EXPECT_NEAR(r.retract_baseline.z_lo_m, c.rz.back(), 2e-9);  // starts at the far end
  EXPECT_NEAR(r.retract_baseline.noise_rms, c.noise, 0.1 * c.noise);
}

// Issue 15 item 7: an approach baseline window must end before the jump to contact, on the
// first pass and on the refit. A simulated tip in humid air with a large meniscus (the
// diagnosis evaluation's capillary case, seed 1006: k 0.485 N/m, R 30 nm, A 1e-19 J,
// bridge 8e-24 m^3, noise 0.2 nm): its approach is short (40 nm start gap), so the far 30 %
// of it reaches the jump; a window over the jump reads the jump as noise (7 nm before).
TEST(Pulloff, ApproachBaselineEndsBeforeTheJumpToContact) {
  afm::sim::SimulationParameters p;
  p.spring_constant_N_per_m = 0.485;
  p.tip_radius_m = 30e-9;
  p.hamaker_J = 10e-20;
  p.noise_m = 0.2e-9;
  p.seed = 1006;
  p.baseline_offset_m = 5e-9;
  p.points = 2000;
  p.start_gap_m = 40e-9;
  p.press_travel_m = 40e-9;
  afm::sim::Capillary cap;
  cap.volume_m3 = 8e-24;
  const std::vector<afm::sim::Effect> effects{cap};
  const auto sim = afm::sim::simulate(p, effects);
  ASSERT_TRUE(sim.snap_in_z_m);
  const auto r = ad::analyze_pulloff(sim.curve);
  ASSERT_TRUE(r.contact.found);
  // The baseline's window ends before the last stable approach point (the jump's start).
  EXPECT_LT(r.approach_baseline.z_hi_m, *sim.snap_in_z_m);
  // Its noise is the simulator's 0.2 nm: the rms of n samples has a standard error of
  // sigma / sqrt(2 n); 5 of them (a false alarm of 6e-7). A window over the jump: 7 nm.
  const double se = 0.2e-9 / std::sqrt(2.0 * static_cast<double>(r.approach_baseline.kept));
  EXPECT_NEAR(r.approach_baseline.noise_rms, 0.2e-9, 5.0 * se);
  // Every window ends before the jump: the baseline is used at most a quarter of its
  // length past its window.
  EXPECT_FALSE(r.flags & ad::kBaselineExtrapolated);
}
