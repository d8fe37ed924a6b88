// Discrepancy diagnosis: where a simulated force curve and a measured one disagree, which
// physical effect the model is missing, and how much adding it shrinks the gap.
//
// 1. Base model: the measured curve's metadata (k, R, the known Hamaker constant, D0,
//    environment, speed) drive the quasi-static simulator (afm/simulate.hpp) with the
//    plain model (smooth sphere, vdW cohesion, rigid contact). The Hamaker constant stays
//    fixed unless Options::fit_hamaker (it would otherwise absorb every adhesion effect).
// 2. Compare: the model is aligned to the measurement by a fitted piezo shift and
//    deflection offset (nuisance parameters of every fit); the residual is split into the
//    regions below. Gap = RMS force residual (nN), over the curve and per region, and the
//    pull-off error (%).
// 3. Candidates: each effect has parameters with physical bounds; each is fitted added to
//    the current model (coarse grid, bounded Nelder-Mead, Levenberg-Marquardt polish with
//    Ceres), with 95 % profile-likelihood intervals (robust to the curve's jumps).
// 4. Choose: among the candidates that pass a likelihood-ratio test at the false-alarm
//    rate Options::false_alarm (on the effective sample count, Bonferroni over the forms
//    tried) and shrink the residual in the region where it sat, the one of lowest BIC;
//    repeat until none passes.
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <limits>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "afm/curve.hpp"
#include "afm/simulate.hpp"

