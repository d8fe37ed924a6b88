#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>

#include "afm/error.hpp"
#include "afm/friction.hpp"
#include "afm/units.hpp"
#include "test_support.hpp"

namespace fr = afm::friction;

namespace {

// A line scan whose trace and retrace are offset +- w around a sloping centre c + s x,
// with turn-around spikes in the first and last 5 % of the points.
std::string scan_text(double w, double c, double s, int n) {
  std::ostringstream o;
  o << "position_um,trace_V,retrace_V\n";
  for (int i = 0; i < n; ++i) {
    const double x = i;
    double spike = (i < n / 20 || i >= n - n / 20) ? 0.5 : 0.0;
    o << x << "," << c + s * (x - (n - 1) / 2.0) + w + spike << "," << c + s * (x - (n - 1) / 2.0) - w << "\n";
  }
  return o.str();
}

// Forward model of a facet (Ogletree et al. 1996): W and Delta of the loop in volts for a
// friction coefficient mu, calibration alpha (N/V), load L, adhesion A, slope theta.
void facet_loop(double mu, double alpha, double L, double A, double th, double& W, double& D) {
  const double s = std::sin(th), c = std::cos(th);
  const double Tu = (L * s + mu * (L * c + A)) / (c - mu * s);
  const double Td = (L * s - mu * (L * c + A)) / (c + mu * s);
  W = 0.5 * (Tu - Td) / alpha;
  D = 0.5 * (Tu + Td) / alpha;
}

fr::LoopResult loop_of(double W, double D) {
  fr::LoopResult r;
  r.half_width = W;
  r.offset = D;
  r.unit = "V";
  return r;
}

}  // namespace

TEST(FrictionLoop, HalfWidthAndOffsetWithEdgesDropped) {
  const auto scan = fr::parse_line_scan(scan_text(0.12, 0.03, 0.001, 200), "scan.csv");
  ASSERT_EQ(scan.trace.size(), 200u);
  EXPECT_NEAR(scan.position_m[3], 3e-6, 1e-18);
  fr::LoopOptions o;
  o.calibration_N_per_V = 20e-9;  // 20 nN/V
  const auto r = fr::analyze_loop(scan, o);
  EXPECT_NEAR(r.half_width, 0.12, 1e-12);   // the spikes are in the dropped 10 %
  EXPECT_NEAR(r.offset, 0.03, 1e-12);       // the slope is symmetric about the centre
  EXPECT_EQ(r.points_used, 160u);
  EXPECT_NEAR(*r.friction_N, 0.12 * 20e-9, 1e-20);
  o.edge_fraction = 0.0;
  const auto all = fr::analyze_loop(scan, o);
  EXPECT_NEAR(all.half_width, 0.12 + 0.5 * 0.5 * 20 / 200.0, 1e-12);  // 20 spiked trace points
}

TEST(FrictionLoop, TwoColumnFilesAndErrors) {
  const auto s = fr::parse_line_scan("# no header\n0.2 -0.1\n0.3 -0.1\n0.25 -0.15\n", "two.txt");
  EXPECT_EQ(s.trace.size(), 3u);
  EXPECT_NEAR(fr::analyze_loop(s, fr::LoopOptions{0.0, {}}).half_width, (0.3 + 0.4 + 0.4) / 6.0, 1e-12);
  try {
    fr::parse_line_scan("0.1,0.2\n0.1,x\n0.1,0.2\n", "bad.csv");
    FAIL();
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(*e.where().line, 2u);
    EXPECT_EQ(*e.where().column, 2u);
  }
  EXPECT_THROW(fr::parse_line_scan("1,2,3,4\n", "four.csv"), afm::ParseError);
}

// Wedge calibration recovers the mu and alpha the forward model was built with.
TEST(WedgeCalibration, RecoversMuAndCalibrationFromForwardModel) {
  const double mu = 0.18, alpha = 35e-9, L = 40e-9, A = 12e-9, th = 54.74 * afm::units::deg;
  double W = 0, D = 0;
  facet_loop(mu, alpha, L, A, th, W, D);
  const double flat_offset = 0.07;  // detector offset, the same on both facets
  fr::WedgeInput in;
  in.facet_angle_rad = th;
  in.load_N = L;
  in.adhesion_N = A;
  in.flat = loop_of(mu * (L + A) / alpha, flat_offset);
  in.slope = loop_of(W, D + flat_offset);
  const auto r = fr::wedge_calibration(in);
  EXPECT_NEAR(r.mu, mu, 1e-10);
  EXPECT_NEAR(r.calibration_N_per_V, alpha, 1e-18);
  EXPECT_NEAR(r.mu_flat, mu, 1e-10);
  ASSERT_EQ(r.roots.size(), 2u);
  EXPECT_GT(r.roots[1] * std::tan(th), 1.0);  // the other root is unphysical
}

TEST(WedgeCalibration, RejectsBadInput) {
  fr::WedgeInput in;
  in.facet_angle_rad = 0.0;
  in.load_N = 1e-8;
  in.flat = loop_of(0.1, 0.0);
  in.slope = loop_of(0.1, 0.1);
  EXPECT_THROW(fr::wedge_calibration(in), afm::InvalidArgument);
  in.facet_angle_rad = 0.5;
  in.slope = loop_of(0.1, 0.0);  // Delta/W = 0: no real root
  EXPECT_THROW(fr::wedge_calibration(in), afm::InvalidArgument);
}
