// Force-law kernels of afm/forces.hpp: closed-form values computed by hand.
#include <cmath>

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "afm/forces.hpp"

namespace f = afm::forces;

namespace {
constexpr double A = 0.111e-20;  // PC/PC in air, thesis Table A.1
constexpr double R = 10e-6;      // the thesis' 20 um particle
constexpr double D0 = 0.165e-9;
}  // namespace

TEST(DemForces, SmoothSphereWallPulloffIsDmt) {
  // A R / (6 D0^2) = 2 pi R W12 (thesis eqs. 3.2, 3.3): 1.11e-26 / (6 * 2.7225e-20) = 6.7952e-8 N.
  const double F = -f::mfix_vdw_sphere_wall_force(A, R, D0, D0, 100e-9, 0.0);
  const double hand = A * R / (6.0 * D0 * D0);
  EXPECT_NEAR(hand, 6.79522e-8, 1e-12);
  EXPECT_NEAR(F / hand, 1.0, 0.005);
  EXPECT_NEAR(F / (2.0 * f::kPi * R * f::work_of_adhesion(A, D0)), 1.0, 0.005);
  // The plateau inside the inner cut-off is the same constant.
  EXPECT_DOUBLE_EQ(f::mfix_vdw_sphere_wall_force(A, R, -5e-9, D0, 100e-9, 0.0),
                   f::mfix_vdw_sphere_wall_force(A, R, D0, D0, 100e-9, 0.0));
  // Continuous at D_in from above, zero beyond D_out.
  EXPECT_NEAR(f::mfix_vdw_sphere_wall_force(A, R, D0 * (1 + 1e-9), D0, 100e-9, 0.0) / -F, 1.0, 1e-8);
  EXPECT_EQ(f::mfix_vdw_sphere_wall_force(A, R, 100e-9, D0, 100e-9, 0.0), 0.0);
  // 1/D^2 law: at D = 2 nm, A R/(6 D^2) = 1.11e-26 / 2.4e-17 = 4.625e-10 N.
  EXPECT_NEAR(-f::mfix_vdw_sphere_wall_force(A, R, 2e-9, D0, 100e-9, 0.0), 4.625e-10, 1e-15);
}

TEST(DemForces, AsperityBracketAtThesisFractionIs0249) {
  // a = 0.332 R: a/(a+R) = 0.332/1.332 = 0.249249; 1/(1 + a/D0)^2 = (1.65e-10/3.32e-6)^2 ~ 2.5e-9.
  const double a = 0.332 * R;
  const double factor = f::mfix_vdw_sphere_wall_force(A, R, D0, D0, 100e-9, a) /
                        f::mfix_vdw_sphere_wall_force(A, R, D0, D0, 100e-9, 0.0);
  EXPECT_NEAR(factor, 0.249, 0.0005);
  EXPECT_NEAR(factor, 0.332 / 1.332, 1e-8);
  // The plain radius-fraction option side by side: factor = f = 0.332.
  const double rf = f::mfix_vdw_sphere_wall_force(A, f::contact_radius_fraction_radius(0.332, R), D0, D0, 100e-9, 0.0) /
                    f::mfix_vdw_sphere_wall_force(A, R, D0, D0, 100e-9, 0.0);
  EXPECT_NEAR(rf, 0.332, 1e-12);
  EXPECT_DOUBLE_EQ(f::asperity_bracket(0.0, R, 1e-9), 1.0);
}

TEST(DemForces, SphereSphereUsesMfixEquivalentRadius) {
  // Equal spheres: R_eq = 2 R R/(2R) = R; sphere-sphere plateau 2 pi gamma R_eq = half the wall value.
  EXPECT_DOUBLE_EQ(f::mfix_equivalent_radius(R, R), R);
  EXPECT_NEAR(f::mfix_equivalent_radius(1.0, 3.0), 1.5, 1e-15);
  const double pp = f::mfix_vdw_sphere_sphere_force(A, R, D0, D0, 100e-9, 0.0);
  const double pw = f::mfix_vdw_sphere_wall_force(A, R, D0, D0, 100e-9, 0.0);
  EXPECT_NEAR(pp / pw, 0.5, 1e-12);
  EXPECT_NEAR(-pp, 2 * f::kPi * f::surface_energy(A, D0) * R, 1e-20);
}

