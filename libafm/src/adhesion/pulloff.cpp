// The per-curve adhesion chain: baseline, contact point, pull-off, snap-in, adhesion work.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <fmt/format.h>

#include "afm/adhesion.hpp"
#include "afm/error.hpp"

namespace afm::adhesion {

std::vector<std::string> flag_names(std::uint32_t flags) {
  std::vector<std::string> out;
  if (flags & kNoAdhesion) out.emplace_back("no_adhesion");
  if (flags & kNoContact) out.emplace_back("no_contact");
  if (flags & kBaselineTooShort) out.emplace_back("baseline_too_short");
  if (flags & kNoisyBaseline) out.emplace_back("noisy_baseline");
  if (flags & kSegmentMissing) out.emplace_back("segment_missing");
  return out;
}

void PulloffOptions::validate() const {
  baseline.validate();
  contact.validate();
  if (!(noise_sigma_factor >= 0.0))
    throw InvalidArgument(fmt::format(
        "PulloffOptions::noise_sigma_factor = {}. Violated constraint: noise_sigma_factor >= 0",
        noise_sigma_factor));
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

baseline::LineFit fit_window(std::span<const double> z, std::span<const double> d, Range w,
                             const baseline::Options& o) {
  return baseline::fit(z, d, w.lo, w.hi, o.tilt, o.clip_sigma, o.clip_iterations);
}

void residual(std::span<const double> z, std::span<const double> d, const baseline::LineFit& f,
              std::vector<double>& out) {
  out.assign(d.begin(), d.end());
  baseline::subtract(f, z, out);
}

struct RetractDip {
  std::size_t imin = 0;
  double delta = 0.0;
  bool dip = false;
};

// z index where the retract leaves contact (first deflection <= 0 from the contact side).
std::size_t leave_contact_index(std::span<const double> r, bool contact_side_first) {
  const std::size_t n = r.size();
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = contact_side_first ? k : n - 1 - k;
    if (r[i] <= 0.0) return i;
  }
  return contact_side_first ? n - 1 : 0;
}

// The snap-off of a baseline-subtracted retract. It is located as the deepest running
// mean over `window` samples (a snap-off ends a run of deep contact-line samples; a noise
// spike is one sample), then delta = -r at the deepest sample of that run. It is an
// adhesion dip when the m samples from where the retract leaves contact down to it have a
// mean significantly below zero, mean < -3 sigma / sqrt(m) (a contact line falling to
// -delta averages -delta/2; baseline noise far from the surface averages 0).
RetractDip find_dip(std::span<const double> r, bool contact_side_first, std::size_t window,
                    double sigma) {
  RetractDip out;
  const std::size_t n = r.size();
  const std::size_t w = std::min(window, n);
  // Work in contact-first order through an index map.
  auto at = [&](std::size_t k) { return contact_side_first ? k : n - 1 - k; };
  double run = 0.0, best = std::numeric_limits<double>::infinity();
  std::size_t kbest = w - 1;
  for (std::size_t k = 0; k < n; ++k) {
    run += r[at(k)];
    if (k >= w) run -= r[at(k - w)];
    if (k + 1 >= w && run < best) {
      best = run;
      kbest = k;
    }
  }
  std::size_t kmin = kbest;
  for (std::size_t k = kbest + 1 - w; k <= kbest; ++k)
    if (r[at(k)] < r[at(kmin)]) kmin = k;
  // The snap-off is the last contact sample: a deeper neighbour just after the run wins.
  if (kmin + 1 < n && r[at(kmin + 1)] < r[at(kmin)]) ++kmin;
  out.imin = at(kmin);
  out.delta = -r[out.imin];
  if (!(out.delta > 0.0)) return out;
  // The retract must start in contact (above the baseline) to leave it.
  if (!(r[at(0)] > 3.0 * sigma && r[at(0)] > 0.0)) return out;
  std::size_t kleave = 0;
  while (kleave < n && r[at(kleave)] > 0.0) ++kleave;
  if (kleave > kmin) kleave = kmin;
  double sum = 0.0;
  for (std::size_t k = kleave; k <= kmin; ++k) sum += r[at(k)];
  const double m = static_cast<double>(kmin - kleave + 1);
  out.dip = sum / m < -3.0 * sigma / std::sqrt(m);
  return out;
}

double leave_contact_z(std::span<const double> z, std::span<const double> r, bool contact_side_first) {
  return z[leave_contact_index(r, contact_side_first)];
}

}  // namespace

