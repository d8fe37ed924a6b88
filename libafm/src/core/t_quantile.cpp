#include "core/t_quantile.hpp"

#include <cmath>

#include <gsl/gsl_cdf.h>

#include "afm/error.hpp"

namespace afm {

double t_quantile(double p, double dof) {
  const double tail = 0.5 + 0.5 * p;
  if (!(dof > 0.0)) throw InvalidArgument("t quantile: degrees of freedom must be positive");
  if (std::isinf(dof) || dof > 1e7) return gsl_cdf_ugaussian_Pinv(tail);
  return gsl_cdf_tdist_Pinv(tail, dof);
}

}  // namespace afm