// The sphere-wall law is computed by the sphere-sphere kernel (doubled); it must give the
// values of its own formula, -A R/(6 D^2) [a/(a+R) + 1/(1+a/D)^2] between the cut-offs and
// -4 pi gamma R [a/(a+R) + 1/(1+a/D_in)^2] inside, bit for bit (as the expanded form that
// it replaced computed them), for every caller (DEM wall contacts, simulator, fits).
TEST(DemForces, SphereWallIsTwiceSphereSphereBitForBit) {
  const double D_out = 100e-9;
  for (double a : {0.0, 0.332 * R, 3.32e-6, 1e-9}) {
    for (double D : {-5e-9, 0.0, D0, 0.2e-9, 1e-9, 2e-9, 7.3e-9, 50e-9, 99.9e-9, 100e-9, 200e-9}) {
      const double wall = f::mfix_vdw_sphere_wall_force(A, R, D, D0, D_out, a);
      // the expanded sphere-wall form (before the merge)
      double expanded = 0.0;
      if (D >= D_out) {
        expanded = 0.0;
      } else if (D <= D0) {
        const double gamma = f::surface_energy(A, D0);
        expanded = -4.0 * f::kPi * gamma * R * f::asperity_bracket(a, R, D0);
      } else {
        const double c = a / (a + R);
        const double Da = D + a;
        expanded = -A * R / 6.0 * (c * Da * Da + D * D) / (D * D * Da * Da);
      }
      EXPECT_EQ(wall, expanded) << "a = " << a << ", D = " << D;
      EXPECT_EQ(wall, 2.0 * f::mfix_vdw_sphere_sphere_force(A, R, D, D0, D_out, a));
      // and the bracket form of the documentation, to rounding
      if (D > D0 && D < D_out) {
        EXPECT_NEAR(wall / (-A * R / (6.0 * D * D) * f::asperity_bracket(a, R, D)), 1.0, 1e-14);
      }
    }
  }
  // the same through ceres::Jet (value and derivative)
  using J = ceres::Jet<double, 1>;
  const J D(2e-9, 0);
  const J w = f::mfix_vdw_sphere_wall_force(J(A), J(R), D, J(D0), J(D_out), J(0.0));
  EXPECT_DOUBLE_EQ(w.a, f::mfix_vdw_sphere_wall_force(A, R, 2e-9, D0, D_out, 0.0));  // Jet divides its own way
  // d/dD of -A R/(6 D^2) = A R/(3 D^3) = 1.11e-26 / 2.4e-26 = 0.4625 N/m
  EXPECT_NEAR(w.v[0], 0.4625, 1e-12);
}

TEST(DemForces, DampingFromRestitution) {
  // m = 1e-11 kg, k = 1 N/m, e = 0.5: ln e = -0.693147; 2 sqrt(1e-11) 0.693147 / sqrt(pi^2 + 0.480453)
  // = 2 * 3.16228e-6 * 0.693147 / 3.21730 = 1.36260e-6 N s/m.
  EXPECT_NEAR(f::damping_from_restitution(1e-11, 1.0, 0.5), 1.36260e-6, 1e-10);
  EXPECT_EQ(f::damping_from_restitution(1e-11, 1.0, 1.0), 0.0);
  EXPECT_NEAR(f::effective_mass(2.0, 2.0), 1.0, 1e-15);
  EXPECT_NEAR(f::contact_duration(1e-11, 1.0), f::kPi * std::sqrt(1e-11), 1e-20);
}

