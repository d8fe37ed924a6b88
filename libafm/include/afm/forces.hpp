// Force laws and contact kernels shared by analysis, fitting, the quasi-static simulator
// and the DEM solver: one stateless templated implementation each (usable with ceres::Jet
// for automatic differentiation). SI units throughout.
#pragma once

#include <cmath>

namespace afm::forces {

inline constexpr double kPi = 3.14159265358979323846;
/// Israelachvili's cut-off distance D0 = 0.165 nm (Intermolecular and Surface Forces).
inline constexpr double kDefaultCutoff_m = 0.165e-9;

/// Work of adhesion from the Hamaker constant, W12 = A12 / (12 pi D0^2)
/// (Israelachvili; thesis eq. 3.3).
template <class T>
T work_of_adhesion(const T& hamaker_J, const T& cutoff_m) {
  return hamaker_J / (12.0 * kPi * cutoff_m * cutoff_m);
}

/// Surface energy gamma = A / (24 pi D0^2) = W12 / 2 (thesis Table 3.3 convention; the
/// MFiX cohesion model's gamma).
template <class T>
T surface_energy(const T& hamaker_J, const T& cutoff_m) {
  return hamaker_J / (24.0 * kPi * cutoff_m * cutoff_m);
}

/// Effective (reduced) modulus, 1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2 (Johnson 1985,
/// Contact Mechanics, eq. 4.22; thesis eq. 3.4).
template <class T>
T effective_modulus(const T& E1_Pa, const T& nu1, const T& E2_Pa, const T& nu2) {
  return 1.0 / ((1.0 - nu1 * nu1) / E1_Pa + (1.0 - nu2 * nu2) / E2_Pa);
}

/// Young's modulus of the sample from the reduced modulus E* of a contact with a probe of
/// modulus E_p and Poisson ratio nu_p: effective_modulus solved for the sample,
/// E_s = (1 - nu_s^2) / (1/E* - (1 - nu_p^2)/E_p) (Johnson 1985, eq. 4.22). A rigid probe
/// is E_p = infinity (then E_s = (1 - nu_s^2) E*). Not positive when the probe is softer
/// than E* allows (1/E* <= (1 - nu_p^2)/E_p).
template <class T>
T sample_modulus_from_reduced(const T& reduced_modulus_Pa, const T& nu_sample, const T& probe_E_Pa,
                              const T& probe_nu) {
  return (1.0 - nu_sample * nu_sample) /
         (1.0 / reduced_modulus_Pa - (1.0 - probe_nu * probe_nu) / probe_E_Pa);
}

/// Hamaker constant from the work of adhesion, A = 12 pi D0^2 W = 24 pi D0^2 gamma with
/// gamma = W/2 (work_of_adhesion and surface_energy solved for A; thesis eq. 3.3).
template <class T>
T hamaker_from_work_of_adhesion(const T& work_of_adhesion_J_per_m2, const T& cutoff_m) {
  return 12.0 * kPi * cutoff_m * cutoff_m * work_of_adhesion_J_per_m2;
}

// ---------------------------------------------------------------------------------------
// Pair-force kernels. Sign convention for every force below: the scalar force along the
// surface normal, positive = repulsive (pushes the bodies apart), negative = attractive.
// Gap D is the surface-to-surface distance (negative = overlap). Stateless templates:
// the DEM solver, the quasi-static simulator and fitters (ceres::Jet) share them.
// ---------------------------------------------------------------------------------------

/// Equivalent radius of two spheres as MFiX uses it in its cohesion model,
/// R_eq = 2 R_i R_j / (R_i + R_j) (MFiX DEM cohesion, calc_cohesive_force; thesis eq. 5.9).
/// Note: this is twice the "reduced radius" R_i R_j / (R_i + R_j).
template <class T>
T mfix_equivalent_radius(const T& R_i_m, const T& R_j_m) {
  return 2.0 * R_i_m * R_j_m / (R_i_m + R_j_m);
}

/// Rabinovich asperity bracket, [a/(a + R) + 1/(1 + a/D)^2] (Rabinovich et al., J.
/// Colloid Interface Sci. 232 (2000) 10, modified Rumpf model; MFiX uses it with
/// a = ASPERITIES; methods.md section 4). a = 0 gives 1 (smooth sphere).
template <class T>
T asperity_bracket(const T& asperity_radius_m, const T& R_m, const T& D_m) {
  const T ratio = asperity_radius_m / D_m;
  return asperity_radius_m / (asperity_radius_m + R_m) + 1.0 / ((1.0 + ratio) * (1.0 + ratio));
}

/// MFiX van der Waals cohesion between two spheres (MFiX soft-sphere DEM, Van der Waals
/// model as in calc_cohesive_force; Hamaker 1937; thesis eqs. 5.8-5.10 as pinned by
/// methods.md section 6), signed (attraction negative). R_eq from
/// mfix_equivalent_radius, a the asperity radius (0 = smooth):
///   D_in < D < D_out: F = -A R_eq / (12 D^2) [a/(a+R_eq) + 1/(1 + a/D)^2]
///   D <= D_in:        F = -2 pi gamma R_eq [a/(a+R_eq) + 1/(1 + a/D_in)^2],
///                     gamma = surface_energy(A, D_in) (the two agree at D = D_in)
///   D >= D_out:       F = 0
template <class T>
T mfix_vdw_sphere_sphere_force(const T& hamaker_J, const T& R_eq_m, const T& D_m,
                               const T& inner_cutoff_m, const T& outer_cutoff_m,
                               const T& asperity_radius_m) {
  if (D_m >= outer_cutoff_m) return T(0.0);
  if (D_m <= inner_cutoff_m) {
    const T gamma = surface_energy(hamaker_J, inner_cutoff_m);
    return -2.0 * kPi * gamma * R_eq_m * asperity_bracket(asperity_radius_m, R_eq_m, inner_cutoff_m);
  }
  // Same as -A R_eq/(12 D^2) * asperity_bracket(a, R_eq, D), written with one division:
  // [a/(a+R)]/D^2 + 1/(D+a)^2 = (c (D+a)^2 + D^2) / (D^2 (D+a)^2), c = a/(a+R).
  const T c = asperity_radius_m / (asperity_radius_m + R_eq_m);
  const T Da = D_m + asperity_radius_m;
  return -hamaker_J * R_eq_m / 12.0 * (c * Da * Da + D_m * D_m) / (D_m * D_m * Da * Da);
}

/// MFiX van der Waals cohesion between a sphere of radius R and a plane wall (same
/// source; methods.md section 6), signed (attraction negative):
///   D_in < D < D_out: F = -A R / (6 D^2) [a/(a+R) + 1/(1 + a/D)^2]
///   D <= D_in:        F = -4 pi gamma R [a/(a+R) + 1/(1 + a/D_in)^2]
///   D >= D_out:       F = 0.
/// This is exactly twice the sphere-sphere law above with R_eq = R (every branch: A R/6 =
/// 2 A R/12, 4 pi gamma R = 2 x 2 pi gamma R, the same bracket), so it is computed by it;
/// doubling is exact in floating point, so the values are bit-identical to the expanded
/// form. With a = 0 the maximum attraction is A R/(6 D_in^2) = 2 pi R W12 (DMT pull-off,
/// Derjaguin, Muller & Toporov 1975; thesis eqs. 3.2, 3.3).
template <class T>
T mfix_vdw_sphere_wall_force(const T& hamaker_J, const T& R_m, const T& D_m,
                             const T& inner_cutoff_m, const T& outer_cutoff_m,
                             const T& asperity_radius_m) {
  return 2.0 * mfix_vdw_sphere_sphere_force(hamaker_J, R_m, D_m, inner_cutoff_m, outer_cutoff_m,
                                            asperity_radius_m);
}

/// The plain "contact radius fraction" alternative to the asperity bracket, side by side:
/// the sphere is replaced by a cap of radius f R (thesis section 5.3.1: "contact radius =
/// 33.2 % of the particle radius"), so every vdW force above scales by f (pull-off
/// f A R/(6 D_in^2)). With the bracket and a = f R the factor is instead
/// f/(f + 1) + 1/(1 + f R/D_in)^2, i.e. 0.249 for f = 0.332 (wall, R >> D_in): the
/// bracket's long-range term is nearly gone and only the asperity term remains.
template <class T>
T contact_radius_fraction_radius(const T& fraction, const T& R_m) {
  return fraction * R_m;
}

/// Normal damping coefficient of the linear spring-dashpot from the coefficient of
/// restitution e (Cundall & Strack 1979; MFiX DES_EN_INPUT; thesis eq. 5.5):
/// eta_n = 2 sqrt(m_eff k_n) |ln e| / sqrt(pi^2 + ln^2 e), m_eff = m_i m_j/(m_i + m_j).
/// e = 1 gives 0; e must be in (0, 1].
template <class T>
T damping_from_restitution(const T& m_eff_kg, const T& k_n_N_per_m, const T& restitution) {
  using std::abs;
  using std::log;
  using std::sqrt;
  const T ln_e = log(restitution);
  return 2.0 * sqrt(m_eff_kg * k_n_N_per_m) * abs(ln_e) / sqrt(kPi * kPi + ln_e * ln_e);
}

/// Reduced mass m_i m_j / (m_i + m_j); a wall (infinite mass) gives m_i.
template <class T>
T effective_mass(const T& m_i_kg, const T& m_j_kg) {
  return m_i_kg * m_j_kg / (m_i_kg + m_j_kg);
}

/// Linear spring-dashpot normal force (Cundall & Strack 1979; thesis eq. 5.2):
/// F_n = k_n delta_n + eta_n d(delta_n)/dt, overlap delta_n = R_i + R_j - |X_j - X_i|
/// (positive in contact), repulsion positive. Not clipped at zero (MFiX does not clip).
template <class T>
T linear_spring_dashpot_force(const T& k_n_N_per_m, const T& eta_n_N_s_per_m, const T& overlap_m,
                              const T& overlap_rate_m_per_s) {
  return k_n_N_per_m * overlap_m + eta_n_N_s_per_m * overlap_rate_m_per_s;
}

/// Mass of a solid sphere, m = rho (4/3) pi R^3 (the DEM particles and the AFM tip
/// particle; thesis section 5.3.1).
template <class T>
T sphere_mass(const T& density_kg_per_m3, const T& R_m) {
  return density_kg_per_m3 * 4.0 / 3.0 * kPi * R_m * R_m * R_m;
}

/// Duration of an undamped linear-spring contact, t_c = pi sqrt(m_eff / k_n) (half the
/// oscillation period; the scale the DEM time step must resolve, MFiX recommends
/// dt <= t_c / 50).
template <class T>
T contact_duration(const T& m_eff_kg, const T& k_n_N_per_m) {
  using std::sqrt;
  return kPi * sqrt(m_eff_kg / k_n_N_per_m);
}

/// Tangential spring with a Coulomb slider (Cundall & Strack 1979; thesis eqs. 5.3-5.4),
/// for one component: trial force F_t = -k_t xi - eta_t v_t, capped to |F_t| <= mu |F_n|.
/// Returns the factor (<= 1) by which the trial force vector (magnitude `trial_N`) is
/// scaled so that it sits on the Coulomb limit; 1 when it sticks.
template <class T>
T coulomb_slider_scale(const T& trial_N, const T& friction_coefficient, const T& normal_N) {
  using std::abs;
  const T limit = friction_coefficient * abs(normal_N);
  if (trial_N <= limit || trial_N == T(0.0)) return T(1.0);
  return limit / trial_N;
}

/// Hertz elastic sphere-plane (or sphere-sphere with the reduced radius) contact force,
/// F = (4/3) E* sqrt(R) delta^(3/2), delta > 0 the overlap (Hertz 1882; Johnson 1985,
/// Contact Mechanics eq. 4.23). E* from effective_modulus. 0 when not overlapping.
template <class T>
T hertz_force(const T& reduced_modulus_Pa, const T& R_m, const T& overlap_m) {
  using std::sqrt;
  if (overlap_m <= T(0.0)) return T(0.0);
  return 4.0 / 3.0 * reduced_modulus_Pa * sqrt(R_m) * overlap_m * sqrt(overlap_m);
}

/// Contact stiffness of the Hertz contact, dF/d(delta) = 2 E* sqrt(R delta).
template <class T>
T hertz_stiffness(const T& reduced_modulus_Pa, const T& R_m, const T& overlap_m) {
  using std::sqrt;
  if (overlap_m <= T(0.0)) return T(0.0);
  return 2.0 * reduced_modulus_Pa * sqrt(R_m * overlap_m);
}

/// DMT contact force: Hertz plus the constant adhesion 2 pi R W12 in contact
/// (Derjaguin, Muller & Toporov, J. Colloid Interface Sci. 53 (1975) 314; thesis eq. 3.2).
/// Only in contact (overlap >= 0); the pull-off at zero overlap is -2 pi R W12.
template <class T>
T dmt_force(const T& reduced_modulus_Pa, const T& R_m, const T& overlap_m,
            const T& work_of_adhesion_J_per_m2) {
  return hertz_force(reduced_modulus_Pa, R_m, overlap_m) - 2.0 * kPi * R_m * work_of_adhesion_J_per_m2;
}

/// Vacuum permittivity [F/m] (CODATA 2018).
inline constexpr double kVacuumPermittivity_F_per_m = 8.8541878128e-12;

/// Debye length of a 1:1 electrolyte in water at 25 C from the ionic strength in mol/L:
/// kappa^-1 = 0.304 nm / sqrt(I[M]) (Israelachvili, Intermolecular and Surface Forces,
/// 3rd ed., eq. 14.37; methods.md section 7).
template <class T>
T debye_length_m(const T& ionic_strength_mol_per_L) {
  using std::sqrt;
  return 0.304e-9 / sqrt(ionic_strength_mol_per_L);
}

/// Electrical double layer, sphere-plane, constant surface potential, Derjaguin
/// approximation (Hogg, Healy & Fuerstenau, Trans. Faraday Soc. 62 (1966) 1638):
/// F = 2 pi eps eps0 kappa R [2 psi1 psi2 e^(-kappa D) - (psi1^2 + psi2^2) e^(-2 kappa D)]
///     / (1 - e^(-2 kappa D)),  kappa = 1/Debye length. Repulsive for like potentials at
/// large D; finite (attractive for unequal potentials) as D -> 0.
template <class T>
T double_layer_constant_potential_force(const T& R_m, const T& D_m, const T& debye_length_m,
                                        const T& psi1_V, const T& psi2_V,
                                        const T& relative_permittivity) {
  using std::exp;
  const T kappa = 1.0 / debye_length_m;
  const T x = exp(-kappa * D_m);
  const T pre = 2.0 * kPi * relative_permittivity * kVacuumPermittivity_F_per_m * kappa * R_m;
  return pre * (2.0 * psi1_V * psi2_V * x - (psi1_V * psi1_V + psi2_V * psi2_V) * x * x) / (1.0 - x * x);
}

/// Electrical double layer, sphere-plane, constant surface charge (psi = potentials at
/// infinite separation), Derjaguin approximation (Usui, J. Colloid Interface Sci. 44
/// (1973) 107; the constant-charge counterpart of Hogg-Healy-Fuerstenau):
/// F = 2 pi eps eps0 kappa R [2 psi1 psi2 e^(-kappa D) + (psi1^2 + psi2^2) e^(-2 kappa D)]
///     / (1 - e^(-2 kappa D)). Diverges (repulsive) as D -> 0.
template <class T>
T double_layer_constant_charge_force(const T& R_m, const T& D_m, const T& debye_length_m,
                                     const T& psi1_V, const T& psi2_V,
                                     const T& relative_permittivity) {
  using std::exp;
  const T kappa = 1.0 / debye_length_m;
  const T x = exp(-kappa * D_m);
  const T pre = 2.0 * kPi * relative_permittivity * kVacuumPermittivity_F_per_m * kappa * R_m;
  return pre * (2.0 * psi1_V * psi2_V * x + (psi1_V * psi1_V + psi2_V * psi2_V) * x * x) / (1.0 - x * x);
}

/// Electrical double layer, sphere-plane, linear superposition approximation (weak overlap
/// of the two Gouy-Chapman layers; Bell, Levine & McCartney, J. Colloid Interface Sci. 33
/// (1970) 335; Israelachvili, Intermolecular and Surface Forces, 3rd ed., eq. 14.36 with the
/// Derjaguin approximation F = 2 pi R W(D)): F = 64 pi eps eps0 kappa R (kT/e)^2
/// tanh(e psi1 / 4kT) tanh(e psi2 / 4kT) e^(-kappa D), 1:1 electrolyte. Equals the far field of
/// the constant-potential law for small potentials; saturates above ~100 mV and stays finite
/// as D -> 0.
template <class T>
T double_layer_linear_superposition_force(const T& R_m, const T& D_m, const T& debye_length_m, const T& psi1_V,
                                          const T& psi2_V, const T& relative_permittivity, const T& temperature_K) {
  using std::exp;
  using std::tanh;
  constexpr double kB = 1.380649e-23;   // J/K (SI 2019, exact)
  constexpr double qe = 1.602176634e-19;  // C (SI 2019, exact)
  const T kappa = 1.0 / debye_length_m;
  const T thermal_V = kB * temperature_K / qe;
  const T pre = 64.0 * kPi * relative_permittivity * kVacuumPermittivity_F_per_m * kappa * R_m * thermal_V * thermal_V;
  return pre * tanh(psi1_V / (4.0 * thermal_V)) * tanh(psi2_V / (4.0 * thermal_V)) * exp(-kappa * D_m);
}

/// Rupture distance of a liquid bridge of volume V, D_rupt = (1 + theta/2) V^(1/3)
/// (Lian, Thornton & Adams, J. Colloid Interface Sci. 161 (1993) 138), theta in rad.
template <class T>
T capillary_rupture_distance(const T& volume_m3, const T& contact_angle_rad) {
  using std::cbrt;
  return (1.0 + 0.5 * contact_angle_rad) * cbrt(volume_m3);
}

/// Capillary bridge (meniscus) force, sphere-plane, constant liquid volume, Derjaguin
/// approximation (Rabinovich, Esayanur & Moudgil, Langmuir 21 (2005) 10992, without the
/// small surface-tension term): F = -4 pi R gamma_L cos(theta) / (1 + D/h), with the
/// immersion depth h = -D + sqrt(D^2 + V/(pi R)) from the bridge volume V (so F(0) =
/// -4 pi R gamma_L cos theta, Israelachvili's meniscus force). Zero beyond the rupture
/// distance; in contact (D <= 0) the D = 0 value.
template <class T>
T capillary_bridge_force(const T& R_m, const T& D_m, const T& surface_tension_N_per_m,
                         const T& contact_angle_rad, const T& volume_m3) {
  using std::cos;
  using std::sqrt;
  if (D_m >= capillary_rupture_distance(volume_m3, contact_angle_rad)) return T(0.0);
  const T F0 = -4.0 * kPi * R_m * surface_tension_N_per_m * cos(contact_angle_rad);
  if (D_m <= T(0.0)) return F0;
  const T h = -D_m + sqrt(D_m * D_m + volume_m3 / (kPi * R_m));
  return F0 / (1.0 + D_m / h);
}

/// Kelvin radius of a water meniscus at relative humidity RH (0..1) and temperature T:
/// r_K = gamma V_m / (R_gas T ln(1/RH)), 0.54 nm / ln(1/RH) at 20 C (Israelachvili,
/// Intermolecular and Surface Forces, 3rd ed., section 17.9); the 0.54 nm is scaled by
/// 293.15 K / T (the temperature dependence of gamma V_m is left out).
template <class T>
T kelvin_radius_m(const T& relative_humidity, const T& temperature_K) {
  using std::log;
  return 0.54e-9 * (293.15 / temperature_K) / log(1.0 / relative_humidity);
}

/// Capillary meniscus at constant Kelvin radius (meniscus in equilibrium with the vapour,
/// Orr, Scriven & Rivas 1975 / Marmur 1993 type), sphere-plane, Derjaguin approximation:
/// the Laplace pressure gamma/r_K on the wetted area 2 pi R (2 r_K cos theta - D), i.e.
/// F = -4 pi R gamma cos(theta) (1 - D / (2 r_K cos theta)) for 0 < D < 2 r_K cos theta
/// (Fisher & Israelachvili 1981; Israelachvili, Intermolecular and Surface Forces, 3rd ed.,
/// section 17.9), the full -4 pi R gamma cos(theta) in contact, 0 beyond.
template <class T>
T capillary_kelvin_force(const T& R_m, const T& D_m, const T& surface_tension_N_per_m,
                         const T& contact_angle_rad, const T& kelvin_radius_m) {
  using std::cos;
  const T c = cos(contact_angle_rad);
  const T F0 = -4.0 * kPi * R_m * surface_tension_N_per_m * c;
  if (D_m <= T(0.0)) return F0;
  const T rupture = 2.0 * kelvin_radius_m * c;
  if (D_m >= rupture) return T(0.0);
  return F0 * (1.0 - D_m / rupture);
}

/// Empirical capillary decay to a rupture distance: linear, F = -F0 (1 - D/D_r) for
/// 0 < D < D_r (Xiao & Qian 2000, Langmuir 16, 8153: the force falls about linearly with
/// the extension of the neck), -F0 in contact, 0 beyond.
template <class T>
T capillary_linear_force(const T& D_m, const T& amplitude_N, const T& rupture_m) {
  if (D_m <= T(0.0)) return -amplitude_N;
  if (D_m >= rupture_m) return T(0.0);
  return -amplitude_N * (1.0 - D_m / rupture_m);
}

/// Empirical capillary decay, exponential: F = -F0 exp(-D/lambda) for D > 0, -F0 in
/// contact (a neck thinning with distance; the tail form of e.g. Butt & Kappl 2009, Adv.
/// Colloid Interface Sci. 146, 48, fitted to AFM retract curves).
template <class T>
T capillary_exponential_force(const T& D_m, const T& amplitude_N, const T& decay_length_m) {
  using std::exp;
  if (D_m <= T(0.0)) return -amplitude_N;
  return -amplitude_N * exp(-D_m / decay_length_m);
}

/// Hydrodynamic drag coefficient of a sphere of radius R at gap D from a plane, moving
/// normal to it: b = 6 pi eta R (c + R/D) (Stokes 1851 far field times the drag
/// coefficient c that lumps the cantilever body; Reynolds lubrication 6 pi eta R^2/D near
/// the wall, Brenner 1961 / Chan & Horn 1985). D <= 0 or infinite D drops the wall term.
template <class T>
T sphere_drag_coefficient(const T& viscosity_Pa_s, const T& R_m, const T& D_m, const T& drag_coefficient) {
  const T wall = D_m > T(0.0) ? R_m / D_m : T(0.0);
  return 6.0 * kPi * viscosity_Pa_s * R_m * (drag_coefficient + wall);
}

/// Reynolds lubrication drag coefficient of a sphere of radius R_w at gap D from a plane,
/// b = 6 pi eta R_w^2 / D (Reynolds 1886; Chan & Horn 1985); 0 for D <= 0. With R_w the
/// tip radius it is the wall term of sphere_drag_coefficient; a larger effective R_w
/// stands for the squeeze film under the cantilever body near the surface.
/// With an offset h > 0 the gap is D + h (D clamped at 0): a slip length or the height
/// of the lever's squeeze film above the tip apex keeps the term finite at contact
/// (an empirical form; it tends to the Reynolds law for D >> h).
template <class T>
T reynolds_drag_coefficient(const T& viscosity_Pa_s, const T& wall_radius_m, const T& D_m,
                            const T& offset_m = T(0.0)) {
  const T gap = (D_m > T(0.0) ? D_m : T(0.0)) + offset_m;
  if (!(gap > T(0.0))) return T(0.0);
  return 6.0 * kPi * viscosity_Pa_s * wall_radius_m * wall_radius_m / gap;
}

/// Drag force on the tip, F = b v with v the tip velocity toward the sample (positive on
/// approach): it opposes the motion, so it reads as repulsion on approach and as
/// attraction on retract. b from sphere_drag_coefficient.
template <class T>
T drag_force(const T& drag_coefficient_N_s_per_m, const T& velocity_toward_sample_m_per_s) {
  return drag_coefficient_N_s_per_m * velocity_toward_sample_m_per_s;
}

}  // namespace afm::forces
