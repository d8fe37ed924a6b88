// afm dem pulloff | convergence | export-lammps: the DEM model of the AFM pull-off
// (thesis section 5.3.1). Scenario from the thesis defaults, a TOML file (--config) or a
// measured curve's metadata (--from-curve), then flag overrides. See docs/dem.md.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <iostream>
#include <memory>
#include <optional>

#include <fmt/format.h>

#include "afm/dem.hpp"
#include "afm/error.hpp"
#include "afm/io.hpp"
#include "afm/simulate.hpp"
#include "afm/units.hpp"
#include "afm/utf8.hpp"
#include "cli_common.hpp"
#include "option_ranges.hpp"
#include "output.hpp"
#include "progress.hpp"
#include "commands.hpp"

namespace afm::cli {

namespace {

struct ScenarioOptions {
  std::string config, from_curve, model, roughness;
  std::string piezo_stiffness, cantilever_stiffness, speed, time_step, asperity_fraction, start_gap,
      press_travel, retract_beyond, output_spacing, hamaker, tip_wall_stiffness;

  void add(CLI::App* sub) {
    auto* c = sub->add_option("--config", config, "Scenario TOML file (keys in docs/dem.md)");
    auto* f = sub->add_option("--from-curve", from_curve,
                              "Take k, R, A (hamaker), D0 (cutoff_distance), speed and z range from a measured curve");
    c->excludes(f);
    sub->add_option("--model", model, "three_particle (thesis, default) or ideal_spring");
    sub->add_option("--piezo-stiffness", piezo_stiffness, "Piezo/tip particle stiffness, e.g. 310N/m (bare: N/m)");
    sub->add_option("--cantilever-stiffness", cantilever_stiffness, "Spring particle / ideal spring k (bare: N/m)");
    sub->add_option("--speed", speed, "Piezo speed (bare: um/s)");
    sub->add_option("--time-step", time_step, "Time step (bare: ns)");
    sub->add_option("--hamaker", hamaker, "Tip-sample Hamaker constant (bare: 1e-20 J)");
    sub->add_option("--asperity-fraction", asperity_fraction, "Asperity radius / particle radius (0 = smooth)");
    sub->add_option("--roughness-model", roughness, "asperity_bracket (MFiX, default) or radius_fraction");
    sub->add_option("--tip-wall-stiffness", tip_wall_stiffness, "Tip-sample contact stiffness (bare: N/m)");
    sub->add_option("--start-gap", start_gap, "Undeflected gap at the start (bare: nm)");
    sub->add_option("--press-travel", press_travel, "Piezo travel beyond contact (bare: nm)");
    sub->add_option("--retract-beyond", retract_beyond, "Retract beyond the start (bare: nm; 0 = automatic)");
    sub->add_option("--output-spacing", output_spacing, "Piezo travel between curve samples (bare: nm)");
  }

  dem::PulloffScenario build() const {
    namespace d = units::dim;
    dem::PulloffScenario s;
    if (!config.empty()) s = dem::read_pulloff_scenario(config, s);
    const std::optional<double> hamaker_J = parse_hamaker();
    if (!from_curve.empty()) {
      auto curves = io::read_all(from_curve);
      if (curves.empty()) throw ParseError(from_curve, FileLocation{}, "no curve in the file");
      // --hamaker stands in for (or overrides) the curve's `hamaker` key.
      if (hamaker_J) curves.front().meta.hamaker_J = *hamaker_J;
      s = dem::scenario_from_curve(curves.front(), s);
    }
    auto q = [](const std::string& text, const units::Dimension& dim, const char* flag, const char* unit, double& out) {
      if (!text.empty()) out = option_quantity(text, dim, flag, unit);
    };
    if (!model.empty()) {
      if (model == "three_particle")
        s.model = dem::CantileverModel::three_particle;
      else if (model == "ideal_spring")
        s.model = dem::CantileverModel::ideal_spring;
      else
        throw InvalidArgument("--model: expected three_particle or ideal_spring, found " + model);
    }
    if (!roughness.empty()) {
      if (roughness == "asperity_bracket")
        s.radius_fraction_model = false;
      else if (roughness == "radius_fraction")
        s.radius_fraction_model = true;
      else
        throw InvalidArgument("--roughness-model: expected asperity_bracket or radius_fraction, found " + roughness);
    }
    q(piezo_stiffness, d::stiffness, "--piezo-stiffness", "N/m", s.piezo_tip_stiffness_N_per_m);
    q(cantilever_stiffness, d::stiffness, "--cantilever-stiffness", "N/m", s.cantilever_stiffness_N_per_m);
    q(speed, d::velocity, "--speed", "um/s", s.speed_m_per_s);
    q(time_step, d::time, "--time-step", "ns", s.time_step_s);
    q(tip_wall_stiffness, d::stiffness, "--tip-wall-stiffness", "N/m", s.tip_wall_stiffness_N_per_m);
    q(asperity_fraction, d::none, "--asperity-fraction", "", s.asperity_fraction);
    q(start_gap, d::length, "--start-gap", "nm", s.start_gap_m);
    q(press_travel, d::length, "--press-travel", "nm", s.press_travel_m);
    q(retract_beyond, d::length, "--retract-beyond", "nm", s.retract_beyond_m);
    q(output_spacing, d::length, "--output-spacing", "nm", s.output_spacing_m);
    if (hamaker_J) s.hamaker_tip_sample_J = *hamaker_J;
    s.validate();
    return s;
  }

