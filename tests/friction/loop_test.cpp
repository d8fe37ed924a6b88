#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "afm/error.hpp"
#include "afm/friction.hpp"
#include "afm/units.hpp"
#include "friction/stats.hpp"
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
  r.unit = std::string(1, 'V');  // (not = "V": GCC 12 -Wrestrict false positive, PR 105329)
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

// ---------------------------------------------------------------------------------------
// Uncertainties of loops and of the wedge calibration

namespace {

// Student-t 97.5 % quantiles, computed independently (numerical integration of the t
// density, bisection): t(3), t(2), t(5/3).
constexpr double kT3 = 3.1824463;
constexpr double kT2 = 4.3026527;
constexpr double kT5over3 = 5.242265;

fr::LineScan scan_of(const std::vector<double>& W, const std::vector<double>& D) {
  fr::LineScan s;
  for (std::size_t i = 0; i < W.size(); ++i) {
    s.position_m.push_back(static_cast<double>(i));
    s.trace.push_back(D[i] + W[i]);
    s.retrace.push_back(D[i] - W[i]);
  }
  return s;
}

}  // namespace

// W = 1, 1, 3, 3 by hand: mean 2, deviations -1 -1 1 1, c0 = 1 (divisor n), rho1 = 1/4,
// rho2 = -1/2, rho3 = -1/4. Geyer pairs: 1 + rho1 = 5/4 > 0, rho2 + rho3 = -3/4 stops, so
// tau = -1 + 2 * 5/4 = 3/2, n_eff = 4 / (3/2) = 8/3, sd = sqrt(4/3), se = sd / sqrt(n_eff)
// = sqrt(1/2), dof = 5/3.
TEST(LoopUncertainty, HandMadeCorrelatedLine) {
  const auto m = fr::correlated_mean({1.0, 1.0, 3.0, 3.0});
  EXPECT_DOUBLE_EQ(m.mean, 2.0);
  EXPECT_NEAR(m.sd, std::sqrt(4.0 / 3.0), 1e-14);
  EXPECT_NEAR(m.effective_points, 8.0 / 3.0, 1e-14);
  EXPECT_NEAR(m.standard_error, std::sqrt(0.5), 1e-14);
  EXPECT_NEAR(m.dof, 5.0 / 3.0, 1e-14);
  EXPECT_NEAR(m.u95, kT5over3 * std::sqrt(0.5), 1e-5);
  // Alternating 1, 3, 1, 3: rho1 = -3/4, rho2 = 1/2, rho3 = -1/4, tau = -1 + 2 (1/4 + 1/4)
  // = 0: more points than there are, so n_eff is capped at n = 4 (dof 3).
  const auto a = fr::correlated_mean({1.0, 3.0, 1.0, 3.0});
  EXPECT_DOUBLE_EQ(a.effective_points, 4.0);
  EXPECT_NEAR(a.u95, kT3 * std::sqrt(4.0 / 3.0) / 2.0, 1e-6);
  EXPECT_THROW(fr::correlated_mean({1.0}), afm::InvalidArgument);
}

