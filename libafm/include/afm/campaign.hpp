// A pull-off campaign: many files (or one force map) analysed curve by curve, duplicates
// dropped, curves grouped (by sample, probe, environment, file or any metadata key), and
// per group the statistics with a 95 % interval of the mean, the populations (Gaussian
// mixture) and the values per cantilever. `afm pulloff` prints this; the Python package
// and a distributed run use the same pieces: analyze_files() per file, then
// summarize_campaign() once over all curves in input order.
#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "afm/adhesion.hpp"
#include "afm/batch.hpp"
#include "afm/curve.hpp"
#include "afm/curve_identity.hpp"
#include "afm/io.hpp"
#include "afm/stats.hpp"

namespace afm::adhesion {

/// The --group-by key of a curve: each field is sample, probe, environment, file,
/// spring_constant, or any other metadata key the file carries (native "# key: value"
/// lines); values joined by "/", "(none)" for an absent one.
std::string group_key(const std::vector<std::string>& fields, const std::string& file, const Metadata& m);

/// One curve of a campaign: where it came from, its group, its pull-off analysis and the
/// calibration and moduli the file states.
struct CurveResult {
  std::string file;
  std::size_t index = 0;  ///< curve index within the file
  std::string group;      ///< group_key of the curve
  PulloffResult r;
  std::optional<double> tip_radius_m, hamaker_J, cutoff_m;
  /// The moduli the file states (sample and probe), for the Tabor parameter.
  std::optional<double> youngs_modulus_Pa, poisson_ratio, probe_youngs_modulus_Pa, probe_poisson_ratio;
  std::string population;  ///< label when its group has two or more populations
  CurveId id;              ///< data + calibration identity (duplicates)
  bool analysed = true;    ///< false: another occurrence of the same curve was analysed
  std::vector<std::string> warnings;  ///< the reader's warnings (ForceCurve::warnings)
  std::optional<GridPosition> grid;   ///< where a map curve sits (grid index, stage position)
};

/// The curves of a group that share one spring constant (a cantilever and its calibration).
struct Cantilever {
  std::optional<double> k;
  std::size_t n = 0;
  stats::Summary deflection, force;
};

struct GroupResult {
  std::string key;
  std::vector<std::size_t> members;  ///< positions in Campaign::curves (ok curves)
  std::size_t rejected = 0;
  stats::Summary deflection, force;
  /// Means over the members; k_mean is absent when the group mixes spring constants (a
  /// mean over different cantilevers describes none of them).
  std::optional<double> k_mean, r_mean, hamaker_mean, cutoff_mean;
  stats::MixtureResult mixture;               ///< on the pull-off deflections of members
  std::vector<stats::Summary> population_force;  ///< per mixture population
  std::vector<Cantilever> cantilevers;        ///< by spring constant, in order of appearance
};

/// Progress of a campaign: the fraction done (0 when unknown) and a short description
/// ("3/10 files, 120 curves"). Called from the thread that runs analyze_campaign.
using CampaignProgressFn = std::function<void(double fraction, const std::string& detail)>;

struct CampaignOptions {
  PulloffOptions pulloff;
  io::ReadOptions read;
  std::vector<std::string> group_by{"sample"};  ///< group_key fields
  stats::Coverage coverage = stats::Coverage::student_t;
  stats::MixtureOptions mixture;
  /// Worker threads; 0: all cores. Files are spread over the workers; one file is read by
  /// one thread and analysed by another.
  unsigned threads = 0;
  CampaignProgressFn progress;  ///< may be empty
  void validate() const;
};

struct Campaign {
  std::vector<CurveResult> curves;   ///< analysed curves in input order, duplicates dropped
  std::vector<GroupResult> groups;   ///< in order of first appearance
  std::vector<Duplicate> duplicates; ///< dropped curves, each the same as a kept one
  std::vector<io::FileError> errors; ///< files or curves that failed; the batch went on
};

/// Reads and analyses every curve of `files`. A bad file or curve is an entry of
/// `errors`; the others are still analysed. Results are the same for any thread count.
Campaign analyze_campaign(const std::vector<std::string>& files, const CampaignOptions& options);

/// The curves of `files` in input order, each analysed once however many files reach it
/// (`claims` is shared by the workers of one campaign), without grouping: the per-file
/// step of a distributed campaign.
std::vector<CurveResult> analyze_files(const std::vector<std::string>& files, const CampaignOptions& options,
                                       CurveClaims& claims, std::vector<io::FileError>& errors);

/// Drops duplicates (the first occurrence in input order is kept and carries the
/// analysis), then groups the curves, with statistics, populations and cantilevers.
Campaign summarize_campaign(std::vector<CurveResult> curves, std::vector<io::FileError> errors,
                            const CampaignOptions& options);

}  // namespace afm::adhesion
