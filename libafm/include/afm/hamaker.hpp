// The Hamaker constant from a measured pull-off (thesis section 3, eq. 3.5) with its
// uncertainty: GUM first-order propagation with sensitivities by automatic differentiation
// (ceres::Jet, inside libafm), an uncertainty budget, and a JCGM 101 Monte Carlo. Also the
// combining relation for the water medium (eq. 3.9) and the pull-off summary that the
// `afm pulloff` JSON carries.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "afm/contact.hpp"
#include "afm/uncertainty.hpp"

namespace afm::adhesion {
struct Campaign;
}

namespace afm::contact {

/// How the model is chosen: fixed, or `automatic` by the Tabor parameter.
enum class ModelChoice { dmt, jkr, maugis_dugdale, automatic };
ModelChoice parse_model_choice(std::string_view text);  ///< dmt|jkr|md|auto
/// Which rule `automatic` applies: the thesis' Tabor rule (mu_T thesis convention < 1 DMT,
/// > 5 JKR) or the Johnson-Greenwood map on lambda.
enum class RegimeRule { thesis, johnson_greenwood };
RegimeRule parse_regime_rule(std::string_view text);  ///< thesis|map
std::string_view to_string(RegimeRule r);

/// Elastic constants of the two bodies (probe 1, sample 2), for the Tabor parameter.
struct ElasticPair {
  double E1_Pa = 0.0;
  double nu1 = 0.0;
  double E2_Pa = 0.0;
  double nu2 = 0.0;
  /// E > 0 finite, -1 < nu < 0.5; InvalidArgument naming the field otherwise.
  void validate() const;
  double effective_modulus_Pa() const;  ///< forces::effective_modulus
};

/// Typical relative standard uncertainties for inputs a user did not state (CLI
/// `--assume-typical-u`; docs/contact.md). Spring constant by the thermal-noise method:
/// about 10 % (interlaboratory comparison of te Riet et al. 2011, Ultramicroscopy 111,
/// 1659). Tip radius from grating or SEM images: about 10 % (the thesis' section 3.2 finds
/// the radii of one tip within 13.5 % over sections and grating tips).
inline constexpr double kTypicalSpringConstantURel = 0.10;
inline constexpr double kTypicalRadiusURel = 0.10;

/// What was measured. Either the pull-off deflection with the spring constant (F = k
/// delta, thesis eq. 3.1) or the force directly. Uncertainties as `stated`.
struct HamakerRequest {
  std::optional<double> deflection_m;
  double deflection_u_m = 0.0;
  std::optional<double> spring_constant_N_per_m;
  double spring_constant_u_N_per_m = 0.0;
  std::optional<double> force_N;  ///< instead of deflection and spring constant
  double force_u_N = 0.0;
  double radius_m = 0.0;
  double radius_u_m = 0.0;
  double cutoff_m = forces::kDefaultCutoff_m;
  double cutoff_u_rel = 0.10;  ///< u(D0)/D0, stated like the others (thesis: 10 %)
  uncertainty::Stated stated = uncertainty::Stated::expanded95;
  /// Correlations between inputs named "D0", "deflection", "k", "R" (or "F").
  std::vector<uncertainty::Correlation> correlations;
  ModelChoice model = ModelChoice::dmt;
  RegimeRule rule = RegimeRule::thesis;
  std::optional<ElasticPair> elastic;  ///< needed by md and auto; gives tabor/regime
  /// Effective Hamaker constant of the probe across the medium for the combining
  /// relation A131 = A132^2 / A_ref (eq. 3.9), e.g. 4.85e-20 J for Si3N4 in water.
  std::optional<double> medium_reference_J;
  double medium_reference_u_J = 0.0;  ///< stated like the others
  bool monte_carlo = true;
  uncertainty::MonteCarloOptions mc;
  /// InvalidArgument naming the field and the rule on a bad value.
  void validate() const;
};

/// One propagated quantity.
struct PropagatedValue {
  double value = 0.0;
  uncertainty::GumResult gum;
  std::optional<uncertainty::MonteCarloResult> mc;
};

struct HamakerResult {
  Model model = Model::dmt;
  std::string model_reason;       ///< why this model (fixed by the user, or the auto rule)
  double pulloff_force_N = 0.0;
  double coefficient = 2.0;       ///< c in F = c pi R W
  PropagatedValue hamaker;        ///< A12 (or the effective A132 in a medium)
  std::optional<PropagatedValue> combined;  ///< A131 from eq. 3.9, with medium_reference_J
  std::optional<double> tabor;               ///< thesis convention, at the result's A
  std::optional<double> tabor_work_of_adhesion;
  std::optional<double> maugis_lambda;
  std::optional<Regime> regime_thesis;
  std::optional<Regime> regime_map;
  std::vector<uncertainty::Input> inputs;  ///< standard uncertainties, SI
  uncertainty::Stated stated = uncertainty::Stated::expanded95;
  std::vector<std::string> warnings;       ///< e.g. an uncertainty larger than its value
};

/// A = 12 D0^2 F / (c R) (eq. 3.5) with the chosen model; GUM (sensitivities by ceres::Jet)
/// and, unless disabled, Monte Carlo.
HamakerResult estimate_hamaker(const HamakerRequest& request);

/// Combining relation (Israelachvili; thesis eq. 3.9): A132 = sqrt(A_ref A131), so
/// A131 = A132^2 / A_ref, with its GUM uncertainty (standard uncertainties in, out).
PropagatedValue combining_relation(double a132_J, double a132_u_J, double reference_J,
                                   double reference_u_J = 0.0);

/// One group of a pull-off campaign (adhesion::GroupResult, or a group of the
/// `afm pulloff --json` result read by the tools), with the calibration found alongside.
struct PulloffGroup {
  std::string key;
  std::size_t n = 0;
  double mean_deflection_m = 0.0;
  double ci95_deflection_m = 0.0;
  std::optional<double> mean_force_N;
  std::optional<double> ci95_force_N;
  std::optional<double> spring_constant_N_per_m;  ///< from the group or its curves' metadata
  std::optional<double> tip_radius_m;
  /// Probe (1) and sample (2) moduli that the group's curves state and agree on
  /// (`probe_youngs_modulus_Pa`, `probe_poisson_ratio`, `youngs_modulus_Pa`,
  /// `poisson_ratio` in curves[]); unset unless all four are known.
  std::optional<ElasticPair> elastic;
  std::string environment;  ///< from the group, when present
  /// n = 1, read with accept_single_curve: one curve has no spread, so the result has no
  /// 95 % interval (null); ci95_deflection_m is then 0 and is NOT an interval.
  bool single_curve = false;
  /// With single_curve: the one curve's retract-baseline noise (rms, m) from the result's
  /// curves[] (`baseline_noise_m`), the reading uncertainty of its pull-off, when given.
  std::optional<double> curve_noise_m;
  /// populations[] of the group (multi-modal pull-off), each n, mean, 95 % half-width.
  struct Population {
    std::size_t n = 0;
    double mean_deflection_m = 0.0;
    double ci95_deflection_m = 0.0;
    std::string label;  ///< "A", "B", ... (A: the largest mean), as in the result
  };
  std::vector<Population> populations;
  /// Set by split_populations on a row that is one population of group `key`.
  std::string population;
};

/// The groups of a pull-off campaign as Hamaker inputs, in the campaign's order: key, n,
/// mean pull-off deflection and its 95 % half-width (a group of one curve: single_curve,
/// with that curve's retract-baseline noise), mean force, the group's spring constant and
/// tip radius (else the value every curve of the group states), the probe and sample
/// moduli every curve states, and the populations. A group without an accepted curve has
/// no pull-off and is left out. The same groups as `afm pulloff --json` read back.
std::vector<PulloffGroup> pulloff_groups(const adhesion::Campaign& campaign);

/// The calibration a group's Hamaker estimate takes from the user instead of the files.
struct GroupOverrides {
  std::optional<double> spring_constant_N_per_m;
  std::optional<double> tip_radius_m;
};

/// `base` (model, D0, uncertainties as the user gives them) completed from the group: the
/// deflection is the group mean and its 95 % half-width the interval of the mean (thesis
/// convention; stated expanded95). One curve has no spread: its half-width is 1.96 times
/// its baseline noise (a standard uncertainty) when known, else 0. k and R: the override,
/// else the group's (MissingMetadata naming --spring-constant / --tip-radius and `source`
/// when neither). The moduli the curves state fill `elastic` when `base` has none.
HamakerRequest hamaker_request_from(const PulloffGroup& group, HamakerRequest base, const GroupOverrides& overrides,
                                    const std::string& source);

/// One row per population where a group has two or more (the thesis reports PC(A) and
/// PC(B) separately, not the pooled PC); other groups stay as they are. A population row
/// keeps the group's key, k, R and environment, takes the population's n, mean and 95 %
/// half-width, and has `population` set to its label. A one-curve population is
/// single_curve (no interval).
std::vector<PulloffGroup> split_populations(const std::vector<PulloffGroup>& groups);

}  // namespace afm::contact
