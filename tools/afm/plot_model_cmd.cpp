// afm plot friction | dem | diagnose: figures of the model-side analyses (the friction
// set-point method and load fits, the DEM pull-off and its convergence study, the
// discrepancy diagnosis). The figure builders are in afm/figures.hpp; docs/plots-model.md.
#include <algorithm>
#include <memory>
#include <optional>

#include <fmt/format.h>

#include "afm/dem.hpp"
#include "afm/diagnose.hpp"
#include "afm/error.hpp"
#include "afm/figures.hpp"
#include "afm/friction.hpp"
#include "afm/io.hpp"
#include "afm/plot.hpp"
#include "afm/simulate.hpp"
#include "afm/units.hpp"
#include "cli_common.hpp"
#include "option_ranges.hpp"
#include "output.hpp"
#include "plot_common.hpp"
#include "progress.hpp"
#include "commands.hpp"
#include "friction_cli.hpp"

namespace afm::cli {

namespace {

namespace ud = units::dim;

using Size = FigureSize;

void add_output(CLI::App* sub, std::string& output, Size& size) {
  add_figure_output(sub, output)->required();
  add_size_options(sub, size);
}

std::vector<std::string> comma_list(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= s.size()) {
    auto end = s.find(',', start);
    if (end == std::string::npos) end = s.size();
    std::string item = s.substr(start, end - start);
    std::erase(item, ' ');
    if (!item.empty()) out.push_back(item);
    start = end + 1;
  }
  return out;
}

// ------------------------------------------------------------------------ friction

// The fit flags are `afm friction setpoint`'s and `afm friction load`'s (friction_cli.hpp).
struct FrictionPlotOptions {
  std::string series, load, output;
  Size size;
  friction_cli::SetpointFlags setpoint;
  friction_cli::LoadFlags load_fit;
  std::string mark;
};

int run_plot_friction(const FrictionPlotOptions& o) {
  if (o.series.empty() == o.load.empty())
    throw InvalidArgument("plot friction: give either a set-point series file or --load LOAD.csv");
  if (!o.load.empty()) {
    friction::LoadFitOptions fo = o.load_fit.fit_options();
    if (!o.mark.empty()) friction::parse_load_model(o.mark);  // a usage error for unknown names
    fo.validate();
    const auto data = friction::read_load_series(o.load);
    const auto a = friction::fit_load_dependence(data, fo);
    render_output(figures::friction_load(data, a, o.mark), o.output, o.size.resolve(900, 600));
  } else {
    const friction::SetpointOptions so = o.setpoint.fit_options();
    const friction::SetpointReadOptions ro = o.setpoint.read_options();
    const auto s = friction::read_setpoint_series(o.series, ro);
    const auto r = friction::analyze_setpoints(s, so);
    render_output(figures::friction_setpoint(s, r), o.output, o.size.resolve(1200, 520));
  }
  fmt::print("{}\n", o.output);
  return kOk;
}

// ------------------------------------------------------------------------ DEM

struct DemPlotOptions {
  std::function<dem::PulloffScenario()> scenario;
  CLI::Option* from_curve = nullptr;
  std::string measured, output;
  Size size;
  bool convergence = false, force = false, quiet = false;
  std::vector<double> stiffness{0.31, 3.1, 31, 310};
};

int run_plot_dem(const DemPlotOptions& o) {
  const dem::PulloffScenario s = o.scenario();
  if (o.convergence) {
    if (!o.measured.empty()) throw InvalidArgument("plot dem: --measured does not apply to --convergence");
    for (double K : o.stiffness)
      if (!(K > 0)) throw InvalidArgument(fmt::format("--stiffness: {} is not positive", K));
    ProgressLine bar("afm plot dem", !o.quiet);
    const auto st = dem::convergence_study(s, o.stiffness, [&bar](double f) { bar.update(f); });
    bar.finish();
    render_output(figures::dem_convergence(st), o.output, o.size.resolve(900, 600));
    fmt::print("{}\n", o.output);
    return kOk;
  }
  std::string measured_file = o.measured;
  if (measured_file.empty() && o.from_curve != nullptr && o.from_curve->count() > 0)
    measured_file = o.from_curve->as<std::string>();
  std::optional<ForceCurve> measured;
  if (!measured_file.empty()) {
    auto curves = io::read_all(measured_file);
    if (curves.empty()) throw ParseError(measured_file, FileLocation{}, "no curve in the file");
    measured = std::move(curves.front());
  }
  ProgressLine bar("afm plot dem", !o.quiet);
  const dem::PulloffRun run = dem::run_pulloff(s, [&bar](double f) { bar.update(f); });
  bar.finish();
  const ForceCurve qs = dem::quasi_static_pulloff(s);
  figures::DemFigureOptions fo;
  fo.force = o.force;
  render_output(figures::dem_curves(run.curve, qs, measured ? &*measured : nullptr, fo), o.output,
               o.size.resolve(900, 600));
  fmt::print("{}\n", o.output);
  return kOk;
}

// ------------------------------------------------------------------------ diagnose

struct DiagnosePlotOptions {
  InputOptions in;
  std::string output;
  Size size;
  std::size_t curve = 0;
  std::string candidates, hamaker;
  bool fit_hamaker = false;
  double min_delta_bic = diagnose::Options{}.min_delta_bic;
};

int run_plot_diagnose(const DiagnosePlotOptions& o) {
  if (o.in.files.size() != 1) throw InvalidArgument("plot diagnose takes one input file");
  diagnose::Options opts;
  opts.candidates = comma_list(o.candidates);
  opts.fit_hamaker = o.fit_hamaker;
  opts.min_delta_bic = o.min_delta_bic;
  opts.validate();
  std::optional<double> hamaker;
  if (!o.hamaker.empty()) hamaker = option_quantity(o.hamaker, ud::energy, "--hamaker");
  auto reader = io::open(o.in.files.front(), o.in.read_options());
  std::size_t i = 0;
  while (auto c = reader->next()) {
    if (i++ != o.curve) continue;
    if (hamaker) c->meta.hamaker_J = *hamaker;
    const auto r = diagnose::diagnose(*c, opts);
    const auto mp = figures::diagnosis(r);
    const int cols = static_cast<int>(mp.cols);
    render_output(mp, o.output, o.size.resolve(std::max(900, 380 * cols), 720));
    fmt::print("{}\n", o.output);
    return kOk;
  }
  throw InvalidArgument(fmt::format("--curve {}: the file has {} curve{}", o.curve, i, i == 1 ? "" : "s"));
}

}  // namespace

