// Baseline of a force-curve segment: a robust offset + tilt line, deflection = a + b z,
// fitted on the non-contact part of the segment far from the surface and subtracted.
// Fitting against z (not the sample index) is what makes a virtual deflection (an optical
// cross-talk linear in z, the same on approach and retract) cancel exactly.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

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
  /// automatic, retract: the shortest of its far windows (0.9, 0.8, 0.7 and this fraction
  /// of the non-contact z range from the far end), used when none fits a line; the
  /// analysis notes a distance beyond a quarter of the window (issue 15 item 7, open for
  /// the retract). The approach uses candidate_windows().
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
  // Set by fit() and select():
  double sigma = 0.0;        ///< robust noise: 1.4826 x median |residual| (MAD about the line)
  double correlation = 0.0;  ///< lag-1 autocorrelation of the kept residuals, in [0, 0.99]
  bool tilted = true;        ///< the slope was fitted (false: offset only)
  /// z distance from the window's near end to the point the baseline is used at (the
  /// contact or snap-off), set by the analysis; 0 when used inside the window.
  double extrapolation_m = 0.0;
  double at(double z_m) const { return offset + slope * z_m; }
  /// Effective number of independent samples among n for AR(1) noise of this correlation:
  /// n (1 - rho) / (1 + rho), at least 1 (Bayley & Hammersley 1946; von Storch & Zwiers 1999, eq. 17.10).
  double effective_count(double n) const;
};

/// Noise of a residual series: robust sigma (MAD) and lag-1 autocorrelation.
struct NoiseStats {
  double sigma = 0.0;
  double correlation = 0.0;
};
NoiseStats noise_stats(std::span<const double> residuals);

/// Effective number of independent samples in a k-sample mean of baseline noise of robust
/// sigma `sigma`: sigma^2 / s_k^2, s_k the robust spread (1.4826 MAD) of the non-overlapping
/// k-sample block means of `residuals`, clamped to [1, k]. 0 when fewer than 8 blocks fit
/// (the caller then uses the AR(1) count, LineFit::effective_count).
double block_effective_count(std::span<const double> residuals, std::size_t k, double sigma);

/// Result of select(): the chosen fit and why.
struct Selection {
  LineFit fit;
  bool lack_of_fit = false;  ///< no candidate window passed the lack-of-fit test
  double f_test_p = 1.0;     ///< p-value of the tilt (F test) on the chosen window
};

/// A candidate baseline window [lo_m, hi_m] (piezo z, m).
struct Window {
  double lo_m = 0.0, hi_m = 0.0;
};

/// The automatic candidate windows between the segment's far end z_far and z_near (the
/// contact or the snap-off), R = z_near - z_far, in the order select() tries them. The
/// nearest 10 % of R is left to long-range forces, so every window ends at z_far + 0.9 R:
/// first the whole far range (length 0.9 R), then windows that leave the far end out, of
/// length 0.8, 0.7, 0.6 and 0.5 R. Each is used at most a fifth of its length past its
/// near end (issue 15 item 7; docs/adhesion.md "Baseline window and model").
std::vector<Window> candidate_windows(double z_far_m, double z_near_m);

/// Automatic baseline model and window among `windows`, tried in order. On each, a tilted
/// line is kept only when it lowers the residual sum of squares significantly (F test on 1
/// and n_eff - 2 degrees of freedom, p < alpha; n_eff the effective count of the correlated
/// noise), then the model must pass a lack-of-fit test (8 block means of the residuals,
/// chi-square with 8 - p degrees of freedom at false-alarm rate alpha, block counts
/// replaced by their effective counts). The first that passes wins; none: `fallback` when
/// given (the model chosen the same way), else the candidate with the highest lack-of-fit
/// p-value (the best-fitting line); lack_of_fit set. A window under 32 samples (the lack-of-fit test's 8 blocks of 4) is
/// tried only when no earlier one was valid.
/// The noise correlation of both tests comes from `reference` (residuals of a first fit on
/// the far end), or when it is empty from the residuals of a tilted line over the last
/// window.
Selection select(std::span<const double> z_m, std::span<const double> deflection,
                 std::span<const Window> windows, const std::optional<Window>& fallback, bool allow_tilt,
                 double clip_sigma, int clip_iterations, double alpha,
                 std::span<const double> reference = {});

/// Robust least-squares line (or constant when !tilt) through the samples whose z lies in
/// [z_lo, z_hi]: ordinary least squares, then `clip_iterations` refits without the
/// residuals beyond clip_sigma * rms (sigma clipping).
LineFit fit(std::span<const double> z_m, std::span<const double> deflection, double z_lo_m,
            double z_hi_m, bool tilt, double clip_sigma, int clip_iterations);

/// deflection[i] -= fit.at(z[i]).
void subtract(const LineFit& fit, std::span<const double> z_m, std::span<double> deflection);

}  // namespace afm::baseline
