// Internal: least-squares lines and the Student-t / F quantiles the friction code needs.
#pragma once

#include <cstddef>
#include <vector>

#include "afm/friction.hpp"
#include "core/t_quantile.hpp"

namespace afm::friction::detail {

/// Ordinary least squares y = a + b x over (x[i], y[i]). Needs n >= 2 and x not all
/// equal (InvalidArgument otherwise). With n == 2 the standard errors are 0.
LineFit fit_line(const std::vector<double>& x, const std::vector<double>& y);

/// Covariance of the slopes of two OLS fits on the same x with correlated residuals:
/// cov(b1, b2) = [sum r1 r2 / (n - 2)] / Sxx.
double slope_covariance(const std::vector<double>& x, const std::vector<double>& y1,
                        const LineFit& f1, const std::vector<double>& y2, const LineFit& f2);

/// The Student-t quantile (core/t_quantile.hpp).
using afm::t_quantile;
/// Upper tail of the F distribution, P(F > f) for (d1, d2) degrees of freedom.
double f_upper_tail(double f, double d1, double d2);

/// Sum of squared residuals of the quadratic least-squares fit (x centred), for the
/// no-replicate linearity test; returns the t statistic of the quadratic coefficient.
double quadratic_term_t(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace afm::friction::detail
