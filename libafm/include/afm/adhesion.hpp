// Adhesion from one force curve (methods.md section 1; thesis section 3.2): baseline,
// contact point, tip-sample separation, pull-off deflection and force (thesis eq. 3.1),
// snap-in, adhesion work and the contact-region slope, each result with quality flags.
//
// Conventions (afm/curve.hpp): z grows toward the sample; deflection is positive in
// repulsion. Pull-off deflection delta is reported positive: retract baseline minus the
// minimum of the retract deflection (the snap-off point).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "afm/baseline.hpp"
#include "afm/curve.hpp"

namespace afm::adhesion {

// ----------------------------------------------------------------------------------------
// Contact point

enum class ContactMethod {
  /// Piecewise fit: a constant (the baseline) then a free line; the split with the least
  /// total squared error is the contact onset (O(n) with prefix sums).
  piecewise,
  /// Ratio of variances (Gavara 2016, Sci. Rep. 6, 21267): argmax over i of
  /// var(d[i+1..i+N]) / var(d[i-N..i-1]).
  ratio_of_variances,
};
const char* to_string(ContactMethod m);  ///< "piecewise", "rov"
/// Parses "piecewise" / "rov" / "ratio-of-variances"; InvalidArgument otherwise.
ContactMethod parse_contact_method(const std::string& text);

struct ContactOptions {
  /// Default: ratio of variances, the closer of the two to the nanite oracles on the real
  /// JPK curves (docs/adhesion.md).
  ContactMethod method = ContactMethod::ratio_of_variances;
  /// Ratio of variances: window N as a fraction of the segment's points (at least 5).
  double rov_window_fraction = 0.03;
  /// Fewer samples than this in contact: no contact.
  std::size_t min_contact_points = 5;
  /// Contact needs the mean deflection of the last min_contact_points approach samples
  /// above this many standard errors of such a mean (baseline noise, effective count for
  /// its correlation): 5 is a one-sided false-alarm rate of 3e-7 per curve.
  double min_contact_sigma = 5.0;
  /// False-alarm rate of each detection per curve (jump to contact, sustained rise,
  /// docs/adhesion.md "Detections and their false-alarm rates").
  double false_alarm = 1e-3;
  void validate() const;
};

struct ContactPoint {
  bool found = false;
  std::size_t index = 0;   ///< first sample in contact (the split, or the first sample at
                           ///< or beyond the zero crossing after a jump to contact)
  std::size_t split = 0;   ///< the method's own split index
  double z_m = 0.0;        ///< piezo position of zero deflection on the contact line
  double slope = 0.0;      ///< d(deflection)/dz over the upper half of the contact region
                           ///< (1 for a rigid contact, below 1 for a compliant one)
  /// Bottom of a significant jump to contact adjacent to the split (the snap-in), if any.
  std::optional<std::size_t> jump_index;
  /// The method's split failed the sustained-rise test and the deviation-from-baseline
  /// point was used instead (a note says so).
  bool fallback = false;
  /// Neither passed the sustained-rise test: the contact is reported but flagged.
  bool uncertain = false;
  std::string note;        ///< why a fallback or the uncertainty
};

/// Contact point of an approach segment whose baseline was already subtracted (z
/// increasing or decreasing; the surface is at the high-z end). noise_rms is the
/// approach baseline noise (for the snap-in test and the contact threshold).
ContactPoint find_contact_point(std::span<const double> z_m, std::span<const double> deflection,
                                double noise_rms, const ContactOptions& options = {},
                                double noise_correlation = 0.0);

/// z such that the largest of n independent standard normal samples exceeds it with
/// probability alpha: Q^-1(1 - (1 - alpha)^(1/n)) (the Sidak max-of-N bound).
double max_of_n_threshold(double alpha, double n);

/// Tip-sample separation s = (z_contact - z) + d (tip position = piezo position corrected
/// by the deflection; nanite / JPK "vertical tip position"): 0 at the contact point and in
/// rigid contact, positive away from the surface.
std::vector<double> tip_sample_separation(std::span<const double> z_m,
                                          std::span<const double> deflection_m, double z_contact_m);

// ----------------------------------------------------------------------------------------
// Pull-off

/// Quality flags. A flagged curve is reported, never counted in the statistics.
enum Flag : std::uint32_t {
  kNoAdhesion = 1u << 0,        ///< no snap-off dip on the retract
  kNoContact = 1u << 1,         ///< the approach never reached the surface
  kBaselineTooShort = 1u << 2,  ///< fewer than min_points baseline samples on a segment
  kNoisyBaseline = 1u << 3,     ///< pull-off below noise_sigma_factor x baseline noise
  kSegmentMissing = 1u << 4,    ///< no approach or no retract segment (or < 3 points)
  kPulloffNotSignificant = 1u << 5,  ///< a dip next to the leave-contact point, below its
                                     ///< max-of-N threshold (value not reported)
  kContactUncertain = 1u << 6,  ///< no contact candidate passed the sustained-rise test
  /// The automatic baseline of a segment is used more than a quarter of its window's
  /// length past the window (docs/adhesion.md "Baseline window and model").
  kBaselineExtrapolated = 1u << 7,
};
/// Names of the flags set in `flags`, in the order above: "no_adhesion", "no_contact",
/// "baseline_too_short", "noisy_baseline", "segment_missing", "pulloff_not_significant",
/// "contact_uncertain", "baseline_extrapolated".
std::vector<std::string> flag_names(std::uint32_t flags);

struct PulloffOptions {
  baseline::Options baseline;
  ContactOptions contact;
  /// noisy_baseline when delta < noise_sigma_factor * retract baseline rms.
  double noise_sigma_factor = 3.0;
  /// The snap-off is located as the deepest running mean over this many retract samples
  /// (a snap-off ends a run of deep contact-line samples, a noise spike is one sample);
  /// delta is then the deepest sample of that run. It counts as adhesion when the m
  /// samples from where the retract leaves contact down to it have a mean below
  /// -3 sigma / sqrt(m) (sigma: retract baseline rms), else the flag is no_adhesion.
  std::size_t dip_window = 3;
  /// False-alarm rate of each detection per curve (pull-off, snap-in, baseline model and
  /// window tests; docs/adhesion.md). Also used for the contact (contact.false_alarm).
  double false_alarm = 1e-3;
  void validate() const;
};

struct PulloffResult {
  std::uint32_t flags = 0;
  bool ok() const { return flags == 0; }
  std::vector<std::string> notes;  ///< information that does not reject the curve

