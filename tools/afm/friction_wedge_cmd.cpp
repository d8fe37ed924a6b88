// afm friction wedge: lateral calibration by the wedge method (docs/friction.md). Registered by setup_friction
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

struct WedgeCmd {
  std::string flat, slope, angle, load, adhesion = "0N";
  std::string angle_u95, load_u95, adhesion_u95;
  double edge = 0.1;
  bool json = false;
};

nlohmann::json wedge_u_json(const fr::WedgeUncertainty& u) {
  nlohmann::json j;
  j["u95"] = u.u95;
  j["standard_uncertainty"] = u.standard_uncertainty;
  j["effective_dof"] = opt(u.effective_dof);
  j["coverage_factor"] = u.coverage_factor;
  nlohmann::json b = nlohmann::json::array();
  for (const auto& t : u.budget) {
    b.push_back({{"input", t.input}, {"sensitivity", t.sensitivity},
                 {"standard_uncertainty", t.standard_uncertainty}, {"share", t.share}});
  }
  j["budget"] = b;
  return j;
}

int run_wedge(const WedgeCmd& o) {
  fr::WedgeInput in;
  in.facet_angle_rad = option_quantity(o.angle, ud::angle, "--angle", "deg");
  in.load_N = option_quantity(o.load, ud::force, "--load");
  in.adhesion_N = option_quantity(o.adhesion, ud::force, "--adhesion");
  in.facet_angle_u95_rad = quantity_opt(o.angle_u95, ud::angle, "--angle-u95", "deg").value_or(0.0);
  in.load_u95_N = quantity_opt(o.load_u95, ud::force, "--load-u95").value_or(0.0);
  in.adhesion_u95_N = quantity_opt(o.adhesion_u95, ud::force, "--adhesion-u95").value_or(0.0);
  fr::LoopOptions lo;
  lo.edge_fraction = o.edge;
  in.flat = fr::analyze_loop(fr::read_line_scan(o.flat), lo);
  in.slope = fr::analyze_loop(fr::read_line_scan(o.slope), lo);
  const auto r = fr::wedge_calibration(in);
  if (o.json) {
    nlohmann::json j;
    j["mu"] = r.mu;
    j["mu_u95"] = r.mu_u.u95;
    j["calibration_N_per_V"] = r.calibration_N_per_V;
    j["calibration_u95_N_per_V"] = r.calibration_u.u95;
    j["mu_flat"] = r.mu_flat;
    j["mu_flat_u95"] = r.mu_flat_u.u95;
    j["roots"] = r.roots;
    j["flat"] = loop_json(in.flat);
    j["slope"] = loop_json(in.slope);
    j["uncertainty"] = {{"mu", wedge_u_json(r.mu_u)},
                        {"calibration_N_per_V", wedge_u_json(r.calibration_u)},
                        {"mu_flat", wedge_u_json(r.mu_flat_u)}};
    j["note"] = r.note;
    std::cout << j.dump(2) << "\n";
  } else {
    fmt::print("wedge calibration (Varenberg et al. 2003)\n");
    fmt::print("  facet: W = {:.6g} +- {:.2g} V, Delta - Delta_flat = {:.6g} V; flat: W = {:.6g} +- {:.2g} V\n",
               in.slope.half_width, in.slope.half_width_u95, in.slope.offset - in.flat.offset,
               in.flat.half_width, in.flat.half_width_u95);
    fmt::print("  mu (facet) = {:.4f} +- {:.2g}   roots {:.4g}, {:.4g}\n", r.mu, r.mu_u.u95, r.roots[0], r.roots[1]);
    fmt::print("  lateral calibration alpha = {:.5g} +- {:.2g} nN/V (95 %, k = {:.3g})\n",
               r.calibration_N_per_V / units::nN, r.calibration_u.u95 / units::nN, r.calibration_u.coverage_factor);
    fmt::print("  mu (flat) = {:.4f} +- {:.2g}\n", r.mu_flat, r.mu_flat_u.u95);
    fmt::print("  alpha budget:");
    for (const auto& t : r.calibration_u.budget)
      if (t.standard_uncertainty > 0.0) fmt::print(" {} {:.0f} %", t.input, 100.0 * t.share);
    fmt::print("\n");
    if (!r.note.empty()) fmt::print("  note: {}\n", r.note);
  }
  return kOk;
}

}  // namespace

void add_wedge_cmd(CLI::App* fr_app) {
  auto o = std::make_shared<WedgeCmd>();
  auto* sub = fr_app->add_subcommand("wedge", "Lateral calibration by the wedge method (Ogletree 1996 / Varenberg 2003)");
  sub->add_option("--flat", o->flat, "Line scan on the flat facet")->required();
  sub->add_option("--slope", o->slope, "Line scan on the sloped facet")->required();
  sub->add_option("--angle", o->angle, "Facet angle, e.g. 54.74deg")->required();
  sub->add_option("--load", o->load, "Applied normal load, e.g. 50nN")->required();
  sub->add_option("--adhesion", o->adhesion, "Adhesion (pull-off) force, e.g. 8nN (default 0)");
  sub->add_option("--angle-u95", o->angle_u95, "95 % uncertainty of the facet angle, e.g. 0.5deg (default 0)");
  sub->add_option("--load-u95", o->load_u95, "95 % uncertainty of the load, e.g. 2nN (default 0)");
  sub->add_option("--adhesion-u95", o->adhesion_u95, "95 % uncertainty of the adhesion, e.g. 1nN (default 0)");
  sub->add_option("--edge-fraction", o->edge, "Fraction of each line dropped at each end (default 0.1)");
  sub->add_flag("--json", o->json, "JSON output");
  set_action(sub, [o] { return run_wedge(*o); });
}

}  // namespace afm::cli::friction_cli
