// afm::fit against the independent generator of generator.hpp (its own closed forms and
// its own cantilever balance): E* within 1 % and W within 3 % at low noise, 95 % interval
// coverage over 200 noisy draws within 90..98 %, and the thesis' mica, silica and calcite
// (Table 3.3 moduli against Si3N4, Table 3.2 pull-off forces, Table 3.4 k and R) fitted
// back to their inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "afm/contact.hpp"
#include "afm/error.hpp"
#include "afm/figures.hpp"
#include "afm/fit.hpp"
#include "generator.hpp"

namespace {

using fitgen::Law;
using fitgen::Spec;

bool adhesive(Law l) { return l == Law::dmt || l == Law::jkr || l == Law::md; }

// md: lambda held at the generator's (the tied mode has its own test).
afm::fit::Options options_for(const Spec& s, afm::fit::Model m) {
  afm::fit::Options o;
  o.model = m;
  o.radius_m = s.R;
  o.half_angle_rad = s.alpha;
  if (m == afm::fit::Model::md) o.maugis_lambda = s.lambda;
  return o;
}

afm::fit::Model model_of(Law l) {
  switch (l) {
    case Law::sphere: return afm::fit::Model::sphere;
    case Law::cone: return afm::fit::Model::cone;
    case Law::pyramid: return afm::fit::Model::pyramid;
    case Law::dmt: return afm::fit::Model::dmt;
    case Law::jkr: return afm::fit::Model::jkr;
    case Law::md: return afm::fit::Model::md;
    default: return afm::fit::Model::hertz;
  }
}

// A cell-like sample for the indentation laws, a stiffer adhesive one for DMT/JKR/MD (MD in
// the transition, lambda = 0.5, pull-off coefficient 1.718).
Spec spec_for(Law l) {
  if (adhesive(l)) {
    Spec s = fitgen::adhesive_spec(l);
    s.lambda = 0.5;
    return s;
  }
  Spec s;
  s.law = l;
  return s;
}

// The branch data straight from the generator (baseline exact; approach: the contact point
// from the truth shifted by 5 % of the travel, so the fit has to find it). `clean` is the
// noiseless branch, computed once per test.
afm::fit::BranchData branch_of(const Spec& s, const fitgen::Branch& clean, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const bool adh = adhesive(s.law);
  fitgen::Branch b = clean;
  fitgen::add_noise(b, s.noise, rng);
  afm::fit::BranchData d;
  d.z_m = b.z;
  d.deflection_m = b.d;
  d.spring_constant_N_per_m = s.k;
  d.noise_m = s.noise;
  d.branch = adh ? afm::fit::Branch::retract : afm::fit::Branch::approach;
  d.contact_z_m = s.zc + 0.05 * s.z_after;
  if (adh) {
    // The last contact sample: the deepest dip of the noiseless curve.
    std::size_t end = 0;
    for (std::size_t i = 0; i < clean.d.size(); ++i)
      if (clean.d[i] < clean.d[end]) end = i;
    d.end_index = end;
    d.contact_z_m = b.z[end] - b.d[end];
  }
  return d;
}

fitgen::Branch clean_branch(const Spec& s) {
  return adhesive(s.law) ? fitgen::retract(s) : fitgen::approach(s);
}

afm::fit::BranchData branch_of(const Spec& s, std::uint64_t seed) { return branch_of(s, clean_branch(s), seed); }

class LowNoise : public ::testing::TestWithParam<Law> {};

TEST_P(LowNoise, EndToEndRecoversModulusAndWork) {
  Spec s = spec_for(GetParam());
  s.noise = adhesive(s.law) ? 0.02e-9 : 0.2e-9;
  const afm::ForceCurve c = fitgen::curve(s, 7);
  const afm::fit::Result r = afm::fit::fit_curve(c, options_for(s, model_of(s.law)));
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.reduced_modulus_Pa.value / s.Estar, 1.0, 0.01) << afm::fit::to_string(r.model);
  EXPECT_GT(r.reduced_modulus_Pa.u95, 0.0);
  if (s.W > 0) {
    ASSERT_TRUE(r.work_of_adhesion_J_per_m2);
    EXPECT_NEAR(r.work_of_adhesion_J_per_m2->value / s.W, 1.0, 0.03);
  } else {
    EXPECT_FALSE(r.work_of_adhesion_J_per_m2);
    EXPECT_NEAR(r.contact_point_z_m.value, s.zc, 0.01 * s.z_after);
  }
  // A rigid probe: E = (1 - nu^2) E*, nu = 0.5.
  EXPECT_NEAR(r.youngs_modulus_Pa.value, 0.75 * r.reduced_modulus_Pa.value, 1e-9 * s.Estar);
}

