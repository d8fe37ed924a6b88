// GUM first-order propagation (JCGM 100:2008) and Monte Carlo propagation of
// distributions (JCGM 101:2008).
#include "afm/uncertainty.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>

#include <Eigen/Dense>
#include <fmt/format.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "afm/error.hpp"

namespace afm::uncertainty {

std::string_view to_string(Stated s) {
  return s == Stated::standard ? "standard" : "95% half-width";
}

Input make_input(std::string name, double value, double stated_uncertainty, Stated stated,
                 std::string unit) {
  if (!std::isfinite(value) || !std::isfinite(stated_uncertainty) || stated_uncertainty < 0.0) {
    throw InvalidArgument(fmt::format(
        "uncertainty of {}: {} (value {}). Violated constraint: finite value, 0 <= uncertainty",
        name, stated_uncertainty, value));
  }
  Input in;
  in.name = std::move(name);
  in.value = value;
  in.standard_uncertainty =
      stated == Stated::standard ? stated_uncertainty : stated_uncertainty / kCoverageFactor95;
  in.unit = std::move(unit);
  return in;
}

std::vector<double> correlation_matrix(const std::vector<Input>& inputs,
                                       const std::vector<Correlation>& correlations) {
  const std::size_t n = inputs.size();
  std::vector<double> r(n * n, 0.0);
  for (std::size_t i = 0; i < n; ++i) r[i * n + i] = 1.0;
  auto index = [&](const std::string& name) {
    for (std::size_t i = 0; i < n; ++i)
      if (inputs[i].name == name) return i;
    std::string names;
    for (const auto& in : inputs) names += (names.empty() ? "" : ", ") + in.name;
    throw InvalidArgument("correlation: unknown input '" + name + "' (inputs are " + names + ")");
  };
  for (const auto& c : correlations) {
    const std::size_t i = index(c.a), j = index(c.b);
    if (i == j) throw InvalidArgument("correlation: '" + c.a + "' with itself");
    if (!(std::abs(c.r) <= 1.0)) {
      throw InvalidArgument(fmt::format(
          "correlation {}-{}: r = {}. Violated constraint: -1 <= r <= 1", c.a, c.b, c.r));
    }
    r[i * n + j] = r[j * n + i] = c.r;
  }
  Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> m(
      r.data(), static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(m);
  if (es.eigenvalues().minCoeff() < -1e-12) {
    throw InvalidArgument(fmt::format(
        "correlation matrix is not positive semi-definite (smallest eigenvalue {:.3g}): the "
        "given correlations contradict each other",
        es.eigenvalues().minCoeff()));
  }
  return r;
}

GumResult propagate_gum(double value, std::span<const double> gradient,
                        const std::vector<Input>& inputs, std::span<const double> correlation,
                        double coverage_factor) {
  const std::size_t n = inputs.size();
  if (gradient.size() != n || (!correlation.empty() && correlation.size() != n * n)) {
    throw InvalidArgument(fmt::format("GUM: {} inputs, {} sensitivities, {} correlation entries",
                                      n, gradient.size(), correlation.size()));
  }
  std::vector<double> cu(n);
  for (std::size_t i = 0; i < n; ++i) cu[i] = gradient[i] * inputs[i].standard_uncertainty;
  std::vector<double> row(n, 0.0);  // sum_j r_ij c_j u_j
  for (std::size_t i = 0; i < n; ++i) {
    if (correlation.empty()) {
      row[i] = cu[i];
    } else {
      for (std::size_t j = 0; j < n; ++j) row[i] += correlation[i * n + j] * cu[j];
    }
  }
  double var = 0.0;
  for (std::size_t i = 0; i < n; ++i) var += cu[i] * row[i];
  if (!(var >= 0.0) || !std::isfinite(var)) {
    throw InvalidArgument("GUM: the combined variance is not finite (check the inputs)");
  }
  GumResult g;
  g.value = value;
  g.standard_uncertainty = std::sqrt(var);
  g.coverage_factor = coverage_factor;
  g.expanded_uncertainty = coverage_factor * g.standard_uncertainty;
  for (std::size_t i = 0; i < n; ++i) {
    BudgetEntry b;
    b.input = inputs[i].name;
    b.sensitivity = gradient[i];
    b.contribution = std::abs(cu[i]);
    b.share = var > 0.0 ? cu[i] * row[i] / var : 0.0;
    g.budget.push_back(std::move(b));
  }
  return g;
}

void MonteCarloOptions::validate() const {
  if (draws < 1000) {
    throw InvalidArgument(fmt::format(
        "MonteCarloOptions::draws = {}. Violated constraint: draws >= 1000 (JCGM 101 asks for "
        "1e5 or more for a 95 % interval)", draws));
  }
  if (!(coverage > 0.0 && coverage < 1.0)) {
    throw InvalidArgument(fmt::format(
        "MonteCarloOptions::coverage = {}. Violated constraint: 0 < coverage < 1", coverage));
  }
  if (!(asymmetry_threshold >= 0.0)) {
    throw InvalidArgument("MonteCarloOptions::asymmetry_threshold must be >= 0");
  }
}

namespace {
struct RngDeleter {
  void operator()(gsl_rng* r) const { gsl_rng_free(r); }
};

// Half a unit of the second significant digit of u (JCGM 101 8.2 with n_dig = 2).
double validation_delta(double u) {
  if (!(u > 0.0)) return 0.0;
  const double e = std::floor(std::log10(u)) - 1.0;
  return 0.5 * std::pow(10.0, e);
}
}  // namespace

MonteCarloResult propagate_monte_carlo(const std::vector<Input>& inputs, const ModelFunction& model,
                                       const MonteCarloOptions& options,
                                       std::span<const double> correlation, const GumResult* gum) {
  options.validate();
  const std::size_t n = inputs.size();
  if (!correlation.empty() && correlation.size() != n * n) {
    throw InvalidArgument("Monte Carlo: correlation matrix size does not match the inputs");
  }
  // Lower Cholesky-like factor L (L L^T = R); LDLT tolerates a semi-definite R.
  std::vector<double> chol;
  if (!correlation.empty()) {
    Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> m(
        correlation.data(), static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(m);
    Eigen::VectorXd ev = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
    Eigen::MatrixXd l = es.eigenvectors() * ev.asDiagonal();  // L L^T = R (not triangular)
    chol.resize(n * n);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j)
        chol[i * n + j] = l(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
  }

  std::unique_ptr<gsl_rng, RngDeleter> rng(gsl_rng_alloc(gsl_rng_mt19937));
  gsl_rng_set(rng.get(), static_cast<unsigned long>(options.seed));

  std::vector<double> y;
  y.reserve(options.draws);
  std::vector<double> x(n), z(n);
  MonteCarloResult r;
  r.seed = options.seed;
  for (std::size_t d = 0; d < options.draws; ++d) {
    for (std::size_t i = 0; i < n; ++i) z[i] = gsl_ran_gaussian_ziggurat(rng.get(), 1.0);
    if (chol.empty()) {
      for (std::size_t i = 0; i < n; ++i)
        x[i] = inputs[i].value + inputs[i].standard_uncertainty * z[i];
    } else {
      for (std::size_t i = 0; i < n; ++i) {
        double s = 0.0;
        for (std::size_t j = 0; j < n; ++j) s += chol[i * n + j] * z[j];
        x[i] = inputs[i].value + inputs[i].standard_uncertainty * s;
      }
    }
    double v;
    try {
      v = model(x);
    } catch (const Error&) {
      v = std::numeric_limits<double>::quiet_NaN();  // e.g. a draw outside the model's domain
    }
    if (std::isfinite(v)) y.push_back(v);
    else ++r.rejected;
  }
  r.draws = y.size();
  if (y.size() < options.draws / 2) {
    throw InvalidArgument(fmt::format(
        "Monte Carlo: {} of {} draws gave no finite result (the input uncertainties reach "
        "outside the model's domain)", r.rejected, options.draws));
  }
  std::sort(y.begin(), y.end());
  const double ny = static_cast<double>(y.size());
  // Mean and SD by compensated two-pass sums.
  const double mean = std::accumulate(y.begin(), y.end(), 0.0) / ny;
  double ss = 0.0;
  for (double v : y) ss += (v - mean) * (v - mean);
  r.mean = mean;
  r.standard_deviation = std::sqrt(ss / (ny - 1.0));
  auto quantile = [&](double p) {
    // JCGM 101 7.7.1: the (p M)-th value of the sorted sample (linear interpolation).
    const double pos = p * (ny - 1.0);
    const std::size_t i = static_cast<std::size_t>(pos);
    if (i + 1 >= y.size()) return y.back();
    return y[i] + (pos - static_cast<double>(i)) * (y[i + 1] - y[i]);
  };
  const double tail = 0.5 * (1.0 - options.coverage);
  r.median = quantile(0.5);
  r.low = quantile(tail);
  r.high = quantile(1.0 - tail);
  const std::size_t q = static_cast<std::size_t>(std::llround(options.coverage * ny));
  std::size_t best = 0;
  double width = y[std::min(q, y.size() - 1)] - y[0];
  for (std::size_t i = 1; i + q < y.size(); ++i) {
    const double w = y[i + q] - y[i];
    if (w < width) {
      width = w;
      best = i;
    }
  }
  r.shortest_low = y[best];
  r.shortest_high = y[std::min(best + q, y.size() - 1)];
  const double centre = gum ? gum->value : r.median;
  const double up = r.high - centre, down = centre - r.low;
  r.asymmetric = std::abs(up - down) > options.asymmetry_threshold * (r.high - r.low);
  if (gum) {
    r.gum_delta = validation_delta(gum->standard_uncertainty);
    r.gum_validated = std::abs(gum->value - gum->expanded_uncertainty - r.low) <= r.gum_delta &&
                      std::abs(gum->value + gum->expanded_uncertainty - r.high) <= r.gum_delta;
  }
  return r;
}

}  // namespace afm::uncertainty
