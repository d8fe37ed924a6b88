#include "friction/stats.hpp"

#include <cmath>
#include <limits>

#include <Eigen/Dense>
#include <gsl/gsl_cdf.h>

#include "afm/error.hpp"

namespace afm::friction::detail {

LineFit fit_line(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = x.size();
  if (n != y.size() || n < 2) {
    throw InvalidArgument("line fit: need at least 2 points with x and y, found " +
                          std::to_string(std::min(n, y.size())));
  }
  double mx = 0.0, my = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= static_cast<double>(n);
  my /= static_cast<double>(n);
  double sxx = 0.0, sxy = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  if (!(sxx > 0.0)) throw InvalidArgument("line fit: all x values are equal");
  LineFit f;
  f.n = n;
  f.slope = sxy / sxx;
  f.intercept = my - f.slope * mx;
  double ssr = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = y[i] - f.intercept - f.slope * x[i];
    ssr += r * r;
  }
  if (n > 2) {
    const double s2 = ssr / static_cast<double>(n - 2);
    f.residual_sd = std::sqrt(s2);
    f.slope_se = std::sqrt(s2 / sxx);
    f.intercept_se = std::sqrt(s2 * (1.0 / static_cast<double>(n) + mx * mx / sxx));
  }
  return f;
}

double slope_covariance(const std::vector<double>& x, const std::vector<double>& y1,
                        const LineFit& f1, const std::vector<double>& y2, const LineFit& f2) {
  const std::size_t n = x.size();
  if (n <= 2) return 0.0;
  double mx = 0.0;
  for (double v : x) mx += v;
  mx /= static_cast<double>(n);
  double sxx = 0.0, s12 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    s12 += (y1[i] - f1.intercept - f1.slope * x[i]) * (y2[i] - f2.intercept - f2.slope * x[i]);
  }
  return s12 / static_cast<double>(n - 2) / sxx;
}

double f_upper_tail(double f, double d1, double d2) {
  if (!(f > 0.0)) return 1.0;
  return gsl_cdf_fdist_Q(f, d1, d2);
}

double quadratic_term_t(const std::vector<double>& x, const std::vector<double>& y) {
  const auto n = static_cast<Eigen::Index>(x.size());
  if (n < 4) return 0.0;
  double mx = 0.0;
  for (double v : x) mx += v;
  mx /= static_cast<double>(n);
  Eigen::MatrixXd A(n, 3);
  Eigen::VectorXd b(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double u = x[static_cast<std::size_t>(i)] - mx;
    A(i, 0) = 1.0;
    A(i, 1) = u;
    A(i, 2) = u * u;
    b(i) = y[static_cast<std::size_t>(i)];
  }
  const Eigen::Matrix3d AtA = A.transpose() * A;
  Eigen::FullPivLU<Eigen::Matrix3d> lu(AtA);
  if (!lu.isInvertible()) return 0.0;
  const Eigen::Vector3d c = lu.solve(A.transpose() * b);
  const double ssr = (b - A * c).squaredNorm();
  const double s2 = ssr / static_cast<double>(n - 3);
  const double var = s2 * lu.inverse()(2, 2);
  if (!(var > 0.0)) return std::numeric_limits<double>::infinity();
  return c(2) / std::sqrt(var);
}

}  // namespace afm::friction::detail
