// afm report INPUT... -o report.html: one self-contained offline HTML report.
#include <filesystem>
#include <memory>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/figures.hpp"
#include "afm/report.hpp"
#include "cli_common.hpp"
#include "commands.hpp"

namespace afm::cli {

namespace {

struct ReportOptions {
  InputOptions in;
  std::string output;
  std::string title = "libafm report";
  std::size_t max_figures = 12;
};

int run_report(const ReportOptions& o) {
  report::Document doc(o.title);
  doc.setting("command", "afm report");
  if (!o.in.format.empty()) doc.setting("--format", o.in.format);
  if (!o.in.spring_constant.empty()) doc.setting("--spring-constant", o.in.spring_constant);
  if (!o.in.sensitivity.empty()) doc.setting("--sensitivity", o.in.sensitivity);
  if (!o.in.tip_radius.empty()) doc.setting("--tip-radius", o.in.tip_radius);

  report::Table summary;
  summary.caption = "Input curves";
  summary.header = {"file", "format", "curve", "segments", "points", "k (N/m)", "sensitivity (nm/V)",
                    "tip radius (nm)"};
  std::vector<FileError> errors;
  std::size_t ok = 0, figures = 0;
  struct Pending {
    ForceCurve curve;
    std::string caption;
  };
  std::vector<Pending> to_draw;
  for (const auto& file : o.in.files) {
    try {
      auto reader = io::open(file, o.in.read_options());
      std::size_t index = 0;
      while (auto c = reader->next()) {
        auto fmt_opt = [](const std::optional<double>& v, double unit) {
          return v ? fmt::format("{:.6g}", *v / unit) : std::string("-");
        };
        if (index < 50) {
          summary.rows.push_back({file, reader->format(), std::to_string(index), std::to_string(c->segments.size()),
                                  std::to_string(c->total_points()), fmt_opt(c->meta.spring_constant_N_per_m, 1.0),
                                  fmt_opt(c->meta.deflection_sensitivity_m_per_V, 1e-9),
                                  fmt_opt(c->meta.tip_radius_m, 1e-9)});
        }
        if (index == 0 && figures < o.max_figures) {
          to_draw.push_back({std::move(*c), fmt::format("{} (curve 0): approach and retract.", file)});
          ++figures;
        }
        ++index;
      }
      doc.input(file);
      ++ok;
    } catch (const Error& e) {
      errors.push_back({file, e.what()});
    }
  }
  doc.heading("Inputs");
  doc.table(summary);
  if (!to_draw.empty()) doc.heading("Force curves");
  for (auto& p : to_draw) {
    figures::CurveFigureOptions fo;
    fo.force = p.curve.meta.spring_constant_N_per_m.has_value();
    try {
      (void)figures::curve(p.curve, fo);
    } catch (const MissingMetadata&) {
      fo.force = false;
    }
    try {
      doc.figure(figures::curve(p.curve, fo), p.caption);
    } catch (const MissingMetadata& e) {
      doc.paragraph(p.caption + " Not drawn: " + e.what());
    }
  }
  if (!errors.empty()) {
    doc.heading("Errors");
    report::Table t;
    t.header = {"file", "message"};
    for (const auto& e : errors) t.rows.push_back({e.file, e.message});
    doc.table(t);
  }
  doc.write(o.output);
  fmt::print("{}\n", o.output);
  report_errors(errors);
  return batch_exit_code(ok, errors);
}

}  // namespace

void setup_report(CLI::App& app) {
  auto o = std::make_shared<ReportOptions>();
  auto* sub = app.add_subcommand("report", "Write one self-contained offline HTML report (figures, tables, provenance)");
  add_input_options(sub, o->in);
  sub->add_option("-o,--output", o->output, "Output file (.html)")->required();
  sub->add_option("--title", o->title, "Report title");
  sub->add_option("--max-figures", o->max_figures, "Curve figures drawn at most");
  sub->footer(kExitCodesHelp);
  set_action(sub, [o] { return run_report(*o); });
}

}  // namespace afm::cli
