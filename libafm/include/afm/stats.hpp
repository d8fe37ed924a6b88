// Statistics over many curves: mean, standard deviation, 95 % interval of the mean
// (Student t by default, z = 1.96 on request; methods.md section 1) and detection of
// populations in a multi-modal set (Gaussian mixture, components chosen by BIC).
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace afm::stats {

/// Coverage factor of the 95 % interval of the mean.
enum class Coverage {
  student_t,  ///< t(0.975, n - 1) (thesis appendix A, PC with n = 30)
  z,          ///< 1.96 (thesis appendix A, calcite with n = 40)
};
const char* to_string(Coverage c);  ///< "t", "z"
/// Parses "t" / "student-t" / "z"; InvalidArgument otherwise.
Coverage parse_coverage(const std::string& text);

/// Two-sided 97.5 % quantile of Student's t with `dof` degrees of freedom (dof >= 1).
double t_quantile_975(std::size_t dof);
/// The coverage factor for n values: t(0.975, n-1) or 1.96; NaN when n < 2.
double coverage_factor(Coverage c, std::size_t n);

struct Summary {
  std::size_t n = 0;
  double mean = 0.0;
  double sd = 0.0;      ///< sample standard deviation (n - 1); 0 when n < 2
  double ci95 = 0.0;    ///< half-width of the 95 % interval of the mean; 0 when n < 2
  double factor = 0.0;  ///< the coverage factor used (t or 1.96); 0 when n < 2
};
/// Mean, SD (n - 1) and k * SD / sqrt(n). n = 0 gives all zeros.
Summary summarize(std::span<const double> values, Coverage coverage = Coverage::student_t);

// ----------------------------------------------------------------------------------------
// Populations

struct MixtureOptions {
  std::size_t max_components = 4;
  /// 0: choose 1..max_components by BIC with the guards below; else force this many.
  std::size_t fixed_components = 0;
  /// A k > 1 model must lower the BIC of the 1-component model by at least this much
  /// (Kass & Raftery 1995: > 10 is "very strong" evidence).
  double min_bic_improvement = 10.0;
  /// Every pair of adjacent components must be separated: Ashman's
  /// D = sqrt(2) |mu1 - mu2| / sqrt(s1^2 + s2^2) >= min_separation (Ashman, Bird & Zepf
  /// 1994: D > 2 for a clean separation).
  double min_separation = 2.0;
  /// Every component must hold at least max(min_members, min_fraction * n) values.
  std::size_t min_members = 5;
  double min_fraction = 0.1;
  std::size_t max_iterations = 500;
  double tolerance = 1e-10;  ///< relative change of the log-likelihood
  void validate() const;
};

struct Population {
  std::string label;   ///< "A", "B", ... by decreasing mean
  Summary summary;     ///< of the members (hard assignment)
  double weight = 0.0, fit_mean = 0.0, fit_sd = 0.0;  ///< the mixture component
};

struct MixtureResult {
  std::size_t components = 1;
  std::vector<Population> populations;        ///< by decreasing mean
  std::vector<std::size_t> membership;        ///< population index of each value
  std::vector<double> bic;                    ///< BIC for 1..max components (NaN if not fitted)
  std::string reason;                         ///< why this number of components
};

/// Fits 1..max Gaussian mixtures by EM (deterministic quantile initialisation), chooses the
/// number of components by BIC with the over-splitting guards of MixtureOptions, assigns
/// each value to its most probable component and summarises each population.
MixtureResult detect_populations(std::span<const double> values, const MixtureOptions& options = {},
                                 Coverage coverage = Coverage::student_t);

}  // namespace afm::stats
