// afm friction load: friction vs load fits (docs/friction.md). Registered by setup_friction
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

struct LoadCmd : friction_cli::LoadFlags {
  std::string file, tip_radius, modulus;
  bool json = false;
};

int run_load(const LoadCmd& o) {
  fr::LoadFitOptions fo = o.fit_options();
  fo.tip_radius_m = quantity_opt(o.tip_radius, ud::length, "--tip-radius");
  fo.reduced_modulus_Pa = quantity_opt(o.modulus, ud::pressure, "--reduced-modulus");
  fo.validate();
  const auto data = fr::read_load_series(o.file);
  const auto a = fr::fit_load_dependence(data, fo);
  if (o.json) {
    nlohmann::json j;
    j["file"] = to_valid_utf8(o.file);
    j["points"] = data.size();
    j["preferred_aic"] = a.preferred_aic;
    j["preferred_bic"] = a.preferred_bic;
    j["fits"] = nlohmann::json::array();
    for (const auto& f : a.fits) {
      nlohmann::json fj;
      fj["model"] = fr::to_string(f.model);
      fj["converged"] = f.converged;
      fj["message"] = f.message;
      for (const auto& p : f.parameters) fj["parameters"][p.name] = {{"value", p.value}, {"u95", p.u95}};
      fj["ssr"] = f.ssr;
      fj["aic"] = opt(f.aic);
      fj["bic"] = opt(f.bic);
      fj["adhesion_offset_N"] = f.adhesion_offset_N;
      fj["adhesion_offset_u95_N"] = f.adhesion_offset_u95_N;
      fj["agrees_with_pulloff"] = f.agrees_with_pulloff ? nlohmann::json(*f.agrees_with_pulloff) : nlohmann::json(nullptr);
      j["fits"].push_back(fj);
    }
    if (fo.pulloff_N) j["pulloff_N"] = *fo.pulloff_N;
    std::cout << j.dump(2) << "\n";
    return kOk;
  }
  fmt::print("{}: {} points\n", o.file, data.size());
  for (const auto& f : a.fits) {
    fmt::print("  {:<9} {}", fr::to_string(f.model), f.converged ? "" : "(not converged: " + f.message + ") ");
    for (const auto& p : f.parameters) {
      if (p.name.size() > 2 && p.name.substr(p.name.size() - 2) == "_N")
        fmt::print(" {} = {:.4g} ± {:.2g} nN ", p.name.substr(0, p.name.size() - 2), p.value / units::nN, p.u95 / units::nN);
      else if (p.name == "tau_Pa")
        fmt::print(" tau = {:.4g} ± {:.2g} MPa ", p.value / 1e6, p.u95 / 1e6);
      else
        fmt::print(" {} = {:.4g} ± {:.2g} ", p.name, p.value, p.u95);
    }
    fmt::print("  AIC {:.2f}  BIC {:.2f}", f.aic, f.bic);
    if (f.agrees_with_pulloff) fmt::print("  {}", *f.agrees_with_pulloff ? "offset agrees with pull-off" : "OFFSET DISAGREES WITH PULL-OFF");
    fmt::print("\n");
  }
  fmt::print("  preferred: {} (AIC), {} (BIC)\n", a.preferred_aic.empty() ? "-" : a.preferred_aic,
             a.preferred_bic.empty() ? "-" : a.preferred_bic);
  return kOk;
}

}  // namespace

void add_load_cmd(CLI::App* fr_app) {
  auto o = std::make_shared<LoadCmd>();
  auto* sub = fr_app->add_subcommand("load", "Friction vs load fits: Amontons, DMT, JKR, COS; AIC/BIC");
  sub->add_option("file", o->file, "Table with load_<unit>, friction_<unit> columns")->required();
  friction_cli::add_load_flags(sub, *o);
  sub->add_option("--tip-radius", o->tip_radius, "Tip radius (with --reduced-modulus: shear strength tau)");
  sub->add_option("--reduced-modulus", o->modulus, "Reduced modulus E*, e.g. 50GPa");
  sub->add_flag("--json", o->json, "JSON output");
  set_action(sub, [o] { return run_load(*o); });
}

}  // namespace afm::cli::friction_cli
