// Contact-mechanics fits of one force curve: the indentation delta = (z - z_c) - d and force
// F = k d from the baseline and contact point of afm/adhesion.hpp, and a least-squares fit
// (Ceres, automatic differentiation) of a contact law from afm/contact.hpp / afm/forces.hpp:
// Hertz paraboloid, Sneddon's exact sphere, cone, Bilodeau's pyramid, Briscoe's blunted cone
// (approach), DMT and JKR (retract). Each result carries a 95 % interval from the Jacobian
// covariance scaled by the residual variance (docs/contact.md "Fits"). SI units throughout.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "afm/adhesion.hpp"
#include "afm/curve.hpp"
#include "afm/forces.hpp"

namespace afm::fit {

/// jkr_two_point: not a least-squares fit but the two-point method of Sun, Akhremitchev &
/// Walker (2004) on the retract (E* and W from the zero-force and the minimum-force points).
/// md: Maugis-Dugdale (retract), the Maugis parameter fixed (Options::maugis_lambda) or tied to
/// E* and W through D0 (lambda = 1.157 mu(W)).
enum class Model { hertz, sphere, cone, pyramid, blunted_cone, dmt, jkr, automatic, jkr_two_point, md };
/// "hertz", "sphere", "cone", "pyramid", "blunted-cone", "dmt", "jkr", "auto", "jkr-two-point",
/// "md".
std::string_view to_string(Model m);
/// Parses the names above; InvalidArgument listing them otherwise.
Model parse_model(std::string_view text);
/// DMT, JKR, MD and the JKR two-point method have a work of adhesion and use the retract branch.
bool is_adhesive(Model m);

enum class Branch { approach, retract };
std::string_view to_string(Branch b);  ///< "approach", "retract"

/// Information criterion for --model auto.
enum class Criterion { aic, bic };
std::string_view to_string(Criterion c);  ///< "AIC", "BIC"
Criterion parse_criterion(std::string_view text);  ///< "aic" / "bic"

struct Options {
  Model model = Model::hertz;
  /// Probe geometry: the radius (hertz, sphere, blunted cone, DMT, JKR) and the half-opening
  /// angle (cone; pyramid: half-angle to the face; blunted cone).
  std::optional<double> radius_m;
  std::optional<double> half_angle_rad;
  /// Contact point fitted (true) or fixed at the contact-point analysis' value.
  bool contact_point_free = true;
  /// Fit range: indentation up to this depth (from the initial contact point) and/or force
  /// up to this fraction of the branch's maximum force; none: the whole contact part.
  std::optional<double> max_indentation_m;
  std::optional<double> max_force_fraction;
  /// Dimitriadis finite-thickness correction (Hertz paraboloid and exact sphere only).
  std::optional<double> thickness_m;
  bool bonded = true;
  /// Sample Poisson ratio (E from E*, and the Dimitriadis coefficients).
  double sample_poisson = 0.5;
  /// Probe elastic constants; absent: a rigid probe (E* = E/(1 - nu^2)).
  std::optional<double> probe_youngs_modulus_Pa;
  double probe_poisson = 0.25;
  /// D0 for the Hamaker constant from W and the Tabor parameter (and md's tied lambda).
  double cutoff_m = forces::kDefaultCutoff_m;
  /// md: the Maugis parameter held fixed at this value; none: lambda = 1.157 mu(W) from the
  /// fitted E*, W, the radius and D0 (self-consistent, Johnson & Greenwood 1997).
  std::optional<double> maugis_lambda;
  Criterion criterion = Criterion::bic;
  /// The branch --model auto compares on: approach (hertz, sphere, cone, pyramid, blunted
  /// cone, as the geometry allows) or retract (dmt, jkr, md).
  Branch auto_branch = Branch::approach;
  /// fit_curve: the indentation from the measured height (closed-loop sensor) when the
  /// segment has one, as JPK DP and nanite do (tip position = measured height + F/k); false:
  /// always the piezo z. The baseline is still a function of the piezo z.
  bool use_measured_height = true;
  adhesion::PulloffOptions pulloff;  ///< baseline and contact-point analysis
  void validate() const;             ///< InvalidArgument naming the field
};

/// A value with the half-width of its 95 % interval.
struct Estimate {
  double value = 0.0;
  double u95 = 0.0;
};

/// One fitted model (for --model auto every candidate is kept).
struct Candidate {
  Model model = Model::hertz;
  bool converged = false;
  double rss_N2 = 0.0;  ///< weighted residual sum of squares (lever weights k/(k + S_i)), N^2
  double aic = 0.0, bic = 0.0;
  std::string note;
};

struct Result {
  Model model = Model::hertz;
  std::string model_reason;
  Branch branch = Branch::approach;
  bool converged = false;
  Estimate reduced_modulus_Pa;
  Estimate youngs_modulus_Pa;  ///< sample E from E*, nu_s and the probe (rigid if none)
  std::optional<Estimate> work_of_adhesion_J_per_m2;  ///< DMT, JKR, MD
  Estimate contact_point_z_m;  ///< u95 = 0 when fixed
  bool contact_point_free = true;
  /// Weighted RSS / (sigma_F^2 ndf), sigma_F = k x the baseline noise: about 1 when the
  /// model fits and the noise is the baseline's (weights: effective variance, docs/contact.md).
  std::optional<double> chi2_per_ndf;
  double residual_rms_N = 0.0;
  double rss_N2 = 0.0;  ///< weighted residual sum of squares (lever weights k/(k + S_i)), N^2
  std::size_t points = 0, parameters = 0;
  double aic = 0.0, bic = 0.0;
  double max_indentation_m = 0.0;  ///< deepest fitted indentation
  double fit_z_lo_m = 0.0, fit_z_hi_m = 0.0;  ///< piezo range of the fitted samples
  // From the measured E* and W (adhesive models): the thesis chain.
  std::optional<double> tabor_parameter;    ///< thesis convention, gamma = W/2
  std::optional<double> maugis_lambda;      ///< 1.157 mu(W); md: the lambda of the fitted curve
  std::string regime;                       ///< "DMT", "MD", "JKR" (thesis rule), or empty
  std::optional<Estimate> hamaker_from_work_J;  ///< A = 24 pi D0^2 gamma
  std::optional<double> radius_m, half_angle_rad;
  /// fit_curve: the pull-off force of the same curve (adhesion::analyze_pulloff), for the
  /// pull-off-derived Hamaker constant beside hamaker_from_work_J.
  std::optional<double> pulloff_force_N;
  /// fit_curve: "height_measured" or "piezo", the z the indentation was formed from.
  std::string z_channel = "piezo";
  std::vector<Candidate> candidates;  ///< --model auto: every model tried
  std::vector<std::string> notes;
};

/// The fit data of one branch: piezo z and baseline-corrected deflection (metres), the
/// spring constant, an initial contact point and the baseline noise (deflection rms).
struct BranchData {
  std::vector<double> z_m, deflection_m;
  double spring_constant_N_per_m = 0.0;
  double contact_z_m = 0.0;
  double noise_m = 0.0;  ///< 0: unknown (no chi^2/ndf)
  Branch branch = Branch::approach;
  bool measured_height = false;  ///< z_m is the measured height, not the piezo z
  /// Retract: the sample index of the snap-off (samples beyond it are out of contact).
  std::optional<std::size_t> end_index;
};

/// delta = (z - z_c) - d (indentation, positive in contact) and F = k d.
std::vector<double> indentation_m(std::span<const double> z_m, std::span<const double> deflection_m,
                                  double contact_z_m);

/// The model force at indentation delta for E* (and W) with the options' geometry and
/// thickness correction (the fitted curve of a plot).
double model_force_N(Model model, const Options& options, double reduced_modulus_Pa,
                     double work_of_adhesion_J_per_m2, double indentation_m);

/// Fits one branch. Throws InvalidArgument for missing geometry or too few points in range.
Result fit_branch(const BranchData& data, const Options& options);

/// The whole chain on a curve: baseline and contact point (adhesion::analyze_pulloff), the
/// branch of the model (approach for non-adhesive models, retract for DMT and JKR), the
/// fit. Throws MissingMetadata without k (or a sensitivity for volts), InvalidArgument when
/// no contact is found or too few samples are in range.
Result fit_curve(const ForceCurve& curve, const Options& options);

/// The branch data fit_curve uses (for plots of the fit range).
BranchData branch_data(const ForceCurve& curve, Branch branch, const Options& options);

}  // namespace afm::fit