namespace afm::diagnose {

enum class Region { approach_far, approach_near, contact, retract_adhesive, pulloff, retract_far };
inline constexpr std::size_t kRegionCount = 6;
/// "approach_far", "approach_near", "contact", "retract_adhesive", "pulloff", "retract_far".
const char* to_string(Region r);

/// Every candidate effect, in the order they are tried.
const std::vector<std::string>& all_candidates();

struct Gap {
  double rms_nN = 0.0;                                ///< over the whole curve
  std::array<double, kRegionCount> region_rms_nN{};   ///< per region (0 where empty)
  std::array<std::size_t, kRegionCount> region_points{};
  double pulloff_error_pct = 0.0;                     ///< (model - measured) / measured
};

struct Parameter {
  std::string name;  ///< e.g. "fraction", "debye_length_m"
  double value = 0.0;
  double u95 = 0.0;  ///< half-width of the 95 % profile interval [low95, high95]
  double low95 = 0.0, high95 = 0.0;  ///< 95 % profile-likelihood interval (may be asymmetric)
  double lower = 0.0, upper = 0.0;
  bool at_bound = false;
  bool log_scale = false;  ///< fitted as log10 (the "range" of a warning is then in decades)
};

struct Step {
  std::string effect;
  std::vector<Parameter> parameters;
  double delta_bic = 0.0;     ///< BIC(after) - BIC(before), negative = better
  double likelihood_ratio = 0.0;   ///< n_eff ln(RSS before / RSS after) of the accepted trial
  double lr_threshold = 0.0;       ///< chi^2(k) quantile at 1 - false_alarm / forms tried
  double effective_samples = 0.0;  ///< n (1 - rho1) / (1 + rho1) of the trial's residual
  Gap gap_after;
  Region region = Region::approach_far;  ///< where the residual sat before this step
  std::string signature;                 ///< what pointed to the effect
  std::string form;                      ///< the functional form that won (BIC), e.g. "constant_volume"
};

/// One assumption of the base model and where it came from (docs/diagnose.md "Base model").
struct Assumption {
  std::string name;    ///< "reduced_modulus", "contact_model", "debye_length", ...
  std::string value;   ///< as printed, with its unit ("45.2 GPa", "DMT", "9.61 nm")
  double number = std::numeric_limits<double>::quiet_NaN();  ///< SI value where numeric
  std::string source;  ///< "metadata youngs_modulus, ...", "flag --rigid-contact", "default"
};

/// A candidate that lowered the BIC but was not named: a fitted parameter at a bound of
/// its range (or not resolved from the value where the effect vanishes).
struct Unresolved {
  std::string effect, form, parameter;
  Region region = Region::approach_far;  ///< the region it tried to fix
  std::string reason;
};

struct Options {
  std::vector<std::string> candidates;  ///< empty: all_candidates() that suit the environment
  bool fit_hamaker = false;
  /// Probability that one step names an effect that is not there (likelihood-ratio test,
  /// Bonferroni over the forms tried in the step; docs/diagnose.md "Acceptance").
  double false_alarm = 0.01;
  /// Extra demand, off at 0: the accepted candidate must also lower the BIC by more.
  double min_delta_bic = 0.0;
  std::size_t max_steps = 4;
  double near_field_m = 30e-9;          ///< approach near field before the contact point
  std::size_t grid_points = 10;         ///< coarse grid per parameter before refinement
  int max_iterations = 20;              ///< Levenberg-Marquardt iterations (final polish)
  std::size_t max_evaluations = 60;     ///< Nelder-Mead evaluations per fitted parameter
  std::size_t model_points = 2000;      ///< samples of each simulated curve at most (interpolated)
  /// Base contact rigid (hard wall) instead of the elastic contact of the stated moduli.
  bool rigid_contact = false;
  /// Progress of the stages (fraction 0..1 of max_steps steps; what runs: "base model",
  /// "step 1: capillary (kelvin) 3/12", ...), e.g. for a progress line; empty: none.
  std::function<void(double fraction, const std::string& stage)> progress{};
  void validate() const;
};

/// One candidate's best fit at one step (reported for transparency).
struct Trial {
  std::string effect;
  std::string form;                  ///< the form fitted (each form is one trial)
  double delta_bic = 0.0;
  double likelihood_ratio = 0.0, lr_threshold = 0.0, effective_samples = 0.0;  ///< as in Step
  double region_rms_after_nN = 0.0;  ///< in the region where the residual sat
  bool accepted = false;
  std::string reason;                ///< why accepted or not
};

struct Result {
  Gap initial, final;
  std::vector<Step> steps;
  std::vector<std::string> missing_effects;  ///< names of the accepted steps, in order
  std::vector<std::vector<Trial>> trials;    ///< per step (the last has no acceptance)
  std::vector<std::string> notes;
  std::map<std::string, double> nuisance;    ///< fitted shift/offset (first curve), hamaker
  std::size_t simulations = 0;
  double wall_s = 0.0;
  /// Noise of the force residual (nN rms per sample, the deflection noise from the
  /// curve's second differences times k): the floor no model removes.
  double noise_nN = 0.0;
  /// Measured curve (first of the batch, deflection in metres) and the model curve of
  /// each stage (0 = base, i = after step i), both on the measured z grid, for figures.
  ForceCurve measured;
  std::vector<ForceCurve> models;
  /// The quasi-static model of each stage (0 = base, i = after step i) of the first curve,
  /// as fitted: simulator parameters and effects (so a stage can be re-simulated, e.g. by
  /// the DEM check below).
  std::vector<sim::SimulationParameters> stage_parameters;
  std::vector<std::vector<sim::Effect>> stage_effects;
  /// The base model's assumptions (first curve) with their sources.
  std::vector<Assumption> base_model;
  /// Candidates that lowered the BIC but were not named (parameter at a bound, ...).
  std::vector<Unresolved> unresolved;
  /// "explained" (systematic gap after <= 2 x noise floor), "partly_explained" (effects
  /// named, the gap shrank, but more is left) or "unexplained".
  std::string verdict;
  Region verdict_region = Region::approach_far;  ///< where the residual still sits most
  std::string verdict_text;                      ///< the verdict with the region that still disagrees
  std::vector<std::string> warnings;             ///< parameters not determined, sign conventions
};

/// The systematic part of a gap: sqrt(max(0, gap^2 - noise^2)), the RMS residual left
/// once the noise floor (Result::noise_nN) is taken out (white noise adds in quadrature).
double systematic_gap_nN(double gap_nN, double noise_nN);

/// Diagnoses one measured curve. Needs k, R and (unless fit_hamaker) the hamaker key in
/// the metadata; throws MissingMetadata naming the key otherwise.
Result diagnose(const ForceCurve& measured, const Options& options = {});
/// Batch mode: curves of one experiment share the effect parameters (fitted jointly);
/// alignment is per curve. Gaps are over all curves.
Result diagnose(std::span<const ForceCurve> measured, const Options& options = {});


// --- DEM check of the diagnosis (`afm diagnose --model dem`) ---------------------------
//
// A DEM run inside a fit loop of hundreds of evaluations is too slow, so the candidate
// search and the fits stay quasi-static; afterwards every stage's model (base, after step
// 1, ...) is re-simulated with the DEM (afm/dem.hpp: the tip particle on an ideal spring
// from a kinematic piezo, above the sample wall) and compared with the measurement by the
// diagnosis' own gap (alignment, regions, residual). Effects map onto the DEM slots:
// asperity -> VdwCohesion asperity bracket, double_layer -> DoubleLayerForce, capillary ->
// CapillaryForce, hydrodynamic_drag -> DragForce, contact_compliance -> HertzNormal;
// virtual_deflection and thermal_drift are measurement artefacts, added to the DEM signal
// by the quasi-static simulator's own artefact code. See docs/diagnose.md "--model dem".

struct DemCheckOptions {
  /// Refuse (InvalidArgument naming the count) when one stage's run would need more steps.
  std::size_t max_steps = 200'000'000;  // about 6 s of DEM at 30 ns per step
  /// Tip-wall linear contact stiffness / k (the quasi-static base contact is rigid; the
  /// DEM's ideal-spring default is 1000 k: contact slope 0.1 % softer).
  double contact_stiffness_ratio = 1000.0;
  /// Damping ratio of the cantilever bond (numerical: 1 = critical, the tip settles fastest).
  double damping_ratio = 1.0;
  /// The DEM speed: the tip settles to 1e-3 of a disturbance within this fraction of the
  /// measured sample spacing (see docs). Smaller = slower, more steps, closer to static.
  double settle_fraction = 0.5;
  /// Within jump_window_samples measured sample spacings of the quasi-static snap-in and
  /// snap-off the DEM runs this many times slower (the saddle-node there slows the
  /// dynamics, so the DEM jump lags); 1 = off. Off when the stage has drag.
  double jump_slowdown = 10.0;
  double jump_window_samples = 3.0;
  double particle_density_kg_per_m3 = 3150.0;  ///< tip particle (thesis PC particle)
  double steps_per_contact = 50.0;              ///< dt = 0.9 t_c / this (MFiX: 50)
  void validate() const;
};

/// The DEM re-simulation of one stage.
struct DemStage {
  std::string label;                  ///< "base", "after asperity", ...
  std::vector<std::string> effects;   ///< the stage's effects
  Gap gap;                            ///< the DEM curve's gap (same code as the quasi-static one)
  double gap_quasistatic_nN = 0.0;    ///< the quasi-static gap of the stage on this curve (= the diagnosis' for one curve)
  double pulloff_dem_m = 0.0;         ///< sim::simple_pulloff of the DEM curve
  double pulloff_quasistatic_m = 0.0; ///< the same rule on the quasi-static curve of the stage
  double pulloff_agreement_pct = 0.0; ///< 100 (DEM - quasi-static) / quasi-static
  /// z of the DEM's snap-off (its largest retract jump) minus the quasi-static one's: the
  /// dynamic delay of the jump, which the gap sees where it exceeds a sample spacing.
  double snap_off_shift_m = 0.0;
  std::vector<std::string> unmapped;  ///< parts of the stage the DEM does not carry (named)
  double time_step_s = 0.0;           ///< this stage's (a Hertz contact changes it)
  std::size_t steps = 0;
  double wall_s = 0.0;
  ForceCurve curve;                   ///< the DEM curve (simulator frame, artefacts added)
};

struct DemCheck {
  double speed_m_per_s = 0.0;          ///< piezo speed of the DEM runs (quasi-static limit)
  double measured_speed_m_per_s = 0.0;
  double time_step_s = 0.0;            ///< from the contact period check (0.9 t_c / 50)
  double contact_stiffness_N_per_m = 0.0;
  std::size_t steps = 0;               ///< over all stages
  double wall_s = 0.0;
  std::vector<DemStage> stages;        ///< 0 = base, i = after step i
  std::vector<std::string> notes;
};

/// The planned DEM time step, speed and steps per stage for a diagnosis of `measured`,
/// without running it (the step count is that of the base stage).
struct DemPlan {
  double speed_m_per_s = 0.0, time_step_s = 0.0, contact_stiffness_N_per_m = 0.0;
  double travel_m = 0.0;
  std::size_t steps = 0;
};
DemPlan plan_dem_check(const ForceCurve& measured, const Result& result, const DemCheckOptions& options = {});

/// Re-simulates every stage of `result` (a diagnosis of `measured` with `options`; for a
/// batch, pass its first curve) with the DEM. Throws InvalidArgument when a stage needs
/// more than DemCheckOptions::max_steps steps (the message names the count and the limit).
DemCheck dem_check(const ForceCurve& measured, const Options& options, const Result& result,
                   const DemCheckOptions& dem_options = {});

}  // namespace afm::diagnose
