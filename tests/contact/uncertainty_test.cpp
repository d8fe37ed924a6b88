// GUM propagation, budget, correlations, Monte Carlo (JCGM 101), and the Hamaker
// estimator's autodiff sensitivities against finite differences.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "afm/error.hpp"
#include "afm/hamaker.hpp"
#include "afm/uncertainty.hpp"
#include "contact/hamaker_internal.hpp"

namespace u = afm::uncertainty;
namespace c = afm::contact;

TEST(Gum, ProductModelByHand) {
  // Y = x1 x2, x1 = 2 +- 0.1, x2 = 3 +- 0.2 (standard): u^2 = (3 0.1)^2 + (2 0.2)^2 = 0.25.
  std::vector<u::Input> in{{"x1", 2.0, 0.1, ""}, {"x2", 3.0, 0.2, ""}};
  const std::array<double, 2> g{3.0, 2.0};
  const auto r = u::propagate_gum(6.0, g, in);
  EXPECT_DOUBLE_EQ(r.standard_uncertainty, 0.5);
  EXPECT_DOUBLE_EQ(r.expanded_uncertainty, 0.5 * u::kCoverageFactor95);
  EXPECT_DOUBLE_EQ(r.budget[0].share, 0.09 / 0.25);
  EXPECT_DOUBLE_EQ(r.budget[1].share, 0.16 / 0.25);
}

TEST(Gum, CorrelationsAddLinearly) {
  // Y = x1 + x2 with r = 1: u = u1 + u2; with r = -1: |u1 - u2|.
  std::vector<u::Input> in{{"a", 1.0, 0.3, ""}, {"b", 1.0, 0.4, ""}};
  const std::array<double, 2> g{1.0, 1.0};
  const auto rp = u::correlation_matrix(in, {{"a", "b", 1.0}});
  EXPECT_NEAR(u::propagate_gum(2.0, g, in, rp).standard_uncertainty, 0.7, 1e-12);
  const auto rm = u::correlation_matrix(in, {{"a", "b", -1.0}});
  EXPECT_NEAR(u::propagate_gum(2.0, g, in, rm).standard_uncertainty, 0.1, 1e-12);
  const auto r = u::propagate_gum(2.0, g, in, u::correlation_matrix(in, {{"a", "b", 0.5}}));
  EXPECT_NEAR(r.budget[0].share + r.budget[1].share, 1.0, 1e-12);
  EXPECT_NEAR(r.standard_uncertainty, std::sqrt(0.09 + 0.16 + 2 * 0.5 * 0.12), 1e-12);
}

TEST(Gum, BadCorrelationsAreRejected) {
  std::vector<u::Input> in{{"a", 1, 1, ""}, {"b", 1, 1, ""}, {"c", 1, 1, ""}};
  EXPECT_THROW(u::correlation_matrix(in, {{"a", "b", 1.5}}), afm::InvalidArgument);
  EXPECT_THROW(u::correlation_matrix(in, {{"a", "zz", 0.5}}), afm::InvalidArgument);
  EXPECT_THROW(u::correlation_matrix(in, {{"a", "a", 0.5}}), afm::InvalidArgument);
  // a~b 0.9, b~c 0.9, a~c -0.9: not positive semi-definite.
  EXPECT_THROW(u::correlation_matrix(in, {{"a", "b", 0.9}, {"b", "c", 0.9}, {"a", "c", -0.9}}),
               afm::InvalidArgument);
}

TEST(Gum, ExpandedInputsAreDividedByK) {
  const auto in = u::make_input("k", 0.485, 0.006, u::Stated::expanded95, "N/m");
  EXPECT_DOUBLE_EQ(in.standard_uncertainty, 0.006 / u::kCoverageFactor95);
  EXPECT_THROW(u::make_input("k", 0.485, -0.006, u::Stated::standard), afm::InvalidArgument);
}

TEST(MonteCarlo, AgreesWithGumForANearlyLinearModel) {
  // Y = x1 x2 with 0.1 % uncertainties: practically linear; MC must validate GUM.
  std::vector<u::Input> in{{"x1", 2.0, 0.002, ""}, {"x2", 3.0, 0.003, ""}};
  const std::array<double, 2> g{3.0, 2.0};
  const auto gum = u::propagate_gum(6.0, g, in);
  u::MonteCarloOptions o;
  o.draws = 200000;
  const auto mc = u::propagate_monte_carlo(in, [](std::span<const double> x) { return x[0] * x[1]; }, o, {}, &gum);
  // Statistical tolerances: SE(mean) = u/sqrt(N) = 1.9e-5; SE of a 2.5 % quantile ~ 2.7 u/sqrt(N).
  const double se = gum.standard_uncertainty / std::sqrt(static_cast<double>(o.draws));
  EXPECT_NEAR(mc.mean, 6.0, 5 * se);
  EXPECT_NEAR(mc.standard_deviation / gum.standard_uncertainty, 1.0, 0.01);
  EXPECT_NEAR(mc.low, 6.0 - gum.expanded_uncertainty, 15 * se);
  EXPECT_NEAR(mc.high, 6.0 + gum.expanded_uncertainty, 15 * se);
  EXPECT_FALSE(mc.asymmetric);
  EXPECT_TRUE(mc.gum_validated);
  EXPECT_EQ(mc.draws, o.draws);
  EXPECT_EQ(mc.rejected, 0u);
}

