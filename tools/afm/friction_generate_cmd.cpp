// afm friction generate: reproducible synthetic data (docs/friction.md). Registered by setup_friction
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

struct GenerateCmd {
  std::string kind;  // setpoint | load | shear
  unsigned long long seed = 1;
  std::optional<double> mu;  // unset: each generator's own default (set-point 0.028, shear 0.75)
  std::string probe = "PC", sample = "PC", environment = "air";
  std::string out;
  // load
  std::string f0 = "2nN", lc = "10nN", noise;
  double alpha = 1.0;
};

int run_generate(const GenerateCmd& o) {
  std::ostringstream s;
  if (o.kind == "setpoint") {
    fr::SetpointGeneratorOptions g;
    g.mu = o.mu.value_or(g.mu);
    g.probe = o.probe;
    g.sample = o.sample;
    g.environment = o.environment;
    auto series = fr::generate_setpoint_series(g, o.seed);
    std::ostringstream body;
    fr::write_setpoint_series(series, body);
    // The magic line must come first: put the provenance comment after it.
    std::string b = body.str();
    const auto nl = b.find('\n');
    s << b.substr(0, nl + 1)
      << fmt::format("# generated: afm friction generate setpoint --mu {:g} --seed {} --probe {} --sample {} --environment {}\n",
                     g.mu, o.seed, o.probe, o.sample, o.environment)
      << b.substr(nl + 1);
  } else if (o.kind == "load") {
    fr::LoadGeneratorOptions g;
    g.f0_N = option_quantity(o.f0, ud::force, "--f0");
    g.Lc_N = option_quantity(o.lc, ud::force, "--lc");
    g.alpha = o.alpha;
    g.load_min_N = -0.8 * g.Lc_N;
    g.load_max_N = 6.0 * g.Lc_N;
    if (!o.noise.empty()) g.noise_N = option_quantity(o.noise, ud::force, "--noise");
    s << fmt::format("# generated: afm friction generate load --f0 {} --lc {} --alpha {:g} --seed {}{}\n", o.f0, o.lc,
                     o.alpha, o.seed, o.noise.empty() ? "" : " --noise " + o.noise);
    s << "load_nN,friction_nN\n";
    for (const auto& p : fr::generate_load_series(g, o.seed))
      s << fmt::format("{:.6g},{:.6g}\n", p.load_N / units::nN, p.friction_N / units::nN);
  } else if (o.kind == "shear") {
    fr::ShearGeneratorOptions g;
    g.mu = o.mu.value_or(g.mu);
    s << fmt::format("# generated: afm friction generate shear --mu {:g} --seed {}\n", g.mu, o.seed);
    s << "normal_stress_kPa,shear_stress_kPa\n";
    for (const auto& p : fr::generate_direct_shear(g, o.seed))
      s << fmt::format("{:.6g},{:.6g}\n", p.normal_stress_Pa / 1e3, p.shear_stress_Pa / 1e3);
  } else {
    throw InvalidArgument("afm friction generate: kind must be setpoint, load or shear, found '" + o.kind + "'");
  }
  if (o.out.empty()) {
    std::cout << s.str();
  } else {
    write_output_text(o.out, s.str());
  }
  return kOk;
}

}  // namespace

void add_generate_cmd(CLI::App* fr_app) {
  auto o = std::make_shared<GenerateCmd>();
  auto* sub = fr_app->add_subcommand("generate", "Reproducible synthetic data (set-point series, load series, direct shear)");
  sub->add_option("kind", o->kind, "setpoint, load or shear")->required();
  sub->add_option("--seed", o->seed, "Random seed (default 1)");
  sub->add_option("--mu", o->mu, fmt::format("True friction coefficient (default: setpoint {:g}, shear {:g})",
                                                   fr::SetpointGeneratorOptions{}.mu, fr::ShearGeneratorOptions{}.mu));
  sub->add_option("--probe", o->probe, "Probe material (setpoint)");
  sub->add_option("--sample", o->sample, "Sample material (setpoint)");
  sub->add_option("--environment", o->environment, "Environment (setpoint)");
  sub->add_option("--f0", o->f0, "Friction at zero load (load), default 2nN");
  sub->add_option("--lc", o->lc, "Critical load Lc (load), default 10nN");
  sub->add_option("--alpha", o->alpha, "COS transition parameter 0 (DMT) .. 1 (JKR) (load), default 1");
  sub->add_option("--noise", o->noise, "Friction noise sd (load), default 0.05nN");
  sub->add_option("-o,--output", o->out, "Write to this file instead of standard output");
  add_hidden_aliases(sub, {{"--out", "--output", &o->out}});
  set_action(sub, [o] { return run_generate(*o); });
}

}  // namespace afm::cli::friction_cli
