// Discrepancy diagnosis (see afm/diagnose.hpp): the step driver (candidates tried, the
// best accepted by BIC, backfitting, polish, intervals) and the verdict. The parts live
// beside it (internal.hpp): candidates.cpp, prepare.cpp, evaluator.cpp, fit.cpp. The fits
// use Ceres (bounded Levenberg-Marquardt with central-difference Jacobians, since the
// simulator follows branches and is not differentiable through its jumps) after a coarse
// grid search.
#include "afm/diagnose.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <string>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "diagnose/gap_hook.hpp"
#include "diagnose/internal.hpp"

namespace afm::diagnose {

const char* to_string(Region r) {
  switch (r) {
    case Region::approach_far: return "approach_far";
    case Region::approach_near: return "approach_near";
    case Region::contact: return "contact";
    case Region::retract_adhesive: return "retract_adhesive";
    case Region::pulloff: return "pulloff";
    case Region::retract_far: return "retract_far";
  }
  return "?";
}

// The candidates are the effect vocabulary of the simulator (sim::effect_names), in its order.
const std::vector<std::string>& all_candidates() { return sim::effect_names(); }

void Options::validate() const {
  for (const auto& c : candidates) {
    const auto& all = all_candidates();
    if (std::find(all.begin(), all.end(), c) == all.end()) {
      std::string list;
      for (const auto& a : all) list += (list.empty() ? "" : ", ") + a;
      throw InvalidArgument("diagnose: unknown candidate '" + c + "' (known: " + list + ")");
    }
  }
  if (!(false_alarm > 0.0 && false_alarm < 1.0))
    throw InvalidArgument("diagnose::Options::false_alarm = " + std::to_string(false_alarm) +
                          ". Violated constraint: 0 < false_alarm < 1");
  if (!(min_delta_bic >= 0.0))
    throw InvalidArgument("diagnose::Options::min_delta_bic = " + std::to_string(min_delta_bic) +
                          ". Violated constraint: min_delta_bic >= 0");
  if (!(near_field_m > 0.0))
    throw InvalidArgument("diagnose::Options::near_field_m must be positive");
  if (grid_points < 3 || grid_points > 200)
    throw InvalidArgument("diagnose::Options::grid_points = " + std::to_string(grid_points) +
                          ". Violated constraint: 3 <= grid_points <= 200");
  if (max_iterations < 1) throw InvalidArgument("diagnose::Options::max_iterations must be >= 1");
  if (model_points < 200) throw InvalidArgument("diagnose::Options::model_points must be >= 200");
}

double systematic_gap_nN(double gap_nN, double noise_nN) {
  return std::sqrt(std::max(0.0, gap_nN * gap_nN - noise_nN * noise_nN));
}

using namespace detail;

namespace {

std::string describe(Region r, double mean_nN, double pulloff_err) {
  const char* sense = mean_nN > 0 ? "above" : "below";
  switch (r) {
    case Region::approach_far:
      return fmt::format("approach far field: measured {} the model on average by {:.3g} nN (baseline shape)", sense, std::fabs(mean_nN));
    case Region::approach_near:
      return fmt::format("approach near field and snap-in: measured {} the model by {:.3g} nN ({} before contact)",
                         sense, std::fabs(mean_nN), mean_nN > 0 ? "repulsion" : "extra attraction");
    case Region::contact:
      return fmt::format("contact region: measured {} the model by {:.3g} nN (contact slope)", sense, std::fabs(mean_nN));
    case Region::retract_adhesive:
    case Region::pulloff:
      return fmt::format("{}: model pull-off {:+.3g} % off the measured one", to_string(r), pulloff_err);
    case Region::retract_far:
      return fmt::format("retract far field: measured {} the model by {:.3g} nN (baseline offset or tail)", sense, std::fabs(mean_nN));
  }
  return "";
}

// The first parameter of term t fitted at a bound of its range (within 1e-3 of the
// range), or nullptr: such a fit says the effect wanted more than its physical range
// allows (or its absence), so it is never named (docs/diagnose.md "Honest verdicts").
const ParamDef* at_bound_parameter(const Term& t) {
  for (std::size_t k = 0; k < t.u.size(); ++k) {
    const ParamDef& pd = t.def->params[k];
    const double lo = lower_internal(pd), hi = upper_internal(pd), span = hi - lo;
    if (std::fabs(t.u[k] - lo) < 1e-3 * span || std::fabs(t.u[k] - hi) < 1e-3 * span) return &pd;
  }
  return nullptr;
}

std::optional<std::string> undetermined(const std::string& effect, const Parameter& p);
std::string double_layer_sign_note(const Step& st);

// The verdict (explained: systematic gap after <= 2 x the noise floor; partly_explained:
// effects named and the gap shrank but more is left; unexplained), the region that still
// disagrees most, and the warnings on the named parameters: a 95 % interval over most of
// the range ("not determined by this curve") and signs against the input convention.
void add_verdict(Result& res) {
  const double noise = res.noise_nN;
  const double sys0 = systematic_gap_nN(res.initial.rms_nN, noise);
  const double sys1 = systematic_gap_nN(res.final.rms_nN, noise);
  res.verdict_region = worst_region(res.final, noise);
  const auto ri = static_cast<std::size_t>(res.verdict_region);
  if (sys1 <= 2.0 * noise) {
    res.verdict = "explained";
    res.verdict_text = fmt::format("explained: systematic gap {:.3g} nN <= 2 x the noise floor {:.3g} nN", sys1, noise);
  } else {
    res.verdict = !res.steps.empty() && sys1 < sys0 ? "partly_explained" : "unexplained";
    res.verdict_text = fmt::format("{}: systematic gap {:.3g} nN (from {:.3g}) > 2 x the noise floor {:.3g} nN; {} still "
                                   "disagrees ({:.3g} nN RMS over {} points)",
                                   res.verdict, sys1, sys0, noise, to_string(res.verdict_region),
                                   res.final.region_rms_nN[ri], res.final.region_points[ri]);
  }
  for (const auto& st : res.steps) {
    for (const auto& p : st.parameters) {
      if (const auto w = undetermined(st.effect, p)) res.warnings.push_back(*w);
      if (p.value < 0.0 && p.name == "slope")
        res.warnings.push_back(fmt::format("{}.slope = {:.4g} < 0: the deflection falls as z rises toward the sample "
                                           "(convention: deflection positive away from the sample)", st.effect, p.value));
      if (p.value < 0.0 && p.name == "deflection_rate_m_per_s")
        res.warnings.push_back(fmt::format("{}.deflection_rate = {:.4g} m/s < 0: the deflection drifts toward the "
                                           "sample (convention: deflection positive away from the sample)", st.effect, p.value));
    }
    if (st.effect == "double_layer") res.notes.push_back(double_layer_sign_note(st));
  }
}

// "Not determined by this curve" (docs/diagnose.md "Honest verdicts"): a 95 % interval over
// more than half the parameter's range (in decades for a log parameter), or much wider than
// the value: for a log parameter an interval spanning more than a factor 10 (the value is
// not known to within a factor ~3 either way), for a linear one a half-width above |value|
// (the interval holds 0 and the opposite sign). A phase has no scale: only the first rule.
std::optional<std::string> undetermined(const std::string& effect, const Parameter& p) {
  const bool log = p.log_scale && p.lower > 0.0;
  const double span = log ? std::log10(p.upper / p.lower) : p.upper - p.lower;
  const double width = log ? std::log10(std::max(p.high95, p.low95 * (1 + 1e-12)) / std::max(p.low95, 1e-300))
                           : p.high95 - p.low95;
  if (!std::isfinite(width)) return std::nullopt;
  if (width > 0.5 * span)
    return fmt::format("{}.{}: not determined by this curve (95 % interval {:.4g} .. {:.4g} spans {:.0f} % of its range)",
                       effect, p.name, p.low95, p.high95, 100.0 * width / span);
  if (log && width > 1.0)
    return fmt::format("{}.{} = {:.4g}: not determined by this curve (95 % interval {:.4g} .. {:.4g}, a factor {:.3g})",
                       effect, p.name, p.value, p.low95, p.high95, p.high95 / p.low95);
  const bool angle = p.name.find("_rad") != std::string::npos;
  if (!log && !angle && 0.5 * width > std::fabs(p.value))
    return fmt::format("{}.{} = {:.4g}: not determined by this curve (95 % interval {:.4g} .. {:.4g} is wider than "
                       "the value and holds 0)", effect, p.name, p.value, p.low95, p.high95);
  return std::nullopt;
}

// The sign convention of a fitted double layer: the force of two surfaces depends on the
// product of their potentials (psi^2, or tanh(e psi1/4kT) tanh(e psi2/4kT)), so a curve
// gives the relative sign, never the absolute one. surface_potential_V is |psi|.
std::string double_layer_sign_note(const Step& st) {
  double psi = 0.0;
  for (const auto& p : st.parameters)
    if (p.name == "surface_potential_V") psi = p.value;
  const bool opposite = st.form.find("opposite") != std::string::npos;
  return opposite ? fmt::format("double_layer ({}): sign convention: surface_potential_V = {:.3g} V is |psi|; tip and "
                                "sample carry opposite signs (attractive), and which of them is positive the curve "
                                "cannot tell", st.form, psi)
                  : fmt::format("double_layer ({}): sign convention: surface_potential_V = {:.3g} V is |psi| of both "
                                "surfaces, of the same sign (repulsive); the force is even in psi, so a pair at -{:.3g} V "
                                "fits as +{:.3g} V: the curve does not give the sign", st.form, psi, psi, psi);
}

// The likelihood-ratio test of one candidate fit against the model without it (`base`:
// the current model or the fit with the candidate dropped, whichever fits better), both
// over the samples usable in both (a fit that moves a model jump excludes other samples:
// compared over its own samples, it "gained" what it left out): LR = n_eff
// ln(RSS_base / RSS_fit) (2 x the log-likelihood gain of a Gaussian fit with the scale
// profiled out; Wilks 1938), n_eff the effective sample count of the candidate's
// prewhitened residual (its lag-1 autocorrelation: a residual still correlated after the
// AR(1) prewhitening, a systematic misfit or noise the AR(1) model misses, holds fewer
// independent samples), against the chi^2(dk) quantile at 1 - alpha / tests.
struct Decision {
  double lr = 0.0, threshold = 0.0, n_eff = 0.0;
  // The same ratio on every usable sample (no correlation correction): a fit pinned at a
  // bound leaves a correlated residual, so its n_eff is small although it tried to fix
  // a real disagreement; `unresolved` lists it when this one passes.
  double lr_uncorrected = 0.0;
};
Decision decide(const Evaluator& ev, const Model& fit, const Model& base, std::size_t dk, std::size_t tests,
                const Options& o) {
  Decision d;
  const auto st = ev.residual_stats(fit, &base);
  d.n_eff = effective_samples(st.used, st.lag1);
  const double gain = st.rss > 0.0 && st.rss_other > st.rss ? std::log(st.rss_other / st.rss) : 0.0;
  d.lr = d.n_eff * gain;
  d.lr_uncorrected = static_cast<double>(st.used) * gain;
  d.threshold = lr_threshold(o.false_alarm, tests, dk);
  return d;
}

// Appends the model of the current stage (first curve) to res.stage_parameters/effects.
void record_stage(Result& res, const std::vector<Prepared>& curves, const Model& m);

}  // namespace

Result diagnose(const ForceCurve& measured, const Options& options) {
  return diagnose(std::span<const ForceCurve>(&measured, 1), options);
}

Result diagnose(std::span<const ForceCurve> measured, const Options& options) {
  options.validate();
  if (measured.empty()) throw InvalidArgument("diagnose: no curves");
  const auto t0 = std::chrono::steady_clock::now();
  Result res;
  std::vector<Prepared> curves;
  curves.reserve(measured.size());
  for (const auto& c : measured) curves.push_back(prepare(c, options));
  const auto no_speed = std::count_if(measured.begin(), measured.end(),
                                      [](const ForceCurve& c) { return !c.meta.velocity_m_per_s; });
  if (no_speed > 0)
    res.notes.push_back(fmt::format("{} of {} curves give no piezo speed: {} um/s assumed (drag forces and drift rates "
                                    "scale with it)",
                                    no_speed, measured.size(), kAssumedSpeed_m_per_s / 1e-6));
  const bool liquid = curves.front().liquid;
  res.base_model = curves.front().assumptions;
  auto progress = [&](double fraction, const std::string& stage) {
    if (options.progress) options.progress(std::clamp(fraction, 0.0, 1.0), stage);
  };
  progress(0.0, "base model");
  // Noise of the force residual (nN rms per sample) over the batch.
  double noise_nN = 0.0;
  for (const auto& p : curves) noise_nN += (p.noise_m * p.k * 1e9) * (p.noise_m * p.k * 1e9);
  noise_nN = std::sqrt(noise_nN / static_cast<double>(curves.size()));
  res.noise_nN = noise_nN;
  Evaluator ev{&curves, &res.simulations};
  {
    double phi = 0.0;
    for (const auto& p : curves) phi += p.noise_phi / static_cast<double>(curves.size());
    ev.ar1_phi = phi;
    if (phi > 0.2)
      res.notes.push_back(fmt::format("coloured noise: lag-1 correlation {:.2f} of the far-field scatter, {:.3g} nN RMS "
                                      "(second differences alone: {:.3g} nN); the residuals are prewhitened (AR(1))",
                                      phi, noise_nN, curves.front().noise_white_m * curves.front().k * 1e9));
  }

  // Candidate list for this environment.
  std::vector<const CandidateDef*> cands;
  const auto& wanted = options.candidates.empty() ? all_candidates() : options.candidates;
  for (const auto& name : wanted) {
    const auto forms = defs_of(name);
    const CandidateDef& d = *forms.front();
    if (options.candidates.empty() && ((d.liquid_only && !liquid) || (d.air_only && liquid))) {
      res.notes.push_back(fmt::format("{} not tried: {}", d.name, d.liquid_only ? "only in liquid" : "only in air"));
      continue;
    }
    for (const CandidateDef* f : forms)
      if (!f->available || f->available(curves.front())) cands.push_back(f);
  }

  // Base model: only the alignment (and the Hamaker constant when asked) is fitted.
  Model model;
  model.fit_hamaker = options.fit_hamaker;
  model.log10_hamaker = std::log10(curves.front().base.hamaker_J);
  const std::size_t n = total_points(curves);
  const std::size_t nc = curves.size();
  if (model.fit_hamaker) model = fit_model(ev, model, options.max_evaluations).model;
  res.initial = gap_of(ev, model, &res.models);
  record_stage(res, curves, model);
  double current_rss = ev.rss(model);
  Gap current_gap = res.initial;
  res.measured.meta = measured.front().meta;
  res.measured.segments = segments_on_grid(curves.front(), curves.front().d);

  std::vector<const CandidateDef*> remaining = cands;
  for (std::size_t step = 0; step < options.max_steps && !remaining.empty(); ++step) {
    const Region where = worst_region(current_gap, noise_nN);
    const double where_rms = current_gap.region_rms_nN[static_cast<std::size_t>(where)];
    const double mean_where = mean_residual(ev, model, where);
    std::vector<Trial> trials;
    const CandidateDef* best_def = nullptr;
    FitOutcome best_fit;
    double best_dbic = 0.0;
    Decision best_decision;
    Gap best_gap;
    const double steps_total = static_cast<double>(options.max_steps);
    std::size_t tried = 0;
    for (const CandidateDef* d : remaining) {
      const std::size_t ti = tried++;
      progress((static_cast<double>(step) + 0.8 * static_cast<double>(ti) / static_cast<double>(remaining.size())) /
                   steps_total,
               fmt::format("step {}: {} ({}) {}/{}", step + 1, d->name, d->form, ti + 1, remaining.size()));
      // Coarse grid over the candidate's parameters (the rest held), then refinement of all.
      Model trial = model;
      trial.terms.push_back({d, std::vector<double>(d->params.size(), 0.0)});
      const std::size_t np = d->params.size();
      auto [best_u, best_rss] = grid_best(ev, trial, trial.terms.size() - 1, options, measured.front().meta);
      Trial t;
      t.effect = d->name;
      t.form = d->form;
      if (!std::isfinite(best_rss)) {
        t.reason = "the simulator rejected every grid point";
        trials.push_back(t);
        continue;
      }
      trial.terms.back().u = best_u;
      // Without the Nelder-Mead restart: the trials only rank the forms; the winner gets it below.
      FitOutcome fit = fit_model(ev, trial, options.max_evaluations * np, false);
      // The candidate's own share of the gain: its fit refines the earlier terms too, and
      // that refit alone (the candidate dropped again) may lower the RSS; the BIC is
      // compared with the better of the current model and that refit, so a candidate
      // fitted to no effect (a drag coefficient at its lower bound, a drift of zero) is
      // not named for the refit of the others.
      double base_rss = current_rss;
      Model base_model = model;
      if (!model.terms.empty()) {
        Model without = fit.model;
        without.terms.pop_back();
        try {
          if (const double r = ev.rss(without); r < base_rss) {
            base_rss = r;
            base_model = without;
          }
        } catch (const Error&) {
        }
      }
      const double dbic = bic(fit.rss, n, free_parameters(fit.model, nc)) - bic(base_rss, n, free_parameters(model, nc));
      const Gap g = gap_of(ev, fit.model);
      t.delta_bic = dbic;
      t.region_rms_after_nN = g.region_rms_nN[static_cast<std::size_t>(where)];
      // The decision (docs/diagnose.md "Acceptance"): a likelihood-ratio test at the stated
      // false-alarm rate on the effective sample count of the candidate's residual.
      const Decision dec = decide(ev, fit.model, base_model, np, remaining.size(), options);
      t.likelihood_ratio = dec.lr;
      t.lr_threshold = dec.threshold;
      t.effective_samples = dec.n_eff;
      // ... and the gap over the whole curve must not grow: an effect that lowers the
      // (prewhitened) RSS while the force gap rises explains nothing (a ripple fitted to the
      // numerical residue of a noise-free curve, AR(1) phi 0.98, did).
      const bool shrinks = t.region_rms_after_nN < 0.95 * where_rms && g.rms_nN <= current_gap.rms_nN;
      const bool bic_ok = !(options.min_delta_bic > 0.0) || dbic < -options.min_delta_bic;
      const bool significant = dec.lr > dec.threshold && bic_ok;
      if (!(dec.lr > dec.threshold))
        t.reason = fmt::format("likelihood ratio {:.1f} on {:.0f} effective samples, not above {:.1f} (false-alarm rate "
                               "{:.3g} over {} forms)", dec.lr, dec.n_eff, dec.threshold, options.false_alarm, remaining.size());
      else if (!bic_ok) t.reason = fmt::format("BIC lowered by {:.1f}, not by more than {:.0f}", -dbic, options.min_delta_bic);
      else if (!shrinks) t.reason = fmt::format("does not shrink the residual in {} (or the whole gap grows)", to_string(where));
      else t.reason = "passes";
      const ParamDef* bound = at_bound_parameter(fit.model.terms.back());
      if (bound != nullptr) {
        const double v = to_physical(*bound, fit.model.terms.back().u[static_cast<std::size_t>(bound - d->params.data())]);
        if (dec.lr_uncorrected > dec.threshold && bic_ok && shrinks)
          res.unresolved.push_back({d->name, d->form, bound->name, where,
                                    fmt::format("{} = {:.4g} at a bound of its range [{:.4g}, {:.4g}]", bound->name, v,
                                                bound->lo, bound->hi)});
        t.reason = fmt::format("not named: {} = {:.4g} at a bound of its range", bound->name, v);
      }
      if (bound == nullptr && significant && shrinks && (best_def == nullptr || dbic < best_dbic)) {
        best_def = d;
        best_decision = dec;
        best_fit = fit;
        best_dbic = dbic;
        best_gap = g;
      }
      trials.push_back(t);
    }
    for (auto& t : trials)
      if (best_def != nullptr && t.effect == best_def->name && t.form == best_def->form) {
        t.accepted = true;
        t.reason = "accepted: lowest BIC";
      }
    res.trials.push_back(trials);
    if (best_def == nullptr) break;
    progress((static_cast<double>(step) + 0.8) / steps_total,
             fmt::format("step {}: {} ({}): refit and intervals", step + 1, best_def->name, best_def->form));
    // The winner's fit, continued with the restart (smaller steps) that the trials skip.
    {
      const FitOutcome f = fit_model(ev, best_fit.model, options.max_evaluations * best_def->params.size());
      if (f.rss < best_fit.rss) {
        best_dbic += bic(f.rss, n, free_parameters(f.model, nc)) - bic(best_fit.rss, n, free_parameters(best_fit.model, nc));
        best_fit.model = f.model;
        best_fit.rss = f.rss;
      }
    }
    // Backfitting (Hastie & Tibshirani 1990 ch. 4): an earlier effect, fitted before this
    // one was in the model, may sit in a basin where it mimicked this one (a long-range
    // double layer standing in for a baseline slope), which NM from there does not leave;
    // the residual it leaves then passes for a further effect. Each earlier term gets its
    // coarse grid again with the others at the new fit, then all are refined together;
    // kept when the RSS is lower.
    for (std::size_t ti = 0; ti + 1 < best_fit.model.terms.size(); ++ti) {
      Model alt = best_fit.model;
      auto [u, r] = grid_best(ev, alt, ti, options, measured.front().meta);
      if (!std::isfinite(r)) continue;
      alt.terms[ti].u = u;
      const FitOutcome f = fit_model(ev, alt, options.max_evaluations * u.size());
      if (f.rss < best_fit.rss) {
        best_dbic += bic(f.rss, n, free_parameters(f.model, nc)) - bic(best_fit.rss, n, free_parameters(best_fit.model, nc));
        best_fit.model = f.model;
        best_fit.rss = f.rss;
      }
    }
    // One more joint refit of all terms before the next step compares candidates with
    // it: a candidate's fit refines every term, so a current model short of its optimum
    // lets any candidate lower the BIC by that refit alone (see also `base_rss`).
    if (best_fit.model.terms.size() >= 2) {
      std::size_t total = 0;
      for (const auto& t : best_fit.model.terms) total += t.u.size();
      const FitOutcome f = fit_model(ev, best_fit.model, options.max_evaluations * total);
      if (f.rss < best_fit.rss) {
        best_dbic += bic(f.rss, n, free_parameters(f.model, nc)) - bic(best_fit.rss, n, free_parameters(best_fit.model, nc));
        best_fit.model = f.model;
        best_fit.rss = f.rss;
      }
    }
    // Polish the winner with Levenberg-Marquardt over its parameters and the alignment
    // together, over the whole curve (jump samples excluded, so the residual is smooth
    // there), for a covariance that carries the correlation with the alignment.
    FitOutcome polished;
    {
      Model start = best_fit.model;
      start.alignment.clear();
      for (std::size_t c = 0; c < nc; ++c) {
        std::array<double, 2> al{};
        (void)ev.model_on_grid(c, ev.simulate(start, c), &al);
        start.alignment.push_back({al[0] * 1e9, al[1] * 1e9});
      }
      polished = refine(ev, start, options.max_iterations);
      Model back = polished.model;
      back.alignment.clear();
      const double rss_back = ev.rss(back);
      if (rss_back < best_fit.rss) {
        best_dbic += bic(rss_back, n, free_parameters(back, nc)) - bic(best_fit.rss, n, free_parameters(best_fit.model, nc));
        best_fit.model = back;
        best_fit.rss = rss_back;
      }
    }

    Step st;
    st.effect = best_def->name;
    st.form = best_def->form;
    st.delta_bic = best_dbic;
    st.likelihood_ratio = best_decision.lr;
    st.lr_threshold = best_decision.threshold;
    st.effective_samples = best_decision.n_eff;
    st.region = where;
    st.signature = describe(where, mean_where, current_gap.pulloff_error_pct);
    // Parameters with their 95 % intervals, of every term (the earlier ones were refitted
    // with this one: their reported values follow the current model).
    auto report = [&](std::size_t ti) {
      std::vector<Parameter> out;
      std::size_t offset = best_fit.model.fit_hamaker ? 1 : 0;
      for (std::size_t j = 0; j < ti; ++j) offset += best_fit.model.terms[j].u.size();
      const Term& term = best_fit.model.terms[ti];
      for (std::size_t k = 0; k < term.u.size(); ++k) {
        const ParamDef& pd = term.def->params[k];
        Parameter par;
        par.name = pd.name;
        par.value = to_physical(pd, term.u[k]);
        par.lower = pd.lo;
        par.upper = pd.hi;
        par.log_scale = pd.log;
        auto [ulo, uhi] = profile_interval(ev, best_fit.model, offset + k, best_fit.rss, lower_internal(pd),
                                           upper_internal(pd), n);
        // Widen to the covariance interval of the joint polish where that is wider (it
        // carries the correlation with the alignment that the profile holds fixed).
        const double sd = polished.sd_internal.size() > offset + k ? polished.sd_internal[offset + k]
                                                                   : std::numeric_limits<double>::quiet_NaN();
        const double u_best = term.u[k];
        if (std::isfinite(sd)) {
          ulo = std::max(lower_internal(pd), std::min(ulo, u_best - 1.96 * sd));
          uhi = std::min(upper_internal(pd), std::max(uhi, u_best + 1.96 * sd));
        }
        par.low95 = to_physical(pd, ulo);
        par.high95 = to_physical(pd, uhi);
        par.u95 = 0.5 * (par.high95 - par.low95);
        const double span = upper_internal(pd) - lower_internal(pd);
        par.at_bound = std::fabs(term.u[k] - lower_internal(pd)) < 1e-3 * span ||
                       std::fabs(term.u[k] - upper_internal(pd)) < 1e-3 * span;
        out.push_back(par);
      }
      return out;
    };
    st.parameters = report(best_fit.model.terms.size() - 1);
    // The effect must be resolved from its absence: a parameter whose 95 % interval
    // holds the value where the effect vanishes (a drift or slope of 0), or fitted at the
    // bound where it vanishes (a drag coefficient at its lower bound), means the BIC gain came from the refit of the
    // earlier terms, not from this effect. It is not named, and as it was the best
    // candidate the search stops (the model before this step stays).
    {
      std::string unresolved;
      for (std::size_t k = 0; k < st.parameters.size(); ++k) {
        const ParamDef& pd = best_def->params[k];
        const Parameter& par = st.parameters[k];
        const double none = none_value(*best_def, k, curves.front());
        // Interior no-effect value (0, a stated E*): the interval holds it. At a bound (log
        // parameters): the fitted value sits at that bound.
        const bool interior = none > pd.lo && none < pd.hi;
        if (par.at_bound) unresolved = pd.name;  // the polish took it to a bound
        else if (interior ? par.low95 <= none && par.high95 >= none
                     : par.at_bound && std::fabs(to_internal(pd, par.value) - to_internal(pd, none)) <
                                           1e-3 * (upper_internal(pd) - lower_internal(pd)))
          unresolved = pd.name;
      }
      if (!unresolved.empty()) {
        for (auto& t : res.trials.back())
          if (t.accepted) {
            t.accepted = false;
            t.reason = fmt::format("not named: {} is not resolved from its no-effect value (the gain is the refit of the earlier effects)", unresolved);
          }
        res.notes.push_back(fmt::format("{} not named: {} is not resolved from the value where the effect vanishes", best_def->name, unresolved));
        res.unresolved.push_back({best_def->name, best_def->form, unresolved, where,
                                  fmt::format("{} not resolved from the value where the effect vanishes (its 95 % "
                                              "interval holds it): the gain was the refit of the earlier effects",
                                              unresolved)});
        break;
      }
    }
    for (std::size_t ti = 0; ti + 1 < best_fit.model.terms.size(); ++ti) {
      bool moved = false;
      for (std::size_t k = 0; k < model.terms[ti].u.size(); ++k) moved = moved || model.terms[ti].u[k] != best_fit.model.terms[ti].u[k];
      if (moved) res.steps[ti].parameters = report(ti);
    }
    model = best_fit.model;
    current_rss = best_fit.rss;
    st.gap_after = gap_of(ev, model, &res.models);
    record_stage(res, curves, model);
    current_gap = st.gap_after;
    res.steps.push_back(st);
    res.missing_effects.push_back(st.effect);
    const std::string named = best_def->name;  // every form of the named effect leaves the list
    remaining.erase(std::remove_if(remaining.begin(), remaining.end(),
                                   [&](const CandidateDef* c) { return c->name == named; }),
                    remaining.end());
  }
  res.final = current_gap;
  {
    std::array<double, 2> al{};
    (void)ev.model_on_grid(0, ev.simulate(model, 0), &al);
    res.nuisance["shift_m"] = al[0];
    res.nuisance["offset_m"] = al[1];
  }
  if (model.fit_hamaker) res.nuisance["hamaker_J"] = std::pow(10.0, model.log10_hamaker);
  // An effect listed as unresolved is dropped there when one of its forms was named, and
  // listed once (its first entry) otherwise.
  {
    std::vector<Unresolved> kept;
    for (const auto& u : res.unresolved) {
      const bool named = std::find(res.missing_effects.begin(), res.missing_effects.end(), u.effect) != res.missing_effects.end();
      const bool seen = std::any_of(kept.begin(), kept.end(), [&](const Unresolved& k) { return k.effect == u.effect; });
      if (!named && !seen) kept.push_back(u);
    }
    res.unresolved = kept;
  }
  add_verdict(res);
  progress(1.0, "done");
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

// ---------------------------------------------------------------- hooks for dem_check.cpp
namespace {
void record_stage(Result& res, const std::vector<Prepared>& curves, const Model& m) {
  sim::SimulationParameters sp = curves.front().base;
  if (m.fit_hamaker) sp.hamaker_J = std::pow(10.0, m.log10_hamaker);
  res.stage_parameters.push_back(sp);
  res.stage_effects.push_back(all_effects_of(m, curves.front()));
}
}  // namespace

namespace detail {
Gap gap_of_model_curve(const ForceCurve& measured, const Options& options, const ForceCurve& model_curve) {
  std::vector<Prepared> curves{prepare(measured, options)};
  std::size_t simulations = 0;
  Evaluator ev{&curves, &simulations, [&](const Model&, std::size_t) {
                 sim::SimulationResult r;
                 r.curve = model_curve;
                 return r;
               }};
  return gap_of(ev, Model{});
}
}  // namespace detail

}  // namespace afm::diagnose