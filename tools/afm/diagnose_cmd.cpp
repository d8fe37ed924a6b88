// afm diagnose CURVE...: where simulation and measurement disagree, the missing effects,
// and the gap before and after each.
#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include <fmt/format.h>

#include "afm/diagnose.hpp"
#include "afm/error.hpp"
#include "afm/units.hpp"
#include "afm/utf8.hpp"
#include "cli_common.hpp"
#include "plot_common.hpp"
#include "option_ranges.hpp"
#include "commands.hpp"
#include "progress.hpp"

namespace afm::cli {

namespace {

struct DiagnoseOptions {
  InputOptions in;
  std::string model = "quasistatic";
  std::string candidates;
  std::string hamaker;
  bool fit_hamaker = false;
  bool rigid_contact = false;
  bool batch = false;
  bool json = false;
  double min_delta_bic = diagnose::Options{}.min_delta_bic;
  double false_alarm = diagnose::Options{}.false_alarm;
  bool quiet = false;
  std::string plot;  ///< --plot: figure of the first curve's (or the batch's) diagnosis
  std::size_t dem_max_steps = diagnose::DemCheckOptions{}.max_steps;  ///< --dem-max-steps
};

// --model dem: the DEM check of every stage (see afm/diagnose.hpp, docs/diagnose.md).
void add_dem_json(nlohmann::json& j, const diagnose::DemCheck& d);
void print_dem_text(const diagnose::DemCheck& d);

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

nlohmann::json number_or_null(double v) {
  if (std::isfinite(v)) return v;
  return nullptr;
}

nlohmann::json result_json(const diagnose::Result& r, const std::string& file) {
  nlohmann::json j;
  j["file"] = to_valid_utf8(file);
  j["gap_initial_nN"] = r.initial.rms_nN;
  j["pulloff_error_initial_pct"] = r.initial.pulloff_error_pct;
  nlohmann::json regions;
  for (std::size_t i = 0; i < diagnose::kRegionCount; ++i)
    regions[diagnose::to_string(static_cast<diagnose::Region>(i))] = r.initial.region_rms_nN[i];
  j["gap_initial_by_region_nN"] = regions;
  j["steps"] = nlohmann::json::array();
  for (const auto& s : r.steps) {
    nlohmann::json sj, params, u95, interval;
    for (const auto& p : s.parameters) {
      params[p.name] = p.value;
      u95[p.name] = number_or_null(p.u95);
      interval[p.name] = {number_or_null(p.low95), number_or_null(p.high95)};
    }
    sj["effect"] = s.effect;
    sj["form"] = s.form;
    sj["parameters"] = params;
    sj["u95"] = u95;
    sj["interval95"] = interval;
    sj["delta_bic"] = s.delta_bic;
    sj["likelihood_ratio"] = s.likelihood_ratio;
    sj["lr_threshold"] = s.lr_threshold;
    sj["effective_samples"] = s.effective_samples;
    sj["gap_after_nN"] = s.gap_after.rms_nN;
    sj["pulloff_error_after_pct"] = s.gap_after.pulloff_error_pct;
    sj["region"] = diagnose::to_string(s.region);
    sj["signature"] = s.signature;
    j["steps"].push_back(sj);
  }
  j["gap_final_nN"] = r.final.rms_nN;
  j["pulloff_error_final_pct"] = r.final.pulloff_error_pct;
  j["missing_effects"] = r.missing_effects;
  // The noise floor and the gaps without it (sqrt(max(0, gap^2 - noise^2))).
  j["noise_nN"] = r.noise_nN;
  j["systematic_gap_initial_nN"] = diagnose::systematic_gap_nN(r.initial.rms_nN, r.noise_nN);
  j["systematic_gap_final_nN"] = diagnose::systematic_gap_nN(r.final.rms_nN, r.noise_nN);
  j["notes"] = r.notes;
  nlohmann::json base = nlohmann::json::array();
  for (const auto& a : r.base_model)
    base.push_back({{"name", a.name}, {"value", a.value}, {"si", number_or_null(a.number)}, {"source", a.source}});
  j["base_model"] = base;
  j["verdict"] = r.verdict;
  j["verdict_region"] = diagnose::to_string(r.verdict_region);
  j["verdict_text"] = r.verdict_text;
  nlohmann::json unresolved = nlohmann::json::array();
  for (const auto& u : r.unresolved)
    unresolved.push_back({{"effect", u.effect}, {"form", u.form}, {"parameter", u.parameter},
                          {"region", diagnose::to_string(u.region)}, {"reason", u.reason}});
  j["unresolved"] = unresolved;
  j["warnings"] = r.warnings;
  // Every candidate form fitted at each step, with its test and why it was or was not named.
  nlohmann::json trials = nlohmann::json::array();
  for (const auto& step : r.trials) {
    nlohmann::json ts = nlohmann::json::array();
    for (const auto& t : step)
      ts.push_back({{"effect", t.effect}, {"form", t.form}, {"delta_bic", number_or_null(t.delta_bic)},
                    {"likelihood_ratio", number_or_null(t.likelihood_ratio)},
                    {"lr_threshold", number_or_null(t.lr_threshold)},
                    {"effective_samples", number_or_null(t.effective_samples)}, {"accepted", t.accepted},
                    {"reason", t.reason}});
    trials.push_back(ts);
  }
  j["trials"] = trials;
  j["simulations"] = r.simulations;
  j["wall_s"] = r.wall_s;
  return j;
}

void print_text(const diagnose::Result& r, const std::string& file) {
  fmt::print("{}\n  base model:\n", file);
  for (const auto& a : r.base_model) fmt::print("    {:<16} {} ({})\n", a.name, a.value, a.source);
  fmt::print("  base model gap: {:.4g} nN RMS, pull-off error {:+.3g} %\n", r.initial.rms_nN,
             r.initial.pulloff_error_pct);
  for (std::size_t i = 0; i < diagnose::kRegionCount; ++i)
    fmt::print("    {:<17} {:.4g} nN ({} points)\n", diagnose::to_string(static_cast<diagnose::Region>(i)),
               r.initial.region_rms_nN[i], r.initial.region_points[i]);
  for (std::size_t k = 0; k < r.steps.size(); ++k) {
    const auto& s = r.steps[k];
    fmt::print("  step {}: add {}{} (likelihood ratio {:.1f} > {:.1f} on {:.0f} effective samples; delta BIC {:.1f}); "
               "signature: {}\n", k + 1, s.effect, s.form.empty() ? "" : " (" + s.form + ")", s.likelihood_ratio,
               s.lr_threshold, s.effective_samples, s.delta_bic, s.signature);
    for (const auto& p : s.parameters)
      fmt::print("    {} = {:.4g} +- {:.2g} (95 %: {:.4g} .. {:.4g}){}\n", p.name, p.value, p.u95, p.low95, p.high95,
                 p.at_bound ? " [at its bound]" : "");
    fmt::print("    gap after: {:.4g} nN RMS, pull-off error {:+.3g} %\n", s.gap_after.rms_nN,
               s.gap_after.pulloff_error_pct);
  }
  if (r.missing_effects.empty()) fmt::print("  missing effects: none (the base model agrees within the noise)\n");
  else {
    std::string list;
    for (const auto& e : r.missing_effects) list += (list.empty() ? "" : ", ") + e;
    fmt::print("  missing effects: {}\n", list);
  }
  fmt::print("  final gap: {:.4g} nN RMS ({} simulations, {:.2f} s)\n", r.final.rms_nN, r.simulations, r.wall_s);
  fmt::print("  noise floor: {:.4g} nN RMS; systematic gap (noise taken out) {:.4g} -> {:.4g} nN\n", r.noise_nN,
             diagnose::systematic_gap_nN(r.initial.rms_nN, r.noise_nN), diagnose::systematic_gap_nN(r.final.rms_nN, r.noise_nN));
  for (const auto& u : r.unresolved)
    fmt::print("  unresolved: {}{} (tried to fix {}): {}\n", u.effect, u.form.empty() ? "" : " (" + u.form + ")",
               diagnose::to_string(u.region), u.reason);
  fmt::print("  verdict: {}\n", r.verdict_text);
  for (const auto& w : r.warnings) fmt::print("  warning: {}\n", w);
  for (const auto& n : r.notes) fmt::print("  note: {}\n", n);
}

int run_diagnose(const DiagnoseOptions& o) {
  if (o.model != "quasistatic" && o.model != "dem")
    throw InvalidArgument("--model " + o.model + ": expected 'quasistatic' or 'dem'");
  const bool dem = o.model == "dem";
  diagnose::DemCheckOptions dem_opts;
  dem_opts.max_steps = o.dem_max_steps;
  dem_opts.validate();
  diagnose::Options opts;
  opts.candidates = split_list(o.candidates);
  opts.fit_hamaker = o.fit_hamaker;
  opts.rigid_contact = o.rigid_contact;
  opts.min_delta_bic = o.min_delta_bic;
  opts.false_alarm = o.false_alarm;
  opts.validate();
  std::optional<double> hamaker;
  if (!o.hamaker.empty()) hamaker = option_quantity(o.hamaker, units::dim::energy, "--hamaker");
  std::vector<FileError> errors;
  std::vector<ForceCurve> batch;
  std::vector<std::string> names;
  nlohmann::json results = nlohmann::json::array();
  std::size_t ok = 0;
  for_each_curve(
      o.in,
      [&](const std::string& file, std::size_t index, ForceCurve& c) {
        if (hamaker) c.meta.hamaker_J = *hamaker;
        const std::string name = index > 0 ? fmt::format("{} (curve {})", file, index) : file;
        if (o.batch) {
          batch.push_back(std::move(c));
          names.push_back(name);
          return;
        }
        ProgressLine bar("afm diagnose", !o.quiet);
        diagnose::Options with_progress = opts;
        with_progress.progress = [&bar, &name](double f, const std::string& stage) { bar.update(f, name + ": " + stage); };
        auto r = diagnose::diagnose(c, with_progress);
        bar.finish();
        std::optional<diagnose::DemCheck> d;
        if (dem) d = diagnose::dem_check(c, opts, r, dem_opts);
        if (!o.plot.empty() && ok == 0) render_diagnosis_plot(r, name, o.plot);
        if (o.json) {
          results.push_back(result_json(r, name));
          if (d) add_dem_json(results.back(), *d);
        } else {
          print_text(r, name);
          if (d) print_dem_text(*d);
        }
        ++ok;
      },
      errors);
  if (o.batch && !batch.empty()) {
    try {
      ProgressLine bar("afm diagnose", !o.quiet);
      diagnose::Options with_progress = opts;
      with_progress.progress = [&bar](double f, const std::string& stage) { bar.update(f, "batch: " + stage); };
      auto r = diagnose::diagnose(std::span<const ForceCurve>(batch), with_progress);
      bar.finish();
      std::optional<diagnose::DemCheck> d;
      if (dem) {
        d = diagnose::dem_check(batch.front(), opts, r, dem_opts);
        d->notes.push_back("batch: the DEM check re-simulates the first curve (" + names.front() + ") only");
      }
      if (!o.plot.empty()) render_diagnosis_plot(r, names.front(), o.plot);
      std::string all;
      for (const auto& n : names) all += (all.empty() ? "" : ", ") + n;
      if (o.json) {
        results.push_back(result_json(r, all));
        if (d) add_dem_json(results.back(), *d);
      } else {
        print_text(r, fmt::format("batch of {} curves", batch.size()));
        if (d) print_dem_text(*d);
      }
      ok = batch.size();
    } catch (const Error& e) {
      errors.push_back({"batch", e.what()});
    }
  }
  if (o.json) {
    nlohmann::json out;
    if (results.size() == 1 && errors.empty()) out = results[0];
    else out["results"] = results;
    out["errors"] = errors_json(errors);
    std::cout << out.dump(2) << "\n";
  }
  report_errors(errors);
  return batch_exit_code(ok, errors);
}

}  // namespace

void setup_diagnose(CLI::App& app) {
  auto o = std::make_shared<DiagnoseOptions>();
  auto* sub = app.add_subcommand(
      "diagnose", "Find where simulation and measurement disagree, name the missing effect, add it, show the gap shrink");
  add_input_options(sub, o->in);
  sub->add_option("--model", o->model,
                  "quasistatic (default) or dem: the fits stay quasi-static, then every stage is re-simulated with "
                  "the DEM and its gap reported beside the quasi-static one");
  std::string names;
  for (const auto& c : diagnose::all_candidates()) names += (names.empty() ? "" : ",") + c;
  sub->add_option("--candidates", o->candidates, "Comma-separated candidate effects (default: all that suit the environment: " + names + ")");
  sub->add_option("--hamaker", o->hamaker, "Known Hamaker constant, e.g. 0.111e-20J (overrides the file's 'hamaker' key)");
  sub->add_flag("--fit-hamaker", o->fit_hamaker, "Let the Hamaker constant vary (it then absorbs adhesion effects)");
  sub->add_flag("--rigid-contact", o->rigid_contact,
                "Base model with a rigid (hard-wall) contact instead of the elastic contact of the stated moduli");
  sub->add_flag("--batch", o->batch, "Fit the effect parameters jointly over all curves (one experiment)");
  sub->add_flag("-q,--quiet", o->quiet, "No progress line on stderr (shown only on a terminal)");
  sub->add_option("--false-alarm", o->false_alarm,
                  "Probability that a step names an effect that is not there (likelihood-ratio test; default 0.01)");
  sub->add_option("--min-delta-bic", o->min_delta_bic,
                  "Also demand this BIC decrease of an accepted effect (default 0: off)");
  sub->add_flag("--json", o->json, "JSON output");
  sub->add_option("--dem-max-steps", o->dem_max_steps,
                  "--model dem: refuse a stage whose DEM run needs more time steps (default 2e8)");
  add_figure_output(sub, o->plot, "--plot", "Also draw measured vs model per stage with residuals (first curve)");
  sub->footer(kExitCodesHelp);
  set_action(sub, [o] { return run_diagnose(*o); });
}


// --- --model dem ------------------------------------------------------------------------
namespace {

void add_dem_json(nlohmann::json& j, const diagnose::DemCheck& d) {
  j["model"] = "dem";
  j["gap_initial_dem_nN"] = d.stages.front().gap.rms_nN;
  j["gap_final_dem_nN"] = d.stages.back().gap.rms_nN;
  for (std::size_t s = 1; s < d.stages.size() && s - 1 < j["steps"].size(); ++s)
    j["steps"][s - 1]["gap_after_dem_nN"] = d.stages[s].gap.rms_nN;
  j["dem_steps"] = d.steps;
  j["dem_wall_s"] = d.wall_s;
  nlohmann::json stages = nlohmann::json::array();
  for (const auto& st : d.stages) {
    nlohmann::json sj;
    sj["stage"] = st.label;
    sj["effects"] = st.effects;
    sj["gap_dem_nN"] = st.gap.rms_nN;
    sj["gap_quasistatic_nN"] = st.gap_quasistatic_nN;
    sj["pulloff_error_dem_pct"] = st.gap.pulloff_error_pct;
    sj["pulloff_dem_m"] = st.pulloff_dem_m;
    sj["pulloff_quasistatic_m"] = st.pulloff_quasistatic_m;
    sj["pulloff_dem_vs_quasistatic_pct"] =
        st.pulloff_quasistatic_m > 0.0 ? nlohmann::json(st.pulloff_agreement_pct) : nlohmann::json(nullptr);
    sj["snap_off_shift_m"] = st.snap_off_shift_m;
    sj["time_step_s"] = st.time_step_s;
    sj["unmapped"] = st.unmapped;
    sj["steps"] = st.steps;
    sj["wall_s"] = st.wall_s;
    stages.push_back(sj);
  }
  j["dem"] = {{"scenario", "ideal_spring"},
              {"speed_m_per_s", d.speed_m_per_s},
              {"measured_speed_m_per_s", d.measured_speed_m_per_s},
              {"time_step_s", d.time_step_s},
              {"contact_stiffness_N_per_m", d.contact_stiffness_N_per_m},
              {"stages", stages},
              {"notes", d.notes}};
}

void print_dem_text(const diagnose::DemCheck& d) {
  fmt::print("  DEM check (ideal spring, {:.3g} m/s, dt {:.3g} s):\n", d.speed_m_per_s, d.time_step_s);
  for (const auto& st : d.stages) {
    std::string agreement = st.pulloff_quasistatic_m > 0.0 ? fmt::format("{:+.2f} %", st.pulloff_agreement_pct)
                                                           : std::string("n/a (no quasi-static pull-off)");
    fmt::print("    {:<28} DEM gap {:.4g} nN RMS (quasi-static {:.4g} nN), pull-off DEM vs quasi-static {}, snap-off "
               "shift {:+.3g} nm, {} steps, {:.2f} s{}\n",
               st.label, st.gap.rms_nN, st.gap_quasistatic_nN, agreement, st.snap_off_shift_m * 1e9, st.steps, st.wall_s,
               st.unmapped.empty() ? "" : fmt::format(" [not in the DEM: {}]", fmt::join(st.unmapped, "; ")));
  }
  for (const auto& n : d.notes) fmt::print("  DEM note: {}\n", n);
}

}  // namespace

}  // namespace afm::cli
