// Baseline of a force-curve segment: a robust offset + tilt line, deflection = a + b z,
// fitted on the non-contact part of the segment far from the surface and subtracted.
// Fitting against z (not the sample index) is what makes a virtual deflection (an optical
// cross-talk linear in z, the same on approach and retract) cancel exactly.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>

namespace afm::baseline {

/// How the baseline region of a segment is chosen.
enum class Region {
  automatic,  ///< far part of the non-contact range, found from the contact / snap-off point
  fixed,      ///< the farthest `fixed_fraction` of the segment's z range, or [z_from_m, z_to_m]
};
const char* to_string(Region r);  ///< "auto", "fixed"
/// Parses "auto" / "automatic" / "fixed"; InvalidArgument otherwise.
Region parse_region(const std::string& text);

struct Options {
  Region region = Region::automatic;
  /// automatic: use the part of the non-contact z range farthest from the surface, this
  /// fraction of it (the rest, nearer the surface, may hold long-range forces).
  double fraction = 0.6;
  /// fixed (and the first pass of automatic): the farthest fraction of the segment's z range.
  double fixed_fraction = 0.3;
  /// fixed: explicit z window (piezo position, m). Both or neither.
  std::optional<double> z_from_m, z_to_m;
  bool tilt = true;              ///< fit offset + slope; false: offset only
  std::size_t min_points = 30;   ///< fewer points in the region: flag baseline_too_short
  double clip_sigma = 4.0;       ///< robust fit: drop residuals beyond clip_sigma * rms
  int clip_iterations = 2;       ///< refits after clipping
  /// Throws InvalidArgument naming the field and the rule it breaks.
  void validate() const;
};

/// A fitted baseline deflection = offset + slope * z over the region [z_lo_m, z_hi_m].
struct LineFit {
  double offset = 0.0;      ///< deflection at z = 0 (same unit as the deflection)
  double slope = 0.0;       ///< d(deflection)/dz
  double noise_rms = 0.0;   ///< rms of the residuals kept by the clipping
  std::size_t points = 0;   ///< samples in the region
  std::size_t kept = 0;     ///< samples kept after clipping
  double z_lo_m = 0.0, z_hi_m = 0.0;
  bool valid = false;       ///< false when the region held fewer than 2 usable points
  double at(double z_m) const { return offset + slope * z_m; }
};

/// Robust least-squares line (or constant when !tilt) through the samples whose z lies in
/// [z_lo, z_hi]: ordinary least squares, then `clip_iterations` refits without the
/// residuals beyond clip_sigma * rms (sigma clipping).
LineFit fit(std::span<const double> z_m, std::span<const double> deflection, double z_lo_m,
            double z_hi_m, bool tilt, double clip_sigma, int clip_iterations);

/// deflection[i] -= fit.at(z[i]).
void subtract(const LineFit& fit, std::span<const double> z_m, std::span<double> deflection);

}  // namespace afm::baseline
