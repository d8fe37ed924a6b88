// Internal parts of the discrepancy diagnosis shared by its translation units
// (candidates.cpp: the candidate effects and their forms; prepare.cpp: the measured curve
// and the base model; evaluator.cpp: the model evaluation, alignment and gaps; fit.cpp:
// fits, BIC and intervals; diagnose.cpp: the step driver and the verdict). Not installed.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "afm/curve.hpp"
#include "afm/diagnose.hpp"
#include "afm/simulate.hpp"

namespace afm::diagnose::detail {

// ---------------------------------------------------------------- candidates
struct ParamDef {
  const char* name;
  double lo, hi;  // physical bounds
  bool log;       // fitted as log10
  double none;    // the value at which the effect vanishes (a bound, or 0)
};


struct Prepared;

struct CandidateDef {
  std::string name;
  std::vector<ParamDef> params;
  std::function<sim::Effect(const std::vector<double>& physical, const Prepared&)> make;
  bool liquid_only = false, air_only = false;
  std::string form;  // the functional form (forms of one effect compete by BIC)
  std::function<bool(const Prepared&)> available{};  // e.g. the Kelvin form needs a stated humidity
};

// ---------------------------------------------------------------- prepared data
struct Prepared {
  const ForceCurve* src = nullptr;
  sim::SimulationParameters base;
  std::vector<double> z, d;        // measured, approach then retract (metres)
  std::vector<double> t;           // measured time (s) of each sample, for the drift
  std::vector<Region> region;
  std::vector<char> at_jump;       // sample next to a measured jump (snap-in, snap-off)
  std::size_t n_app = 0;
  double sigma = 0.0;              // deflection noise (m), residual scale
  double noise_m = 0.0;            // deflection noise (m): far-field scatter, else second differences
  double noise_white_m = 0.0;      // the second-difference (white-noise) estimate
  double noise_phi = 0.0;          // lag-1 autocorrelation of the noise (AR(1))
  double k = 0.0;
  double delta_meas = 0.0;         // measured pull-off deflection
  double z_contact = 0.0;
  double shift0_m = 0.0;           // initial piezo shift: measured z = model z + shift
  double model_z_min_m = 0.0;      // the model's retract must reach this z (model frame)
  bool liquid = false;
  // Too few approach far-field samples to fix the deflection offset (a short approach):
  // the retract far field serves as the baseline of the alignment too. Without a baseline
  // the contact region alone cannot tell a piezo shift from an offset (slope 1).
  bool align_on_retract_far = false;
  // The base model beyond SimulationParameters: the effects the metadata states (the
  // elastic contact of the stated moduli), the stated E* (the contact_compliance
  // candidate's no-effect value), the Debye length of the stated ionic strength, the
  // Kelvin radius of the stated humidity, and every assumption with its source.
  std::vector<sim::Effect> base_effects;
  std::optional<double> base_e_star;
  std::optional<double> debye_m;
  std::optional<double> kelvin_radius_m;
  double temperature_K = 298.15;   // of the base model (the double layer's kT/e)
  std::vector<Assumption> assumptions;
};

// Fewest approach far-field samples that fix the alignment's deflection offset.
constexpr std::ptrdiff_t kMinBaselineSamples = 20;

// A curve without a piezo speed in its metadata is simulated at this speed; diagnose()
// says so in the notes (drag forces and drift rates scale with it).
constexpr double kAssumedSpeed_m_per_s = 1e-6;

// ---------------------------------------------------------------- candidates.cpp
/// Every candidate form (the effect vocabulary of the simulator, sim::effect_names, in its order).
const std::vector<CandidateDef>& candidate_defs();
// The value of parameter k of candidate d at which the effect vanishes on curve p: the
// definition's, except for contact_compliance over an elastic base model (the stated E*).
double none_value(const CandidateDef& d, std::size_t k, const Prepared& p);
// Every form of the candidate effect `name`.
std::vector<const CandidateDef*> defs_of(const std::string& name);

// Linear parameters are fitted in units of their half range, so every internal
// coordinate is of order one.
inline double scale_of(const ParamDef& p) { return 0.5 * (p.hi - p.lo); }
inline double to_internal(const ParamDef& p, double v) { return p.log ? std::log10(v) : v / scale_of(p); }
inline double to_physical(const ParamDef& p, double u) { return p.log ? std::pow(10.0, u) : u * scale_of(p); }
inline double lower_internal(const ParamDef& p) { return p.log ? std::log10(p.lo) : p.lo / scale_of(p); }
inline double upper_internal(const ParamDef& p) { return p.log ? std::log10(p.hi) : p.hi / scale_of(p); }

// ---------------------------------------------------------------- model state
// The current model: the accepted effects with their parameters (internal coordinates),
// and the optional free Hamaker constant. The alignment is solved at every evaluation.
struct Term {
  const CandidateDef* def;
  std::vector<double> u;  // internal coordinates
};

struct Model {
  std::vector<Term> terms;
  bool fit_hamaker = false;
  double log10_hamaker = 0.0;
  /// Empty: every evaluation aligns the model itself (far field and contact region).
  /// Else per curve (shift nm, offset nm), fitted with the rest over the whole curve.
  std::vector<std::array<double, 2>> alignment;
};

// ---------------------------------------------------------------- prepare.cpp
bool is_liquid(const Metadata& m);
/// The measured curve c ready for the fits: samples, regions, jumps, noise and base model.
Prepared prepare(const ForceCurve& c, const Options& o);

// ---------------------------------------------------------------- evaluator.cpp
std::vector<sim::Effect> effects_of(const Model& m, const Prepared& p);
// Every effect of one simulation of curve p: the base model's (the stated elastic contact;
// replaced by a fitted contact_compliance term) and the model's terms.
std::vector<sim::Effect> all_effects_of(const Model& m, const Prepared& p);

struct Evaluator {
  const std::vector<Prepared>* curves = nullptr;
  std::size_t* simulations = nullptr;
  /// When set, stands in for the quasi-static simulator (the DEM curves of dem_check.cpp).
  std::function<sim::SimulationResult(const Model&, std::size_t)> simulator{};
  /// Lag-1 correlation of the noise (AR(1)); the residuals are prewhitened with it.
  double ar1_phi = 0.0;