INSTANTIATE_TEST_SUITE_P(Laws, LowNoise,
                         ::testing::Values(Law::hertz, Law::sphere, Law::cone, Law::pyramid, Law::dmt, Law::jkr, Law::md));

class Coverage : public ::testing::TestWithParam<Law> {};

TEST_P(Coverage, NinetyFivePercentIntervalsCoverTheTruth) {
  Spec s = spec_for(GetParam());
  s.n = 400;
  const bool adh = adhesive(s.law);
  s.noise = adh ? 0.3e-9 : 3e-9;
  int covered_E = 0, covered_W = 0;
  const int draws = 200;
  const fitgen::Branch clean = clean_branch(s);
  for (int i = 0; i < draws; ++i) {
    const afm::fit::Result r = afm::fit::fit_branch(branch_of(s, clean, 1000 + i), options_for(s, model_of(s.law)));
    if (std::fabs(r.reduced_modulus_Pa.value - s.Estar) <= r.reduced_modulus_Pa.u95) ++covered_E;
    if (adh && std::fabs(r.work_of_adhesion_J_per_m2->value - s.W) <= r.work_of_adhesion_J_per_m2->u95) ++covered_W;
  }
  std::printf("coverage %s: E* %d/200, W %d/200\n", std::string(afm::fit::to_string(model_of(s.law))).c_str(),
              covered_E, covered_W);
  EXPECT_GE(covered_E, 180) << "E* coverage " << covered_E << "/200";
  EXPECT_LE(covered_E, 196) << "E* coverage " << covered_E << "/200";
  if (adh) {
    EXPECT_GE(covered_W, 180) << "W coverage " << covered_W << "/200";
    EXPECT_LE(covered_W, 196) << "W coverage " << covered_W << "/200";
  }
}

INSTANTIATE_TEST_SUITE_P(Laws, Coverage,
                         ::testing::Values(Law::hertz, Law::sphere, Law::cone, Law::pyramid, Law::dmt, Law::jkr, Law::md));

// Thesis Table 3.3 (E, nu of the sample and of Si3N4), Table 3.2 (pull-off force) and
// Table 3.4 (k, R): a DMT curve made by the generator with those inputs fits back to them.
struct ThesisMaterial {
  const char* name;
  double E_GPa, nu, force_nN, R_nm;
};