TEST(LoopUncertainty, AnalyzeLoopCarriesTheLineAndCalibrationUncertainty) {
  const auto scan = scan_of({1.0, 1.0, 3.0, 3.0}, {0.5, 0.5, 0.5, 0.5});
  fr::LoopOptions o;
  o.edge_fraction = 0.0;
  o.calibration_N_per_V = 10e-9;
  o.calibration_u95_N_per_V = 1e-9;
  const auto r = fr::analyze_loop(scan, o);
  EXPECT_DOUBLE_EQ(r.half_width, 2.0);
  EXPECT_NEAR(r.half_width_u95, kT5over3 * std::sqrt(0.5), 1e-5);
  EXPECT_DOUBLE_EQ(r.offset, 0.5);
  EXPECT_DOUBLE_EQ(r.offset_u95, 0.0);  // a constant offset
  // F = alpha W: c1 = alpha se = 10 nN sqrt(1/2) (dof 5/3), c2 = W u_alpha = 2 * 1 nN / 1.96.
  const double c1 = 10e-9 * std::sqrt(0.5), c2 = 2.0 * 1e-9 / 1.959963984540054;
  const double uc = std::hypot(c1, c2), nu = std::pow(uc, 4) / (std::pow(c1, 4) / (5.0 / 3.0));
  EXPECT_NEAR(*r.friction_N, 20e-9, 1e-20);
  EXPECT_NEAR(*r.friction_u95_N, afm::friction::detail::t_quantile(0.95, nu) * uc, 1e-15);
  EXPECT_GT(nu, 5.0 / 3.0);  // the exactly-stated calibration adds degrees of freedom
  // In N already: the line's u95 is the friction's.
  auto n = scan;
  const auto rn = fr::analyze_loop([&] { n.unit = "N"; return n; }(), fr::LoopOptions{0.0, {}, 0.0});
  EXPECT_DOUBLE_EQ(*rn.friction_u95_N, rn.half_width_u95);
  // A NaN cell is an error, not a silent NaN.
  auto bad = scan;
  bad.trace[2] = std::nan("");
  EXPECT_THROW(fr::analyze_loop(bad, o), afm::InvalidArgument);
}

TEST(LoopUncertainty, MeanOverLinesIsTBased) {
  std::vector<fr::LoopResult> lines;
  for (double w : {1.0, 1.2, 1.4}) {
    fr::LoopResult l;
    l.half_width = w;
    l.offset = 0.1;
    l.unit = "V";
    l.friction_N = w * 5e-9;
    lines.push_back(l);
  }
  const auto s = fr::summarize_lines(lines);
  EXPECT_EQ(s.lines, 3u);
  EXPECT_NEAR(s.half_width, 1.2, 1e-14);
  EXPECT_NEAR(s.half_width_sd, 0.2, 1e-14);
  EXPECT_NEAR(s.half_width_u95, kT2 * 0.2 / std::sqrt(3.0), 1e-6);
  EXPECT_NEAR(*s.friction_N, 6e-9, 1e-22);
  EXPECT_NEAR(*s.friction_u95_N, kT2 * 1e-9 / std::sqrt(3.0), 1e-15);
  EXPECT_NEAR(s.offset_u95, 0.0, 1e-15);  // equal offsets (up to rounding of their mean)
  EXPECT_THROW(fr::summarize_lines({lines[0]}), afm::InvalidArgument);
  lines[1].unit = "N";
  EXPECT_THROW(fr::summarize_lines(lines), afm::InvalidArgument);
}

// Monte Carlo: lines whose loop width carries AR(1) noise (phi 0.6, i.e. tau = 4): the
// autocorrelation-aware 95 % interval covers the true width at about its stated rate, where
// the naive sd / sqrt(n) interval would cover only about 68 %.
TEST(LoopUncertainty, MonteCarloCoverageWithCorrelatedNoise) {
  std::mt19937_64 rng(20261213);
  std::normal_distribution<double> z(0.0, 1.0);
  const double W = 0.2, phi = 0.6, sigma = 0.02;
  const int trials = 400, n = 256;
  int covered = 0, naive_covered = 0;
  for (int t = 0; t < trials; ++t) {
    std::vector<double> w(n), d(n, 0.05);
    double e = z(rng) * sigma / std::sqrt(1.0 - phi * phi);
    for (int i = 0; i < n; ++i) {
      e = phi * e + sigma * z(rng);
      w[static_cast<std::size_t>(i)] = W + e;
    }
    const auto r = fr::analyze_loop(scan_of(w, d), fr::LoopOptions{0.0, {}, 0.0});
    if (std::fabs(r.half_width - W) <= r.half_width_u95) ++covered;
    if (std::fabs(r.half_width - W) <= 1.96 * r.half_width_sd / std::sqrt(double(n))) ++naive_covered;
  }
  const double rate = double(covered) / trials;
  EXPECT_GT(rate, 0.91) << covered;
  EXPECT_LT(rate, 0.985) << covered;
  EXPECT_LT(double(naive_covered) / trials, 0.80) << naive_covered;
}