void render_diagnosis_plot(const diagnose::Result& r, const std::string& title, const std::string& output) {
  const auto mp = figures::diagnosis(r, title.empty() ? std::string() : "diagnosis: " + title);
  render_output(mp, output, {std::max(900, 380 * static_cast<int>(mp.cols)), 720});
}

void add_plot_model_subcommands(CLI::App& plot) {
  {
    auto o = std::make_shared<FrictionPlotOptions>();
    auto* sub = plot.add_subcommand(
        "friction", "Set-point series: N0 and dN1+dN2 vs set-point with the fit (thesis Figs. 3.21/3.22); "
                    "--load: friction vs load with the fitted models");
    sub->add_option("series", o->series, "Set-point series (# afm-friction-setpoint: 1), as `afm friction setpoint`");
    sub->add_option("--load", o->load, "Friction-vs-load table (load_<unit>, friction_<unit>), as `afm friction load`");
    add_output(sub, o->output, o->size);
    friction_cli::add_setpoint_flags(sub, o->setpoint);  // set-point series
    friction_cli::add_load_flags(sub, o->load_fit);      // --load
    sub->add_option("--mark", o->mark, "Model drawn as the chosen one (default: lowest AIC)");
    sub->footer(kExitCodesHelp);
    set_action(sub, [o] { return run_plot_friction(*o); });
  }
  {
    auto o = std::make_shared<DemPlotOptions>();
    auto* sub = plot.add_subcommand(
        "dem", "DEM and quasi-static curves vs the measured one (thesis Fig. 5.5); --convergence: pull-off vs "
               "piezo/tip particle stiffness (Fig. 5.6). Runs what `afm dem pulloff` / `dem convergence` run, with "
               "the same options, and draws it");
    o->scenario = add_dem_scenario_options(sub);
    o->from_curve = sub->get_option("--from-curve");
    sub->add_option("--measured", o->measured, "Measured curve to draw beside the simulation (default: --from-curve's)");
    sub->add_flag("--convergence", o->convergence, "Plot the convergence study instead of the curves");
    sub->add_option("--stiffness", o->stiffness, "Piezo/tip stiffness values in N/m (--convergence)")->delimiter(',');
    sub->add_flag("--force", o->force, "Plot force instead of deflection");
    sub->add_flag("-q,--quiet", o->quiet, "No progress line on stderr (shown only on a terminal)");
    add_output(sub, o->output, o->size);
    sub->footer(kExitCodesHelp);
    set_action(sub, [o] { return run_plot_dem(*o); });
  }
  {
    auto o = std::make_shared<DiagnosePlotOptions>();
    auto* sub = plot.add_subcommand(
        "diagnose", "Measured vs model before and after each added effect, gap per step, residuals");
    add_input_options(sub, o->in);
    add_output(sub, o->output, o->size);
    sub->add_option("--curve", o->curve, "Curve of a multi-curve file (0-based)");
    sub->add_option("--candidates", o->candidates, "Comma-separated candidate effects (as `afm diagnose`)");
    sub->add_option("--hamaker", o->hamaker, "Known Hamaker constant, e.g. 0.111e-20J (overrides the file)");
    sub->add_flag("--fit-hamaker", o->fit_hamaker, "Let the Hamaker constant vary");
    sub->add_option("--min-delta-bic", o->min_delta_bic, "Also demand this BIC decrease of an accepted effect (default 0: off)");
    sub->footer(kExitCodesHelp);
    set_action(sub, [o] { return run_plot_diagnose(*o); });
  }
}

}  // namespace afm::cli