TEST(Thesis, MicaSilicaCalciteFitBackToTheirInputs) {
  const ThesisMaterial mats[] = {{"mica", 70.7, 0.25, 50.70, 76.98},
                                 {"silica", 72.4, 0.17, 14.66, 19.70},
                                 {"calcite", 75.0, 0.30, 10.19, 19.70}};
  for (const auto& m : mats) {
    // 1/E* = (1 - nu^2)/E + (1 - 0.2^2)/280 GPa, by hand here.
    const double Estar = 1.0 / ((1 - m.nu * m.nu) / (m.E_GPa * 1e9) + 0.96 / 280e9);
    Spec s;
    s.law = Law::dmt;
    s.Estar = Estar;
    s.R = m.R_nm * 1e-9;
    s.W = m.force_nN * 1e-9 / (2 * fitgen::kPi * s.R);  // DMT: F = 2 pi R W
    s.k = 0.485;
    s.zc = 200e-9;
    s.z_before = 150e-9;
    s.z_after = 60e-9;
    s.n = 1000;
    // A 0.485 N/m lever on a 60 GPa contact indents < 1 nm: only a curve with 1 pm noise
    // resolves E* (docs/contact.md "Limits").
    s.noise = 1e-12;
    afm::fit::Options o = options_for(s, afm::fit::Model::dmt);
    o.probe_youngs_modulus_Pa = 280e9;
    o.probe_poisson = 0.2;
    o.sample_poisson = m.nu;
    const afm::fit::Result r = afm::fit::fit_branch(branch_of(s, 3), o);
    EXPECT_NEAR(r.reduced_modulus_Pa.value / Estar, 1.0, 0.01) << m.name;
    EXPECT_NEAR(r.youngs_modulus_Pa.value / (m.E_GPa * 1e9), 1.0, 0.02) << m.name;
    ASSERT_TRUE(r.work_of_adhesion_J_per_m2);
    EXPECT_NEAR(r.work_of_adhesion_J_per_m2->value / s.W, 1.0, 0.03) << m.name;
    // The pull-off force back: 2 pi R W.
    EXPECT_NEAR(2 * fitgen::kPi * s.R * r.work_of_adhesion_J_per_m2->value / (m.force_nN * 1e-9), 1.0, 0.03);
    // A = 24 pi D0^2 gamma, gamma = W/2: mica's thesis DMT value 10.76e-20 J (Table 3.6)
    // uses R = 76.98 nm and F = 50.70 nN, so W = F/(2 pi R) gives the same A.
    ASSERT_TRUE(r.hamaker_from_work_J);
    const double A_hand = 24 * fitgen::kPi * 0.165e-9 * 0.165e-9 * s.W / 2;
    EXPECT_NEAR(r.hamaker_from_work_J->value / A_hand, 1.0, 0.03) << m.name;
    if (std::string(m.name) == "mica") {
      EXPECT_NEAR(A_hand / 1e-20, 10.76, 0.01);
    }
    ASSERT_TRUE(r.tabor_parameter);
    EXPECT_EQ(r.regime, "DMT") << m.name;  // thesis: mu_T ~ 0.2 for all three
  }
}

TEST(Kernels, ClosedFormLimits) {
  // Sneddon sphere -> Hertz for a << R; blunted cone = Hertz below b, -> cone far above.
  const double E = 1e6, R = 1e-6;
  EXPECT_NEAR(afm::contact::sneddon_sphere_force(E, R, 1e-10) / afm::forces::hertz_force(E, R, 1e-10), 1.0, 1e-3);
  const double al = 0.35, b = R * std::cos(al);
  const double d_small = 0.5 * b * b / R;
  EXPECT_NEAR(afm::contact::briscoe_blunted_cone_force(E, R, al, d_small) / afm::forces::hertz_force(E, R, d_small),
              1.0, 1e-9);
  const double d_big = 1e-3;  // a ~ 2 delta tan(alpha)/pi >> b: the cap's share is O(b/a)
  const double b_over_a = b / (2 * d_big * std::tan(al) / fitgen::kPi);
  EXPECT_NEAR(afm::contact::briscoe_blunted_cone_force(E, R, al, d_big) / afm::contact::sneddon_cone_force(E, al, d_big),
              1.0, 1.5 * b_over_a);
  EXPECT_GT(afm::contact::briscoe_blunted_cone_force(E, R, al, d_big), afm::contact::sneddon_cone_force(E, al, d_big));
  // JKR: zero force at a0^3 = 6 pi W R^2 / K (K = 4E*/3), delta there = a0^2/(3R).
  const double W = 0.05, a0 = std::cbrt(6 * fitgen::kPi * W * R * R / (4 * E / 3));
  EXPECT_NEAR(afm::contact::jkr_force(E, R, W, a0 * a0 / (3 * R)) / (1.5 * fitgen::kPi * R * W), 0.0, 1e-9);
  // Two-point method on exact JKR points: F_ad = 1.5 pi R W at a_c = a0 / 4^(1/3).
  const double ac = a0 / std::cbrt(4.0);
  const double d_ad = ac * ac / R - std::sqrt(2 * fitgen::kPi * W * ac / E);
  const auto tp = afm::contact::jkr_two_point(1.5 * fitgen::kPi * R * W, a0 * a0 / (3 * R) - d_ad, R);
  EXPECT_NEAR(tp.reduced_modulus_Pa / E, 1.0, 1e-9);
  EXPECT_NEAR(tp.work_of_adhesion_J_per_m2 / W, 1.0, 1e-12);
  // Dimitriadis, bonded, nu = 0.5: the printed coefficients 1.133, 1.283, 0.769, 0.0975.
  const double chi = 0.3, h = 1e-6, dl = chi * chi * h * h / R;
  const double printed = 1 + 1.133 * chi + 1.283 * chi * chi + 0.769 * chi * chi * chi + 0.0975 * std::pow(chi, 4);
  EXPECT_NEAR(afm::contact::dimitriadis_factor(R, dl, h, 0.5, true), printed, 2e-3);
}

