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

}  // namespace afm::forces
