#include "pulloff_json.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <string_view>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/utf8.hpp"
#include "cli_common.hpp"

namespace afm::cli {

using contact::ElasticPair;
using contact::PulloffGroup;

std::string coverage_description(stats::Coverage coverage) {
  return coverage == stats::Coverage::z ? "z = 1.96" : "Student t (n - 1 degrees of freedom)";
}

nlohmann::json campaign_json(const adhesion::Campaign& campaign, const adhesion::CampaignOptions& o,
                             const std::string& group_by_text, const std::string& populations_text) {
  const auto& curves = campaign.curves;
  const auto& groups = campaign.groups;
  const auto& errors = campaign.errors;
  const auto& duplicates = campaign.duplicates;
  nlohmann::json out;
  nlohmann::json cj = nlohmann::json::array();
  for (const auto& rec : curves) {
    const auto& r = rec.r;
    nlohmann::json j;
    j["file"] = to_valid_utf8(rec.file);
    j["index"] = rec.index;
    j["ok"] = r.ok();
    j["flags"] = adhesion::flag_names(r.flags);
    j["pulloff_deflection_m"] = opt(r.pulloff_deflection_m);
    j["pulloff_force_N"] = opt(r.pulloff_force_N);
    j["snap_in_force_N"] = opt(r.snap_in_force_N);
    j["adhesion_work_J"] = opt(r.adhesion_work_J);
    j["contact_slope"] = opt(r.contact_slope);
    j["group"] = rec.group;
    j["population"] = rec.population.empty() ? nlohmann::json(nullptr) : nlohmann::json(rec.population);
    j["snap_in_deflection_m"] = opt(r.snap_in_deflection_m);
    j["snap_in_distance_m"] = opt(r.snap_in_distance_m);
    j["snap_off_separation_m"] = opt(r.snap_off_separation_m);
    j["contact_index"] = r.contact.found ? nlohmann::json(r.contact.index) : nlohmann::json(nullptr);
    j["contact_z_m"] = r.contact.found ? nlohmann::json(r.contact.z_m) : nlohmann::json(nullptr);
    // Issue 21: a map curve's grid index and stage position, so that a spreadsheet can
    // rebuild the map (null for a single curve).
    const auto* g = rec.grid ? &*rec.grid : nullptr;
    j["grid_ix"] = g && g->ix ? nlohmann::json(*g->ix) : nlohmann::json(nullptr);
    j["grid_iy"] = g && g->iy ? nlohmann::json(*g->iy) : nlohmann::json(nullptr);
    j["position_x_m"] = g && g->x_m ? nlohmann::json(*g->x_m) : nlohmann::json(nullptr);
    j["position_y_m"] = g && g->y_m ? nlohmann::json(*g->y_m) : nlohmann::json(nullptr);
    j["snap_off_index"] = r.snap_off_index ? nlohmann::json(*r.snap_off_index) : nlohmann::json(nullptr);
    j["baseline_noise_m"] = r.retract_baseline.valid ? nlohmann::json(r.retract_baseline.noise_rms)
                                                     : nlohmann::json(nullptr);
    // Issue 15 item 7: how far the retract (approach) baseline is extrapolated past its
    // fit window to the snap-off (contact) point.
    j["baseline_extrapolation_m"] = r.retract_baseline.valid ? nlohmann::json(r.retract_baseline.extrapolation_m)
                                                             : nlohmann::json(nullptr);
    j["approach_baseline_extrapolation_m"] = r.approach_baseline.valid
                                                 ? nlohmann::json(r.approach_baseline.extrapolation_m)
                                                 : nlohmann::json(nullptr);
    // The fit windows (piezo z, m) and models behind those distances.
    auto window = [](const baseline::LineFit& f) {
      return f.valid ? nlohmann::json::array({f.z_lo_m, f.z_hi_m}) : nlohmann::json(nullptr);
    };
    j["baseline_window_m"] = window(r.retract_baseline);
    j["approach_baseline_window_m"] = window(r.approach_baseline);
    j["baseline_tilted"] = r.retract_baseline.valid ? nlohmann::json(r.retract_baseline.tilted) : nlohmann::json(nullptr);
    j["approach_baseline_tilted"] =
        r.approach_baseline.valid ? nlohmann::json(r.approach_baseline.tilted) : nlohmann::json(nullptr);
    j["spring_constant_N_per_m"] = opt(r.spring_constant_N_per_m);
    j["tip_radius_m"] = opt(rec.tip_radius_m);
    j["youngs_modulus_Pa"] = opt(rec.youngs_modulus_Pa);  // sample, from the file
    j["poisson_ratio"] = opt(rec.poisson_ratio);
    j["probe_youngs_modulus_Pa"] = opt(rec.probe_youngs_modulus_Pa);
    j["probe_poisson_ratio"] = opt(rec.probe_poisson_ratio);
    j["notes"] = r.notes;
    j["warnings"] = nlohmann::json::array();  // the reader's warnings for this curve
    for (const auto& w : rec.warnings) j["warnings"].push_back(to_valid_utf8(w));
    cj.push_back(std::move(j));
  }
  out["curves"] = std::move(cj);
  nlohmann::json gj = nlohmann::json::array();
  for (const auto& g : groups) {
    nlohmann::json j;
    j["key"] = g.key;
    j["group_by"] = to_valid_utf8(group_by_text);
    j["n"] = g.deflection.n;
    j["rejected"] = g.rejected;
    j.update(summary_json(g.deflection, "mean_deflection_m", "std_deflection_m", "ci95_deflection_m"));
    j["n_force"] = g.force.n;
    j.update(summary_json(g.force, "mean_force_N", "std_force_N", "ci95_force_N"));
    j["coverage"] = stats::to_string(o.coverage);
    j["coverage_description"] = coverage_description(o.coverage);
    j["coverage_factor"] = g.deflection.n > 1 ? nlohmann::json(g.deflection.factor) : nlohmann::json(nullptr);
    j["spring_constant_N_per_m"] = opt(g.k_mean);  // null when the group mixes spring constants
    nlohmann::json kj = nlohmann::json::array();
    for (const auto& c : g.cantilevers) {
      nlohmann::json q;
      q["spring_constant_N_per_m"] = opt(c.k);
      q["n"] = c.n;
      q.update(summary_json(c.deflection, "mean_deflection_m", "std_deflection_m", "ci95_deflection_m"));
      q["n_force"] = c.force.n;
      q.update(summary_json(c.force, "mean_force_N", "std_force_N", "ci95_force_N"));
      kj.push_back(std::move(q));
    }
    j["spring_constants"] = std::move(kj);
    j["mixed_spring_constants"] = g.cantilevers.size() > 1;
    j["tip_radius_m"] = opt(g.r_mean);
    if (g.hamaker_mean) j["hamaker_J"] = *g.hamaker_mean;
    if (g.cutoff_mean) j["cutoff_distance_m"] = *g.cutoff_mean;
    j["populations_reason"] = g.mixture.reason;
    nlohmann::json bic = nlohmann::json::array();
    for (double b : g.mixture.bic) bic.push_back(std::isfinite(b) ? nlohmann::json(b) : nlohmann::json(nullptr));
    j["bic"] = bic;
    nlohmann::json pj = nlohmann::json::array();
    for (std::size_t p = 0; p < g.mixture.populations.size(); ++p) {
      const auto& pop = g.mixture.populations[p];
      nlohmann::json q;
      q["label"] = pop.label;
      q["n"] = pop.summary.n;
      q.update(summary_json(pop.summary, "mean_deflection_m", "std_deflection_m", "ci95_deflection_m"));
      q.update(summary_json(g.population_force[p], "mean_force_N", "std_force_N", "ci95_force_N"));
      q["weight"] = pop.weight;
      nlohmann::json mem = nlohmann::json::array();
      for (std::size_t j2 = 0; j2 < g.members.size(); ++j2)
        if (g.mixture.membership[j2] == p) mem.push_back(g.members[j2]);
      q["curves"] = mem;  // positions in "curves"
      pj.push_back(std::move(q));
    }
    j["populations"] = std::move(pj);
    gj.push_back(std::move(j));
  }
  out["groups"] = std::move(gj);
  out["errors"] = errors_json(errors);
  nlohmann::json dj = nlohmann::json::array();
  for (const auto& d : duplicates)
    dj.push_back({{"file", to_valid_utf8(d.file)}, {"index", d.index}, {"same_as_file", to_valid_utf8(d.same_as_file)},
                  {"same_as_index", d.same_as_index}});
  out["duplicates"] = std::move(dj);  // dropped curves (each the same as a kept one)
  out["options"] = {{"contact_method", adhesion::to_string(o.pulloff.contact.method)},
                    {"baseline", baseline::to_string(o.pulloff.baseline.region)},
                    {"baseline_fraction", o.pulloff.baseline.fraction},
                    {"group_by", to_valid_utf8(group_by_text)},
                    {"coverage", stats::to_string(o.coverage)},
                    {"populations", populations_text}};
  return out;
}

namespace {

std::optional<double> number_at(const nlohmann::json& j, const char* key) {
  auto it = j.find(key);
  if (it == j.end() || !it->is_number()) return std::nullopt;
  const double v = it->get<double>();
  if (!std::isfinite(v)) return std::nullopt;
  return v;
}

// A calibration value that every curve (of the group, when the curves name it) agrees on.
std::optional<double> common_curve_value(const nlohmann::json& root, const std::string& key,
                                         const char* field) {
  auto it = root.find("curves");
  if (it == root.end() || !it->is_array()) return std::nullopt;
  std::optional<double> common;
  auto belongs = [&](const nlohmann::json& c) {
    for (const char* gk : {"group", "key"}) {
      auto g = c.find(gk);
      if (g != c.end() && g->is_string() && g->get<std::string>() != key) return false;
    }
    return true;
  };
  for (const auto& c : *it) {
    if (!c.is_object() || !belongs(c)) continue;
    const nlohmann::json* src = &c;
    if (auto m = c.find("metadata"); m != c.end() && m->is_object()) src = &*m;
    auto v = number_at(*src, field);
    if (!v) v = number_at(c, field);
    if (!v) continue;
    if (common && std::abs(*common - *v) > 1e-12 * std::abs(*common)) return std::nullopt;
    common = v;
  }
  return common;
}

// The baseline noise of the one usable curve of a group (single-curve groups), when the
// result's curves[] name their group and carry it.
std::optional<double> single_curve_noise(const nlohmann::json& root, const std::string& key) {
  auto it = root.find("curves");
  if (it == root.end() || !it->is_array()) return std::nullopt;
  std::optional<double> noise;
  std::size_t found = 0;
  for (const auto& c : *it) {
    if (!c.is_object()) continue;
    auto g = c.find("group");
    auto ok = c.find("ok");
    if (g == c.end() || !g->is_string() || g->get<std::string>() != key) continue;
    if (ok != c.end() && ok->is_boolean() && !ok->get<bool>()) continue;
    ++found;
    noise = number_at(c, "baseline_noise_m");
  }
  if (found != 1 || !noise || *noise < 0.0) return std::nullopt;
  return noise;
}

}  // namespace

namespace {

// Populations without a label in the file get "A", "B", ... by decreasing mean, the
// labelling of stats::detect_populations.
void label_populations(std::vector<PulloffGroup::Population>& pops) {
  std::vector<std::size_t> order(pops.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return pops[a].mean_deflection_m > pops[b].mean_deflection_m; });
  for (std::size_t r = 0; r < order.size(); ++r)
    if (pops[order[r]].label.empty()) pops[order[r]].label = std::string(1, static_cast<char>('A' + r % 26));
}

}  // namespace