TEST(FitErrors, MissingGeometryAndTooFewPoints) {
  Spec s = spec_for(Law::cone);
  afm::fit::Options o;
  o.model = afm::fit::Model::cone;  // no angle
  EXPECT_THROW(afm::fit::fit_branch(branch_of(s, 1), o), afm::InvalidArgument);
  o.half_angle_rad = s.alpha;
  o.max_indentation_m = 1e-15;
  EXPECT_THROW(afm::fit::fit_branch(branch_of(s, 1), o), afm::InvalidArgument);
}

TEST(FitAuto, ChoosesTheGeneratingLawByBic) {
  for (Law l : {Law::hertz, Law::cone}) {
    Spec s = spec_for(l);
    s.noise = 0.5e-9;
    afm::fit::Options o = options_for(s, afm::fit::Model::automatic);
    const afm::fit::Result r = afm::fit::fit_branch(branch_of(s, 11), o);
    EXPECT_EQ(r.model, model_of(l)) << r.model_reason;
    EXPECT_NE(r.model_reason.find("BIC"), std::string::npos);
    EXPECT_EQ(r.candidates.size(), 5u);
  }
}

}  // namespace

namespace {

// The JKR two-point method (--model jkr-two-point) on the independent generator's JKR
// retract (E* = 2 MPa, W = 20 mJ/m^2, R = 1 um, k = 0.5 N/m, 0.02 nm noise, samples 0.9 nm
// apart in z). Bounds: W within 2 %, E* within 4 % (measured: E* 1.0 % high, W 0.07 % low).
// Looser than the full fit's 1 % / 3 % because E* ~ |F_ad| Delta^(-3/2) rests on two points:
// Delta = u_0 - u_ad (about 126 nm here) is located from a parabola and a line through a few
// samples each; the force is flat at its minimum and not symmetric about it, so the vertex
// u_ad is off by about 1 nm (1.2 % of E* per nm).
TEST(JkrTwoPoint, GeneratorCurveGivesModulusAndWork) {
  Spec s = spec_for(Law::jkr);
  s.noise = 0.02e-9;
  const afm::ForceCurve c = fitgen::curve(s, 11);
  const afm::fit::Result r = afm::fit::fit_curve(c, options_for(s, afm::fit::Model::jkr_two_point));
  EXPECT_EQ(r.model, afm::fit::Model::jkr_two_point);
  EXPECT_EQ(r.branch, afm::fit::Branch::retract);
  EXPECT_NEAR(r.reduced_modulus_Pa.value / s.Estar, 1.0, 0.04);
  ASSERT_TRUE(r.work_of_adhesion_J_per_m2);
  EXPECT_NEAR(r.work_of_adhesion_J_per_m2->value / s.W, 1.0, 0.02);
  EXPECT_GT(r.reduced_modulus_Pa.u95, 0.0);
  EXPECT_GT(r.work_of_adhesion_J_per_m2->u95, 0.0);
  // The contact point from the JKR zero-load depth delta_0 = a0^2/(3R): the generator's z_c.
  EXPECT_NEAR(r.contact_point_z_m.value, s.zc, 5e-9);
  // Without adhesion there is no minimum-force point: a clear error, not a number.
  Spec h = spec_for(Law::dmt);
  h.W = 0.0;
  h.law = Law::hertz;
  afm::fit::BranchData b;
  const fitgen::Branch rb = fitgen::retract(h);
  b.z_m = rb.z;
  b.deflection_m = rb.d;
  b.spring_constant_N_per_m = h.k;
  b.branch = afm::fit::Branch::retract;
  EXPECT_THROW(afm::fit::fit_branch(b, options_for(h, afm::fit::Model::jkr_two_point)), afm::InvalidArgument);
}

}  // namespace

