// Pieces `afm plot` and `afm report` share: one pass over the input curves that runs the
// pull-off analysis (as `afm pulloff`, grouped by --group-by) and fills a force map when
// the curves carry grid positions; the thesis reproduction the Hamaker chart is drawn from.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "afm/adhesion.hpp"
#include "afm/figures.hpp"
#include "afm/thesis.hpp"
#include "cli_common.hpp"
#include "afm/curve_identity.hpp"

namespace afm::cli {

struct PulloffPass {
  std::vector<figures::PulloffGroupData> groups;  ///< in order of first appearance
  std::vector<FileError> errors;
  std::size_t curves = 0;     ///< curves read (analysed or not)
  std::size_t with_grid = 0;  ///< curves with a grid position
  /// The curves with a grid position (all of them, or `with_grid` of `curves` when map
  /// files are mixed with single curves).
  std::optional<figures::ForceMapBuilder> map;
  std::vector<std::string> inputs;  ///< files that gave at least one curve
  /// Curves dropped as repeats of an earlier one (curve_identity.hpp), as `afm pulloff`.
  std::vector<Duplicate> duplicates;
};

/// A group key as a reader sees it: a field the files do not give ("(none)" in group_key)
/// is named, e.g. "all curves (no sample in the files)" or "PC (no probe in the files)".
std::string display_group(const std::string& key, const std::vector<std::string>& fields);

/// Reads every curve of `in` (or an `afm pulloff --json` result: files ending in .json),
/// analyses each (adhesion::analyze_pulloff), groups by `group_by` (group_key) and, when
/// `map_quantity` is given, builds a force map of the curves with grid positions. A curve
/// without k keeps its deflection; the group's forces are kept only when all have one.
/// `on_curve`, when set, also sees every curve read (after the analysis). A curve whose
/// data and calibration repeat an earlier one's (curve_identity.hpp) is skipped, listed in
/// `duplicates` and warned about on stderr, one line per pair of files, as `afm pulloff`.
/// Group keys are shown as display_group() gives them.
/// `result` is the curve's pull-off analysis, or null when it could not run (missing metadata).
using CurveVisitor = std::function<void(const std::string& file, std::size_t index, ForceCurve& c,
                                        const adhesion::PulloffResult* result)>;
PulloffPass collect_pulloffs(const InputOptions& in, const std::string& group_by,
                             const adhesion::PulloffOptions& po,
                             std::optional<figures::MapQuantity> map_quantity = std::nullopt,
                             const CurveVisitor& on_curve = {});

/// The thesis reproduction and, with a campaign pull-off JSON, the campaign chain (air
/// rows), as `afm reproduce thesis` computes them.
struct ThesisRun {
  std::filesystem::path dir;
  thesis::ThesisData data;
  thesis::Report report;
  std::optional<thesis::Report> campaign;
  std::vector<std::string> unmatched;  ///< rows kept from Table 3.4 (no campaign group)
};
/// InvalidArgument when the folder is not found.
ThesisRun run_thesis(const std::string& data_dir, const std::string& campaign_pulloff,
                     const thesis::ReproduceOptions& options);

/// --width and --height of a figure (0: not given). Given one of them, the other keeps the
/// figure kind's aspect ratio; the fonts scale with the size against the kind's default, so
/// that a figure drawn larger for a paper keeps its proportions.
struct FigureSize {
  int width = 0, height = 0;
  plot::RenderOptions resolve(int default_width, int default_height) const;
};
void add_size_options(CLI::App* sub, FigureSize& size);

/// The figure output option (-o,--output, or `name`) of a command that draws: .svg, .png,
/// .pdf or .eps, checked when the options are parsed, before any work is done.
CLI::Option* add_figure_output(CLI::App* sub, std::string& output, const std::string& name = "-o,--output",
                               const std::string& what = "Output file");

}  // namespace afm::cli
