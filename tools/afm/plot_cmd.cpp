// afm plot KIND INPUT... -o FILE.svg|.png: publication figures through gnuplot.
#include <algorithm>
#include <memory>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/figures.hpp"
#include "afm/plot.hpp"
#include "cli_common.hpp"
#include "output.hpp"
#include "commands.hpp"
#include "plot_common.hpp"
#include "fit_cli.hpp"

namespace afm::cli {

namespace {

struct PlotCurveOptions {
  InputOptions in;
  std::string output;
  bool force = false;
  bool separation = false;
  bool no_markers = false;
  std::size_t curve = 0;
  FigureSize size;
  bool fit = false;
  FitFlags fit_flags;
};

int run_plot_curve(const PlotCurveOptions& o) {
  if (o.in.files.size() != 1) throw InvalidArgument("plot curve takes one input file");
  auto reader = io::open(o.in.files.front(), o.in.read_options());
  std::size_t i = 0;
  while (auto c = reader->next()) {
    if (i++ != o.curve) continue;
    figures::CurveFigureOptions fo;
    fo.force = o.force;
    fo.separation = o.separation;
    fo.annotate = !o.no_markers;
    const plot::RenderOptions ro = o.size.resolve(900, 600);
    if (o.fit) {
      render_output(fit_figure(*c, o.fit_flags.options()), o.output, ro);
      fmt::print("{}\n", o.output);
      return kOk;
    }
    render_output(figures::curve(*c, fo), o.output, ro);
    fmt::print("{}\n", o.output);
    return kOk;
  }
  throw InvalidArgument(fmt::format("--curve {}: the file has {} curve{}", o.curve, i, i == 1 ? "" : "s"));
}

struct PlotPulloffOptions {
  InputOptions in;
  std::string output;
  std::string group_by = "sample";
  std::string coverage = "t";
  std::size_t populations = 0;
  std::size_t bins = 0;
  bool deflection = false;
  FigureSize size;
};

int run_plot_pulloff(const PlotPulloffOptions& o) {
  figures::PulloffFigureOptions fo;
  fo.coverage = stats::parse_coverage(o.coverage);
  fo.bins = o.bins;
  fo.prefer_force = !o.deflection;
  if (o.populations > 4) throw InvalidArgument("--populations: expected 0 (auto) or 1..4");
  fo.mixture.fixed_components = o.populations;
  const PulloffPass pass = collect_pulloffs(o.in, o.group_by, adhesion::PulloffOptions{});
  plot::Multiplot mp;
  mp.title = fmt::format("pull-off by {}", o.group_by);
  std::vector<FileError> errors = pass.errors;
  for (const auto& g : pass.groups) {
    if (g.deflection_m.empty()) {
      errors.push_back({g.key, fmt::format("group '{}': every curve was rejected ({})", g.key, g.rejected)});
      continue;
    }
    const auto d = figures::pulloff_distribution(g, fo);
    fmt::print("{}: n = {}, rejected {}, mean {:.3f} +- {:.3f} {} (95 %), populations {}\n", g.key, d.values.size(),
               g.rejected, d.summary.mean * 1e9, d.summary.ci95 * 1e9, d.force ? "nN" : "nm", d.mixture.components);
    mp.panels.push_back(figures::pulloff_figure(d, fo));
  }
  if (mp.panels.empty()) {
    report_errors(errors);
    throw InvalidArgument("plot pulloff: no group with an analysed curve to draw");
  }
  if (mp.panels.size() == 1) {
    render_output(mp.panels.front(), o.output, o.size.resolve(900, 600));
  } else {
    // Panels of at least 420 x 400 px by default (two rows of three: 1260 x 800).
    mp.cols = mp.panels.size() <= 3 ? mp.panels.size() : 3;
    mp.rows = (mp.panels.size() + mp.cols - 1) / mp.cols;
    render_output(mp, o.output,
                  o.size.resolve(std::max(900, 420 * static_cast<int>(mp.cols)), std::max(600, 400 * static_cast<int>(mp.rows))));
  }
  fmt::print("{}\n", o.output);
  report_errors(errors);
  return batch_exit_code(pass.inputs.size(), errors);
}

struct PlotHamakerOptions {
  std::string data;
  std::string campaign_pulloff;
  std::string output;
  FigureSize size;
};

int run_plot_hamaker(const PlotHamakerOptions& o) {
  thesis::ReproduceOptions ro;
  ro.monte_carlo = false;  // the chart shows the GUM intervals of Tables 3.6/3.7
  const ThesisRun run = run_thesis(o.data, o.campaign_pulloff, ro);
  const auto bars = figures::hamaker_bars(run.data, run.report, run.campaign ? &*run.campaign : nullptr);
  render_output(figures::hamaker_figure(bars), o.output, o.size.resolve(1100, 600));
  for (const auto& b : bars) {
    fmt::print("{}: DMT {:.2f} +- {:.2f}{}{} x 1e-20 J{}\n", b.label, b.dmt, b.dmt_u95,
               b.jkr ? fmt::format(", JKR {:.2f} +- {:.2f}", *b.jkr, b.jkr_u95.value_or(0.0)) : "",
               b.campaign_dmt ? fmt::format(", campaign DMT {:.2f} +- {:.2f}", *b.campaign_dmt,
                                            b.campaign_dmt_u95.value_or(0.0))
                              : "",
               b.literature ? fmt::format("; literature {:.2f} ({})", *b.literature, b.literature_source) : "");
  }
  fmt::print("{}\n", o.output);
  return kOk;
}

struct PlotMapOptions {
  InputOptions in;
  std::string output;
  std::string quantity = "pulloff";
  FigureSize size;
  FitFlags fit_flags;
};

int run_plot_map(const PlotMapOptions& o) {
  figures::ForceMapBuilder map(figures::parse_map_quantity(o.quantity));
  map.set_fit_options(o.fit_flags.options());
  std::vector<FileError> errors;
  for_each_curve(o.in, [&](const std::string&, std::size_t, ForceCurve& c) { map.add(c); }, errors);
  if (map.curves() == 0) {
    report_errors(errors);
    throw Error("plot map: no force-map curve (with a grid position) in the input");
  }
  render_output(map.heat_map(), o.output, o.size.resolve(800, 700));
  fmt::print("{} x {} map of {} curves\n", map.nx(), map.ny(), map.curves());
  if (const auto n = map.note(); !n.empty()) fmt::print("note: {}\n", n);
  fmt::print("{}\n", o.output);
  report_errors(errors);
  return batch_exit_code(map.curves(), errors);
}

}  // namespace

void setup_plot(CLI::App& app) {
  auto* plot = app.add_subcommand("plot", "Draw figures (SVG, PNG, PDF or EPS by the output's extension) with gnuplot");
  plot->require_subcommand(1);
  plot->footer(kExitCodesHelp);
  {
    auto o = std::make_shared<PlotCurveOptions>();
    auto* sub = plot->add_subcommand(
        "curve", "One curve: deflection or force vs z or separation, with baselines, contact, snap-in, pull-off");
    add_input_options(sub, o->in);
    add_figure_output(sub, o->output)->required();
    sub->add_flag("--force", o->force, "Plot force (needs the spring constant) instead of deflection");
    sub->add_flag("--separation", o->separation,
                  "x = tip-sample separation (z_c - z) + d, baseline subtracted (thesis Figs. 3.5/3.6)");
    sub->add_flag("--no-markers", o->no_markers, "Raw segments only (no pull-off analysis drawn)");
    sub->add_option("--curve", o->curve, "Curve of a multi-curve file (0-based)");
    add_size_options(sub, o->size);
    sub->add_flag("--fit", o->fit,
                  "Force vs indentation with the fitted contact model and the fit range (afm fit's flags)");
    add_fit_flags(sub, o->fit_flags, o->in.tip_radius);
    set_action(sub, [o] { return run_plot_curve(*o); });
  }
  {
    auto o = std::make_shared<PlotPulloffOptions>();
    auto* sub = plot->add_subcommand(
        "pulloff", "Pull-off distribution per group: histogram, fitted populations, mean +- 95 % (Fig. 3.9)");
    add_input_options(sub, o->in);
    add_figure_output(sub, o->output)->required();
    sub->add_option("--group-by", o->group_by,
                    "Group as afm pulloff: sample, probe, environment, file or a metadata key (comma-separated)")
        ->capture_default_str();
    sub->add_option("--coverage", o->coverage, "95 % interval of the mean: t or z")->capture_default_str();
    sub->add_option("--populations", o->populations, "Populations per group: 0 = auto (BIC), or 1..4");
    sub->add_option("--bins", o->bins, "Histogram bins (0: max of Sturges and sqrt(n))");
    sub->add_flag("--deflection", o->deflection, "Plot the pull-off deflection even when forces are known");
    add_size_options(sub, o->size);
    sub->footer("INPUT: curve files, or `afm pulloff --json` results (*.json).");
    set_action(sub, [o] { return run_plot_pulloff(*o); });
  }
  {
    auto o = std::make_shared<PlotHamakerOptions>();
    auto* sub = plot->add_subcommand(
        "hamaker", "The thesis' Hamaker constants (Tables 3.6/3.7) as bars with 95 % error bars vs literature");
    add_figure_output(sub, o->output)->required();
    sub->add_option("--data", o->data, "Folder with the thesis CSVs (default: data/thesis of the sources)");
    sub->add_option("--campaign-pulloff", o->campaign_pulloff,
                    "An `afm pulloff --json` result of data/thesis-campaign/: add its DMT values");
    add_size_options(sub, o->size);
    set_action(sub, [o] { return run_plot_hamaker(*o); });
  }
  {
    auto o = std::make_shared<PlotMapOptions>();
    auto* sub = plot->add_subcommand(
        "map", "Force map as a heat map (pull-off, snap-in, adhesion work, contact slope) with a colour bar");
    add_input_options(sub, o->in);
    add_figure_output(sub, o->output)->required();
    sub->add_option("--quantity", o->quantity,
                    "pulloff, deflection, snap-in, work, slope, or from a fit per curve (afm fit's flags): "
                    "modulus, work-of-adhesion")
        ->capture_default_str();
    add_size_options(sub, o->size);
    add_fit_flags(sub, o->fit_flags, o->in.tip_radius);
    set_action(sub, [o] { return run_plot_map(*o); });
  }
  add_plot_model_subcommands(*plot);
}

}  // namespace afm::cli