namespace {

// Maugis-Dugdale towards the ends of its range, on the generator's own MD retract
// (long-double bisection of the MD equations, not libafm's kernel). The MD fit returns its
// inputs (E* 1 %, W 3 %) at every lambda; the DMT (JKR) fit of the same curve must agree
// with it to the same 1 % / 3 % once lambda is near enough to the limit. MD reaches DMT only
// slowly: at lambda = 0.05 the DMT fit's E* is about 4 % low on this curve (the cohesive zone
// outside a still carries part of the adhesion), so the DMT agreement is required at
// lambda = 0.002 and the approach to it checked (the gap shrinks as lambda falls).
struct MdLimit {
  double lambda;
  afm::fit::Model limit;
  bool limit_agrees;  // the limit law's fit within 1 % (E*) and 3 % (W) of the MD fit
};

struct MdPair {
  afm::fit::Result md, limit;
};

MdPair fit_md_and_limit(double lambda, afm::fit::Model limit) {
  Spec s = fitgen::adhesive_spec(Law::md);
  s.lambda = lambda;
  s.noise = 0.02e-9;
  const afm::fit::BranchData b = branch_of(s, 5);
  MdPair p{afm::fit::fit_branch(b, options_for(s, afm::fit::Model::md)), afm::fit::fit_branch(b, options_for(s, limit))};
  std::printf("MD lambda %.3g: E* %.5g W %.5g; %s: E* %+.2f %% W %+.2f %%\n", lambda, p.md.reduced_modulus_Pa.value,
              p.md.work_of_adhesion_J_per_m2->value, std::string(afm::fit::to_string(limit)).c_str(),
              100 * (p.limit.reduced_modulus_Pa.value / p.md.reduced_modulus_Pa.value - 1),
              100 * (p.limit.work_of_adhesion_J_per_m2->value / p.md.work_of_adhesion_J_per_m2->value - 1));
  return p;
}

class MdLimits : public ::testing::TestWithParam<MdLimit> {};

TEST_P(MdLimits, MdFitRecoversInputsAndApproachesTheLimitLaw) {
  const MdLimit c = GetParam();
  const Spec s = fitgen::adhesive_spec(Law::md);
  const MdPair p = fit_md_and_limit(c.lambda, c.limit);
  ASSERT_TRUE(p.md.converged);
  EXPECT_NEAR(p.md.reduced_modulus_Pa.value / s.Estar, 1.0, 0.01);
  ASSERT_TRUE(p.md.work_of_adhesion_J_per_m2);
  EXPECT_NEAR(p.md.work_of_adhesion_J_per_m2->value / s.W, 1.0, 0.03);
  ASSERT_TRUE(p.md.maugis_lambda);
  EXPECT_DOUBLE_EQ(*p.md.maugis_lambda, c.lambda);
  if (c.limit_agrees) {
    EXPECT_NEAR(p.limit.reduced_modulus_Pa.value / p.md.reduced_modulus_Pa.value, 1.0, 0.01);
    EXPECT_NEAR(p.limit.work_of_adhesion_J_per_m2->value / p.md.work_of_adhesion_J_per_m2->value, 1.0, 0.03);
  }
}

INSTANTIATE_TEST_SUITE_P(Ends, MdLimits,
                         ::testing::Values(MdLimit{0.05, afm::fit::Model::dmt, false},
                                           MdLimit{0.002, afm::fit::Model::dmt, true},
                                           MdLimit{5.0, afm::fit::Model::jkr, true},
                                           MdLimit{20.0, afm::fit::Model::jkr, true}));

TEST(MdLimits, DmtGapShrinksAsLambdaFalls) {
  double prev = 1.0;
  for (double lambda : {0.05, 0.01, 0.002}) {
    const MdPair p = fit_md_and_limit(lambda, afm::fit::Model::dmt);
    const double gap = std::fabs(p.limit.reduced_modulus_Pa.value / p.md.reduced_modulus_Pa.value - 1);
    EXPECT_LT(gap, prev) << "lambda " << lambda;
    prev = gap;
  }
}

// The tied mode: lambda = 1.157 mu(W) from E*, W, R and D0 (Johnson & Greenwood 1997). The
// generator gets lambda from the same relation written by hand, mu = (R W^2/(E*^2 D0^3))^(1/3);
// with E* = 2 MPa, W = 20 mJ/m^2, R = 1 um, D0 = 53.6 nm gives lambda = 1.
TEST(MdTied, LambdaFromModulusWorkAndCutoff) {
  Spec s = fitgen::adhesive_spec(Law::md);
  const double D0 = 53.6e-9;
  s.lambda = 1.157 * std::cbrt(s.R * s.W * s.W / (s.Estar * s.Estar * D0 * D0 * D0));
  EXPECT_NEAR(s.lambda, 1.0, 0.01);
  s.noise = 0.02e-9;
  afm::fit::Options o = options_for(s, afm::fit::Model::md);
  o.maugis_lambda.reset();
  o.cutoff_m = D0;
  const afm::fit::Result r = afm::fit::fit_branch(branch_of(s, 9), o);
  ASSERT_TRUE(r.converged);
  EXPECT_NEAR(r.reduced_modulus_Pa.value / s.Estar, 1.0, 0.01);
  ASSERT_TRUE(r.work_of_adhesion_J_per_m2);
  EXPECT_NEAR(r.work_of_adhesion_J_per_m2->value / s.W, 1.0, 0.03);
  ASSERT_TRUE(r.maugis_lambda);
  EXPECT_NEAR(*r.maugis_lambda / s.lambda, 1.0, 0.02);
  // The regime is the thesis rule on mu_T formed with gamma = W/2: mu_T = (lambda / 1.157)
  // 2^(-2/3) = 0.545 < 1, "DMT", although the Johnson-Greenwood map puts lambda = 1 in MD.
  ASSERT_TRUE(r.tabor_parameter);
  EXPECT_NEAR(*r.tabor_parameter, s.lambda / 1.157 / std::cbrt(4.0), 0.01);
  EXPECT_EQ(r.regime, "DMT");
}

// --model auto on the retract compares dmt, jkr and md and says why.
TEST(MdAuto, RetractCandidatesIncludeMd) {
  Spec s = fitgen::adhesive_spec(Law::md);
  s.lambda = 0.5;
  s.noise = 0.02e-9;
  afm::fit::Options o = options_for(s, afm::fit::Model::automatic);
  o.maugis_lambda = s.lambda;
  const afm::fit::Result r = afm::fit::fit_branch(branch_of(s, 13), o);
  ASSERT_EQ(r.candidates.size(), 3u);
  EXPECT_EQ(r.candidates[2].model, afm::fit::Model::md);
  EXPECT_EQ(r.model, afm::fit::Model::md) << r.model_reason;
  EXPECT_NE(r.model_reason.find("md"), std::string::npos);
}

}  // namespace

