// The force-curve model. One convention inside, SI units:
//  - z (piezo position) increases as the probe moves toward the sample;
//  - deflection is positive when the cantilever bends away from the sample (repulsion),
//    so force F = k * deflection is positive in repulsive contact, negative in adhesion.
// Every reader maps its format's convention to this one (docs/formats.md says how).
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace afm {

enum class SegmentKind { approach, dwell, retract, modulation, unknown };

/// "approach", "dwell", "retract", "modulation", "unknown".
const char* to_string(SegmentKind kind);
/// Parses segment names: approach|extend, dwell|pause|intermediate|hold, retract|withdraw,
/// modulation; anything else is unknown.
SegmentKind parse_segment_kind(const std::string& name);

/// The physical quantity a segment's deflection signal is stored in.
enum class DeflectionUnit { volt, metre, newton };
const char* to_string(DeflectionUnit unit);

/// One segment of a curve: ordered samples of piezo position and deflection, with
/// optional channels (empty vectors where the file has none).
struct Segment {
  SegmentKind kind = SegmentKind::unknown;
  std::string label;  ///< the file's own name for the segment ("extend", "pause", ...)
  std::vector<double> z_m;               ///< piezo position, toward the sample positive
  std::vector<double> deflection;        ///< in `deflection_unit`, repulsion positive
  DeflectionUnit deflection_unit = DeflectionUnit::metre;
  std::vector<double> time_s;            ///< optional
  std::vector<double> height_measured_m; ///< optional (closed-loop sensor), same sign as z
  std::vector<double> lateral;           ///< optional lateral (friction) signal
  std::string lateral_unit;              ///< "V", "N", ... for `lateral`
  std::optional<double> duration_s;      ///< from the file's settings, if it says

  std::size_t size() const noexcept { return z_m.size(); }
  bool empty() const noexcept { return z_m.empty(); }
};

/// Where a curve sits in a force map.
struct GridPosition {
  std::size_t index = 0;  ///< the file's own curve index
  std::optional<std::size_t> ix, iy;  ///< grid indices
  std::optional<double> x_m, y_m;     ///< stage position
  std::optional<std::size_t> nx, ny;  ///< grid size in points
};

/// Metadata of a curve. Optional values are absent when the file does not give them; a
/// quantity that needs a missing value throws MissingMetadata naming the override flag.
struct Metadata {
  std::optional<double> spring_constant_N_per_m;
  std::optional<double> deflection_sensitivity_m_per_V;
  std::optional<double> tip_radius_m;
  std::optional<double> velocity_m_per_s;          ///< piezo speed (approach, or both)
  std::optional<double> retract_velocity_m_per_s;  ///< when it differs from the approach
  // Quantities the analyses rely on (native-format keys in brackets):
  std::optional<double> hamaker_J;                 ///< [hamaker] the "known" value
  std::optional<double> cutoff_distance_m;         ///< [cutoff_distance] D0
  std::optional<double> youngs_modulus_Pa;         ///< [youngs_modulus] sample
  std::optional<double> poisson_ratio;             ///< [poisson_ratio] sample
  std::optional<double> probe_youngs_modulus_Pa;   ///< [probe_youngs_modulus]
  std::optional<double> probe_poisson_ratio;       ///< [probe_poisson_ratio]
  std::optional<double> humidity;                  ///< [humidity] relative, 0..1
  std::optional<double> ph;                        ///< [ph]
  std::optional<double> ionic_strength_mol_per_m3; ///< [ionic_strength] (1 M = 1000 mol/m^3)
  std::string probe, sample, environment;
  std::string instrument, software, format, source_file;
  std::string date, time;  ///< as the file gives them (time normalised to 24 h if known)
  std::optional<GridPosition> grid;
  std::map<std::string, std::string> extra;  ///< every other key/value the file carries
};

/// Calibration values given by the user, applied over (or in place of) the file's.
struct CalibrationOverrides {
  std::optional<double> spring_constant_N_per_m;
  std::optional<double> deflection_sensitivity_m_per_V;
  std::optional<double> tip_radius_m;
  bool any() const {
    return spring_constant_N_per_m || deflection_sensitivity_m_per_V || tip_radius_m;
  }
};

class ForceCurve {
 public:
  Metadata meta;
  std::vector<Segment> segments;
  std::vector<std::string> warnings;  ///< things the reader noticed but could use

  /// First segment of this kind, or nullptr.
  const Segment* find(SegmentKind kind) const;
  /// Index of the first segment of this kind.
  std::optional<std::size_t> index_of(SegmentKind kind) const;
  std::size_t total_points() const;

  /// Deflection of segment i in metres. Volts need the sensitivity; newtons need k.
  std::vector<double> deflection_m(std::size_t i) const;
  /// Force of segment i in newtons, F = k * deflection (repulsion positive).
  std::vector<double> force_N(std::size_t i) const;
  /// The spring constant, or MissingMetadata("spring constant", "--spring-constant").
  double spring_constant() const;
  /// The sensitivity, or MissingMetadata("sensitivity", "--sensitivity").
  double sensitivity() const;

  /// Applies user calibration. A new sensitivity also rescales deflections stored in
  /// metres that the file derived from volts with its own sensitivity (when known); a new
  /// spring constant rescales forces the file stored in newtons.
  void apply(const CalibrationOverrides& o);
};

}  // namespace afm