  // The model curve of one evaluation: the simulated physical deflection (in the model's
  // z frame, before shift/offset) and the measurement artefacts, which are added on the
  // measured grid (measured z and time), not simulated: a baseline slope or drift then
  // does not depend on the piezo shift nor on the model's z range and time axis, so the
  // model range can extend beyond the measured one (Run::artefact).
  struct Run : sim::SimulationResult {
    double slope = 0.0;         // virtual deflection, per measured z
    double rate_m_per_s = 0.0;  // deflection drift, per measured time
    // Interference ripple (amplitude sin(2 pi z / period + phase), measured z) and drift
    // settling (amplitude (1 - e^(-t/tau)), t from the first measured sample).
    double ripple_m = 0.0, ripple_period_m = 1.0, ripple_phase_rad = 0.0;
    double settling_m = 0.0, settling_time_s = 1.0;
    double artefact(const Prepared& p, std::size_t i) const {
      double a = slope * p.z[i] + rate_m_per_s * p.t[i];
      if (ripple_m != 0.0) a += ripple_m * std::sin(2.0 * 3.14159265358979323846 * p.z[i] / ripple_period_m + ripple_phase_rad);
      if (settling_m != 0.0) a += settling_m * (1.0 - std::exp(-(p.t[i] - p.t.front()) / settling_time_s));
      return a;
    }
  };
  // The last simulation of each curve and what it was made of (the Hamaker constant and
  // the physical terms): a model that differs from it only in its measurement artefacts
  // (slope, drift, ripple, settling: added on the measured grid) reuses it. The simulator
  // is deterministic, so a reuse gives the same curve.
  struct Cached {
    bool valid = false;
    double log10_hamaker = 0.0;
    std::vector<std::pair<const CandidateDef*, std::vector<double>>> terms;
    sim::SimulationResult result;
  };
  mutable std::vector<Cached> cache{};