namespace {

// The Dimitriadis bottom-effect option on a Hertz curve of a 4 um bonded layer (nu = 0.5,
// the generator's printed eq. 12 coefficients; chi = sqrt(R delta)/h up to 0.4 here): with
// --thickness the fit returns E* (1 %), without it E* comes out high (the layer's substrate
// stiffens the contact), so the correction is what recovers the input. libafm uses the
// general-nu eq. 11, whose chi^4 term at nu = 0.5 is -0.0975 where eq. 12 prints +0.0975
// (docs/contact.md): 0.3 % of the force at chi = 0.4, so the range stays there.
TEST(FitOptions, DimitriadisThicknessRecoversTheModulus) {
  Spec s = spec_for(Law::hertz);
  s.thickness = 4e-6;
  s.noise = 0.2e-9;
  const afm::fit::BranchData b = branch_of(s, 21);
  afm::fit::Options o = options_for(s, afm::fit::Model::hertz);
  const afm::fit::Result plain = afm::fit::fit_branch(b, o);
  o.thickness_m = s.thickness;
  const afm::fit::Result corrected = afm::fit::fit_branch(b, o);
  ASSERT_TRUE(corrected.converged);
  EXPECT_NEAR(corrected.reduced_modulus_Pa.value / s.Estar, 1.0, 0.01);
  const double chi = std::sqrt(s.R * corrected.max_indentation_m) / s.thickness;
  EXPECT_GT(chi, 0.35);  // the correction is large in this range (factor 1.7 at chi = 0.4)
  EXPECT_GT(plain.reduced_modulus_Pa.value / s.Estar, 1.0 + 0.01) << "uncorrected E* not high";
  std::printf("Dimitriadis: chi_max %.2f, E*/input corrected %.4f, uncorrected %.4f\n", chi,
              corrected.reduced_modulus_Pa.value / s.Estar, plain.reduced_modulus_Pa.value / s.Estar);
}

// The fit range by depth and by force fraction: the fitted samples stay in the range (the
// range is taken from the initial contact point, 5 % of the travel past the true one), and
// E* is still the input.
TEST(FitOptions, RangeByDepthAndForceFraction) {
  Spec s = spec_for(Law::hertz);
  s.noise = 0.2e-9;
  const afm::fit::BranchData b = branch_of(s, 23);
  afm::fit::Options o = options_for(s, afm::fit::Model::hertz);
  const afm::fit::Result full = afm::fit::fit_branch(b, o);
  o.max_indentation_m = 0.3e-6;
  const afm::fit::Result depth = afm::fit::fit_branch(b, o);
  EXPECT_NEAR(depth.reduced_modulus_Pa.value / s.Estar, 1.0, 0.01);
  EXPECT_LE(depth.max_indentation_m, 0.3e-6 + (b.contact_z_m - s.zc) + 1e-9);
  EXPECT_LT(depth.points, full.points);
  o.max_indentation_m.reset();
  o.max_force_fraction = 0.5;
  const afm::fit::Result frac = afm::fit::fit_branch(b, o);
  EXPECT_NEAR(frac.reduced_modulus_Pa.value / s.Estar, 1.0, 0.01);
  double fmax = 0.0, fmax_fit = 0.0;
  for (std::size_t i = 0; i < b.z_m.size(); ++i) {
    fmax = std::max(fmax, b.deflection_m[i]);
    if (b.z_m[i] <= frac.fit_z_hi_m) fmax_fit = std::max(fmax_fit, b.deflection_m[i]);
  }
  EXPECT_LE(fmax_fit, 0.5 * fmax);
  EXPECT_GT(fmax_fit, 0.45 * fmax);  // the range reaches its bound (samples 2.5 nm apart in z)
  EXPECT_LT(frac.points, full.points);
}

// A work-of-adhesion map (afm plot map --quantity work-of-adhesion) of four generator DMT
// curves on a 2 x 2 grid: each cell is the W of fit_curve on that curve, and within 3 % of
// the generator's W.
TEST(FitMaps, WorkOfAdhesionCellsAreTheFittedWork) {
  Spec s = spec_for(Law::dmt);
  s.noise = 0.02e-9;
  afm::figures::ForceMapBuilder map(afm::figures::MapQuantity::work_of_adhesion);
  afm::fit::Options o = options_for(s, afm::fit::Model::dmt);
  map.set_fit_options(o);
  std::vector<double> fitted;
  for (std::size_t i = 0; i < 4; ++i) {
    afm::ForceCurve c = fitgen::curve(s, 60 + i);
    afm::GridPosition g;
    g.index = i;
    g.ix = i % 2;
    g.iy = i / 2;
    g.nx = 2;
    g.ny = 2;
    c.meta.grid = g;
    fitted.push_back(afm::fit::fit_curve(c, o).work_of_adhesion_J_per_m2->value);
    map.add(c);
  }
  EXPECT_EQ(map.failed(), 0u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(map.value(i % 2, i / 2) / fitted[i], 1.0, 1e-9);
    EXPECT_NEAR(fitted[i] / s.W, 1.0, 0.03);
  }
}

}  // namespace
