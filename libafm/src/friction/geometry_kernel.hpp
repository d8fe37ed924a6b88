// Internal: the Ruan-Bhushan geometry factor as a templated kernel (double or ceres::Jet).
#pragma once

#include <cmath>

namespace afm::friction::detail {

/// L / (2 l), L = Lc cos(theta), l = Lc sin(theta) + h_t cos(theta): the moment balance
/// about the cantilever root that turns the summed piezo corrections (dN1 + dN2) into the
/// friction force, f = (dN1 + dN2) L / (2 l) (Ruan & Bhushan 1994, J. Tribol. 116, 378;
/// thesis eqs. 2.7 and 2.9).
template <class T>
T ruan_bhushan_geometry_factor(const T& cantilever_length_m, const T& tip_height_m,
                               const T& angle_rad) {
  using std::cos;
  using std::sin;
  const T L = cantilever_length_m * cos(angle_rad);
  const T l = cantilever_length_m * sin(angle_rad) + tip_height_m * cos(angle_rad);
  return L / (2.0 * l);
}

/// mu = [d(dN1 + dN2)/d setpoint] [d setpoint/d N0] L/(2 l) (thesis eq. 3.11), from the
/// raw slopes of H0 and dH1 + dH2 against the set-point and their scale factors to metres
/// (z sensitivity for volts, 1 for lengths); the spring constant k enters both normal
/// forces (N0 = k H0, dN = k dH) and cancels, it is kept so its sensitivity is shown as 0.
template <class T>
T ruan_bhushan_mu(const T& slope_H0_raw, const T& slope_dH_raw, const T& k_N_per_m,
                  const T& scale_H0_m, const T& scale_dH_m, const T& cantilever_length_m,
                  const T& tip_height_m, const T& angle_rad) {
  const T slope_N0 = k_N_per_m * scale_H0_m * slope_H0_raw;
  const T slope_dN = k_N_per_m * scale_dH_m * slope_dH_raw;
  return slope_dN / slope_N0 *
         ruan_bhushan_geometry_factor(cantilever_length_m, tip_height_m, angle_rad);
}

}  // namespace afm::friction::detail