TEST(MonteCarlo, SeededAndCorrelated) {
  std::vector<u::Input> in{{"a", 1.0, 0.3, ""}, {"b", 1.0, 0.4, ""}};
  const auto r = u::correlation_matrix(in, {{"a", "b", 1.0}});
  u::MonteCarloOptions o;
  o.draws = 100000;
  auto sum = [](std::span<const double> x) { return x[0] + x[1]; };
  const auto m1 = u::propagate_monte_carlo(in, sum, o, r);
  const auto m2 = u::propagate_monte_carlo(in, sum, o, r);
  EXPECT_EQ(m1.low, m2.low);  // same seed, same draws
  EXPECT_NEAR(m1.standard_deviation, 0.7, 0.01);
  o.seed = 7;
  EXPECT_NE(u::propagate_monte_carlo(in, sum, o, r).low, m1.low);
  o.draws = 10;
  EXPECT_THROW(u::propagate_monte_carlo(in, sum, o), afm::InvalidArgument);
}

TEST(Hamaker, AutodiffSensitivitiesMatchFiniteDifferences) {
  const double estar = 1.0 / ((1 - 0.25 * 0.25) / 70.7e9 + (1 - 0.2 * 0.2) / 280e9);
  const std::vector<double> x{0.165e-9, 104.54e-9, 0.485, 76.98e-9};
  for (auto model : {c::Model::dmt, c::Model::jkr, c::Model::maugis_dugdale}) {
    std::vector<double> g(4), dummy(4);
    const double a = c::hamaker_value_and_gradient(model, false, x, g, estar);
    for (std::size_t i = 0; i < 4; ++i) {
      auto xp = x, xm = x;
      const double h = 1e-6 * x[i];
      xp[i] += h;
      xm[i] -= h;
      const double fd = (c::hamaker_value_and_gradient(model, false, xp, dummy, estar) -
                         c::hamaker_value_and_gradient(model, false, xm, dummy, estar)) / (2 * h);
      EXPECT_NEAR(g[i] / fd, 1.0, 1e-6) << "model " << c::to_string(model) << " input " << i;
    }
    if (model == c::Model::dmt) {
      // Closed form: dA/dD0 = 2A/D0, dA/dR = -A/R.
      EXPECT_NEAR(g[0], 2 * a / x[0], 1e-9 * std::abs(g[0]));
      EXPECT_NEAR(g[3], -a / x[3], 1e-9 * std::abs(g[3]));
    }
  }
}

TEST(Hamaker, MicaReproducesTable36AndTheMonteCarloInterval) {
  c::HamakerRequest q;
  q.deflection_m = 104.54e-9;
  q.deflection_u_m = 1.40e-9;
  q.spring_constant_N_per_m = 0.485;
  q.spring_constant_u_N_per_m = 0.006;
  q.radius_m = 76.98e-9;
  q.radius_u_m = 10.39e-9;
  const auto r = c::estimate_hamaker(q);
  EXPECT_NEAR(r.hamaker.value / 1e-20, 10.76, 0.005);
  EXPECT_NEAR(r.hamaker.gum.expanded_uncertainty / 1e-20, 2.60, 0.005);
  EXPECT_NEAR(r.hamaker.gum.budget[0].share, 0.683, 0.001);  // D0 dominates (methods.md 3)
  ASSERT_TRUE(r.hamaker.mc);
  // methods.md section 3: asymmetric [8.41, 13.67]; 2e5 draws: quantile SE ~ 0.01.
  EXPECT_NEAR(r.hamaker.mc->low / 1e-20, 8.41, 0.04);
  EXPECT_NEAR(r.hamaker.mc->high / 1e-20, 13.67, 0.05);
  EXPECT_TRUE(r.hamaker.mc->asymmetric);
  EXPECT_FALSE(r.hamaker.mc->gum_validated);
  EXPECT_TRUE(r.warnings.empty());
}

