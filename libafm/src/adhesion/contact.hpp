// Internal: the contact-point search with a neighbourhood hint (used after a baseline
// refit, when the split can only move a little).
#pragma once

#include <limits>
#include <span>

#include "afm/adhesion.hpp"

namespace afm::adhesion::detail {

/// find_contact_point, searching only within max(10, n/100) samples of near->split when
/// `near` is a found contact point. `noise`: baseline residuals the effective counts of
/// k-sample means come from (those inside the baseline's own window); empty: the far 30 %
/// of the approach (right for a baseline fitted there). `baseline_from_z`: the baseline
/// window's far end; the piecewise method's constant part starts there (NaN: at the far
/// end of the segment).
ContactPoint find_contact_point_near(std::span<const double> z_m, std::span<const double> deflection,
                                     double noise_rms, const ContactOptions& options,
                                     const ContactPoint* near, double correlation = 0.0,
                                     std::span<const double> noise = {},
                                     double baseline_from_z = std::numeric_limits<double>::quiet_NaN());

}  // namespace afm::adhesion::detail
