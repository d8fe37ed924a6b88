// afm fit FILES...: contact-mechanics fit of every curve (afm/fit.hpp): E*, E of the
// sample, W, the contact point, chi^2/ndf and the residual rms, each with a 95 % interval;
// from W and E* the Tabor parameter, the regime and the Hamaker constant beside the
// pull-off one; then per-group means with the 95 % interval of the mean as afm pulloff.
#include <cmath>
#include <iostream>
#include <map>
#include <memory>

#include <fmt/format.h>

#include "afm/contact.hpp"
#include "afm/error.hpp"
#include "afm/fit.hpp"
#include "afm/stats.hpp"
#include "afm/units.hpp"
#include "afm/utf8.hpp"
#include "cli_common.hpp"
#include "commands.hpp"
#include "contact_cli.hpp"
#include "fit_cli.hpp"
#include "option_ranges.hpp"

namespace afm::cli {

namespace {

namespace cc = contact_cli;

struct FitCmdOptions {
  InputOptions in;
  FitFlags fit;
  std::string group_by = "sample";
  std::string coverage = "t";
  bool json = false;
};

struct FitRecord {
  std::string file;
  std::size_t index = 0;
  std::string group;
  fit::Result r;
  std::optional<GridPosition> grid;  ///< force-map curves: where the curve sits
};

/// A force-map curve's position (null members where the file does not give them).
nlohmann::json grid_json(const GridPosition& g) {
  auto idx = [](const std::optional<std::size_t>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
  return {{"index", g.index}, {"ix", idx(g.ix)}, {"iy", idx(g.iy)}, {"nx", idx(g.nx)},
          {"ny", idx(g.ny)},  {"x_m", opt(g.x_m)}, {"y_m", opt(g.y_m)}};
}

nlohmann::json estimate_json(nlohmann::json& j, const char* key, const std::optional<fit::Estimate>& e) {
  j[key] = e ? nlohmann::json(e->value) : nlohmann::json(nullptr);
  j[std::string(key) + "_u95"] = e ? nlohmann::json(e->u95) : nlohmann::json(nullptr);
  return j;
}

/// A = 12 D0^2 F / (c R) from the curve's own pull-off, with the fitted model's coefficient.
std::optional<double> hamaker_from_pulloff(const fit::Result& r, double d0) {
  if (!r.pulloff_force_N || !r.radius_m || !fit::is_adhesive(r.model)) return std::nullopt;
  const double c = r.model == fit::Model::dmt ? contact::kDmtCoefficient
                   : r.model == fit::Model::md && r.maugis_lambda
                       ? contact::md_pulloff_coefficient_tabulated(*r.maugis_lambda)
                       : contact::kJkrCoefficient;
  return contact::hamaker_from_pulloff_force(*r.pulloff_force_N, *r.radius_m, d0, c);
}

nlohmann::json curve_json(const FitRecord& rec, double d0) {
  const fit::Result& r = rec.r;
  nlohmann::json j;
  j["file"] = to_valid_utf8(rec.file);
  j["index"] = rec.index;
  j["group"] = rec.group;
  j["model"] = std::string(fit::to_string(r.model));
  j["model_reason"] = r.model_reason;
  j["branch"] = std::string(fit::to_string(r.branch));
  j["z_channel"] = r.z_channel;
  j["converged"] = r.converged;
  estimate_json(j, "reduced_modulus_Pa", r.reduced_modulus_Pa);
  estimate_json(j, "youngs_modulus_Pa", r.youngs_modulus_Pa);
  estimate_json(j, "work_of_adhesion_J_per_m2", r.work_of_adhesion_J_per_m2);
  estimate_json(j, "contact_point_z_m", r.contact_point_z_m);
  j["contact_point_free"] = r.contact_point_free;
  j["tabor_parameter"] = opt(r.tabor_parameter);
  j["tabor_convention"] = "thesis";
  j["maugis_lambda"] = opt(r.maugis_lambda);
  j["regime"] = r.regime.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.regime);
  estimate_json(j, "hamaker_from_work_J", r.hamaker_from_work_J);
  j["hamaker_from_pulloff_J"] = opt(hamaker_from_pulloff(r, d0));
  j["pulloff_force_N"] = opt(r.pulloff_force_N);
  j["chi2_per_ndf"] = opt(r.chi2_per_ndf);
  j["residual_rms_N"] = r.residual_rms_N;
  j["points"] = r.points;
  j["parameters"] = r.parameters;
  j["aic"] = r.aic;
  j["bic"] = r.bic;
  j["max_indentation_m"] = r.max_indentation_m;
  j["fit_z_range_m"] = {r.fit_z_lo_m, r.fit_z_hi_m};
  j["radius_m"] = opt(r.radius_m);
  j["half_angle_deg"] = r.half_angle_rad ? nlohmann::json(*r.half_angle_rad / units::deg) : nlohmann::json(nullptr);
  nlohmann::json cands = nlohmann::json::array();
  for (const auto& c : r.candidates)
    cands.push_back({{"model", std::string(fit::to_string(c.model))}, {"converged", c.converged},
                     {"aic", std::isfinite(c.aic) ? nlohmann::json(c.aic) : nlohmann::json(nullptr)},
                     {"bic", std::isfinite(c.bic) ? nlohmann::json(c.bic) : nlohmann::json(nullptr)},
                     {"note", c.note}});
  j["candidates"] = std::move(cands);
  j["notes"] = r.notes;
  j["grid"] = rec.grid ? grid_json(*rec.grid) : nlohmann::json(nullptr);
  return j;
}

struct GroupFit {
  std::string key;
  std::vector<std::size_t> members;
  stats::Summary reduced, youngs, work;
  std::optional<double> radius_m;
  std::optional<double> tabor;
  std::string regime;
};

std::vector<GroupFit> group_fits(const std::vector<FitRecord>& recs, stats::Coverage coverage, double d0) {
  std::vector<GroupFit> groups;
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < recs.size(); ++i) {
    auto [it, fresh] = index.emplace(recs[i].group, groups.size());
    if (fresh) groups.push_back(GroupFit{recs[i].group, {}, {}, {}, {}, {}, {}, {}});
    if (recs[i].r.converged) groups[it->second].members.push_back(i);
  }
  for (auto& g : groups) {
    std::vector<double> es, e, w;
    for (std::size_t i : g.members) {
      const fit::Result& r = recs[i].r;
      es.push_back(r.reduced_modulus_Pa.value);
      e.push_back(r.youngs_modulus_Pa.value);
      if (r.work_of_adhesion_J_per_m2) w.push_back(r.work_of_adhesion_J_per_m2->value);
      if (r.radius_m) g.radius_m = r.radius_m;
    }
    g.reduced = stats::summarize(es, coverage);
    g.youngs = stats::summarize(e, coverage);
    g.work = stats::summarize(w, coverage);
    // The Tabor parameter of the group from its mean E* and mean W (thesis convention).
    if (g.work.n > 0 && g.reduced.n > 0 && g.radius_m && g.work.mean > 0.0) {
      const double A = forces::hamaker_from_work_of_adhesion(g.work.mean, d0);
      g.tabor = contact::tabor_parameter(A, *g.radius_m, g.reduced.mean, d0, contact::TaborConvention::thesis);
      g.regime = std::string(contact::to_string(contact::regime_thesis_rule(*g.tabor)));
    }
  }
  return groups;
}

nlohmann::json group_json(const GroupFit& g, stats::Coverage coverage, const std::string& group_by) {
  nlohmann::json j;
  j["key"] = g.key;
  j["group_by"] = group_by;
  j["n"] = g.reduced.n;
  j.update(summary_json(g.reduced, "mean_reduced_modulus_Pa", "std_reduced_modulus_Pa", "ci95_reduced_modulus_Pa"));
  j.update(summary_json(g.youngs, "mean_youngs_modulus_Pa", "std_youngs_modulus_Pa", "ci95_youngs_modulus_Pa"));
  j["n_work"] = g.work.n;
  j.update(summary_json(g.work, "mean_work_of_adhesion_J_per_m2", "std_work_of_adhesion_J_per_m2",
                        "ci95_work_of_adhesion_J_per_m2"));
  j["coverage"] = stats::to_string(coverage);
  j["tabor_parameter"] = opt(g.tabor);
  j["regime"] = g.regime.empty() ? nlohmann::json(nullptr) : nlohmann::json(g.regime);
  return j;
}

std::string pm(const fit::Estimate& e, double unit, const char* u) {
  return fmt::format("{:.4g} +- {:.2g} {}", e.value / unit, e.u95 / unit, u);
}

void print_text(const std::vector<FitRecord>& recs, const std::vector<GroupFit>& groups, double d0) {
  for (const auto& rec : recs) {
    const fit::Result& r = rec.r;
    fmt::print("{} (curve {}): {} on the {}{}\n", rec.file, rec.index, fit::to_string(r.model),
               fit::to_string(r.branch), r.converged ? "" : " (NOT converged)");
    if (!r.model_reason.empty()) fmt::print("  model: {}\n", r.model_reason);
    fmt::print("  E* = {}, E = {}\n", pm(r.reduced_modulus_Pa, 1e3, "kPa"), pm(r.youngs_modulus_Pa, 1e3, "kPa"));
    if (r.work_of_adhesion_J_per_m2) fmt::print("  W = {}\n", pm(*r.work_of_adhesion_J_per_m2, 1e-3, "mJ/m^2"));
    fmt::print("  contact point z = {} ({}), max indentation {:.4g} nm, {} points\n",
               pm(r.contact_point_z_m, units::um, "um"), r.contact_point_free ? "free" : "fixed",
               r.max_indentation_m / units::nm, r.points);
    fmt::print("  residual rms {:.3g} pN, chi^2/ndf {}\n", r.residual_rms_N / 1e-12,
               r.chi2_per_ndf ? fmt::format("{:.3g}", *r.chi2_per_ndf) : std::string("- (no baseline noise)"));
    if (r.model == fit::Model::md && r.maugis_lambda)
      fmt::print("  Maugis parameter lambda {:.4g} of the fit\n", *r.maugis_lambda);
    if (r.tabor_parameter)
      fmt::print("  Tabor parameter {:.3g} (thesis convention, from the fitted E* and W): {}\n", *r.tabor_parameter,
                 r.regime);
    if (r.hamaker_from_work_J) {
      const auto ap = hamaker_from_pulloff(r, d0);
      fmt::print("  Hamaker constant from W {:.4g} +- {:.2g} x 1e-20 J{}\n", r.hamaker_from_work_J->value / 1e-20,
                 r.hamaker_from_work_J->u95 / 1e-20,
                 ap ? fmt::format(" (from the pull-off: {:.4g})", *ap / 1e-20) : std::string());
    }
    for (const auto& n : r.notes) fmt::print("  note: {}\n", n);
  }
  for (const auto& g : groups) {
    fmt::print("\n{}: n = {}", g.key, g.reduced.n);
    if (g.reduced.n > 0) fmt::print(", mean E* {:.4g} kPa", g.reduced.mean / 1e3);
    if (g.reduced.n > 1) fmt::print(" +- {:.2g} kPa (95 % of the mean)", g.reduced.ci95 / 1e3);
    if (g.work.n > 0) fmt::print(", mean W {:.4g} mJ/m^2", g.work.mean / 1e-3);
    if (g.work.n > 1) fmt::print(" +- {:.2g}", g.work.ci95 / 1e-3);
    if (g.tabor) fmt::print(", Tabor {:.3g} ({})", *g.tabor, g.regime);
    fmt::print("\n");
  }
}

int run_fit(const FitCmdOptions& o) {
  const fit::Options fo = o.fit.options();
  const stats::Coverage coverage = stats::parse_coverage(o.coverage);
  const auto fields = split_group_fields(o.group_by);
  (void)o.in.read_options();  // bad overrides are a usage error before any work
  std::vector<FitRecord> recs;
  std::vector<FileError> errors;
  for_each_curve(
      o.in,
      [&](const std::string& file, std::size_t index, ForceCurve& c) {
        try {
          recs.push_back({file, index, group_key(fields, file, c.meta), fit::fit_curve(c, fo), c.meta.grid});
        } catch (const Error& e) {
          errors.push_back({file + fmt::format(" (curve {})", index), e.what()});
        }
      },
      errors);
  const auto groups = group_fits(recs, coverage, fo.cutoff_m);
  if (o.json) {
    nlohmann::json out;
    nlohmann::json cj = nlohmann::json::array();
    for (const auto& rec : recs) cj.push_back(curve_json(rec, fo.cutoff_m));
    out["curves"] = std::move(cj);
    nlohmann::json gj = nlohmann::json::array();
    for (const auto& g : groups) gj.push_back(group_json(g, coverage, o.group_by));
    out["groups"] = std::move(gj);
    out["errors"] = errors_json(errors);
    out["options"] = o.fit.json(o.in.tip_radius);
    std::cout << out.dump(2) << "\n";
  } else {
    print_text(recs, groups, fo.cutoff_m);
  }
  report_errors(errors);
  return batch_exit_code(recs.size(), errors);
}

}  // namespace

void setup_fit(CLI::App& app) {
  auto o = std::make_shared<FitCmdOptions>();
  auto* sub = app.add_subcommand(
      "fit",
      "Contact-mechanics fit per curve (Hertz, Sneddon sphere, cone, pyramid, blunted cone on the approach; "
      "DMT, JKR on the retract): E*, E, W, contact point with 95 % intervals, Tabor parameter, Hamaker from W");
  add_input_options(sub, o->in);
  add_fit_flags(sub, o->fit, o->in.tip_radius);
  sub->add_option("--group-by", o->group_by, "Group curves by sample, probe, environment, file, or a metadata key")
      ->capture_default_str();
  sub->add_option("--coverage", o->coverage, "95 % interval of a group mean: t (Student t) or z (1.96)")
      ->capture_default_str();
  sub->add_flag("--json", o->json, "JSON output (keys in docs/contact.md)");
  sub->footer(kExitCodesHelp);
  set_action(sub, [o] { return run_fit(*o); });
}

}  // namespace afm::cli