PulloffResult analyze_pulloff(std::span<const double> az, std::span<const double> ad,
                              std::span<const double> rz, std::span<const double> rd,
                              std::optional<double> k, const PulloffOptions& o) {
  o.validate();
  PulloffResult res;
  res.spring_constant_N_per_m = k;
  if (k && !(*k > 0.0 && std::isfinite(*k)))
    throw InvalidArgument(fmt::format("analyze_pulloff: spring constant {} N/m is not positive", *k));
  if (az.size() != ad.size() || rz.size() != rd.size())
    throw InvalidArgument("analyze_pulloff: z and deflection arrays differ in length");
  const bool have_a = az.size() >= 3, have_r = rz.size() >= 3;
  if (!have_a || !have_r) res.flags |= kSegmentMissing;
  const bool automatic = o.baseline.region == baseline::Region::automatic;
  thread_local std::vector<double> a, r;

  // ---- approach: baseline, contact point, snap-in
  if (have_a) {
    const Range zr = z_range(az);
    res.approach_baseline = fit_window(az, ad, fixed_window(o.baseline, zr), o.baseline);
    if (res.approach_baseline.valid) {
      residual(az, ad, res.approach_baseline, a);
      res.contact = find_contact_point(az, a, res.approach_baseline.noise_rms, o.contact);
      if (automatic && res.contact.found) {
        const double z_surface = std::min(az[res.contact.split], res.contact.z_m);
        const Range w{zr.lo, zr.lo + o.baseline.fraction * (z_surface - zr.lo)};
        auto refit = fit_window(az, ad, w, o.baseline);
        if (refit.valid) {
          res.approach_baseline = refit;
          residual(az, ad, res.approach_baseline, a);
          res.contact = find_contact_point(az, a, res.approach_baseline.noise_rms, o.contact);
        } else {
          res.approach_baseline.points = refit.points;  // report how short it was
        }
      }
    }
    if (res.approach_baseline.points < o.baseline.min_points) res.flags |= kBaselineTooShort;
    if (!res.contact.found) {
      res.flags |= kNoContact;
    } else {
      res.contact_slope = res.contact.slope;
      // Snap-in: the minimum before the contact line rises through zero.
      const bool inc = az.front() <= az.back();
      const std::size_t n = az.size();
      std::size_t imin = n;
      double dmin = 0.0;
      for (std::size_t kk = 0; kk < n; ++kk) {
        const std::size_t i = inc ? kk : n - 1 - kk;
        if (i == res.contact.index) break;
        if (a[i] < dmin) {
          dmin = a[i];
          imin = i;
        }
      }
      const double sigma = res.approach_baseline.noise_rms;
      if (imin < n && -dmin > o.noise_sigma_factor * sigma) {
        res.snap_in_deflection_m = -dmin;
        if (k) res.snap_in_force_N = *k * -dmin;
        // The jump starts from the last sample before the minimum (far side).
        const std::size_t from = inc ? (imin > 0 ? imin - 1 : imin) : std::min(imin + 1, n - 1);
        res.snap_in_distance_m = (res.contact.z_m - az[from]) + a[from];
      } else {
        res.notes.emplace_back("no snap-in detected on the approach");
      }
    }
  }

  // ---- retract: baseline, snap-off, adhesion work
  if (have_r) {
    const Range zr = z_range(rz);
    const bool contact_first = rz.front() >= rz.back();  // retract starts at the surface
    res.retract_baseline = fit_window(rz, rd, fixed_window(o.baseline, zr), o.baseline);
    if (res.retract_baseline.valid) {
      residual(rz, rd, res.retract_baseline, r);
      RetractDip dip = find_dip(r, contact_first, o.dip_window, res.retract_baseline.noise_rms);
      if (automatic) {
        const double z_surface = dip.dip ? rz[dip.imin] : leave_contact_z(rz, r, contact_first);
        const Range w{zr.lo, zr.lo + o.baseline.fraction * (z_surface - zr.lo)};
        auto refit = fit_window(rz, rd, w, o.baseline);
        if (refit.valid) {
          res.retract_baseline = refit;
          residual(rz, rd, res.retract_baseline, r);
          dip = find_dip(r, contact_first, o.dip_window, res.retract_baseline.noise_rms);
        } else {
          res.retract_baseline.points = refit.points;
        }
      }
      const double sigma = res.retract_baseline.noise_rms;
      if (!dip.dip) {
        res.flags |= kNoAdhesion;
      } else {
        res.pulloff_deflection_m = dip.delta;
        res.snap_off_index = dip.imin;
        if (k) res.pulloff_force_N = *k * dip.delta;
        if (dip.delta < o.noise_sigma_factor * sigma) res.flags |= kNoisyBaseline;
        // Separation needs the contact z; without an approach contact, the z where the
        // retract leaves contact stands in for it.
        const double z_c = res.contact.found ? res.contact.z_m : leave_contact_z(rz, r, contact_first);
        const std::size_t n = rz.size();
        auto sep = [&](std::size_t i) { return (z_c - rz[i]) + r[i]; };
        res.snap_off_separation_m = sep(dip.imin);
        if (k) {
          // Attractive region around the snap-off: from the last non-negative sample on the
          // contact side to the first non-negative sample past the jump.
          std::size_t i0 = dip.imin, i1 = dip.imin;
          if (contact_first) {
            while (i0 > 0 && r[i0] < 0.0) --i0;
            while (i1 + 1 < n && r[i1] < 0.0) ++i1;
          } else {
            while (i0 + 1 < n && r[i0] < 0.0) ++i0;
            while (i1 > 0 && r[i1] < 0.0) --i1;
            std::swap(i0, i1);
          }
          // Trapezoid of min(F, 0) against the separation, in retract order (away from
          // the surface); W > 0 for attraction.
          double w = 0.0;
          const std::size_t lo = std::min(i0, i1), hi = std::max(i0, i1);
          for (std::size_t i = lo; i < hi; ++i) {
            const double f0 = std::min(r[i], 0.0), f1 = std::min(r[i + 1], 0.0);
            const double ds = contact_first ? sep(i + 1) - sep(i) : sep(i) - sep(i + 1);
            w -= 0.5 * (f0 + f1) * ds;
          }
          res.adhesion_work_J = *k * w;
        }
      }
    }
    if (res.retract_baseline.points < o.baseline.min_points) res.flags |= kBaselineTooShort;
  }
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