  // Pull-off on the retract (thesis eq. 3.1: F = k delta).
  std::optional<double> pulloff_deflection_m;  ///< delta > 0
  std::optional<double> pulloff_force_N;       ///< k delta (absent without k)
  std::optional<std::size_t> snap_off_index;   ///< index of the minimum in the retract
  std::optional<double> snap_off_separation_m;
  // Snap-in (jump to contact) on the approach, positive magnitudes.
  std::optional<double> snap_in_deflection_m;
  std::optional<double> snap_in_force_N;
  std::optional<double> snap_in_distance_m;  ///< tip-sample separation the jump starts from
  /// Adhesion work: area of the attractive part of the retract force vs tip-sample
  /// separation around the snap-off, W = -integral F ds over F < 0 (trapezoid), J.
  std::optional<double> adhesion_work_J;
  std::optional<double> contact_slope;        ///< d(deflection)/dz in approach contact
  ContactPoint contact;
  baseline::LineFit approach_baseline, retract_baseline;  ///< extrapolation_m set
  /// The false-alarm rate the detections used (PulloffOptions::false_alarm).
  double false_alarm = 1e-3;
  std::optional<double> spring_constant_N_per_m;
};

/// The full per-curve chain on the first approach and first retract segment. Throws
/// MissingMetadata only when the deflection cannot be expressed in metres (volts without
/// a sensitivity, newtons without k); every other problem is a flag.
PulloffResult analyze_pulloff(const ForceCurve& curve, const PulloffOptions& options = {});

/// Same on raw arrays (deflection in metres); k may be absent (no forces then).
PulloffResult analyze_pulloff(std::span<const double> approach_z_m,
                              std::span<const double> approach_deflection_m,
                              std::span<const double> retract_z_m,
                              std::span<const double> retract_deflection_m,
                              std::optional<double> spring_constant_N_per_m,
                              const PulloffOptions& options = {});

// ----------------------------------------------------------------------------------------
// Synthetic curves (tests, benchmarks and the data/thesis-campaign generator share them)

/// A rigid-contact adhesion curve: baseline with offset, a virtual-deflection tilt the
/// same on both segments, Gaussian noise, a short attractive tail and a jump to contact on
/// approach, a contact line of slope `contact_slope`, and on retract the contact line down
/// to -pulloff_deflection_m, where the lever snaps off to the baseline. The retract grid
/// puts one sample exactly on the snap-off point, so the recorded minimum is the pull-off
/// deflection plus that sample's noise.
struct SyntheticCurveSpec {
  std::size_t points_per_segment = 600;
  double spring_constant_N_per_m = 0.485;
  double pulloff_deflection_m = 30e-9;
  double snap_in_deflection_m = 5e-9;   ///< 0: no jump to contact
  double contact_slope = 1.0;
  double trigger_deflection_m = 30e-9;  ///< deflection at the turnaround
  double baseline_length_m = 300e-9;    ///< z distance from the far end to the snap-off
  double offset_m = 10e-9;              ///< baseline offset (both segments)
  double retract_offset_m = 0.0;        ///< extra retract offset (hydrodynamic drag)
  double tilt = 0.0;                    ///< virtual deflection d(deflection)/dz, both segments
  double noise_m = 0.1e-9;              ///< Gaussian noise rms on every sample
  double z_start_m = 0.0;               ///< piezo position of the far end
  bool approach = true, retract = true; ///< which segments to emit
  void validate() const;
};

/// The z of the contact point (zero deflection on the contact line) of a synthetic curve.
double synthetic_contact_z(const SyntheticCurveSpec& spec);

/// Deflection in metres; metadata: spring constant only. Reproducible for a seed on every
/// platform (own normal generator on std::mt19937_64).
ForceCurve synthetic_curve(const SyntheticCurveSpec& spec, std::uint64_t seed);

}  // namespace afm::adhesion
