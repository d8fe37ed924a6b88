// Contact kernels: DMT/JKR pull-off, Tabor and Maugis parameters, the exact Maugis-Dugdale
// coefficient against the values of methods.md, the tabulated and COS forms, the MD
// fixed point, and derivatives through ceres::Jet.
#include <gtest/gtest.h>

#include <cmath>

#include <ceres/jet.h>

#include "afm/contact.hpp"
#include "afm/error.hpp"
#include "afm/forces.hpp"

namespace c = afm::contact;
namespace f = afm::forces;

namespace {
constexpr double kPi = 3.14159265358979323846;
const double kEstarMicaSi3N4 = 1.0 / ((1 - 0.25 * 0.25) / 70.7e9 + (1 - 0.2 * 0.2) / 280e9);
}  // namespace

TEST(Contact, DmtAndJkrPulloffAreCPiRW) {
  // R = 20 nm, W = 0.05 J/m^2: DMT 2 pi R W = 6.2832e-9 N, JKR 1.5 pi R W = 4.7124e-9 N.
  EXPECT_NEAR(c::dmt_pulloff_force(20e-9, 0.05), 6.283185307e-9, 1e-17);
  EXPECT_NEAR(c::jkr_pulloff_force(20e-9, 0.05), 4.712388980e-9, 1e-17);
  EXPECT_DOUBLE_EQ(c::pulloff_force(1.75, 20e-9, 0.05), 1.75 * kPi * 20e-9 * 0.05);
}

TEST(Contact, HamakerFromPulloffIsEq35) {
  // Mica in air (Table 3.4): F = 0.485 N/m x 104.54 nm, R = 76.98 nm: A = 10.7588e-20 J.
  const double F = 0.485 * 104.54e-9;
  EXPECT_NEAR(c::hamaker_from_pulloff_force(F, 76.98e-9, 0.165e-9, 2.0) / 1e-20, 10.75884, 1e-5);
  EXPECT_NEAR(c::hamaker_from_pulloff_force(F, 76.98e-9, 0.165e-9, 1.5) / 1e-20, 14.34512, 1e-5);
  // Round trip through W: F = c pi R A/(12 pi D0^2).
  const double A = 3e-20, R = 30e-9, D0 = 0.165e-9;
  const double W = f::work_of_adhesion(A, D0);
  EXPECT_NEAR(c::hamaker_from_pulloff_force(c::dmt_pulloff_force(R, W), R, D0, 2.0), A, 1e-32);
}

TEST(Contact, TaborParameterBothConventions) {
  // Table 3.3, mica: A = 12.80e-20 J, R = 35 nm, E* (mica, Si3N4) = 59.92 GPa.
  EXPECT_NEAR(kEstarMicaSi3N4 / 1e9, 59.9203, 1e-4);
  const double thesis = c::tabor_parameter(12.8e-20, 35e-9, kEstarMicaSi3N4, 0.165e-9, c::TaborConvention::thesis);
  const double textbook =
      c::tabor_parameter(12.8e-20, 35e-9, kEstarMicaSi3N4, 0.165e-9, c::TaborConvention::work_of_adhesion);
  EXPECT_NEAR(thesis, 0.203584, 1e-5);
  EXPECT_NEAR(textbook, 0.323169, 1e-5);
  EXPECT_NEAR(textbook / thesis, std::cbrt(4.0), 1e-12);  // W = 2 gamma, mu ~ g^(2/3)
  EXPECT_NEAR(c::maugis_parameter(12.8e-20, 35e-9, kEstarMicaSi3N4, 0.165e-9), 1.157 * textbook, 1e-12);
}

TEST(Contact, RegimeRules) {
  EXPECT_EQ(c::regime_thesis_rule(0.2), c::Regime::dmt);
  EXPECT_EQ(c::regime_thesis_rule(2.0), c::Regime::maugis_dugdale);
  EXPECT_EQ(c::regime_thesis_rule(5.5), c::Regime::jkr);
  EXPECT_EQ(c::regime_johnson_greenwood(0.05), c::Regime::dmt);
  EXPECT_EQ(c::regime_johnson_greenwood(0.374), c::Regime::maugis_dugdale);
  EXPECT_EQ(c::regime_johnson_greenwood(6.0), c::Regime::jkr);
}

TEST(Contact, MaugisDugdaleExactCoefficientMatchesMethods) {
  // methods.md section 2 (Johnson & Greenwood 1997): within 0.1 %.
  const std::pair<double, double> ref[] = {{0.01, 1.998}, {0.1, 1.951}, {0.5, 1.718},
                                           {1.0, 1.601},  {2.0, 1.535}, {5.0, 1.506}};
  for (auto [lambda, cref] : ref) {
    const double cx = c::md_pulloff_coefficient(lambda);
    EXPECT_LT(std::abs(cx / cref - 1.0), 1e-3) << "lambda " << lambda << ": " << cx;
    // Four printed digits: the exact value rounds to the printed one.
    EXPECT_NEAR(cx, cref, 0.0006) << "lambda " << lambda;
  }
  // Limits: DMT and JKR.
  EXPECT_NEAR(c::md_pulloff_coefficient(1e-4), 2.0, 1e-3);
  EXPECT_NEAR(c::md_pulloff_coefficient(1e3), 1.5, 1e-3);
  EXPECT_THROW(c::md_pulloff_coefficient(0.0), afm::InvalidArgument);
  EXPECT_THROW(c::md_pulloff_coefficient(-1.0), afm::InvalidArgument);
}

