// Measurement uncertainty: first-order GUM propagation (JCGM 100:2008, section 5) with an
// uncertainty budget and optional correlations, and the Monte Carlo propagation of
// distributions (JCGM 101:2008). The sensitivities are supplied by the caller; libafm's
// measurands (afm/hamaker.hpp) compute them by automatic differentiation (ceres::Jet).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace afm::uncertainty {

/// Coverage factor of a 95 % interval of a normal distribution (97.5 % quantile).
inline constexpr double kCoverageFactor95 = 1.959963984540054;

/// How input uncertainties are stated. The thesis gives 95 % half-widths (Tables 3.4,
/// 3.5; u_D0 = 0.10 D0 likewise), combined in quadrature (eq. 3.8): identical to
/// combining standard uncertainties U/k and expanding the result by the same k.
enum class Stated { standard, expanded95 };
std::string_view to_string(Stated s);  ///< "standard", "95% half-width"

/// One input quantity: best estimate and its standard uncertainty (SI).
struct Input {
  std::string name;
  double value = 0.0;
  double standard_uncertainty = 0.0;
  std::string unit;  ///< for display ("m", "N/m")
};

/// Builds an Input from a stated uncertainty (standard, or a 95 % half-width divided by
/// k = 1.96).
Input make_input(std::string name, double value, double stated_uncertainty, Stated stated,
                 std::string unit = {});

/// Correlation coefficient between two named inputs, -1 <= r <= 1.
struct Correlation {
  std::string a;
  std::string b;
  double r = 0.0;
};

/// Correlation matrix for `inputs` (identity plus the given pairs). Throws
/// InvalidArgument naming the pair when an input is unknown, |r| > 1, or the matrix is
/// not positive semi-definite.
std::vector<double> correlation_matrix(const std::vector<Input>& inputs,
                                       const std::vector<Correlation>& correlations);

/// One input's part of the combined variance.
struct BudgetEntry {
  std::string input;
  double sensitivity = 0.0;   ///< dY/dx_i
  double contribution = 0.0;  ///< |dY/dx_i| u_i (standard uncertainty of Y from x_i alone)
  /// Share of the variance: c_i u_i sum_j r_ij c_j u_j / u_c^2 (sums to 1; with
  /// correlations a share may be negative).
  double share = 0.0;
};

/// Result of the first-order propagation.
struct GumResult {
  double value = 0.0;
  double standard_uncertainty = 0.0;
  double coverage_factor = kCoverageFactor95;
  double expanded_uncertainty = 0.0;  ///< k u_c, the 95 % half-width
  std::vector<BudgetEntry> budget;
};

/// u_c^2 = sum_ij c_i c_j r_ij u_i u_j (JCGM 100 eq. 13). `gradient` holds dY/dx_i;
/// `correlation` is row-major n x n or empty (independent inputs).
GumResult propagate_gum(double value, std::span<const double> gradient,
                        const std::vector<Input>& inputs, std::span<const double> correlation = {},
                        double coverage_factor = kCoverageFactor95);

/// Options of the Monte Carlo propagation.
struct MonteCarloOptions {
  std::size_t draws = 200000;        ///< JCGM 101 7.2: at least 1e5 for a 95 % interval
  std::uint64_t seed = 20120501;     ///< fixed by default: reproducible runs
  double coverage = 0.95;
  /// Relative asymmetry |(high - y) - (y - low)| / (high - low) above which the interval
  /// is reported as asymmetric.
  double asymmetry_threshold = 0.05;
  void validate() const;
};

/// Result of the Monte Carlo propagation (normal input distributions).
struct MonteCarloResult {
  std::size_t draws = 0;
  std::size_t rejected = 0;  ///< draws whose output was not finite (dropped, counted)
  std::uint64_t seed = 0;
  double mean = 0.0;
  double standard_deviation = 0.0;
  double median = 0.0;
  double low = 0.0;   ///< probabilistically symmetric coverage interval (JCGM 101 7.7)
  double high = 0.0;
  double shortest_low = 0.0;  ///< shortest coverage interval (JCGM 101 7.7.2)
  double shortest_high = 0.0;
  bool asymmetric = false;    ///< relative to the GUM estimate y (see asymmetry_threshold)
  /// JCGM 101 section 8: the GUM interval y +- U agrees with [low, high] within delta,
  /// half a unit of the second significant digit of u_c.
  bool gum_validated = false;
  double gum_delta = 0.0;
};

/// The model: Y = f(x), x in the order of `inputs`.
using ModelFunction = std::function<double(std::span<const double>)>;

/// Draws every input from N(value, u^2) (correlated through the Cholesky factor of
/// `correlation` when given), evaluates the model, and summarises the output
/// distribution. `gum` (optional) is used for the asymmetry and validation figures.
MonteCarloResult propagate_monte_carlo(const std::vector<Input>& inputs, const ModelFunction& model,
                                       const MonteCarloOptions& options,
                                       std::span<const double> correlation = {},
                                       const GumResult* gum = nullptr);

}  // namespace afm::uncertainty
