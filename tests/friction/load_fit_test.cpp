#include <gtest/gtest.h>

#include <cmath>

#include "afm/contact.hpp"
#include "afm/error.hpp"
#include "afm/friction.hpp"
#include "friction/contact_area.hpp"
#include "test_support.hpp"

namespace fr = afm::friction;
namespace ct = afm::contact;

// JKR and DMT radii against the COS form: a(L)/a(0) with Lc = (3/2) pi W R (JKR, alpha 1)
// and Lc = 2 pi W R (DMT, alpha 0).
TEST(ContactArea, JkrAndDmtAreTheCosLimits) {
  const double R = 30e-9, Es = 50e9, K = 4.0 / 3.0 * Es, W = 0.05;
  const double Lc_jkr = 1.5 * ct::kPi * W * R, Lc_dmt = 2.0 * ct::kPi * W * R;
  for (double L : {-0.9 * Lc_jkr, -0.3 * Lc_jkr, 0.0, 5e-9, 40e-9}) {
    EXPECT_NEAR(ct::jkr_contact_radius(R, Es, W, L) / ct::jkr_contact_radius(R, Es, W, 0.0),
                ct::cos_contact_radius_ratio(1.0, L / Lc_jkr), 1e-12);
    EXPECT_NEAR(ct::dmt_contact_radius(R, Es, W, L) / ct::dmt_contact_radius(R, Es, W, 0.0),
                ct::cos_contact_radius_ratio(0.0, L / Lc_dmt), 1e-12);
  }
  // Hand-computed zero-load radii: JKR a0^3 = R/K * 6 pi W R, DMT a0^3 = R/K * 2 pi W R.
  EXPECT_NEAR(ct::jkr_contact_radius(R, Es, W, 0.0), std::cbrt(R / K * 6.0 * ct::kPi * W * R), 1e-20);
  EXPECT_NEAR(ct::dmt_contact_radius(R, Es, W, 0.0), std::cbrt(R / K * 2.0 * ct::kPi * W * R), 1e-20);
  // W back from the pull-off force (thesis eq. 3.2 inverted).
  EXPECT_NEAR(ct::work_of_adhesion_from_pulloff(Lc_jkr, R, ct::kJkrCoefficient), W, 1e-15);
  // At the JKR pull-off L = -Lc the radius is a0 / 4^(1/3).
  EXPECT_NEAR(ct::cos_contact_radius_ratio(1.0, -1.0), std::pow(0.25, 1.0 / 3.0), 1e-12);
  // The friction kernel is f0 (a/a0)^2.
  EXPECT_NEAR(afm::friction::detail::cos_friction(2e-9, Lc_jkr, 1.0, 0.0), 2e-9, 1e-22);
}

TEST(LoadFit, AmontonsExactLine) {
  std::vector<fr::LoadPoint> d;
  for (int i = 0; i < 8; ++i) {
    const double L = i * 5e-9;
    d.push_back({L, 0.3 * (L + 4e-9) + (i % 2 ? 1e-12 : -1e-12)});
  }
  fr::LoadFitOptions o;
  o.models = {fr::LoadModel::amontons};
  o.pulloff_N = 4e-9;
  const auto a = fr::fit_load_dependence(d, o);
  ASSERT_EQ(a.fits.size(), 1u);
  EXPECT_NEAR(a.fits[0].find("mu")->value, 0.3, 1e-3);
  EXPECT_NEAR(a.fits[0].adhesion_offset_N, 4e-9, 2e-11);
  EXPECT_TRUE(*a.fits[0].agrees_with_pulloff);
}

// The shipped JKR series (f0 2 nN, Lc 10 nN, alpha 1): JKR is preferred, its Lc covers the
// truth, Amontons' offset is far off and flagged against the 10 nN pull-off.
TEST(LoadFit, ShippedJkrSeries) {
  const auto d = fr::read_load_series(afm::test::source_dir() / "data" / "friction" / "load_jkr.csv");
  ASSERT_EQ(d.size(), 30u);
  fr::LoadFitOptions o;
  o.pulloff_N = 10e-9;
  o.pulloff_u95_N = 0.5e-9;
  o.tip_radius_m = 30e-9;
  o.reduced_modulus_Pa = 50e9;
  const auto a = fr::fit_load_dependence(d, o);
  EXPECT_EQ(a.preferred_aic, "jkr");
  EXPECT_EQ(a.preferred_bic, "jkr");
  const fr::LoadFit* jkr = nullptr;
  const fr::LoadFit* amo = nullptr;
  const fr::LoadFit* cos = nullptr;
  for (const auto& f : a.fits) {
    if (f.model == fr::LoadModel::jkr) jkr = &f;
    if (f.model == fr::LoadModel::amontons) amo = &f;
    if (f.model == fr::LoadModel::cos) cos = &f;
  }
  ASSERT_TRUE(jkr && amo && cos);
  ASSERT_TRUE(jkr->converged);
  EXPECT_LE(std::fabs(jkr->find("Lc_N")->value - 10e-9), jkr->find("Lc_N")->u95);
  EXPECT_LE(std::fabs(jkr->find("f0_N")->value - 2e-9), jkr->find("f0_N")->u95);
  EXPECT_TRUE(*jkr->agrees_with_pulloff);
  EXPECT_FALSE(*amo->agrees_with_pulloff);
  EXPECT_LE(std::fabs(cos->find("alpha")->value - 1.0), cos->find("alpha")->u95 + 1e-9);
  // tau = f0 / (pi a0^2), a0^3 = R/K 6 pi W R with W = Lc / (1.5 pi R).
  const double Lc = jkr->find("Lc_N")->value, f0 = jkr->find("f0_N")->value;
  const double W = Lc / (1.5 * ct::kPi * 30e-9);
  const double a0 = std::cbrt(30e-9 / (4.0 / 3.0 * 50e9) * 6.0 * ct::kPi * W * 30e-9);
  ASSERT_NE(jkr->find("tau_Pa"), nullptr);
  EXPECT_NEAR(jkr->find("tau_Pa")->value, f0 / (ct::kPi * a0 * a0), 1e-6 * f0 / (ct::kPi * a0 * a0));
}

TEST(LoadFit, TooFewPoints) {
  EXPECT_THROW(fr::fit_load_dependence({{0, 1e-9}, {1e-9, 2e-9}}), afm::InvalidArgument);
  const auto a = fr::fit_load_dependence({{0, 1e-9}, {1e-9, 1.2e-9}, {2e-9, 1.5e-9}});
  for (const auto& f : a.fits)
    if (f.model == fr::LoadModel::cos) {
      EXPECT_FALSE(f.converged);  // 3 points, 3 parameters
    }
}
