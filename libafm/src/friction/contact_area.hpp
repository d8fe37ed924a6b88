// Internal: contact radius against load for adhesive elastic spheres, as templated kernels
// (double or ceres::Jet). K = 4 E* / 3, W the work of adhesion, L the applied load
// (positive compressive), R the tip radius. SI units.
// These are contact-mechanics kernels that could move to a shared contact header.
#pragma once

#include <cmath>

namespace afm::friction::detail {

inline constexpr double kPi = 3.14159265358979323846;

/// DMT: a^3 = (R / K) (L + 2 pi W R) (Derjaguin, Muller & Toporov 1975, J. Colloid
/// Interface Sci. 53, 314; Maugis 2000, Contact, Adhesion and Rupture of Elastic Solids).
template <class T>
T dmt_contact_radius(const T& R_m, const T& K_Pa, const T& W_J_per_m2, const T& load_N) {
  using std::cbrt;
  return cbrt(R_m / K_Pa * (load_N + 2.0 * kPi * W_J_per_m2 * R_m));
}

/// JKR: a^3 = (R / K) [L + 3 pi W R + sqrt(6 pi W R L + (3 pi W R)^2)] (Johnson, Kendall &
/// Roberts 1971, Proc. R. Soc. Lond. A 324, 301, eq. 13).
template <class T>
T jkr_contact_radius(const T& R_m, const T& K_Pa, const T& W_J_per_m2, const T& load_N) {
  using std::cbrt;
  using std::sqrt;
  const T c = 3.0 * kPi * W_J_per_m2 * R_m;
  return cbrt(R_m / K_Pa * (load_N + c + sqrt(2.0 * c * load_N + c * c)));
}

/// The Carpick-Ogletree-Salmeron transition form, a / a0 = [(alpha + sqrt(1 + L/Lc)) /
/// (1 + alpha)]^(2/3), Lc > 0 the critical (pull-off) load, alpha 0 (DMT) .. 1 (JKR)
/// (Carpick, Ogletree & Salmeron 1999, J. Colloid Interface Sci. 211, 395, eq. 9).
/// alpha = 1 reproduces JKR with Lc = (3/2) pi W R, alpha = 0 DMT with Lc = 2 pi W R.
template <class T>
T cos_contact_radius_ratio(const T& alpha, const T& load_over_Lc) {
  using std::pow;
  using std::sqrt;
  return pow((alpha + sqrt(1.0 + load_over_Lc)) / (1.0 + alpha), 2.0 / 3.0);
}

/// Single-asperity friction f = tau pi a^2 written with f0 = tau pi a0^2, the friction at
/// zero load: f = f0 (a / a0)^2 (Bowden & Tabor; Carpick et al. 1999).
template <class T>
T cos_friction(const T& f0_N, const T& Lc_N, const T& alpha, const T& load_N) {
  const T r = cos_contact_radius_ratio(alpha, load_N / Lc_N);
  return f0_N * r * r;
}

}  // namespace afm::friction::detail