namespace {

fr::LoopResult loop_with_u(double W, double D, double uW, double uD, double dof, double r = 0.0) {
  fr::LoopResult l = loop_of(W, D);
  l.half_width_se = uW;
  l.offset_se = uD;
  l.half_width_dof = l.offset_dof = dof;
  l.half_width_offset_correlation = r;
  return l;
}

}  // namespace

// No adhesion: Varenberg's quadratic divided by L is s c mu^2 - r mu + s c = 0 with
// r = Delta'/W, so mu = (r - sqrt(r^2 - 4 s^2 c^2)) / (2 s c) and alpha = mu L / ((c^2 -
// mu^2 s^2) W). By hand: d mu / d r = (1 - r / sqrt(r^2 - 4 s^2 c^2)) / (2 s c),
// d alpha / d mu = (L / W) (c^2 + mu^2 s^2) / (c^2 - mu^2 s^2)^2, dr/dW = -Delta'/W^2,
// dr/dDelta' = 1/W, so d alpha/dW = -alpha/W + (d alpha/d mu)(d mu/d r)(-Delta'/W^2),
// d alpha/dDelta_slope = -d alpha/dDelta_flat = (d alpha/d mu)(d mu/d r)/W, d alpha/dL =
// alpha/L (mu does not depend on L without adhesion).
TEST(WedgeUncertainty, HandDerivativesAndGumCombination) {
  const double mu0 = 0.18, alpha0 = 35e-9, L = 40e-9, th = 54.74 * afm::units::deg;
  double W = 0, D = 0;
  facet_loop(mu0, alpha0, L, 0.0, th, W, D);
  const double off = 0.07;
  fr::WedgeInput in;
  in.facet_angle_rad = th;
  in.load_N = L;
  in.slope = loop_with_u(W, D + off, 0.002, 0.003, 50.0);
  in.flat = loop_with_u(mu0 * L / alpha0, off, 0.001, 0.0015, 40.0);
  in.facet_angle_u95_rad = 0.5 * afm::units::deg;
  in.load_u95_N = 1e-9;
  const auto res = fr::wedge_calibration(in);
  ASSERT_NEAR(res.mu, mu0, 1e-10);
  ASSERT_NEAR(res.calibration_N_per_V, alpha0, 1e-17);

  const double s = std::sin(th), c = std::cos(th), r = D / W, a = res.calibration_N_per_V, mu = res.mu;
  const double sq = std::sqrt(r * r - 4 * s * s * c * c);
  EXPECT_NEAR(mu, (r - sq) / (2 * s * c), 1e-12);
  const double dmu_dr = (1.0 - r / sq) / (2 * s * c);
  const double da_dmu = L / W * (c * c + mu * mu * s * s) / std::pow(c * c - mu * mu * s * s, 2);
  const double da_dW = -a / W + da_dmu * dmu_dr * (-D / (W * W));
  const double da_dD = da_dmu * dmu_dr / W;
  const double da_dL = a / L;
  const auto& b = res.calibration_u.budget;
  ASSERT_EQ(b.size(), 7u);
  EXPECT_EQ(b[0].input, "W_slope");
  EXPECT_NEAR(b[0].sensitivity, da_dW, 1e-9 * std::fabs(da_dW));
  EXPECT_NEAR(b[1].sensitivity, da_dD, 1e-9 * std::fabs(da_dD));
  EXPECT_NEAR(b[2].sensitivity, -da_dD, 1e-9 * std::fabs(da_dD));
  EXPECT_EQ(b[3].sensitivity, 0.0);  // alpha does not use the flat's width
  EXPECT_NEAR(b[5].sensitivity, da_dL, 1e-9 * da_dL);
  // theta by a central difference of the forward solution.
  auto alpha_at = [&](double t) {
    fr::WedgeInput x = in;
    x.facet_angle_rad = t;
    return fr::wedge_calibration(x).calibration_N_per_V;
  };
  const double h = 1e-6, da_dth = (alpha_at(th + h) - alpha_at(th - h)) / (2 * h);
  EXPECT_NEAR(b[4].sensitivity, da_dth, 1e-6 * std::fabs(da_dth));
  // GUM: independent inputs here (no W-Delta correlation given), Welch-Satterthwaite dof.
  const double cW = da_dW * 0.002, cDs = da_dD * 0.003, cDf = -da_dD * 0.0015;
  const double cth = b[4].sensitivity * 0.5 * afm::units::deg / 1.959963984540054;
  const double cL = da_dL * 1e-9 / 1.959963984540054;
  const double uc = std::sqrt(cW * cW + cDs * cDs + cDf * cDf + cth * cth + cL * cL);
  const double nu = std::pow(uc, 4) / (std::pow(cW, 4) / 50 + std::pow(cDs, 4) / 50 + std::pow(cDf, 4) / 40);
  EXPECT_NEAR(res.calibration_u.standard_uncertainty, uc, 1e-9 * uc);
  EXPECT_NEAR(res.calibration_u.effective_dof, nu, 1e-6 * nu);
  EXPECT_NEAR(res.calibration_u.u95, afm::friction::detail::t_quantile(0.95, nu) * uc, 1e-9 * uc);
  // mu_flat = alpha W_flat / L: its W_flat sensitivity is alpha / L.
  EXPECT_NEAR(res.mu_flat_u.budget[3].sensitivity, a / L, 1e-9 * a / L);
  // A W-Delta correlation on the facet enters as 2 r c_W c_D.
  fr::WedgeInput rc = in;
  rc.slope.half_width_offset_correlation = 0.5;
  const auto cr = fr::wedge_calibration(rc);
  EXPECT_NEAR(cr.calibration_u.standard_uncertainty, std::sqrt(uc * uc + 2 * 0.5 * cW * cDs), 1e-9 * uc);
}