  Run simulate(const Model& m, std::size_t c) const;
  // Model deflection and slope at measured z (model frame z - shift).
  static void sample(const Segment& s, double z, bool ascending, double& value, double& slope,
                     std::size_t* hint = nullptr);
  // Aligns the model to curve c: piezo shift and deflection offset (evaluator.cpp).
  std::array<double, 2> align(std::size_t c, const Run& r) const;
  // Model deflection at the measured samples (metres), aligned.
  std::vector<double> model_on_grid(std::size_t c, const Run& r, std::array<double, 2>* alignment = nullptr,
                                    std::vector<char>* usable = nullptr, const Model* explicit_alignment = nullptr) const;
  // Normalised residuals (measured - model) / sigma of curve c, prewhitened for AR(1) noise.
  void residuals(const Model& m, std::size_t c, double* r) const;
  double rss(const Model& m) const;
  // Over the samples usable for m (and for `other`, when given): the lag-1
  // autocorrelation of m's prewhitened residuals (pairs within a segment), the number of
  // samples, and the RSS of m and of `other` on them.
  struct ResidualStats {
    double lag1 = 0.0;
    std::size_t used = 0;
    double rss = 0.0, rss_other = 0.0;
  };
  ResidualStats residual_stats(const Model& m, const Model* other = nullptr) const;
};

std::size_t total_points(const std::vector<Prepared>& curves);
// The model's jumps (z intervals of segment s steeper than any stable branch, |dd/dz| > 1),
// whether z lies within h of one, and the measured spacing around sample i.
std::vector<std::pair<double, double>> jump_intervals(const Segment& s);
bool near_jump(const std::vector<std::pair<double, double>>& jumps, double z, double h);
double spacing_at(const Prepared& p, std::size_t i);
// Approach and retract segments of curve p with the given deflection on its measured grid.
std::vector<Segment> segments_on_grid(const Prepared& p, const std::vector<double>& deflection);
Gap gap_of(const Evaluator& ev, const Model& m, std::vector<ForceCurve>* model_curves = nullptr);
// Region whose squared residual in excess of the noise contributes most.
Region worst_region(const Gap& g, double noise_nN);
// Mean signed residual in a region (nN): positive = measured above the model.
double mean_residual(const Evaluator& ev, const Model& m, Region region);

// ---------------------------------------------------------------- fit.cpp
// The alignment (shift, offset per curve) counts as fitted parameters too.
std::size_t free_parameters(const Model& m, std::size_t curves);
// BIC (Schwarz 1978) of a least-squares fit with n (prewhitened) residuals and k free parameters.
double bic(double rss, std::size_t n, std::size_t k);

// Effective number of independent samples of n residuals with lag-1 autocorrelation rho
// (AR(1); Bartlett 1946): n (1 - rho) / (1 + rho), rho clamped to [0, 0.99].
double effective_samples(std::size_t n, double rho);
// Threshold of the likelihood-ratio test of one candidate form with dk parameters: the
// chi^2(dk) quantile at 1 - alpha / tests (Wilks 1938; Bonferroni over the forms tried in
// one step), so a step names an effect that is not there with probability <= alpha.
double lr_threshold(double alpha, std::size_t tests, std::size_t dk);

struct FitOutcome {
  Model model;
  double rss = 0.0;
  std::vector<double> sd_internal;  // per packed parameter (NaN when not estimable)
};

// Levenberg-Marquardt polish (Ceres) of every free parameter of `start`, with covariance.
FitOutcome refine(const Evaluator& ev, const Model& start, int max_iterations);
// Derivative-free (bounded Nelder-Mead) fit of every free parameter of `m`; with `restart`,
// a second Nelder-Mead from the best point with smaller steps (half the evaluations).
FitOutcome fit_model(const Evaluator& ev, const Model& m, std::size_t max_evals, bool restart = true);
// 95 % profile interval of packed coordinate k, the others held at the optimum.
std::pair<double, double> profile_interval(const Evaluator& ev, const Model& m, std::size_t k, double rss_min,
                                           double lo_bound, double hi_bound, std::size_t n);
// Best point of a coarse grid over the parameters of term `ti` of `m` (the rest held).
std::pair<std::vector<double>, double> grid_best(const Evaluator& ev, Model m, std::size_t ti, const Options& o,
                                                 const Metadata& meta);

}  // namespace afm::diagnose::detail
