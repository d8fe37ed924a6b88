// afm report [INPUT...] [--thesis] -o report.html: one self-contained offline HTML report:
// the input curves (table and annotated figures), per-group pull-off statistics with their
// distributions, the force map of map files, and the thesis reproduction (Tables 3.2,
// 3.3, 3.6, 3.7 with the verdicts, and the Hamaker bar chart); for `afm fit --json` results
// the contact-mechanics section (report_fit.cpp).
#include <filesystem>
#include <memory>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/figures.hpp"
#include "afm/report.hpp"
#include "cli_common.hpp"
#include "output.hpp"
#include "commands.hpp"
#include "plot_common.hpp"
#include "report_fit.hpp"

namespace afm::cli {

namespace {

struct ReportOptions {
  InputOptions in;
  std::string output;
  std::string title = "libafm report";
  std::size_t max_figures = 12;
  std::string group_by = "sample";
  std::string coverage = "t";
  std::string quantity = "pulloff";
  bool thesis = false;
  bool mc = false;
  std::string data;
  std::string campaign_pulloff;
};

std::string num(double v, int digits) { return fmt::format("{:.{}f}", v, digits); }

// Files as the tables name them: the path below the folder all inputs share (printed once
// in the caption), not the full path on every row.
bool inside(const std::string& dir, const std::string& folder) {
  return dir.compare(0, folder.size(), folder) == 0 &&
         (dir.size() == folder.size() || folder.back() == '/' || dir[folder.size()] == '/');
}

std::string common_folder(const std::vector<std::string>& files) {
  if (files.empty()) return {};
  std::string prefix = std::filesystem::path(files.front()).parent_path().string();
  for (const auto& f : files) {
    const std::string dir = std::filesystem::path(f).parent_path().string();
    while (!prefix.empty() && !inside(dir, prefix)) {
      const std::string up = std::filesystem::path(prefix).parent_path().string();
      prefix = up == prefix ? std::string() : up;  // "/" is its own parent
    }
  }
  return prefix == "/" ? std::string() : prefix;
}

void strip_folder(report::Table& t, const std::string& folder) {
  if (folder.empty()) return;
  for (auto& row : t.rows)
    if (!row.empty() && row[0].compare(0, folder.size() + 1, folder + "/") == 0) row[0] = row[0].substr(folder.size() + 1);
  t.caption += " (files in " + folder + "/)";
}

// Results per curve, as JPK Data Processing lists them: curve, grid cell and stage position,
// contact point, pull-off, snap-in, adhesion work, flags.
constexpr std::size_t kMaxResultRows = 200;

report::Table per_curve_table() {
  report::Table t;
  t.caption = "Pull-off analysis per curve (as `afm pulloff --csv --per-curve`)";
  t.header = {"file", "curve", "grid (ix, iy)", "position (µm)", "contact z (nm)", "pull-off (nN)",
              "pull-off (nm)", "snap-in (nN)", "work (fJ)", "flags"};
  return t;
}

std::vector<std::string> per_curve_row(const std::string& file, std::size_t index, const ForceCurve& c,
                                       const adhesion::PulloffResult* r) {
  auto val = [](const std::optional<double>& v, double unit, int digits) {
    return v ? fmt::format("{:.{}f}", *v / unit, digits) : std::string("-");
  };
  std::string grid = "-", position = "-";
  if (const auto& g = c.meta.grid) {
    if (g->ix && g->iy) grid = fmt::format("{}, {}", *g->ix, *g->iy);
    if (g->x_m && g->y_m) position = fmt::format("{:.3g}, {:.3g}", *g->x_m / 1e-6, *g->y_m / 1e-6);
  }
  if (r == nullptr)
    return {file, std::to_string(index), grid, position, "-", "-", "-", "-", "-", "not analysed (metadata missing)"};
  std::string flags;
  for (const auto& f : adhesion::flag_names(r->flags)) flags += (flags.empty() ? "" : ", ") + f;
  const auto contact = r->contact.found ? std::optional<double>(r->contact.z_m) : std::nullopt;
  return {file, std::to_string(index), grid, position, val(contact, 1e-9, 1),
          val(r->pulloff_force_N, 1e-9, 2), val(r->pulloff_deflection_m, 1e-9, 2), val(r->snap_in_force_N, 1e-9, 2),
          val(r->adhesion_work_J, 1e-15, 3), flags.empty() ? "-" : flags};
}

void curve_sections(report::Document& doc, const ReportOptions& o, std::vector<FileError>& errors,
                    std::size_t& ok_files) {
  report::Table summary;
  summary.caption = "Input curves";
  constexpr std::size_t kMaxRows = 20;
  std::size_t not_listed = 0;
  summary.header = {"file", "format", "curve", "segments", "points", "k (N/m)", "sensitivity (nm/V)",
                    "tip radius (nm)"};
  struct Pending {
    ForceCurve curve;
    std::string caption;
  };
  std::vector<Pending> to_draw;
  auto fmt_opt = [](const std::optional<double>& v, double unit) {
    return v ? fmt::format("{:.6g}", *v / unit) : std::string("-");
  };
  const stats::Coverage coverage = stats::parse_coverage(o.coverage);
  report::Table results = per_curve_table();
  std::size_t results_not_listed = 0;
  const PulloffPass pass = collect_pulloffs(
      o.in, o.group_by, adhesion::PulloffOptions{}, figures::parse_map_quantity(o.quantity),
      [&](const std::string& file, std::size_t index, ForceCurve& c, const adhesion::PulloffResult* r) {
        if (results.rows.size() >= kMaxResultRows) ++results_not_listed;
        else results.rows.push_back(per_curve_row(file, index, c, r));
        if (summary.rows.size() >= kMaxRows) {
          ++not_listed;
        } else {
          summary.rows.push_back({file, c.meta.format, std::to_string(index), std::to_string(c.segments.size()),
                                  std::to_string(c.total_points()), fmt_opt(c.meta.spring_constant_N_per_m, 1.0),
                                  fmt_opt(c.meta.deflection_sensitivity_m_per_V, 1e-9),
                                  fmt_opt(c.meta.tip_radius_m, 1e-9)});
        }
        if (index == 0 && to_draw.size() < o.max_figures)
          to_draw.push_back({std::move(c), fmt::format("{} (curve 0): approach and retract.", file)});
      });
  for (const auto& e : pass.errors) errors.push_back(e);
  for (const auto& f : pass.inputs) {
    if (f.size() > 5 && f.compare(f.size() - 5, 5, ".json") == 0) {
      summary.rows.push_back({f, "afm pulloff --json", "-", "-", "-", "-", "-", "-"});
    }
    doc.input(f);
  }
  ok_files = pass.inputs.size();
  const std::string folder = common_folder(pass.inputs);
  strip_folder(summary, folder);
  strip_folder(results, folder);
  doc.heading("Inputs");
  doc.table(summary);
  if (not_listed > 0)
    doc.paragraph(fmt::format("... and {} more curves (the table lists the first {}).", not_listed, kMaxRows));

  if (!to_draw.empty()) doc.heading("Force curves");
  for (auto& p : to_draw) {
    // Annotated (baselines, contact, snap-in, pull-off) in force when k is known; the
    // raw segments when the analysis cannot run; a note when nothing can be drawn.
    figures::CurveFigureOptions fo;
    fo.force = p.curve.meta.spring_constant_N_per_m.has_value();
    fo.annotate = true;
    std::string note;
    try {
      doc.figure(figures::curve(p.curve, fo), p.caption +
                                                  " Dashed: the baselines; shaded: the approach baseline's fit "
                                                  "region; markers: contact point, snap-in, pull-off.");
      continue;
    } catch (const Error& e) {
      note = e.what();
    }
    fo.annotate = false;
    for (bool force : {fo.force, false}) {
      fo.force = force;
      try {
        doc.figure(figures::curve(p.curve, fo), p.caption + " Raw segments (pull-off analysis not drawn: " + note + ").");
        note.clear();
        break;
      } catch (const MissingMetadata& e) {
        note = e.what();
      }
    }
    if (!note.empty()) doc.paragraph(p.caption + " Not drawn: " + note);
  }

  // Pull-off statistics per group (more than one analysed curve).
  std::size_t analysed = 0;
  for (const auto& g : pass.groups) analysed += g.deflection_m.size() + g.rejected;
  if (analysed > 1) {
    doc.heading("Pull-off statistics");
    doc.paragraph(fmt::format("Grouped by {}; 95 % interval of the mean with {}; populations by a Gaussian "
                              "mixture (1..4 components by BIC), as `afm pulloff`.",
                              o.group_by, coverage == stats::Coverage::z ? "z = 1.96" : "Student t (n - 1)"));
    report::Table t;
    t.caption = "Pull-off per group (force when every curve has k, else deflection)";
    t.header = {"group", "n", "rejected", "quantity", "mean", "SD", "95 % +-", "populations"};
    std::vector<figures::PulloffDistribution> dists;
    figures::PulloffFigureOptions fo;
    fo.coverage = coverage;
    for (const auto& g : pass.groups) {
      if (g.deflection_m.empty()) {
        t.rows.push_back({g.key, "0", std::to_string(g.rejected), "-", "-", "-", "-", "-"});
        continue;
      }
      auto d = figures::pulloff_distribution(g, fo);
      std::string pops = std::to_string(d.mixture.components);
      if (d.mixture.components > 1)
        for (const auto& p : d.mixture.populations)
          pops += fmt::format("; {}: n = {}, {} ± {}", p.label, p.summary.n, num(p.summary.mean * 1e9, 2),
                              num(p.summary.ci95 * 1e9, 2));
      t.rows.push_back({g.key, std::to_string(d.values.size()), std::to_string(g.rejected),
                        d.force ? "force (nN)" : "deflection (nm)", num(d.summary.mean * 1e9, 2),
                        num(d.summary.sd * 1e9, 2), num(d.summary.ci95 * 1e9, 2), pops});
      dists.push_back(std::move(d));
    }
    doc.table(t);
    for (const auto& d : dists) {
      if (d.values.size() < 2) continue;
      doc.figure(figures::pulloff_figure(d, fo),
                 fmt::format("Pull-off distribution of {} (n = {}): histogram, fitted populations, mean ± 95 %.",
                             d.key, d.values.size()));
    }
  }

  // Force map.
  if (pass.map && pass.map->curves() > 1) {
    doc.heading("Force map");
    const std::string note = pass.map->note();
    doc.figure(pass.map->heat_map(),
               fmt::format("{} map, {} x {} cells from {} curves.{}{}", figures::to_string(figures::parse_map_quantity(o.quantity)),
                           pass.map->nx(), pass.map->ny(), pass.map->curves(), note.empty() ? "" : " " + note + ".",
                           pass.with_grid < pass.curves
                               ? fmt::format(" The map holds the {} curves that carry a grid position; {} {} "
                                             "without one (single curves) {} in the tables above.",
                                             pass.with_grid, pass.curves - pass.with_grid,
                                             pass.curves - pass.with_grid == 1 ? "curve" : "curves",
                                             pass.curves - pass.with_grid == 1 ? "is" : "are")
                               : std::string()),
               {800, 700});
  }
  // Results per curve last: a long table would push the figures down the page.
  if (!results.rows.empty()) {
    doc.heading("Results per curve");
    doc.table(results);
    if (results_not_listed > 0)
      doc.paragraph(fmt::format("... and {} more curves (the table lists the first {}; `afm pulloff --csv "
                                "--per-curve` gives them all).",
                                results_not_listed, kMaxResultRows));
  }
}

report::Table verdict_table(const thesis::Report& rep, const std::string& table, const std::string& caption) {
  report::Table t;
  t.caption = caption;
  t.header = {"row", "column", "computed", "published", "verdict", "note"};
  for (const auto& c : rep.cells) {
    if (c.table != table) continue;
    t.rows.push_back({c.row, c.column, num(c.computed, c.decimals), c.published_text,
                      std::string(thesis::to_string(c.verdict)), c.note});
  }
  return t;
}

void thesis_sections(report::Document& doc, const ReportOptions& o) {
  thesis::ReproduceOptions ro;
  ro.monte_carlo = o.mc;
  const ThesisRun run = run_thesis(o.data, o.campaign_pulloff, ro);
  for (const char* f : {"table_3_4_3_5_measurement_inputs.csv", "table_3_3_reference_materials.csv",
                        "table_3_2_pulloff_forces.csv", "table_3_6_3_7_hamaker.csv"})
    doc.input(run.dir / f);
  if (!o.campaign_pulloff.empty()) doc.input(o.campaign_pulloff);
  doc.setting("--thesis data", run.dir.string());
  auto section = [&](const thesis::Report& rep, const std::string& name) {
    doc.heading(name);
    doc.paragraph(fmt::format("Inputs: {}. {} cells: {} equal to the printed precision, {} named inconsistencies "
                              "of the thesis, {} mismatches. Verdict: {}.",
                              rep.inputs_label, rep.cells.size(), rep.count(thesis::Verdict::equal),
                              rep.count(thesis::Verdict::named_inconsistency), rep.count(thesis::Verdict::mismatch),
                              rep.ok() ? "every published cell reproduced or a named inconsistency"
                                       : "NOT reproduced"));
    for (const auto& p : rep.problems) doc.paragraph("Problem: " + p);
    doc.table(verdict_table(rep, "3.2", "Table 3.2: pull-off forces against Si3N4 (nN), mean ± 95 %"));
    doc.table(verdict_table(rep, "3.3", "Table 3.3: Tabor parameters (thesis convention, R = 35 nm, D0 = 0.165 nm)"));
    doc.table(verdict_table(rep, "3.6", "Table 3.6: Hamaker constants in air (× 10⁻²⁰ J), mean ± 95 %"));
    doc.table(verdict_table(rep, "3.7", "Table 3.7: Hamaker constants in water (× 10⁻²⁰ J), A132, A131 by eq. 3.9"));
    if (!rep.monte_carlo.empty()) {
      report::Table t;
      t.caption = "Monte Carlo (JCGM 101) vs GUM for the DMT Hamaker constants (× 10⁻²⁰ J)";
      t.header = {"row", "GUM", "± 95 %", "MC mean", "MC low", "MC high", "reference"};
      for (const auto& m : rep.monte_carlo)
        t.rows.push_back({m.row, num(m.value, 2), num(m.u95, 2), num(m.mc.mean, 2), num(m.mc.low, 2),
                          num(m.mc.high, 2), m.reference ? num(*m.reference, 2) : "-"});
      doc.table(t);
    }
  };
  section(run.report, "Thesis reproduction (Lomboy 2012, chapter 3)");
  if (run.campaign) {
    section(*run.campaign, "Campaign chain (air rows from the pull-off result)");
    for (const auto& u : run.unmatched) doc.paragraph("Kept the Table 3.4/3.5 deflection (no pull-off group): " + u);
  }
  const auto bars = figures::hamaker_bars(run.data, run.report, run.campaign ? &*run.campaign : nullptr);
  doc.heading("Hamaker constants vs literature");
  doc.figure(figures::hamaker_figure(bars),
             "Hamaker constants computed from the thesis inputs (DMT bars, JKR points, 95 % error bars) and the "
             "literature values (diamonds).",
             {1100, 600});
  report::Table t;
  t.caption = "Literature values (× 10⁻²⁰ J) and where they come from";
  t.header = {"row", "DMT", "literature", "source"};
  for (const auto& b : bars)
    if (b.literature) t.rows.push_back({b.label, num(b.dmt, 2), num(*b.literature, 2), b.literature_source});
  doc.table(t);
}

int run_report(const ReportOptions& o) {
  if (o.in.files.empty() && !o.thesis)
    throw InvalidArgument("report: give input files, --thesis, or both");
  report::Document doc(o.title);
  doc.setting("command", o.thesis ? "afm report --thesis" : "afm report");
  if (!o.in.format.empty()) doc.setting("--format", o.in.format);
  if (!o.in.spring_constant.empty()) doc.setting("--spring-constant", o.in.spring_constant);
  if (!o.in.sensitivity.empty()) doc.setting("--sensitivity", o.in.sensitivity);
  if (!o.in.tip_radius.empty()) doc.setting("--tip-radius", o.in.tip_radius);
  doc.setting("--group-by", o.group_by);
  doc.setting("--coverage", o.coverage);
  std::vector<FileError> errors;
  std::size_t ok = 0;
  // `afm fit --json` results get the contact-mechanics section; every other input (curves,
  // `afm pulloff --json` results) the curve sections.
  std::vector<std::pair<std::string, nlohmann::json>> fits;
  ReportOptions curves = o;
  curves.in.files.clear();
  for (const auto& f : o.in.files) {
    if (f.size() > 5 && f.compare(f.size() - 5, 5, ".json") == 0)
      if (auto j = read_fit_result(f)) {
        fits.emplace_back(f, std::move(*j));
        continue;
      }
    curves.in.files.push_back(f);
  }
  if (!curves.in.files.empty()) curve_sections(doc, curves, errors, ok);
  for (const auto& f : fits) doc.input(f.first);
  if (!fits.empty()) ok += fit_sections(doc, fits, errors);
  if (o.thesis) thesis_sections(doc, o);
  if (!errors.empty()) {
    doc.heading("Errors");
    report::Table t;
    t.header = {"file", "message"};
    for (const auto& e : errors) t.rows.push_back({e.file, e.message});
    doc.table(t);
  }
  // When every input failed (and there is no thesis part) there is nothing to report: the
  // errors go to stderr and an existing OUTPUT stays as it was.
  if (!o.in.files.empty() && ok == 0 && !o.thesis) {
    report_errors(errors);
    return kInputError;
  }
  write_output_text(o.output, doc.html());
  fmt::print("{}\n", o.output);
  report_errors(errors);
  if (o.in.files.empty()) return kOk;
  return batch_exit_code(ok, errors);
}

}  // namespace

void setup_report(CLI::App& app) {
  auto o = std::make_shared<ReportOptions>();
  auto* sub = app.add_subcommand("report", "Write one self-contained offline HTML report (figures, tables, provenance)");
  add_input_options(sub, o->in, false);
  sub->add_option("-o,--output", o->output, "Output file (.html)")->required();
  sub->add_option("--title", o->title, "Report title");
  sub->add_option("--max-figures", o->max_figures, "Curve figures drawn at most");
  sub->add_option("--group-by", o->group_by, "Pull-off groups, as afm pulloff")->capture_default_str();
  sub->add_option("--coverage", o->coverage, "95 % interval of the mean: t or z")->capture_default_str();
  sub->add_option("--quantity", o->quantity, "Force-map quantity: pulloff, deflection, snap-in, work, slope")
      ->capture_default_str();
  sub->add_flag("--thesis", o->thesis,
                "Add the thesis reproduction (Tables 3.2, 3.3, 3.6, 3.7 with verdicts, Hamaker bar chart)");
  sub->add_option("--data", o->data, "With --thesis: folder with the thesis CSVs (default: data/thesis)");
  sub->add_option("--campaign-pulloff", o->campaign_pulloff,
                  "With --thesis: an `afm pulloff --json` result of data/thesis-campaign/ (the campaign chain)");
  sub->add_flag("--mc", o->mc, "With --thesis: also the Monte Carlo intervals (slower)");
  sub->footer(kExitCodesHelp);
  set_action(sub, [o] { return run_report(*o); });
}

}  // namespace afm::cli
