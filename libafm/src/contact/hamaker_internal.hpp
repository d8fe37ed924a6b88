// Internal: the Hamaker measurand's value and gradient (contact/hamaker.cpp), which
// estimate_hamaker propagates; tests check the gradient against finite differences.
#pragma once

#include <span>

#include "afm/hamaker.hpp"

namespace afm::contact {

/// Sensitivities dA/dx (x as in `estimate_hamaker`'s inputs) by automatic differentiation.
/// Returns A.
double hamaker_value_and_gradient(Model model, bool from_force, std::span<const double> x,
                                  std::span<double> gradient, double effective_modulus_Pa);

}  // namespace afm::contact
