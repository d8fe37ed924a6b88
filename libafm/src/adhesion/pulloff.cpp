// The per-curve adhesion chain: baseline, contact point, pull-off, snap-in, adhesion work.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "afm/adhesion.hpp"
#include "afm/error.hpp"
#include "adhesion/contact.hpp"

#include <gsl/gsl_cdf.h>

namespace afm::adhesion {

std::vector<std::string> flag_names(std::uint32_t flags) {
  std::vector<std::string> out;
  if (flags & kNoAdhesion) out.emplace_back("no_adhesion");
  if (flags & kNoContact) out.emplace_back("no_contact");
  if (flags & kBaselineTooShort) out.emplace_back("baseline_too_short");
  if (flags & kNoisyBaseline) out.emplace_back("noisy_baseline");
  if (flags & kSegmentMissing) out.emplace_back("segment_missing");
  if (flags & kPulloffNotSignificant) out.emplace_back("pulloff_not_significant");
  if (flags & kContactUncertain) out.emplace_back("contact_uncertain");
  if (flags & kBaselineExtrapolated) out.emplace_back("baseline_extrapolated");
  return out;
}

void PulloffOptions::validate() const {
  baseline.validate();
  contact.validate();
  if (!(noise_sigma_factor >= 0.0))
    throw InvalidArgument(fmt::format(
        "PulloffOptions::noise_sigma_factor = {}. Violated constraint: noise_sigma_factor >= 0",
        noise_sigma_factor));
  if (!(false_alarm > 0.0 && false_alarm < 0.5))
    throw InvalidArgument(fmt::format(
        "PulloffOptions::false_alarm = {}. Violated constraint: 0 < false_alarm < 0.5", false_alarm));
  if (dip_window < 1 || dip_window > 1000)
    throw InvalidArgument(fmt::format(
        "PulloffOptions::dip_window = {}. Violated constraint: 1 <= dip_window <= 1000", dip_window));
}

namespace {

struct Range {
  double lo, hi;
};

Range z_range(std::span<const double> z) {
  auto [lo, hi] = std::minmax_element(z.begin(), z.end());
  return {*lo, *hi};
}

// First-pass (or fixed) baseline window: the far (low-z) end of the segment.
Range fixed_window(const baseline::Options& o, Range zr) {
  if (o.z_from_m) return {*o.z_from_m, *o.z_to_m};
  return {zr.lo, zr.lo + o.fixed_fraction * (zr.hi - zr.lo)};
}

// The far-end first window must hold no jump (issue 15 item 7). In ascending z (toward the
// surface) both a jump to contact on the approach and the snap-off on the retract are a
// downward step that stays down. Returns the z of the last sample before the largest
// downward step of `w` when that step is significant: the single-sample drop below
// -s_e max_of_n_threshold(alpha, m - 1), s_e the robust sigma (1.4826 MAD) of the m - 1
// first differences in the window (a jump is one difference and does not inflate it), and
// the median of the 5 samples after the step below the median of the 5 before by s_e
// max_of_n_threshold too (a single spike returns, a jump does not).
std::optional<double> jump_in_window(std::span<const double> z, std::span<const double> d, Range w,
                                     double alpha) {
  constexpr std::size_t q = 5;
  std::vector<double> zs, ds;  // window samples in ascending z
  const bool inc = z.front() <= z.back();
  for (std::size_t k = 0; k < z.size(); ++k) {
    const std::size_t i = inc ? k : z.size() - 1 - k;
    if (z[i] >= w.lo && z[i] <= w.hi) {
      zs.push_back(z[i]);
      ds.push_back(d[i]);
    }
  }
  const std::size_t m = ds.size();
  if (m < 4 * q) return std::nullopt;
  std::vector<double> e(m - 1);
  for (std::size_t k = 0; k + 1 < m; ++k) e[k] = ds[k + 1] - ds[k];
  // A floor of 1 pm on the noise of a sample-to-sample difference: no AFM resolves
  // deflection steps finer (thermal and detector noise are 10 pm and up), and without it a
  // noise-free (simulated) curve's smooth force-law curvature would count as a jump.
  constexpr double kResolution_m = 1e-12;
  const double s_raw = baseline::noise_stats(e).sigma;
  if (!(s_raw > 0.0)) return std::nullopt;  // quantised data: most steps are zero
  const double s_e = std::max(s_raw, kResolution_m);
  const double t = s_e * max_of_n_threshold(alpha, static_cast<double>(m - 1));
  auto median = [&](std::size_t a, std::size_t b) {  // of ds[a, b)
    std::vector<double> v(ds.begin() + static_cast<std::ptrdiff_t>(a), ds.begin() + static_cast<std::ptrdiff_t>(b));
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  std::optional<std::size_t> best;
  for (std::size_t k = q - 1; k + q < m; ++k) {
    if (!(e[k] < -t) || (best && e[k] >= e[*best])) continue;
    if (median(k + 1, k + 1 + q) - median(k + 1 - q, k + 1) < -t) best = k;
  }
  if (!best) return std::nullopt;
  return zs[*best];
}

// The first-pass window, cut to end a tenth of the way before a jump inside it (see
// jump_in_window); `jump_z` gets the jump's z.
Range first_window(std::span<const double> z, std::span<const double> d, const baseline::Options& o, Range zr,
                   double alpha, std::optional<double>& jump_z) {
  Range w = fixed_window(o, zr);
  jump_z.reset();
  if (o.region != baseline::Region::automatic) return w;
  jump_z = jump_in_window(z, d, w, alpha);
  if (jump_z) w.hi = w.lo + 0.9 * (*jump_z - w.lo);
  return w;
}

baseline::LineFit fit_window(std::span<const double> z, std::span<const double> d, Range w,
                             const baseline::Options& o, bool final_fit) {
  // The first pass of the automatic region only locates the surface: no clipping there.
  return baseline::fit(z, d, w.lo, w.hi, o.tilt, o.clip_sigma, final_fit ? o.clip_iterations : 0);
}

void residual(std::span<const double> z, std::span<const double> d, const baseline::LineFit& f,
              std::vector<double>& out) {
  out.resize(d.size());
  for (std::size_t i = 0; i < d.size(); ++i) out[i] = d[i] - (f.offset + f.slope * z[i]);
}

struct RetractDip {
  std::size_t imin = 0;
  double delta = 0.0;
  bool dip = false;          ///< a candidate dip next to the leave-contact point
  bool significant = false;  ///< it passed both tests below
  double threshold = 0.0;    ///< the depth it had to exceed
  bool jump = false;         ///< it ends in a significant snap-off jump
};

// The snap-off of a baseline-subtracted retract r (docs/adhesion.md, "Detections"):
//  - the retract must start in contact: r at the contact end above Q^-1(alpha) sigma;
//  - kleave: the first sample at or below zero from the contact side;
//  - the snap-off is the largest significant upward jump after kleave, J(k) = mean of the w
//    samples after k minus the mean of the (up to) w samples before it, above
//    sigma sqrt(1/w_eff + 1/w_eff) max_of_n_threshold(alpha, N_eff) with a negative mean
//    before; the dip is [kleave, k + w]. Without such a jump the dip ends where the running
//    mean of w samples first comes back above zero;
//  - delta = -r at the deepest sample of the dip (after a jump), or the deepest sample of
//    the deepest w-sample run (no jump);
//  - significant: delta above sigma max_of_n_threshold(alpha, N_eff of the dip) and the dip
//    attached to the contact: mean of r from kleave to the deepest sample below
//    -Q^-1(alpha) sigma / sqrt(m_eff) (a contact line falling to -delta averages -delta/2;
//    baseline far from the surface averages 0).
RetractDip find_dip(std::span<const double> r, bool contact_side_first, std::size_t window,
                    const baseline::LineFit& bl, double alpha) {
  RetractDip out;
  const std::size_t n = r.size();
  const double sigma = bl.sigma;
  auto at = [&](std::size_t k) { return contact_side_first ? k : n - 1 - k; };
  auto eff = [&](std::size_t c) { return bl.effective_count(static_cast<double>(c)); };
  const double z1 = gsl_cdf_ugaussian_Qinv(alpha);
  if (n < 3 || !(sigma >= 0.0)) return out;  // sigma 0 (noise-free): every dip counts
  if (!(r[at(0)] > z1 * sigma && r[at(0)] > 0.0)) return out;
  std::size_t kleave = 0;
  while (kleave < n && r[at(kleave)] > 0.0) ++kleave;
  if (kleave >= n) return out;
  const std::size_t w = std::min(window, n);
  // Snap-off jump.
  const double tj = sigma * std::sqrt(2.0 / eff(w)) * max_of_n_threshold(alpha, eff(n - kleave));
  std::size_t kend = n - 1;
  double best_jump = 0.0;  // the largest significant jump: the snap-off, not a stick-slip step
  double before = 0.0;
  std::size_t nb = 0;
  for (std::size_t k = kleave; k + w < n; ++k) {
    before += r[at(k)];
    ++nb;
    if (nb > w) {
      before -= r[at(k - w)];
      --nb;
    }
    double after = 0.0;
    for (std::size_t j = k + 1; j <= k + w; ++j) after += r[at(j)];
    const double mb = before / static_cast<double>(nb), ma = after / static_cast<double>(w);
    if (mb < 0.0 && ma - mb > tj && ma - mb > best_jump) {
      best_jump = ma - mb;
      out.jump = true;
      kend = std::min(n - 1, k + w);
    }
  }
  std::size_t kmin = kleave;
  if (out.jump) {
    for (std::size_t k = kleave; k <= kend; ++k)
      if (r[at(k)] < r[at(kmin)]) kmin = k;
  } else {
    double run = 0.0, best = std::numeric_limits<double>::infinity();
    std::size_t kbest = kleave;
    for (std::size_t k = kleave; k < n; ++k) {
      run += r[at(k)];
      if (k >= kleave + w) run -= r[at(k - w)];
      const std::size_t len = std::min(w, k - kleave + 1);
      if (len == w && run > 0.0) {
        kend = k;
        break;
      }
      if (len == w && run < best) {
        best = run;
        kbest = k;
      }
    }
    const std::size_t k0 = kbest + 1 >= kleave + w ? kbest + 1 - w : kleave;
    kmin = k0;
    for (std::size_t k = k0; k <= kbest; ++k)
      if (r[at(k)] < r[at(kmin)]) kmin = k;
  }
  out.imin = at(kmin);
  out.delta = -r[out.imin];
  if (!(out.delta > 0.0)) return out;
  out.dip = true;
  out.threshold = sigma * max_of_n_threshold(alpha, eff(kend - kleave + 1));
  double sum = 0.0;
  for (std::size_t k = kleave; k <= kmin; ++k) sum += r[at(k)];
  const std::size_t m = kmin - kleave + 1;
  const bool attached = sum / static_cast<double>(m) < -z1 * sigma / std::sqrt(eff(m));
  out.significant = out.delta > out.threshold && attached;
  return out;
}

// z index where the retract leaves contact (first deflection <= 0 from the contact side).
std::size_t leave_contact_index(std::span<const double> r, bool contact_side_first) {
  const std::size_t n = r.size();
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = contact_side_first ? k : n - 1 - k;
    if (r[i] <= 0.0) return i;
  }
  return contact_side_first ? n - 1 : 0;
}

double leave_contact_z(std::span<const double> z, std::span<const double> r, bool contact_side_first) {
  return z[leave_contact_index(r, contact_side_first)];
}


// The residuals r (already about the line f) of the samples inside f's window, in segment order.
std::vector<double> window_residuals(std::span<const double> z, std::span<const double> r,
                                     const baseline::LineFit& f) {
  std::vector<double> out;
  for (std::size_t i = 0; i < z.size(); ++i)
    if (z[i] >= f.z_lo_m && z[i] <= f.z_hi_m) out.push_back(r[i]);
  return out;
}

// Automatic baseline of one segment between its far end and z_near (the contact or the
// snap-off), window and model by baseline::select over baseline::candidate_windows.
baseline::LineFit auto_baseline(std::span<const double> z, std::span<const double> d, Range zr, double z_near,
                                const baseline::LineFit& first, const std::vector<double>& first_res,
                                const PulloffOptions& o, PulloffResult& res, const char* segment) {
  // The first fit's residuals in its own window (the far end), in segment order.
  const std::vector<double> reference = window_residuals(z, first_res, first);
  // Approach: the bounded candidates, none fitting: the best-fitting of them (the
  // deflection before the contact is baseline up to the 10 % margin).
  // Retract: the far windows as before the bound (0.9, 0.8, 0.7, then `fraction` of the
  // range from the far end; none fitting: the last), the distance reported and noted past
  // a quarter of the window. Bounded windows next to the snap-off were tried and not kept
  // (issue 15 item 7 stays open for the retract): after the snap-off a retract can hold
  // tethers and necks for microns (CellHesion 2016: a plateau 0.1 V below the baseline from
  // -26 to -21 um; X60: a step 260 nm past the snap-off), which such a window takes for
  // baseline: the JPK-2h pull-off fell from 1.059 to 0.776 nN, 4 of the 2021 map's
  // pull-offs and the afmformats tab curve's were lost.
  std::vector<baseline::Window> windows;
  std::optional<baseline::Window> fallback;
  if (std::string_view(segment) == "approach") {
    windows = baseline::candidate_windows(zr.lo, z_near);
  } else {
    for (double f : {0.9, 0.8, 0.7})
      if (f > o.baseline.fraction) windows.push_back({zr.lo, zr.lo + f * (z_near - zr.lo)});
    fallback = baseline::Window{zr.lo, zr.lo + o.baseline.fraction * (z_near - zr.lo)};
  }
  const auto sel = baseline::select(z, d, windows, fallback, o.baseline.tilt, o.baseline.clip_sigma,
                                    o.baseline.clip_iterations, o.false_alarm, reference);
  baseline::LineFit f = sel.fit;
  f.extrapolation_m = std::max(0.0, z_near - f.z_hi_m);
  // One note per segment: a later pass replaces an earlier one.
  const std::string prefix = fmt::format("{} baseline: no window", segment);
  std::erase_if(res.notes, [&](const std::string& n) { return n.rfind(prefix, 0) == 0; });
  if (sel.lack_of_fit && f.valid)
    res.notes.push_back(fmt::format("{} baseline: no window within the extrapolation bound passed the "
                                    "lack-of-fit test (p < {:g}); {} ({:.4g} um to {:.4g} um) is used",
                                    segment, o.false_alarm, fallback ? "the far window" : "the best-fitting one",
                                    f.z_lo_m * 1e6, f.z_hi_m * 1e6));
  return f;
}

// The extrapolation bound (issue 15 item 7): a line fitted over a window of length L is
// used at most d = L / 4 past the window's near end. A curvature c z^2 that the
// lack-of-fit test just misses leaves a residual c L^2 / 6 at the window's end and
// c ((L/2 + d)^2 - L^2/12) at d: 2.9 times the in-window size at d = L/4, while the line's
// own standard error, sigma sqrt(1/n + 12 (L/2 + d)^2 / (n L^2)), has grown 1.4 times from
// the window's end (the prediction variance of a
// least-squares line, sigma^2 (1/n + (z - zbar)^2 / Szz); Draper & Smith, Applied Regression Analysis). Farther, the baseline at the point
// of use is no longer constrained by its data. The automatic windows meet the bound by
// construction (candidate_windows); a contact that moved after the refits can break it:
// flagged. The retract's far windows and fixed windows beyond it are noted.
void check_extrapolation(const baseline::LineFit& f, const PulloffOptions& o, PulloffResult& res,
                         const char* segment, bool flag) {
  if (!f.valid) return;
  const double bound = 0.25 * (f.z_hi_m - f.z_lo_m);
  if (!(f.extrapolation_m > bound)) return;
  const bool automatic = o.baseline.region == baseline::Region::automatic;
  if (automatic && flag) res.flags |= kBaselineExtrapolated;
  res.notes.push_back(fmt::format("{} baseline used {:.4g} um past its window ({:.4g} um to {:.4g} um), "
                                  "more than a quarter of its length{}",
                                  segment, f.extrapolation_m * 1e6, f.z_lo_m * 1e6, f.z_hi_m * 1e6,
                                  automatic ? "" : " (fixed window, as asked)"));
}

// Snap-in: the deepest sample of a jump to contact adjacent to the contact point, i.e. the
// contact search's jump, or the deepest of the w samples before the contact split (w: the
// contact window) when that is below -sigma max_of_n_threshold(alpha, w_eff).
void snap_in(std::span<const double> az, const std::vector<double>& a, const PulloffOptions& o,
             std::optional<double> k, PulloffResult& res) {
  const bool inc = az.front() <= az.back();
  const std::size_t n = az.size();
  const baseline::LineFit& bl = res.approach_baseline;
  const double sigma = bl.sigma;
  std::optional<std::size_t> imin = res.contact.jump_index;
  if (!imin && sigma >= 0.0) {
    const std::size_t w = std::max<std::size_t>(
        o.contact.min_contact_points,
        static_cast<std::size_t>(o.contact.rov_window_fraction * static_cast<double>(n)));
    // Samples from w before the split up to the contact index, in approach order.
    const std::size_t js = inc ? res.contact.split : n - 1 - res.contact.split;
    const std::size_t jc = inc ? res.contact.index : n - 1 - res.contact.index;
    const std::size_t j0 = js > w ? js - w : 0;
    std::size_t best = n;
    for (std::size_t j = j0; j < std::max(jc, js + 1) && j < n; ++j) {
      const std::size_t i = inc ? j : n - 1 - j;
      if (best == n || a[i] < a[best]) best = i;
    }
    const double count = static_cast<double>(std::max(js + 1, jc) - j0);
    if (best < n && a[best] < -sigma * max_of_n_threshold(o.false_alarm, bl.effective_count(count)))
      imin = best;
  }
  if (!imin || !(a[*imin] < 0.0) || !(-a[*imin] > o.noise_sigma_factor * bl.noise_rms)) {
    res.notes.emplace_back("no snap-in detected on the approach");
    return;
  }
  const double dmin = a[*imin];
  res.snap_in_deflection_m = -dmin;
  if (k) res.snap_in_force_N = *k * -dmin;
  // The jump starts from the last sample before the minimum (far side).
  const std::size_t from = inc ? (*imin > 0 ? *imin - 1 : *imin) : std::min(*imin + 1, n - 1);
  res.snap_in_distance_m = (res.contact.z_m - az[from]) + a[from];
}

void analyze_approach(std::span<const double> az, std::span<const double> ad, std::optional<double> k,
                      const PulloffOptions& o, PulloffResult& res, std::vector<double>& a) {
  const bool automatic = o.baseline.region == baseline::Region::automatic;
  ContactOptions co = o.contact;
  co.false_alarm = o.false_alarm;
  const Range zr = z_range(az);
  std::optional<double> jump_z;
  const Range w0 = first_window(az, ad, o.baseline, zr, o.false_alarm, jump_z);
  res.approach_baseline = fit_window(az, ad, w0, o.baseline, !automatic);
  if (res.approach_baseline.valid) {
    residual(az, ad, res.approach_baseline, a);
    res.contact = find_contact_point(az, a, res.approach_baseline.sigma, co, res.approach_baseline.correlation);
    // The refit's windows end before the surface point (and a jump to contact); when the
    // refit moves the contact by more than a twentieth of the range, once more.
    const baseline::LineFit first_fit = res.approach_baseline;
    const std::vector<double> first_res = a;
    for (int pass = 0; pass < 2 && automatic && res.contact.found; ++pass) {
      double z_surface = std::min(az[res.contact.split], res.contact.z_m);
      if (jump_z) z_surface = std::min(z_surface, *jump_z);
      auto refit = auto_baseline(az, ad, zr, z_surface, first_fit, first_res, o, res, "approach");
      if (!refit.valid) {
        res.approach_baseline.points = refit.points;  // report how short it was
        break;
      }
      res.approach_baseline = refit;
      residual(az, ad, res.approach_baseline, a);
      const ContactPoint previous = res.contact;
      const std::vector<double> noise = window_residuals(az, a, res.approach_baseline);
      res.contact = detail::find_contact_point_near(az, a, res.approach_baseline.sigma, co, &previous,
                                                    res.approach_baseline.correlation, noise,
                                                    res.approach_baseline.z_lo_m);
      if (!res.contact.found ||
          std::abs(std::min(az[res.contact.split], res.contact.z_m) - z_surface) <= 0.05 * (z_surface - zr.lo))
        break;
    }
  }
  if (res.approach_baseline.points < o.baseline.min_points) res.flags |= kBaselineTooShort;
  if (!res.contact.found) {
    res.flags |= kNoContact;
    return;
  }
  // Where the approach baseline is used: the contact, or the bottom of a jump to contact
  // (the snap-in depth is read there; past it the contact line, not the baseline, is data).
  res.approach_baseline.extrapolation_m =
      std::max(0.0, std::min(az[res.contact.split], res.contact.z_m) - res.approach_baseline.z_hi_m);
  check_extrapolation(res.approach_baseline, o, res, "approach", true);
  if (!res.contact.note.empty()) res.notes.push_back(res.contact.note);
  res.contact_slope = res.contact.slope;
  if (res.contact.uncertain) {
    res.flags |= kContactUncertain;
    return;
  }
  snap_in(az, a, o, k, res);
}

// Adhesion work around the snap-off: W = -integral of min(F, 0) ds (trapezoid).
double adhesion_work(std::span<const double> rz, const std::vector<double>& r, std::size_t imin,
                     bool contact_first, double z_c) {
  const std::size_t n = rz.size();
  auto sep = [&](std::size_t i) { return (z_c - rz[i]) + r[i]; };
  // Attractive region around the snap-off: from the last non-negative sample on the
  // contact side to the first non-negative sample past the jump.
  std::size_t i0 = imin, i1 = imin;
  if (contact_first) {
    while (i0 > 0 && r[i0] < 0.0) --i0;
    while (i1 + 1 < n && r[i1] < 0.0) ++i1;
  } else {
    while (i0 + 1 < n && r[i0] < 0.0) ++i0;
    while (i1 > 0 && r[i1] < 0.0) --i1;
    std::swap(i0, i1);
  }
  // Trapezoid of min(F, 0) against the separation, in retract order (away from the
  // surface); W > 0 for attraction.
  double w = 0.0;
  const std::size_t lo = std::min(i0, i1), hi = std::max(i0, i1);
  for (std::size_t i = lo; i < hi; ++i) {
    const double f0 = std::min(r[i], 0.0), f1 = std::min(r[i + 1], 0.0);
    const double ds = contact_first ? sep(i + 1) - sep(i) : sep(i) - sep(i + 1);
    w -= 0.5 * (f0 + f1) * ds;
  }
  return w;
}

void analyze_retract(std::span<const double> rz, std::span<const double> rd, std::optional<double> k,
                     const PulloffOptions& o, PulloffResult& res, std::vector<double>& r) {
  const bool automatic = o.baseline.region == baseline::Region::automatic;
  const Range zr = z_range(rz);
  const bool contact_first = rz.front() >= rz.back();  // retract starts at the surface
  // (No jump guard on the retract's far window: real retracts hold steps there, start
  // transients and tether ruptures, and cutting the window before them left a few samples
  // (X60_3_x4_0146: baseline_too_short; the Chiaro curve: 0.03 um). The snap-off itself
  // bounds the refit windows below.)
  res.retract_baseline = fit_window(rz, rd, fixed_window(o.baseline, zr), o.baseline, !automatic);
  if (!res.retract_baseline.valid) {
    if (res.retract_baseline.points < o.baseline.min_points) res.flags |= kBaselineTooShort;
    return;
  }
  residual(rz, rd, res.retract_baseline, r);
  RetractDip dip = find_dip(r, contact_first, o.dip_window, res.retract_baseline, o.false_alarm);
  double z_surface = dip.dip ? rz[dip.imin] : leave_contact_z(rz, r, contact_first);
  if (automatic) {
    auto refit = auto_baseline(rz, rd, zr, z_surface, res.retract_baseline, r, o, res, "retract");
    if (refit.valid) {
      res.retract_baseline = refit;
      residual(rz, rd, res.retract_baseline, r);
      dip = find_dip(r, contact_first, o.dip_window, res.retract_baseline, o.false_alarm);
      z_surface = dip.dip ? rz[dip.imin] : leave_contact_z(rz, r, contact_first);
    } else {
      res.retract_baseline.points = refit.points;
    }
  }
  res.retract_baseline.extrapolation_m = std::max(0.0, z_surface - res.retract_baseline.z_hi_m);
  // The retract's far fallback (auto_baseline) is noted, not flagged: it is the window
  // used before the bound, on most real retracts (open: a test that finds where the
  // adhesive region after the snap-off ends would let a bounded window be used there).
  check_extrapolation(res.retract_baseline, o, res, "retract", false);
  if (res.retract_baseline.points < o.baseline.min_points) res.flags |= kBaselineTooShort;
  const double sigma = res.retract_baseline.noise_rms;
  if (!dip.dip) {
    res.flags |= kNoAdhesion;
    return;
  }
  if (!dip.significant) {
    // No significant adhesion. A candidate deeper than one sample's Q^-1(alpha) sigma is a
    // dip that failed the max-of-N or attachment test: named as such.
    res.flags |= kNoAdhesion;
    if (!(dip.delta > gsl_cdf_ugaussian_Qinv(o.false_alarm) * res.retract_baseline.sigma)) return;
    res.flags |= kPulloffNotSignificant;
    res.notes.push_back(fmt::format(
        "pull-off not significant: the dip next to where the retract leaves contact is {:.3g} nm deep "
        "at z = {:.4g} um; a dip must exceed {:.3g} nm (max-of-N bound, false-alarm rate {:g}) and "
        "stay below the baseline from the leave-contact point", dip.delta * 1e9, rz[dip.imin] * 1e6,
        dip.threshold * 1e9, o.false_alarm));
    return;
  }
  res.pulloff_deflection_m = dip.delta;
  res.snap_off_index = dip.imin;
  if (k) res.pulloff_force_N = *k * dip.delta;
  if (dip.delta < o.noise_sigma_factor * sigma) res.flags |= kNoisyBaseline;
  // Separation on the retract is counted from where the retract itself crosses zero
  // deflection (its contact line), not from the approach's contact point: hysteresis,
  // drift or a viscoelastic sample move the two apart (SOURCES.md CellHesion curve).
  const double z_c = leave_contact_z(rz, r, contact_first);
  res.snap_off_separation_m = (z_c - rz[dip.imin]) + r[dip.imin];
  if (k) res.adhesion_work_J = *k * adhesion_work(rz, r, dip.imin, contact_first, z_c);
}

}  // namespace

PulloffResult analyze_pulloff(std::span<const double> az, std::span<const double> ad,
                              std::span<const double> rz, std::span<const double> rd,
                              std::optional<double> k, const PulloffOptions& o) {
  o.validate();
  PulloffResult res;
  res.spring_constant_N_per_m = k;
  res.false_alarm = o.false_alarm;
  if (k && !(*k > 0.0 && std::isfinite(*k)))
    throw InvalidArgument(fmt::format("analyze_pulloff: spring constant {} N/m is not positive", *k));
  if (az.size() != ad.size() || rz.size() != rd.size())
    throw InvalidArgument("analyze_pulloff: z and deflection arrays differ in length");
  const bool have_a = az.size() >= 3, have_r = rz.size() >= 3;
  if (!have_a || !have_r) res.flags |= kSegmentMissing;
  thread_local std::vector<double> a, r;
  if (have_a) analyze_approach(az, ad, k, o, res, a);
  if (have_r) analyze_retract(rz, rd, k, o, res, r);
  if (!k) res.notes.emplace_back("no spring constant: forces and adhesion work not computed");
  return res;
}

PulloffResult analyze_pulloff(const ForceCurve& curve, const PulloffOptions& o) {
  const auto ia = curve.index_of(SegmentKind::approach);
  const auto ir = curve.index_of(SegmentKind::retract);
  std::optional<double> k = curve.meta.spring_constant_N_per_m;
  static const std::vector<double> empty;
  auto defl = [&](std::optional<std::size_t> i) -> std::vector<double> {
    if (!i) return {};
    const Segment& s = curve.segments[*i];
    if (s.deflection_unit == DeflectionUnit::metre) return {};  // used in place below
    return curve.deflection_m(*i);
  };
  const std::vector<double> da = defl(ia), dr = defl(ir);
  auto pick = [&](std::optional<std::size_t> i, const std::vector<double>& conv)
      -> std::pair<std::span<const double>, std::span<const double>> {
    if (!i) return {empty, empty};
    const Segment& s = curve.segments[*i];
    const std::vector<double>& d = s.deflection_unit == DeflectionUnit::metre ? s.deflection : conv;
    const std::size_t n = std::min(s.z_m.size(), d.size());
    return {std::span<const double>(s.z_m.data(), n), std::span<const double>(d.data(), n)};
  };
  auto [az, ad] = pick(ia, da);
  auto [rz, rd] = pick(ir, dr);
  return analyze_pulloff(az, ad, rz, rd, k, o);
}

}  // namespace afm::adhesion
