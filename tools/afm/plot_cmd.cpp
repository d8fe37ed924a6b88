// afm plot KIND INPUT... -o FILE.svg|.png: publication figures through gnuplot.
#include <memory>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/figures.hpp"
#include "afm/plot.hpp"
#include "cli_common.hpp"
#include "commands.hpp"

namespace afm::cli {

namespace {

struct PlotCurveOptions {
  InputOptions in;
  std::string output;
  bool force = false;
  std::size_t curve = 0;
  int width = 900, height = 600;
};

int run_plot_curve(const PlotCurveOptions& o) {
  if (o.in.files.size() != 1) throw InvalidArgument("plot curve takes one input file");
  auto reader = io::open(o.in.files.front(), o.in.read_options());
  std::size_t i = 0;
  while (auto c = reader->next()) {
    if (i++ != o.curve) continue;
    figures::CurveFigureOptions fo;
    fo.force = o.force;
    plot::RenderOptions ro{o.width, o.height};
    plot::render(figures::curve(*c, fo), o.output, ro);
    fmt::print("{}\n", o.output);
    return kOk;
  }
  throw InvalidArgument(fmt::format("--curve {}: the file has {} curve{}", o.curve, i, i == 1 ? "" : "s"));
}

}  // namespace

void setup_plot(CLI::App& app) {
  auto* plot = app.add_subcommand("plot", "Draw figures (SVG or PNG by the output's extension) with gnuplot");
  plot->require_subcommand(1);
  plot->footer(kExitCodesHelp);
  {
    auto o = std::make_shared<PlotCurveOptions>();
    auto* sub = plot->add_subcommand("curve", "Approach and retract of one curve: deflection or force vs z");
    add_input_options(sub, o->in);
    sub->add_option("-o,--output", o->output, "Output file (.svg or .png)")->required();
    sub->add_flag("--force", o->force, "Plot force (needs the spring constant) instead of deflection");
    sub->add_option("--curve", o->curve, "Curve of a multi-curve file (0-based)");
    sub->add_option("--width", o->width, "Width in pixels");
    sub->add_option("--height", o->height, "Height in pixels");
    set_action(sub, [o] { return run_plot_curve(*o); });
  }
  add_plot_model_subcommands(*plot);
}

}  // namespace afm::cli