TEST(Contact, TabulatedAndCosCoefficients) {
  for (double lambda = 1e-3; lambda < 500.0; lambda *= 1.37) {
    const double exact = c::md_pulloff_coefficient(lambda);
    EXPECT_NEAR(c::md_pulloff_coefficient_tabulated(lambda) / exact, 1.0, 1e-8) << lambda;
    // COS: within 1.7 % (Carpick, Ogletree & Salmeron 1999).
    EXPECT_LT(std::abs(c::cos_pulloff_coefficient(lambda) / exact - 1.0), 0.017) << lambda;
  }
  EXPECT_DOUBLE_EQ(c::cos_pulloff_coefficient(1e-9), 2.0 - 2.0 * 0.25 * 4.04 * std::pow(1e-9, 1.4) /
                                                              (4.04 * std::pow(1e-9, 1.4) + 1.0));
}

TEST(Contact, CoefficientDerivativeByJetMatchesFiniteDifference) {
  using J = ceres::Jet<double, 1>;
  for (double lambda : {0.05, 0.3, 1.0, 3.0}) {
    const J exact = c::md_pulloff_coefficient(J(lambda, 0));
    const double h = 1e-5 * lambda;
    const double fd = (c::md_pulloff_coefficient(lambda + h) - c::md_pulloff_coefficient(lambda - h)) / (2 * h);
    EXPECT_NEAR(exact.v[0], fd, 1e-5 * std::abs(fd) + 1e-8) << lambda;
    EXPECT_LT(exact.v[0], 0.0);  // c falls from 2 to 1.5
    double d = 0.0;
    c::md_pulloff_coefficient_tabulated(lambda, &d);
    EXPECT_NEAR(d, fd, 1e-5 * std::abs(fd) + 1e-8) << lambda;
  }
}

TEST(Contact, MaugisDugdaleFixedPointSatisfiesItsEquation) {
  // Mica in air: F = 50.70 nN, R = 76.98 nm.
  const double F = 0.485 * 104.54e-9, R = 76.98e-9, D0 = 0.165e-9;
  int it = 0;
  const double A = c::hamaker_maugis_dugdale(F, R, D0, kEstarMicaSi3N4, &it);
  const double lambda = c::maugis_parameter(A, R, kEstarMicaSi3N4, D0);
  const double cx = c::md_pulloff_coefficient(lambda);
  EXPECT_NEAR(c::pulloff_force(cx, R, f::work_of_adhesion(A, D0)) / F, 1.0, 1e-9);
  EXPECT_GT(A, c::hamaker_from_pulloff_force(F, R, D0, 2.0));
  EXPECT_LT(A, c::hamaker_from_pulloff_force(F, R, D0, 1.5));
  EXPECT_LT(it, 40);
  // Stiff limit: E* huge -> lambda -> 0 -> DMT.
  EXPECT_NEAR(c::hamaker_maugis_dugdale(F, R, D0, 1e16) / c::hamaker_from_pulloff_force(F, R, D0, 2.0), 1.0, 2e-3);
}

TEST(Contact, MaugisDugdaleFixedPointDerivativesByJet) {
  using J = ceres::Jet<double, 2>;
  const double F = 5e-8, R = 77e-9, D0 = 0.165e-9, E = kEstarMicaSi3N4;
  const J a = c::hamaker_maugis_dugdale(J(F, 0), J(R, 1), J(D0), J(E));
  const double hf = 1e-6 * F, hr = 1e-6 * R;
  const double dF = (c::hamaker_maugis_dugdale(F + hf, R, D0, E) - c::hamaker_maugis_dugdale(F - hf, R, D0, E)) / (2 * hf);
  const double dR = (c::hamaker_maugis_dugdale(F, R + hr, D0, E) - c::hamaker_maugis_dugdale(F, R - hr, D0, E)) / (2 * hr);
  EXPECT_NEAR(a.v[0] / dF, 1.0, 1e-5);
  EXPECT_NEAR(a.v[1] / dR, 1.0, 1e-5);
}

TEST(Contact, ParsesNames) {
  EXPECT_EQ(c::parse_model("md"), c::Model::maugis_dugdale);
  EXPECT_EQ(c::parse_tabor_convention("work-of-adhesion"), c::TaborConvention::work_of_adhesion);
  EXPECT_THROW(c::parse_model("hertz"), afm::InvalidArgument);
  EXPECT_THROW(c::parse_tabor_convention("x"), afm::InvalidArgument);
}