TEST(DemForces, CoulombSlider) {
  EXPECT_DOUBLE_EQ(f::coulomb_slider_scale(0.1, 0.5, 1.0), 1.0);  // sticks: 0.1 <= 0.5
  EXPECT_DOUBLE_EQ(f::coulomb_slider_scale(2.0, 0.5, 1.0), 0.25);  // slides: capped to 0.5
  EXPECT_DOUBLE_EQ(f::coulomb_slider_scale(2.0, 0.5, -1.0), 0.25);  // |F_n|
}

TEST(DemForces, DebyeLengthAndDoubleLayer) {
  EXPECT_NEAR(f::debye_length_m(1.0), 0.304e-9, 1e-18);
  EXPECT_NEAR(f::debye_length_m(0.01), 3.04e-9, 1e-17);
  EXPECT_NEAR(f::debye_length_m(1e-4), 30.4e-9, 1e-16);
  // Far field of constant potential, equal psi: 4 pi eps eps0 kappa R psi^2 exp(-kappa D).
  const double L = 10e-9, psi = -0.05, eps = 78.5, D = 60e-9;
  const double far = 4 * f::kPi * eps * f::kVacuumPermittivity_F_per_m / L * R * psi * psi * std::exp(-D / L);
  EXPECT_NEAR(f::double_layer_constant_potential_force(R, D, L, psi, psi, eps) / far, 1.0, 5e-3);
  EXPECT_NEAR(f::double_layer_constant_charge_force(R, D, L, psi, psi, eps) / far, 1.0, 5e-3);
  // Equal potentials: 4 pi eps kappa R psi^2 x/(1+x) exactly (constant potential).
  const double x = std::exp(-1.0);
  const double exact = 4 * f::kPi * eps * f::kVacuumPermittivity_F_per_m / L * R * psi * psi * x / (1 + x);
  EXPECT_NEAR(f::double_layer_constant_potential_force(R, L, L, psi, psi, eps) / exact, 1.0, 1e-12);
  // Constant charge is the more repulsive at short range.
  EXPECT_GT(f::double_layer_constant_charge_force(R, 1e-9, L, psi, psi, eps),
            f::double_layer_constant_potential_force(R, 1e-9, L, psi, psi, eps));
}

TEST(DemForces, DoubleLayerLinearSuperposition) {
  // Hand-computed (Israelachvili eq. 14.36 with Derjaguin): kT/e = 1.380649e-23 * 298.15 /
  // 1.602176634e-19 = 0.0256926 V; tanh(0.05 / (4 * 0.0256926)) = 0.451451;
  // F = 64 pi 78.5 eps0 / 10 nm * 10 um * (0.0256926)^2 * 0.451451^2 * e^-1 = 6.91658e-9 N.
  const double L = 10e-9, eps = 78.5, T = 298.15;
  EXPECT_NEAR(f::double_layer_linear_superposition_force(R, L, L, 0.05, 0.05, eps, T), 6.91658e-9, 1e-13);
  // Opposite signs attract: tanh(-0.03 / (4 kT/e)) = -0.283926 -> F = -4.34948e-9 N.
  EXPECT_NEAR(f::double_layer_linear_superposition_force(R, L, L, 0.05, -0.03, eps, T), -4.34948e-9, 1e-13);
  // Small potentials: tanh(x) -> x, the far field of the constant-potential law,
  // 4 pi eps eps0 kappa R psi1 psi2 e^(-kappa D) (relative difference ~ x^2/3 = 1e-4 at 1 mV).
  const double psi = 1e-3, D = 60e-9;
  const double far = 4 * f::kPi * eps * f::kVacuumPermittivity_F_per_m / L * R * psi * psi * std::exp(-D / L);
  EXPECT_NEAR(f::double_layer_linear_superposition_force(R, D, L, psi, psi, eps, T) / far, 1.0, 2e-4);
  // Finite at contact (no divergence, unlike constant charge).
  EXPECT_TRUE(std::isfinite(f::double_layer_linear_superposition_force(R, 0.0, L, 0.3, 0.3, eps, T)));
}