  std::optional<double> parse_hamaker() const {
    if (hamaker.empty()) return std::nullopt;
    const bool has_unit = hamaker.find_first_of("J") != std::string::npos;
    return has_unit ? option_quantity(hamaker, units::dim::energy, "--hamaker")
                    : option_value("--hamaker", units::dim::energy,
                                   units::parse_number(hamaker, "--hamaker") * units::hamaker_unit_J, hamaker);
  }
};

struct PulloffOptions {
  ScenarioOptions sc;
  std::string output;
  bool json = false, quiet = false;
};

int run_pulloff(const PulloffOptions& o) {
  const dem::PulloffScenario s = o.sc.build();
  ProgressLine bar("afm dem pulloff", !o.quiet);
  const dem::PulloffRun r = dem::run_pulloff(s, [&bar](double f) { bar.update(f); });
  bar.finish();
  const auto qs = sim::simple_pulloff(dem::quasi_static_pulloff(s));
  if (!o.output.empty()) {
    std::ostringstream text;
    io::write_native(r.curve, text);
    write_output_text(o.output, text.str());
  }
  for (const auto& w : r.warnings) std::cerr << "afm: warning: " << w << "\n";
  if (o.json) {
    nlohmann::json j;
    j["pulloff_deflection_m"] = r.pulloff_deflection_m;
    j["pulloff_force_N"] = r.pulloff_force_N;
    j["snap_in_force_N"] = r.snap_in_force_N;
    j["steps"] = r.steps;
    j["wall_s"] = r.wall_s;
    j["ns_per_step"] = r.ns_per_step;
    j["cpu_s"] = r.cpu_s;
    j["cpu_ns_per_step"] = r.cpu_ns_per_step;
    j["model"] = s.model == dem::CantileverModel::three_particle ? "three_particle" : "ideal_spring";
    j["piezo_tip_stiffness_N_per_m"] = s.piezo_tip_stiffness_N_per_m;
    j["chain_stiffness_N_per_m"] = s.chain_stiffness();
    j["predicted_pulloff_force_N"] = s.predicted_pulloff_force();
    j["quasi_static_pulloff_deflection_m"] = qs.pulloff_deflection_m;
    j["output"] = o.output.empty() ? nlohmann::json(nullptr) : nlohmann::json(to_valid_utf8(o.output));
    j["warnings"] = r.warnings;
    std::cout << j.dump(2) << "\n";
  } else {
    fmt::print("DEM pull-off ({} model, piezo/tip stiffness {:.4g} N/m, k = {:.4g} N/m)\n",
               s.model == dem::CantileverModel::three_particle ? "three-particle" : "ideal-spring",
               s.piezo_tip_stiffness_N_per_m, s.cantilever_stiffness_N_per_m);
    fmt::print("  pull-off deflection  {:.4f} nm  (quasi-static {:.4f} nm)\n", r.pulloff_deflection_m * 1e9,
               qs.pulloff_deflection_m * 1e9);
    fmt::print("  pull-off force       {:.4f} nN  (cohesion law {:.4f} nN)\n", r.pulloff_force_N * 1e9,
               s.predicted_pulloff_force() * 1e9);
    fmt::print("  snap-in force        {:.4f} nN\n", r.snap_in_force_N * 1e9);
    fmt::print("  steps {}  wall {:.3f} s  {:.1f} ns/step  (CPU {:.3f} s, {:.1f} ns/step)\n", r.steps, r.wall_s,
               r.ns_per_step, r.cpu_s, r.cpu_ns_per_step);
    if (!o.output.empty()) fmt::print("  curve written to {}\n", o.output);
  }
  return kOk;
}

struct ConvergenceOptions {
  ScenarioOptions sc;
  std::vector<double> stiffness{0.31, 3.1, 31, 310, 3100};
  bool json = false, quiet = false;
};

int run_convergence(const ConvergenceOptions& o) {
  for (double K : o.stiffness)
    if (!(K > 0)) throw InvalidArgument(fmt::format("--stiffness: {} is not positive", K));
  ProgressLine bar("afm dem convergence", !o.quiet);
  const dem::ConvergenceStudy st =
      dem::convergence_study(o.sc.build(), o.stiffness, [&bar](double f) { bar.update(f); });
  bar.finish();
  const double ref_d = st.ideal_spring_pulloff_deflection_m;
  if (o.json) {
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& p : st.points)
      rows.push_back({{"piezo_tip_stiffness_N_per_m", p.piezo_tip_stiffness_N_per_m},
                      {"time_step_s", p.time_step_s},
                      {"pulloff_deflection_m", p.pulloff_deflection_m},
                      {"ratio_to_ideal_spring", p.ratio_to_ideal_spring},
                      {"steps", p.steps},
                      {"wall_s", p.wall_s}});
    nlohmann::json j;
    j["ideal_spring_pulloff_deflection_m"] = ref_d;
    j["rows"] = rows;
    std::cout << j.dump(2) << "\n";
    return kOk;
  }
  fmt::print("Pull-off deflection vs piezo/tip particle stiffness (thesis Fig. 5.6)\n");
  fmt::print("ideal spring (k = {:.4g} N/m): {:.4f} nm  [{} steps, {:.2f} s]\n", st.cantilever_stiffness_N_per_m,
             ref_d * 1e9, st.ideal_spring_steps, st.ideal_spring_wall_s);
  fmt::print("{:>14} {:>12} {:>18} {:>16} {:>12} {:>9}\n", "stiffness N/m", "dt ns", "pull-off defl. nm",
             "ratio to ideal", "steps", "wall s");
  for (const auto& p : st.points)
    fmt::print("{:>14.4g} {:>12.4g} {:>18.4f} {:>16.5f} {:>12} {:>9.2f}\n", p.piezo_tip_stiffness_N_per_m,
               p.time_step_s * 1e9, p.pulloff_deflection_m * 1e9, p.ratio_to_ideal_spring, p.steps, p.wall_s);
  return kOk;
}

struct ExportOptions {
  ScenarioOptions sc;
  std::string output, dump = "afm_lammps_out.txt";
  bool run = false, json = false;
};

int run_export(const ExportOptions& o) {
  dem::PulloffScenario s = o.sc.build();
  s.model = dem::CantileverModel::ideal_spring;
  s.asperity_fraction = 0.0;
  if (!o.output.empty()) {
    const auto ex = dem::export_lammps(s, o.dump);
    write_output_text(o.output, ex.input);
    if (!o.json && !o.run)
      fmt::print("{} (ideal spring, smooth DMT; {} steps; output to {})\n", o.output, ex.steps, o.dump);
  }
  if (!o.run) {
    if (o.json) std::cout << nlohmann::json{{"output", to_valid_utf8(o.output)}}.dump(2) << "\n";
    return kOk;
  }
  const auto tmp = std::filesystem::temp_directory_path() / fmt::format("afm_lammps_{}", std::rand());
  const dem::LammpsRun l = dem::run_lammps(s, tmp.string());
  const dem::PulloffRun ours = dem::run_pulloff(s);
  std::filesystem::remove_all(tmp);
  const double rel = (l.pulloff_deflection_m - ours.pulloff_deflection_m) / ours.pulloff_deflection_m;
  if (o.json) {
    nlohmann::json j{{"lammps_pulloff_deflection_m", l.pulloff_deflection_m},
                     {"afm_pulloff_deflection_m", ours.pulloff_deflection_m},
                     {"predicted_pulloff_deflection_m", s.predicted_pulloff_force() / s.cantilever_stiffness_N_per_m},
                     {"relative_difference", rel},
                     {"steps", ours.steps},
                     {"lammps_wall_s", l.wall_s},
                     {"afm_wall_s", ours.wall_s},
                     {"lammps_cpu_s", l.cpu_s},
                     {"afm_cpu_s", ours.cpu_s},
                     {"lammps_executable", to_valid_utf8(l.executable)}};
    std::cout << j.dump(2) << "\n";
  } else {
    fmt::print("pull-off deflection: LAMMPS {:.4f} nm, afm {:.4f} nm (difference {:+.3f} %), DMT 4 pi gamma R / k = {:.4f} nm\n",
               l.pulloff_deflection_m * 1e9, ours.pulloff_deflection_m * 1e9, 100 * rel,
               s.predicted_pulloff_force() / s.cantilever_stiffness_N_per_m * 1e9);
    fmt::print("wall time for {} steps: LAMMPS {:.3f} s, afm {:.3f} s (CPU: LAMMPS {:.3f} s, afm {:.3f} s)\n",
               ours.steps, l.wall_s, ours.wall_s, l.cpu_s, ours.cpu_s);
  }
  return kOk;
}

}  // namespace

