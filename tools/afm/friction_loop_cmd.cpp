// afm friction loop: friction from trace/retrace line scans (docs/friction.md). Registered by setup_friction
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

struct LoopCmd {
  std::vector<std::string> files;
  std::string nid, channel = "Friction force";
  std::size_t line = 0, lines = 1;
  std::string calibration, calibration_u95;
  double edge = 0.1;
  bool json = false;
};


nlohmann::json lines_json(const fr::LinesSummary& s) {
  nlohmann::json j;
  j["lines"] = s.lines;
  j["half_width"] = s.half_width;
  j["half_width_sd"] = s.half_width_sd;
  j["half_width_u95"] = s.half_width_u95;
  j["offset"] = s.offset;
  j["offset_u95"] = s.offset_u95;
  j["unit"] = s.unit;
  j["friction_N"] = opt(s.friction_N);
  j["friction_u95_N"] = opt(s.friction_u95_N);
  return j;
}

int run_loop(const LoopCmd& o) {
  fr::LoopOptions lo;
  lo.edge_fraction = o.edge;
  lo.calibration_N_per_V = quantity_opt(o.calibration, kForcePerVolt, "--calibration");
  lo.calibration_u95_N_per_V = quantity_opt(o.calibration_u95, kForcePerVolt, "--calibration-u95").value_or(0.0);
  if (lo.calibration_u95_N_per_V > 0.0 && !lo.calibration_N_per_V) {
    throw InvalidArgument("--calibration-u95 needs --calibration");
  }
  lo.validate();
  if (o.lines < 1) throw InvalidArgument("--lines: expected at least 1");
  std::vector<FileError> errors;
  nlohmann::json results = nlohmann::json::array();
  std::vector<fr::LoopResult> done;
  // (file, NID line or none)
  std::vector<std::pair<std::string, std::optional<std::size_t>>> inputs;
  for (const auto& f : o.files) inputs.push_back({f, std::nullopt});
  for (std::size_t i = 0; !o.nid.empty() && i < o.lines; ++i) inputs.push_back({o.nid, o.line + i});
  if (inputs.empty()) throw InvalidArgument("afm friction loop: give line-scan files or --nid FILE");
  for (const auto& [file, nid_line] : inputs) {
    const std::string name = nid_line ? fmt::format("{} (line {})", file, *nid_line) : file;
    try {
      const auto r = fr::analyze_loop(nid_line ? fr::read_nid_lateral_line(file, *nid_line, o.channel)
                                               : fr::read_line_scan(file), lo);
      if (o.json) {
        auto j = loop_json(r);
        j["file"] = to_valid_utf8(file);
        if (nid_line) j["line"] = *nid_line;
        results.push_back(j);
      } else {
        fmt::print("{}\n  half loop width {:.6g} +- {:.2g} {} (95 %, {:.1f} effective of {} points; sd along the "
                   "line {:.3g}), offset {:.6g} +- {:.2g} {}\n",
                   name, r.half_width, r.half_width_u95, r.unit, r.half_width_effective_points, r.points_used,
                   r.half_width_sd, r.offset, r.offset_u95, r.unit);
        if (r.friction_N) fmt::print("  friction {:.5g} +- {:.2g} nN, offset {:.5g} +- {:.2g} nN\n",
                                     *r.friction_N / units::nN, *r.friction_u95_N / units::nN,
                                     *r.offset_N / units::nN, *r.offset_u95_N / units::nN);
        else fmt::print("  friction in N needs --calibration (N/V), e.g. from afm friction wedge\n");
      }
      done.push_back(r);
    } catch (const Error& e) {
      errors.push_back({name, e.what()});
    }
  }
  std::optional<fr::LinesSummary> summary;
  if (done.size() >= 2) {
    try {
      summary = fr::summarize_lines(done);
    } catch (const Error& e) {
      errors.push_back({"mean over lines", e.what()});
    }
  }
  if (o.json) {
    if (inputs.size() == 1 && done.size() == 1) {
      std::cout << results[0].dump(2) << "\n";
    } else {
      nlohmann::json j{{"results", results}, {"errors", errors_json(errors)}};
      j["mean_over_lines"] = summary ? lines_json(*summary) : nlohmann::json(nullptr);
      std::cout << j.dump(2) << "\n";
    }
  } else if (summary) {
    fmt::print("mean over {} lines (t-based, lines as repeats)\n  half loop width {:.6g} +- {:.2g} {} (sd {:.3g}), "
               "offset {:.6g} +- {:.2g} {}\n",
               summary->lines, summary->half_width, summary->half_width_u95, summary->unit, summary->half_width_sd,
               summary->offset, summary->offset_u95, summary->unit);
    if (summary->friction_N)
      fmt::print("  friction {:.5g} +- {:.2g} nN\n", *summary->friction_N / units::nN,
                 *summary->friction_u95_N / units::nN);
  }
  report_errors(errors);
  return batch_exit_code(done.size(), errors);
}

}  // namespace

nlohmann::json loop_json(const friction::LoopResult& r) {
  nlohmann::json j;
  j["half_width"] = r.half_width;
  j["half_width_sd"] = r.half_width_sd;
  j["half_width_u95"] = r.half_width_u95;
  j["half_width_se"] = r.half_width_se;
  j["half_width_effective_points"] = r.half_width_effective_points;
  j["offset"] = r.offset;
  j["offset_sd"] = r.offset_sd;
  j["offset_u95"] = r.offset_u95;
  j["offset_se"] = r.offset_se;
  j["offset_effective_points"] = r.offset_effective_points;
  j["unit"] = r.unit;
  j["points_used"] = r.points_used;
  j["friction_N"] = opt(r.friction_N);
  j["friction_u95_N"] = opt(r.friction_u95_N);
  j["offset_N"] = opt(r.offset_N);
  j["offset_u95_N"] = opt(r.offset_u95_N);
  return j;
}

void add_loop_cmd(CLI::App* fr_app) {
  auto o = std::make_shared<LoopCmd>();
  auto* sub = fr_app->add_subcommand("loop", "Friction from trace/retrace line scans (half the loop width)");
  sub->add_option("files", o->files, "Line scans: [position,] trace, retrace columns");
  sub->add_option("--nid", o->nid, "Nanosurf NID lateral-force image: use one line of its forward/backward frames");
  sub->add_option("--line", o->line, "Line of the NID image (0-based, default 0)");
  sub->add_option("--channel", o->channel, "NID channel name (default 'Friction force')");
  sub->add_option("--lines", o->lines, "With --nid: this many lines from --line on, averaged (default 1)");
  sub->add_option("--calibration", o->calibration, "Lateral calibration factor with unit, e.g. 25nN/V");
  sub->add_option("--calibration-u95", o->calibration_u95, "Its 95 % uncertainty, e.g. 1.2nN/V (default 0)");
  sub->add_option("--edge-fraction", o->edge, "Fraction of the line dropped at each end (default 0.1)");
  sub->add_flag("--json", o->json, "JSON output");
  set_action(sub, [o] { return run_loop(*o); });
}

}  // namespace afm::cli::friction_cli