// Monte Carlo: white noise on trace and retrace of both facets (the forward model of the
// facets as above, with adhesion); the 95 % interval of alpha and mu covers the truth at
// about the stated rate.
TEST(WedgeUncertainty, MonteCarloCoverage) {
  const double mu0 = 0.18, alpha0 = 35e-9, L = 40e-9, A = 12e-9, th = 54.74 * afm::units::deg;
  double W = 0, D = 0;
  facet_loop(mu0, alpha0, L, A, th, W, D);
  const double Wf = mu0 * (L + A) / alpha0, off = 0.07, noise = 0.02;
  std::mt19937_64 rng(987654321);
  std::normal_distribution<double> z(0.0, 1.0);
  const int trials = 300, n = 128;
  int cov_alpha = 0, cov_mu = 0;
  auto line = [&](double w, double d) {
    fr::LineScan s;
    for (int i = 0; i < n; ++i) {
      s.position_m.push_back(i);
      s.trace.push_back(d + w + noise * z(rng));
      s.retrace.push_back(d - w + noise * z(rng));
    }
    return s;
  };
  for (int t = 0; t < trials; ++t) {
    fr::WedgeInput in;
    in.facet_angle_rad = th;
    in.load_N = L;
    in.adhesion_N = A;
    in.flat = fr::analyze_loop(line(Wf, off), fr::LoopOptions{0.0, {}, 0.0});
    in.slope = fr::analyze_loop(line(W, D + off), fr::LoopOptions{0.0, {}, 0.0});
    const auto r = fr::wedge_calibration(in);
    if (std::fabs(r.calibration_N_per_V - alpha0) <= r.calibration_u.u95) ++cov_alpha;
    if (std::fabs(r.mu - mu0) <= r.mu_u.u95) ++cov_mu;
  }
  EXPECT_GT(double(cov_alpha) / trials, 0.91) << cov_alpha;
  EXPECT_LT(double(cov_alpha) / trials, 0.985) << cov_alpha;
  EXPECT_GT(double(cov_mu) / trials, 0.91) << cov_mu;
  EXPECT_LT(double(cov_mu) / trials, 0.985) << cov_mu;
}
