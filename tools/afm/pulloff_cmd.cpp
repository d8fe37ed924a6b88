// afm pulloff FILES...: pull-off deflection and force of every curve (baseline, contact
// point, snap-off, snap-in, adhesion work, flags), then per-group statistics with a 95 %
// interval of the mean and Gaussian-mixture populations: the library's campaign
// (afm/campaign.hpp), printed as text, CSV or JSON.

#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "afm/adhesion.hpp"
#include "afm/campaign.hpp"
#include "afm/error.hpp"
#include "afm/stats.hpp"
#include "afm/units.hpp"
#include "afm/utf8.hpp"
#include "cli_common.hpp"
#include "commands.hpp"
#include "plot_common.hpp"
#include "progress.hpp"
#include "pulloff_json.hpp"

namespace afm::cli {

namespace {

struct PulloffCmdOptions {
  InputOptions in;
  std::string group_by = "sample";
  bool json = false, csv = false, per_curve = false, quiet = false;
  std::string coverage = "t";
  std::string populations = "auto";
  std::string contact_method = "rov";
  std::string baseline = "auto";
  double baseline_fraction = baseline::Options{}.fraction;
  unsigned threads = 0;
};

// Per-curve CSV (issue 21): one row per curve with the grid index and stage position of map
// curves and the contact point, in the units a person reads, named in the column
// (pulloff_nN, contact_z_nm), so that a spreadsheet can rebuild the map. Empty cells: not
// known (no grid, no contact, no snap-in).
void print_per_curve_csv(const std::vector<adhesion::CurveResult>& curves) {
  fmt::print("file,index,group,grid_ix,grid_iy,position_x_um,position_y_um,ok,flags,population,contact_z_nm,"
             "pulloff_deflection_nm,pulloff_nN,snap_in_nN,adhesion_work_fJ,contact_slope_nm_per_nm\n");
  auto num = [](const std::optional<double>& v, double unit) {
    return v ? fmt::format("{:.9g}", *v / unit) : std::string();
  };
  auto idx = [](const std::optional<std::size_t>& v) { return v ? std::to_string(*v) : std::string(); };
  auto quoted = [](const std::string& t) {  // RFC 4180: a quote inside a field is doubled
    std::string q = "\"";
    for (char ch : t) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
    return q + "\"";
  };
  for (const auto& rec : curves) {
    std::string flags;
    for (const auto& f : adhesion::flag_names(rec.r.flags)) flags += (flags.empty() ? "" : ";") + f;
    const GridPosition g = rec.grid.value_or(GridPosition{});
    const auto contact_z = rec.r.contact.found ? std::optional<double>(rec.r.contact.z_m) : std::nullopt;
    fmt::print("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", quoted(rec.file), rec.index, quoted(rec.group),
               idx(g.ix), idx(g.iy), num(g.x_m, 1e-6), num(g.y_m, 1e-6), rec.r.ok() ? 1 : 0, flags,
               rec.population, num(contact_z, 1e-9), num(rec.r.pulloff_deflection_m, 1e-9),
               num(rec.r.pulloff_force_N, 1e-9), num(rec.r.snap_in_force_N, 1e-9), num(rec.r.adhesion_work_J, 1e-15),
               num(rec.r.contact_slope, 1.0));
  }
}

int run_pulloff(const PulloffCmdOptions& o) {
  adhesion::PulloffOptions po;
  po.contact.method = adhesion::parse_contact_method(o.contact_method);
  po.baseline.region = baseline::parse_region(o.baseline);
  po.baseline.fraction = o.baseline_fraction;
  po.validate();
  const stats::Coverage coverage = stats::parse_coverage(o.coverage);
  stats::MixtureOptions mo;
  if (o.populations != "auto") {
    std::size_t n = 0;
    try {
      n = static_cast<std::size_t>(std::stoul(o.populations));
    } catch (const std::exception&) {
      throw InvalidArgument("--populations: expected auto or 1..4, found '" + o.populations + "'");
    }
    if (n < 1 || n > 4)
      throw InvalidArgument("--populations: expected auto or 1..4, found '" + o.populations + "'");
    mo.fixed_components = n;
  }
  mo.validate();
  const auto fields = split_group_fields(o.group_by);
  adhesion::CampaignOptions co;
  co.pulloff = po;
  co.read = o.in.read_options();  // bad overrides are a usage error before any work
  co.group_by = fields;
  co.coverage = coverage;
  co.mixture = mo;
  co.threads = o.threads;
  ProgressLine progress("afm pulloff", !o.quiet);
  co.progress = [&progress](double fraction, const std::string& detail) { progress.update(fraction, detail); };
  adhesion::Campaign campaign = adhesion::analyze_campaign(o.in.files, co);
  progress.finish();
  const auto& curves = campaign.curves;
  const auto& groups = campaign.groups;
  const auto& duplicates = campaign.duplicates;
  const auto& errors = campaign.errors;
  // The readers' warnings (e.g. an IBW segment split that follows ZSnsr, not the note),
  // once per analysed curve, as `afm inspect` shows them.
  for (const auto& c : curves)
    for (const auto& w : c.analysed ? c.warnings : std::vector<std::string>{})
      std::cerr << fmt::format("afm: warning: {}{}: {}\n", to_valid_utf8(c.file),
                               c.index > 0 ? fmt::format(" (curve {})", c.index) : "", to_valid_utf8(w));
  for (const auto& w : duplicate_warnings(duplicates)) std::cerr << "afm: warning: " << w << "\n";

  for (const auto& g : groups) {
    if (g.cantilevers.size() < 2) continue;
    std::string ks;
    for (const auto& c : g.cantilevers) ks += (ks.empty() ? "" : ", ") + human(c.k, 1.0, "N/m");
    std::cerr << fmt::format("afm: warning: group '{}' pools curves of {} different spring constants "
                             "({}); the values per spring constant are reported too, "
                             "--group-by spring_constant separates them\n",
                             display_group(g.key, fields), g.cantilevers.size(), ks);
  }

  const std::string coverage_name = coverage_description(coverage);
  if (o.json) {
    std::cout << campaign_json(campaign, co, o.group_by, o.populations).dump(2) << "\n";
  } else if (o.csv && o.per_curve) {
    print_per_curve_csv(curves);
  } else if (o.csv) {
    fmt::print("key,population,n,rejected,mean_deflection_m,std_deflection_m,ci95_deflection_m,"
               "mean_force_N,std_force_N,ci95_force_N,coverage,spring_constant_N_per_m,tip_radius_m\n");
    auto num = [](double v, bool have) { return have ? fmt::format("{:.9g}", v) : std::string(); };
    for (const auto& g : groups) {
      auto row = [&](const std::string& pop, const stats::Summary& d, const stats::Summary& f,
                     std::size_t rejected) {
        fmt::print("\"{}\",{},{},{},{},{},{},{},{},{},{},{},{}\n", g.key, pop, d.n, rejected,
                   num(d.mean, d.n > 0), num(d.sd, d.n > 1), num(d.ci95, d.n > 1), num(f.mean, f.n > 0),
                   num(f.sd, f.n > 1), num(f.ci95, f.n > 1), stats::to_string(coverage),
                   g.k_mean ? fmt::format("{:.9g}", *g.k_mean) : "", g.r_mean ? fmt::format("{:.9g}", *g.r_mean) : "");
      };
      row("all", g.deflection, g.force, g.rejected);
      if (g.mixture.components > 1)
        for (std::size_t p = 0; p < g.mixture.populations.size(); ++p)
          row(g.mixture.populations[p].label, g.mixture.populations[p].summary, g.population_force[p], 0);
    }
  } else {
    fmt::print("pull-off by {} ({} curves, 95 % interval of the mean: {})\n", o.group_by, curves.size(),
               coverage_name);
    for (const auto& g : groups) {
      fmt::print("\n{}: n = {}{}\n", display_group(g.key, fields), g.deflection.n,
                 g.rejected > 0 ? fmt::format(" ({} rejected)", g.rejected) : "");
      if (g.deflection.n == 0) continue;
      // One curve has no spread: its SD and interval are undefined, not zero (the JSON and
      // CSV leave them null/empty too).
      auto spread = [](const auto& s, double unit, const char* u) {
        return s.n > 1 ? fmt::format("SD {:.2f} {}, 95 % interval +- {:.2f} {}", s.sd / unit, u, s.ci95 / unit, u)
                       : std::string("no SD or interval from one curve");
      };
      fmt::print("  pull-off deflection: mean {:.2f} nm, {}\n", g.deflection.mean / units::nm,
                 spread(g.deflection, units::nm, "nm"));
      if (g.force.n > 0)
        fmt::print("  pull-off force:      mean {:.2f} nN, {}\n", g.force.mean / units::nN,
                   spread(g.force, units::nN, "nN"));
      if (g.cantilevers.size() > 1) {
        fmt::print("  {} different spring constants pooled (warning); per spring constant:\n",
                   g.cantilevers.size());
        for (const auto& c : g.cantilevers) {
          fmt::print("    k {}: n = {}, pull-off deflection mean {:.2f} nm", human(c.k, 1.0, "N/m"), c.n,
                     c.deflection.mean / units::nm);
          if (c.force.n > 0) fmt::print(", force mean {:.2f} nN", c.force.mean / units::nN);
          if (c.deflection.n > 1) fmt::print(" (95 % +- {:.2f} nm)", c.deflection.ci95 / units::nm);
          fmt::print("\n");
        }
        fmt::print("  tip radius {}\n", human(g.r_mean, units::nm, "nm"));
      } else {
        fmt::print("  spring constant {}, tip radius {}\n", human(g.k_mean, 1.0, "N/m"),
                   human(g.r_mean, units::nm, "nm"));
      }
      fmt::print("  populations: {} ({})\n", g.mixture.components, g.mixture.reason);
      if (g.mixture.components > 1) {
        for (std::size_t p = 0; p < g.mixture.populations.size(); ++p) {
          const auto& s = g.mixture.populations[p].summary;
          const auto& f = g.population_force[p];
          fmt::print("    {}: n = {}, mean {:.2f} nm, SD {:.2f} nm, 95 % +- {:.2f} nm; force {:.2f} +- {:.2f} nN\n",
                     g.mixture.populations[p].label, s.n, s.mean / units::nm, s.sd / units::nm,
                     s.ci95 / units::nm, f.mean / units::nN, f.ci95 / units::nN);
        }
      }
    }
    std::size_t nrej = 0;
    for (const auto& rec : curves) nrej += rec.r.ok() ? 0 : 1;
    if (nrej > 0) {
      fmt::print("\nrejected curves ({}):\n", nrej);
      for (const auto& rec : curves) {
        if (rec.r.ok()) continue;
        std::string flags;
        for (const auto& f : adhesion::flag_names(rec.r.flags)) flags += (flags.empty() ? "" : ", ") + f;
        fmt::print("  {} (curve {}): {}\n", rec.file, rec.index, flags);
      }
    }
  }
  report_errors(errors);
  return batch_exit_code(curves.size(), errors);
}

}  // namespace

void setup_pulloff(CLI::App& app) {
  auto opts = std::make_shared<PulloffCmdOptions>();
  auto* sub = app.add_subcommand(
      "pulloff",
      "Pull-off deflection and force per curve (baseline, contact point, snap-off, snap-in, "
      "adhesion work, quality flags), per-group mean with a 95 % interval and populations");
  add_input_options(sub, opts->in);
  sub->add_option("--group-by", opts->group_by,
                  "Group curves by sample, probe, environment, file, or any metadata key of the "
                  "file (comma-separated for several, e.g. sample,environment)")
      ->capture_default_str();
  sub->add_flag("--json", opts->json, "JSON output (keys in docs/adhesion.md)");
  sub->add_flag("--csv", opts->csv, "CSV output: one row per group and population");
  sub->add_flag("--per-curve", opts->per_curve, "With --csv: one row per curve instead");
  sub->add_option("--coverage", opts->coverage,
                  "95 % interval of the mean: t (Student t, n-1 dof) or z (1.96)")
      ->capture_default_str();
  sub->add_option("--populations", opts->populations,
                  "Populations per group: auto (Gaussian mixture 1..4 by BIC) or a fixed number; "
                  "1 disables detection")
      ->capture_default_str();
  sub->add_option("--contact-method", opts->contact_method,
                  "Contact point: rov (ratio of variances, Gavara 2016) or piecewise (constant + line fit)")
      ->capture_default_str();
  sub->add_option("--baseline", opts->baseline,
                  "Baseline region: auto (far part of the non-contact range) or fixed (farthest "
                  "30 % of each segment's z range)")
      ->capture_default_str();
  sub->add_option("--baseline-fraction", opts->baseline_fraction,
                  "auto baseline, retract: the shortest far window, as a fraction of the non-contact z "
                  "range from the far end (docs/adhesion.md)")
      ->capture_default_str();
  sub->add_option("--threads", opts->threads, "Worker threads (default: all cores)");
  sub->add_flag("--quiet,-q", opts->quiet, "No progress bar");
  set_action(sub, [opts] { return run_pulloff(*opts); });
}

}  // namespace afm::cli