TEST(DemForces, CapillaryBridge) {
  // At contact: -4 pi R gamma cos(theta) = -4 pi 1e-5 0.072 = -9.0478e-6 N.
  EXPECT_NEAR(f::capillary_bridge_force(R, 0.0, 0.072, 0.0, 1e-24), -9.04779e-6, 1e-10);
  const double V = 1e-24;  // rupture at (1 + 0)(1e-24)^(1/3) = 10 nm; (1 + pi/4) 10 nm at 90 deg
  EXPECT_NEAR(f::capillary_rupture_distance(V, 0.0), 10e-9, 1e-18);
  EXPECT_NEAR(f::capillary_rupture_distance(V, f::kPi / 2), (1 + f::kPi / 4) * 10e-9, 1e-18);
  EXPECT_EQ(f::capillary_bridge_force(R, 10e-9, 0.072, 0.0, V), 0.0);
  // h = -D + sqrt(D^2 + V/(pi R)) at D = 1 nm: V/(pi R) = 3.1831e-20, h = 1.7841e-10 -> F0/(1 + 5.605)
  const double h = -1e-9 + std::sqrt(1e-18 + V / (f::kPi * R));
  EXPECT_NEAR(f::capillary_bridge_force(R, 1e-9, 0.072, 0.0, V), -9.04779e-6 / (1 + 1e-9 / h), 1e-11);
}

TEST(DemForces, DragAndHertz) {
  // Stokes far field: 6 pi eta R = 6 pi 1e-3 1e-5 = 1.88496e-7 N s/m; near-wall term R/D.
  EXPECT_NEAR(f::sphere_drag_coefficient(1e-3, R, 0.0, 1.0), 1.88496e-7, 1e-12);
  EXPECT_NEAR(f::sphere_drag_coefficient(1e-3, R, 1e-6, 1.0), 1.88496e-7 * 11.0, 1e-11);
  EXPECT_NEAR(f::drag_force(2.0, 3.0), 6.0, 1e-15);
  // Hertz: (4/3) E* sqrt(R) d^1.5 with E* = 1 GPa, R = 1e-5, d = 1e-9: 4/3 * 1e9 * 3.16228e-3 * 3.16228e-14
  EXPECT_NEAR(f::hertz_force(1e9, R, 1e-9), 1.33333e-7, 1e-11);
  EXPECT_EQ(f::hertz_force(1e9, R, -1e-9), 0.0);
  EXPECT_NEAR(f::dmt_force(1e9, R, 0.0, 0.01), -2 * f::kPi * R * 0.01, 1e-18);
  EXPECT_NEAR(f::effective_modulus(2e9, 0.3, 2e9, 0.3), 1e9 / 0.91, 1.0);
}

TEST(DemForces, KernelsWorkWithCeresJet) {
  // dF/dD of the 1/D^2 branch = A R / (3 D^3), by forward-mode autodiff.
  using J = ceres::Jet<double, 1>;
  const J D(2e-9, 0);
  const J F = f::mfix_vdw_sphere_wall_force(J(A), J(R), D, J(D0), J(100e-9), J(0.0));
  EXPECT_NEAR(F.v[0] / (A * R / (3 * 8e-27)), 1.0, 1e-12);
  const J Fd = f::double_layer_constant_potential_force(J(R), J(20e-9, 0), J(10e-9), J(-0.05), J(-0.05), J(78.5));
  const double h = 1e-13;
  const double fd = (f::double_layer_constant_potential_force(R, 20e-9 + h, 10e-9, -0.05, -0.05, 78.5) -
                     f::double_layer_constant_potential_force(R, 20e-9 - h, 10e-9, -0.05, -0.05, 78.5)) /
                    (2 * h);
  EXPECT_NEAR(Fd.v[0] / fd, 1.0, 1e-5);
}
