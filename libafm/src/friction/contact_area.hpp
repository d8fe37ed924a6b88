// Internal: single-asperity friction against load with the COS contact area, as a
// templated kernel (double or ceres::Jet). The contact-radius laws themselves (DMT, JKR and
// the COS transition form) are the contact-mechanics kernels of afm/contact.hpp.
#pragma once

#include "afm/contact.hpp"

namespace afm::friction::detail {

/// Single-asperity friction f = tau pi a^2 written with f0 = tau pi a0^2, the friction at
/// zero load: f = f0 (a / a0)^2, a / a0 by contact::cos_contact_radius_ratio (Bowden &
/// Tabor; Carpick, Ogletree & Salmeron 1999, J. Colloid Interface Sci. 211, 395).
template <class T>
T cos_friction(const T& f0_N, const T& Lc_N, const T& alpha, const T& load_N) {
  const T r = contact::cos_contact_radius_ratio(alpha, load_N / Lc_N);
  return f0_N * r * r;
}

}  // namespace afm::friction::detail