TEST(Hamaker, ForceInputAndStandardUncertainties) {
  c::HamakerRequest q;
  q.force_N = 50.7e-9;
  q.force_u_N = 0.68e-9;
  q.radius_m = 76.98e-9;
  q.radius_u_m = 10.39e-9;
  q.stated = u::Stated::standard;
  q.monte_carlo = false;
  const auto r = c::estimate_hamaker(q);
  EXPECT_NEAR(r.hamaker.value / 1e-20, 12 * 0.165 * 0.165 * 50.7 / (2 * 76.98) * 100, 1e-9);
  const double rel = std::sqrt(0.2 * 0.2 + std::pow(0.68 / 50.7, 2) + std::pow(10.39 / 76.98, 2));
  EXPECT_NEAR(r.hamaker.gum.standard_uncertainty / r.hamaker.value, rel, 1e-12);
}

TEST(Hamaker, BadInputsAndWarnings) {
  c::HamakerRequest q;
  q.deflection_m = 100e-9;
  q.spring_constant_N_per_m = 0.5;
  q.radius_m = 20e-9;
  q.monte_carlo = false;
  auto bad = q;
  bad.radius_m = -1e-9;
  EXPECT_THROW(c::estimate_hamaker(bad), afm::InvalidArgument);
  bad = q;
  bad.radius_m = 0.0;
  EXPECT_THROW(c::estimate_hamaker(bad), afm::InvalidArgument);
  bad = q;
  bad.spring_constant_N_per_m = 0.0;
  EXPECT_THROW(c::estimate_hamaker(bad), afm::InvalidArgument);
  bad = q;
  bad.deflection_m = -5e-9;
  EXPECT_THROW(c::estimate_hamaker(bad), afm::InvalidArgument);
  bad = q;
  bad.model = c::ModelChoice::automatic;  // needs elastic constants
  EXPECT_THROW(c::estimate_hamaker(bad), afm::InvalidArgument);
  bad = q;
  bad.elastic = c::ElasticPair{280e9, 0.5, 70e9, 0.2};
  EXPECT_THROW(c::estimate_hamaker(bad), afm::InvalidArgument);
  auto w = q;
  w.radius_u_m = 30e-9;  // larger than the radius
  w.deflection_u_m = 1e-9;
  w.spring_constant_u_N_per_m = 0.01;
  const auto r = c::estimate_hamaker(w);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("radius"), std::string::npos) << r.warnings[0];
  // An input without a stated uncertainty (0) is named, not silently left out.
  auto z = w;
  z.radius_u_m = 0.0;
  z.spring_constant_u_N_per_m = 0.0;
  const auto rz = c::estimate_hamaker(z);
  ASSERT_EQ(rz.warnings.size(), 2u);
  EXPECT_EQ(rz.warnings[0], "spring constant: no uncertainty stated (taken as 0), so the 95 % interval leaves it out");
  EXPECT_EQ(rz.warnings[1], "radius: no uncertainty stated (taken as 0), so the 95 % interval leaves it out");
}

TEST(Hamaker, AutoPicksByTaborAndSaysWhy) {
  c::HamakerRequest q;
  q.deflection_m = 104.54e-9;
  q.spring_constant_N_per_m = 0.485;
  q.radius_m = 76.98e-9;
  q.monte_carlo = false;
  q.model = c::ModelChoice::automatic;
  q.elastic = c::ElasticPair{280e9, 0.2, 70.7e9, 0.25};
  auto r = c::estimate_hamaker(q);
  EXPECT_EQ(r.model, c::Model::dmt);  // mu_T = 0.24 < 1
  EXPECT_NE(r.model_reason.find("< 1"), std::string::npos) << r.model_reason;
  q.rule = c::RegimeRule::johnson_greenwood;  // lambda = 0.43: Maugis-Dugdale
  r = c::estimate_hamaker(q);
  EXPECT_EQ(r.model, c::Model::maugis_dugdale);
  EXPECT_NE(r.model_reason.find("Johnson-Greenwood"), std::string::npos);
  EXPECT_GT(r.coefficient, 1.5);
  EXPECT_LT(r.coefficient, 2.0);
}

TEST(Hamaker, CombiningRelationEq39) {
  // PC(A) water: A132 = 2.8884e-20 J +- 1.2505 (95 %) -> A131 = 1.7202 +- 1.4895.
  const auto p = c::combining_relation(2.88843e-20, 1.25055e-20, 4.85e-20);
  EXPECT_NEAR(p.value / 1e-20, 1.72021, 1e-4);
  EXPECT_NEAR(p.gum.standard_uncertainty / 1e-20, 1.48953, 1e-4);  // standard in, standard out
  EXPECT_THROW(c::combining_relation(-1e-20, 0, 4.85e-20), afm::InvalidArgument);
}