std::function<dem::PulloffScenario()> add_dem_scenario_options(CLI::App* sub) {
  auto sc = std::make_shared<ScenarioOptions>();
  sc->add(sub);
  return [sc] { return sc->build(); };
}

void setup_dem(CLI::App& app) {
  auto* dem = app.add_subcommand("dem", "DEM model of the AFM pull-off (thesis ch. 5)");
  dem->require_subcommand(1);
  {
    auto o = std::make_shared<PulloffOptions>();
    auto* sub = dem->add_subcommand("pulloff", "Simulate one approach-retract curve with the DEM");
    o->sc.add(sub);
    sub->add_option("-o,--output", o->output, "Write the simulated curve (native afm-curve CSV)");
    sub->add_flag("--json", o->json, "JSON output (SI units)");
    sub->add_flag("-q,--quiet", o->quiet, "No progress line on stderr (shown only on a terminal)");
    sub->footer(kExitCodesHelp);
    set_action(sub, [o] { return run_pulloff(*o); });
  }
  {
    auto o = std::make_shared<ConvergenceOptions>();
    auto* sub = dem->add_subcommand("convergence", "Pull-off vs piezo/tip particle stiffness (thesis Fig. 5.6)");
    o->sc.add(sub);
    sub->add_option("--stiffness", o->stiffness, "Piezo/tip stiffness values in N/m")->delimiter(',');
    sub->add_flag("--json", o->json, "JSON output (SI units)");
    sub->add_flag("-q,--quiet", o->quiet, "No progress line on stderr (shown only on a terminal)");
    sub->footer(kExitCodesHelp);
    set_action(sub, [o] { return run_convergence(*o); });
  }
  {
    auto o = std::make_shared<ExportOptions>();
    auto* sub = dem->add_subcommand("export-lammps", "Write the scenario as a LAMMPS input (ideal spring, smooth DMT)");
    o->sc.add(sub);
    sub->add_option("-o,--output", o->output, "LAMMPS input file to write");
    sub->add_option("--dump", o->dump, "File the LAMMPS run writes (step z_tip z_piezo)");
    sub->add_flag("--run", o->run, "Run LAMMPS on it and compare its pull-off and wall time with ours");
    sub->add_flag("--json", o->json, "JSON output (with --run)");
    sub->footer(kExitCodesHelp);
    set_action(sub, [o] {
      if (o->output.empty() && !o->run) throw InvalidArgument("export-lammps: give -o FILE and/or --run");
      return run_export(*o);
    });
  }
}

}  // namespace afm::cli