std::vector<PulloffGroup> read_pulloff_result(const std::string& path, bool accept_single_curve) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ParseError(path, {}, "cannot open the pull-off result");
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    FileLocation w;
    w.byte_offset = e.byte;
    throw ParseError(path, w, std::string("pull-off result: not valid JSON (") + e.what() + ")");
  }
  auto groups = root.find("groups");
  if (!root.is_object() || groups == root.end() || !groups->is_array()) {
    FileLocation w;
    w.entry = "groups";
    throw ParseError(path, w,
                     "pull-off result: expected an object with a \"groups\" array (the "
                     "`afm pulloff --json` output), found none");
  }
  std::vector<PulloffGroup> out;
  std::size_t i = 0;
  for (const auto& g : *groups) {
    FileLocation w;
    w.entry = fmt::format("groups[{}]", i);
    if (!g.is_object()) throw ParseError(path, w, "expected an object");
    PulloffGroup pg;
    auto k = g.find("key");
    pg.key = (k != g.end() && k->is_string()) ? k->get<std::string>() : fmt::format("group {}", i);
    if (auto n = number_at(g, "n"); n && *n >= 0) pg.n = static_cast<std::size_t>(*n);
    // One curve: no spread, the interval is null (`afm pulloff` writes null, not 0).
    auto single = [&](const nlohmann::json& o, std::size_t n) {
      auto c = o.find("ci95_deflection_m");
      return accept_single_curve && n == 1 && (c == o.end() || c->is_null());
    };
    pg.single_curve = single(g, pg.n);
    for (const char* req : {"mean_deflection_m", "ci95_deflection_m"}) {
      if (!number_at(g, req) && !(pg.single_curve && std::string_view(req) == "ci95_deflection_m")) {
        w.entry = fmt::format("groups[{}].{}", i, req);
        throw ParseError(path, w,
                         pg.n == 1 ? "expected a finite number, found none (a group of one curve has no 95 % "
                                     "interval)"
                                   : "expected a finite number, found none");
      }
    }
    pg.mean_deflection_m = *number_at(g, "mean_deflection_m");
    pg.ci95_deflection_m = pg.single_curve ? 0.0 : *number_at(g, "ci95_deflection_m");
    if (pg.single_curve) pg.curve_noise_m = single_curve_noise(root, pg.key);
    pg.mean_force_N = number_at(g, "mean_force_N");
    pg.ci95_force_N = number_at(g, "ci95_force_N");
    if (auto e = g.find("environment"); e != g.end() && e->is_string()) pg.environment = e->get<std::string>();
    pg.spring_constant_N_per_m = number_at(g, "spring_constant_N_per_m");
    if (!pg.spring_constant_N_per_m)
      pg.spring_constant_N_per_m = common_curve_value(root, pg.key, "spring_constant_N_per_m");
    pg.tip_radius_m = number_at(g, "tip_radius_m");
    if (!pg.tip_radius_m) pg.tip_radius_m = common_curve_value(root, pg.key, "tip_radius_m");
    const auto e1 = common_curve_value(root, pg.key, "probe_youngs_modulus_Pa");
    const auto nu1 = common_curve_value(root, pg.key, "probe_poisson_ratio");
    const auto e2 = common_curve_value(root, pg.key, "youngs_modulus_Pa");
    const auto nu2 = common_curve_value(root, pg.key, "poisson_ratio");
    if (e1 && nu1 && e2 && nu2) {
      const ElasticPair e{*e1, *nu1, *e2, *nu2};
      try {
        e.validate();
        pg.elastic = e;
      } catch (const InvalidArgument&) {
        // e.g. nu = 0.5 (incompressible) is outside the Tabor kernels' range: not used, and
        // a model that needs moduli then asks for --E1 .. --nu2.
      }
    }
    if (auto ps = g.find("populations"); ps != g.end() && ps->is_array()) {
      for (const auto& p : *ps) {
        auto m = p.is_object() ? number_at(p, "mean_deflection_m") : std::nullopt;
        auto c = p.is_object() ? number_at(p, "ci95_deflection_m") : std::nullopt;
        const bool one = p.is_object() && number_at(p, "n") == std::optional<double>(1.0) && single(p, 1);
        if (!m || (!c && !one)) {
          w.entry = fmt::format("groups[{}].populations", i);
          throw ParseError(path, w, "expected mean_deflection_m and ci95_deflection_m in each population");
        }
        PulloffGroup::Population pop;
        pop.mean_deflection_m = *m;
        pop.ci95_deflection_m = c.value_or(0.0);  // one curve: 0, not an interval
        if (auto n = number_at(p, "n"); n && *n >= 0) pop.n = static_cast<std::size_t>(*n);
        if (auto l = p.find("label"); l != p.end() && l->is_string()) pop.label = l->get<std::string>();
        pg.populations.push_back(pop);
      }
      label_populations(pg.populations);
    }
    out.push_back(std::move(pg));
    ++i;
  }
  if (out.empty()) {
    FileLocation w;
    w.entry = "groups";
    throw ParseError(path, w, "pull-off result: the groups array is empty");
  }
  return out;
}


}  // namespace afm::cli
