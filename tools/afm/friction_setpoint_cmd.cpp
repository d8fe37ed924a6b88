// afm friction setpoint: mu from Ruan-Bhushan set-point series (docs/friction.md). Registered by setup_friction
// (friction_cmd.cpp); shared flags and helpers in friction_cli.hpp.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "afm/error.hpp"
#include "afm/friction.hpp"
#include "afm/units.hpp"
#include "afm/utf8.hpp"
#include "cli_common.hpp"
#include "commands.hpp"
#include "friction_cli.hpp"
#include "option_ranges.hpp"
#include "output.hpp"

namespace afm::cli::friction_cli {

namespace {

namespace fr = afm::friction;
namespace ud = afm::units::dim;

struct SetpointCmd : friction_cli::SetpointFlags {
  std::vector<std::string> files;
  bool json = false;
  bool groups = false;
};

nlohmann::json setpoint_json(const std::string& file, const fr::SetpointSeries& s, const fr::SetpointResult& r) {
  nlohmann::json j;
  j["file"] = to_valid_utf8(file);
  j["probe"] = s.probe;
  j["sample"] = s.sample;
  j["environment"] = s.environment;
  j["mu"] = opt(r.mu);
  j["u95"] = opt(r.u95);
  j["standard_uncertainty"] = opt(r.standard_uncertainty);
  j["coverage_factor"] = opt(r.coverage_factor);
  j["effective_dof"] = opt(r.effective_dof);
  j["linear_range"] = {r.linear_range.first, r.linear_range.second};
  j["setpoint_unit"] = s.setpoint_unit;
  j["slope_N0"] = opt(r.slope_N0);
  j["slope_dN"] = opt(r.slope_dN);
  j["slope_N0_se"] = opt(r.slope_N0_se);
  j["slope_dN_se"] = opt(r.slope_dN_se);
  j["slopes_correlation"] = opt(r.slopes_correlation);
  j["geometry_factor"] = opt(r.geometry_factor);
  j["points_used"] = r.points_used;
  j["points_excluded"] = r.points_excluded;
  j["adhesion_setpoints"] = r.adhesion_setpoints;
  j["range_method"] = r.range_method;
  nlohmann::json g = nlohmann::json::array();
  for (const auto& x : r.groups) {
    g.push_back({{"setpoint", x.setpoint}, {"readings", x.readings}, {"N0_N", x.N0_mean_N},
                 {"dN_N", x.dN_mean_N}, {"friction_N", x.friction_mean_N}, {"used", x.used},
                 {"regime", x.regime}});
  }
  j["setpoints"] = g;
  nlohmann::json b = nlohmann::json::array();
  for (const auto& t : r.budget) {
    b.push_back({{"input", t.name}, {"value", t.value}, {"standard_uncertainty", t.standard_uncertainty},
                 {"sensitivity", t.sensitivity}, {"variance_share", t.variance_share}});
  }
  j["budget"] = b;
  j["warnings"] = r.warnings;
  return j;
}

void print_setpoint(const std::string& file, const fr::SetpointSeries& s, const fr::SetpointResult& r,
                    bool groups) {
  const std::string pair = (s.probe.empty() ? "-" : s.probe) + "/" + (s.sample.empty() ? "-" : s.sample);
  fmt::print("{}\n  pair {} in {}\n", file, pair, s.environment.empty() ? "-" : s.environment);
  fmt::print("  mu = {:.4f} ± {:.4f} (95 %, k = {:.3f}, nu_eff = {:.1f})\n", r.mu, r.u95, r.coverage_factor,
             r.effective_dof);
  fmt::print("  linear range {:g} .. {:g} {} ({})\n", r.linear_range.first, r.linear_range.second,
             s.setpoint_unit, r.range_method);
  fmt::print("  d N0 / d setpoint = {:.5g} nN/{}   d(dN1+dN2) / d setpoint = {:.5g} nN/{}\n",
             r.slope_N0 / units::nN, s.setpoint_unit, r.slope_dN / units::nN, s.setpoint_unit);
  fmt::print("  geometry factor L/(2l) = {:.5g}\n", r.geometry_factor);
  fmt::print("  readings used {}, excluded {}\n", r.points_used, r.points_excluded);
  std::string adh;
  for (double v : r.adhesion_setpoints) adh += fmt::format("{}{:g}", adh.empty() ? "" : ", ", v);
  fmt::print("  adhesion-regime set-points ({}): {}\n", s.setpoint_unit, adh.empty() ? "none" : adh);
  if (groups) {
    fmt::print("  {:>10} {:>4} {:>10} {:>12} {:>12}  regime\n", "setpoint", "n", "N0 nN", "dN1+dN2 nN",
               "friction nN");
    for (const auto& g : r.groups) {
      fmt::print("  {:>10g} {:>4} {:>10.4g} {:>12.4g} {:>12.4g}  {}\n", g.setpoint, g.readings,
                 g.N0_mean_N / units::nN, g.dN_mean_N / units::nN, g.friction_mean_N / units::nN, g.regime);
    }
    fmt::print("  uncertainty budget (share of u_c^2):\n");
    for (const auto& t : r.budget) fmt::print("    {:<22} {:6.1f} %\n", t.name, 100.0 * t.variance_share);
  }
  for (const auto& w : r.warnings) fmt::print("  warning: {}\n", w);
}

int run_setpoint(const SetpointCmd& o) {
  const fr::SetpointOptions so = o.fit_options();
  const auto ro = o.read_options();
  // Flag values are usage errors (exit 1), checked once before any file is read.
  if (ro.spring_constant_N_per_m && !(*ro.spring_constant_N_per_m > 0.0))
    throw InvalidArgument(fmt::format("--spring-constant: expected k > 0, found {:g} N/m", *ro.spring_constant_N_per_m));
  if (ro.cantilever_angle_rad && !(*ro.cantilever_angle_rad >= 0.0 && *ro.cantilever_angle_rad < 90.0 * units::deg))
    throw InvalidArgument(fmt::format("--cantilever-angle: {:g} deg is out of range; expected 0 deg <= theta < 90 deg",
                                      *ro.cantilever_angle_rad / units::deg));
  std::vector<FileError> errors;
  nlohmann::json results = nlohmann::json::array();
  std::size_t ok = 0;
  for (const auto& file : o.files) {
    try {
      const auto s = fr::read_setpoint_series(file, ro);
      const auto r = fr::analyze_setpoints(s, so);
      if (o.json) results.push_back(setpoint_json(file, s, r));
      else print_setpoint(file, s, r, o.groups);
      ++ok;
    } catch (const Error& e) {
      std::string msg = e.what();
      errors.push_back({file, msg});
    }
  }
  if (o.json) {
    if (o.files.size() == 1 && ok == 1) {
      std::cout << results[0].dump(2) << "\n";
    } else {
      nlohmann::json out;
      out["results"] = results;
      out["errors"] = errors_json(errors);
      std::cout << out.dump(2) << "\n";
    }
  }
  report_errors(errors);
  return batch_exit_code(ok, errors);
}

}  // namespace

void add_setpoint_cmd(CLI::App* fr_app) {
  auto o = std::make_shared<SetpointCmd>();
  auto* sub = fr_app->add_subcommand("setpoint", "mu from Ruan-Bhushan set-point series (thesis eq. 3.11)");
  sub->add_option("files", o->files, "Set-point series (# afm-friction-setpoint: 1)")->required();
  sub->add_flag("--json", o->json, "JSON output (one object per file; {results, errors} for several)");
  sub->add_flag("--groups", o->groups, "Text output: list every set-point and the uncertainty budget");
  friction_cli::add_setpoint_flags(sub, *o);
  sub->footer(kExitCodesHelp);
  set_action(sub, [o] { return run_setpoint(*o); });
}

}  // namespace afm::cli::friction_cli
