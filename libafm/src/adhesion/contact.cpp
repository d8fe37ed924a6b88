// Contact point on the approach: piecewise constant + line fit, or the ratio of variances
// (Gavara 2016). Tip-sample separation.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <fmt/format.h>

#include "afm/adhesion.hpp"
#include "afm/error.hpp"
#include "adhesion/contact.hpp"

#include <gsl/gsl_cdf.h>

namespace afm::adhesion {

const char* to_string(ContactMethod m) {
  return m == ContactMethod::ratio_of_variances ? "rov" : "piecewise";
}

ContactMethod parse_contact_method(const std::string& text) {
  if (text == "piecewise" || text == "piecewise-linear") return ContactMethod::piecewise;
  if (text == "rov" || text == "ratio-of-variances") return ContactMethod::ratio_of_variances;
  throw InvalidArgument("contact method: expected piecewise or rov, found '" + text + "'");
}

void ContactOptions::validate() const {
  if (!(rov_window_fraction > 0.0 && rov_window_fraction < 0.5))
    throw InvalidArgument(fmt::format(
        "ContactOptions::rov_window_fraction = {}. Violated constraint: 0 < rov_window_fraction < 0.5",
        rov_window_fraction));
  if (min_contact_points < 2)
    throw InvalidArgument(fmt::format(
        "ContactOptions::min_contact_points = {}. Violated constraint: min_contact_points >= 2",
        min_contact_points));
  if (!(false_alarm > 0.0 && false_alarm < 0.5))
    throw InvalidArgument(fmt::format(
        "ContactOptions::false_alarm = {}. Violated constraint: 0 < false_alarm < 0.5", false_alarm));
  if (!(min_contact_sigma >= 0.0))
    throw InvalidArgument(fmt::format(
        "ContactOptions::min_contact_sigma = {}. Violated constraint: min_contact_sigma >= 0",
        min_contact_sigma));
}

namespace {

// Prefix sums over the samples in surface-last order, in centred, scaled units (nm) so
// that the variance formulas do not lose precision to the absolute piezo position.
// Only the prefixes j in [lo, hi] are stored (plus j = 0 and j = n): a search restricted
// to a window needs no more, and the stores are what the build costs.
struct Prefix {
  struct S {
    double z = 0, d = 0, zz = 0, zd = 0, dd = 0;
  };
  std::vector<S> v;
  S total;
  std::size_t lo = 0, hi = 0, n = 0;
  std::size_t extra = 0;  ///< one more stored prefix (the baseline's start; 0: none)
  S extra_s;
  void build(std::span<const double> zs, std::span<const double> ds, bool reversed, double zc,
             double scale, std::size_t store_lo, std::size_t store_hi, std::size_t store_extra) {
    n = zs.size();
    extra = store_extra;
    lo = store_lo;
    hi = std::min(store_hi, n);
    v.resize(hi - lo + 1);
    S acc;
    for (std::size_t j = 0; j < n; ++j) {
      if (j >= lo && j <= hi) v[j - lo] = acc;
      if (j == extra) extra_s = acc;
      const std::size_t i = reversed ? n - 1 - j : j;
      const double x = (zs[i] - zc) * scale, y = ds[i] * scale;
      acc.z += x;
      acc.d += y;
      acc.zz += x * x;
      acc.zd += x * y;
      acc.dd += y * y;
    }
    if (hi == n) v[n - lo] = acc;
    total = acc;
  }
  S at(std::size_t j) const {
    if (j == 0) return {};
    if (j == n) return total;
    if (j == extra) return extra_s;
    return v[j - lo];
  }
  // Sum over [a, b).
  S sum(std::size_t a, std::size_t b) const {
    const S A = at(a), B = at(b);
    return {B.z - A.z, B.d - A.d, B.zz - A.zz, B.zd - A.zd, B.dd - A.dd};
  }
  double var_d(std::size_t a, std::size_t b) const {  // population variance over [a, b)
    const S s = sum(a, b);
    const double k = static_cast<double>(b - a), m = s.d / k;
    return std::max(0.0, s.dd / k - m * m);
  }
  double sse_const(std::size_t a, std::size_t b) const {
    const S s = sum(a, b);
    return std::max(0.0, s.dd - s.d * s.d / static_cast<double>(b - a));
  }
  // Least-squares line y = p + q x over [a, b); returns its SSE.
  double line(std::size_t a, std::size_t b, double& p, double& q) const {
    const S s = sum(a, b);
    const double k = static_cast<double>(b - a);
    const double mx = s.z / k, my = s.d / k;
    const double vxx = s.zz - k * mx * mx, vxy = s.zd - k * mx * my, vyy = s.dd - k * my * my;
    if (!(vxx > 0.0)) {
      q = 0.0;
      p = my;
      return std::max(0.0, vyy);
    }
    q = vxy / vxx;
    p = my - q * mx;
    return std::max(0.0, vyy - q * vxy);
  }
};

thread_local Prefix tl_prefix;

// Bottom of a significant jump below the baseline adjacent to split (see the caller).
template <class At, class Eff>
std::optional<std::size_t> adjacent_jump(std::span<const double> ds, const At& at, std::size_t split,
                                         std::size_t n, double sigma, double z_up, double alpha,
                                         const Eff& eff) {
  if (!(sigma >= 0.0)) return std::nullopt;
  std::size_t jmin = split, j = split;
  for (; j < n && ds[at(j)] < z_up * sigma; ++j)
    if (ds[at(j)] < ds[at(jmin)]) jmin = j;
  const double count = static_cast<double>(std::max<std::size_t>(1, j - split));
  if (ds[at(jmin)] < -sigma * max_of_n_threshold(alpha, eff(count)) && ds[at(jmin)] < 0.0) return jmin;
  return std::nullopt;
}

// Sustained rise after c: the mean of the k samples after c exceeds the mean of the k
// before it by Q^-1(alpha) standard errors (one test at false-alarm rate alpha).
template <class At, class Eff>
bool rise_test(std::span<const double> ds, const At& at, std::size_t c, std::size_t n, std::size_t k,
               double sigma, double z_up, const Eff& eff) {
  const std::size_t ka = std::min(k, n - c), kb = std::min(k, c);
  if (ka < 2 || kb < 2) return ka >= 2;  // no room before: the far end is the contact
  double sa = 0.0, sb = 0.0;
  for (std::size_t j = c; j < c + ka; ++j) sa += ds[at(j)];
  for (std::size_t j = c - kb; j < c; ++j) sb += ds[at(j)];
  const double diff = sa / static_cast<double>(ka) - sb / static_cast<double>(kb);
  const double se = sigma * std::sqrt(1.0 / eff(static_cast<double>(ka)) + 1.0 / eff(static_cast<double>(kb)));
  return diff > z_up * se;
}

// Deviation from baseline: the start of the final stretch over which the running mean of
// k samples stays above sigma_k x max_of_n_threshold(alpha, n / k), scanned from the
// surface end (sigma_k: the noise of a k-sample mean). n when the end is not above it.
template <class At, class Eff>
std::size_t deviation_from_baseline(std::span<const double> ds, const At& at, std::size_t n, std::size_t k,
                                    double sigma, double alpha, const Eff& eff) {
  if (n < 2 * k || !(sigma > 0.0)) return n;
  const double t = sigma / std::sqrt(eff(static_cast<double>(k))) *
                   max_of_n_threshold(alpha, static_cast<double>(n) / static_cast<double>(k));
  double run = 0.0;
  for (std::size_t j = n - k; j < n; ++j) run += ds[at(j)];
  if (!(run / static_cast<double>(k) > t)) return n;
  // Window [j, j + k) slides toward the far end while its mean stays above t.
  std::size_t j = n - k;
  while (j > 0) {
    const double next = run + ds[at(j - 1)] - ds[at(j - 1 + k)];
    if (!(next / static_cast<double>(k) > t)) break;
    run = next;
    --j;
  }
  return j;
}

// Least-squares line over [a, n) in surface-last order, scaled units (as Prefix::line).
// False (and q = 0) when the z values do not spread.
template <class At>
bool line_direct(std::span<const double> zs, std::span<const double> ds, const At& at, std::size_t a,
                 std::size_t n, double zc, double scale, double& p, double& q) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t j = a; j < n; ++j) {
    const double x = (zs[at(j)] - zc) * scale, y = ds[at(j)] * scale;
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  const double k = static_cast<double>(n - a);
  const double vxx = sxx - sx * sx / k;
  q = vxx > 0.0 ? (sxy - sx * sy / k) / vxx : 0.0;
  p = sy / k - q * sx / k;
  return vxx > 0.0;
}

}  // namespace

ContactPoint find_contact_point(std::span<const double> zs, std::span<const double> ds,
                                double noise_rms, const ContactOptions& o, double correlation) {
  return detail::find_contact_point_near(zs, ds, noise_rms, o, nullptr, correlation);
}

double max_of_n_threshold(double alpha, double n) {
  const double p = -std::expm1(std::log1p(-alpha) / std::max(1.0, n));  // 1 - (1 - alpha)^(1/n)
  return gsl_cdf_ugaussian_Qinv(p);
}

namespace detail {

ContactPoint find_contact_point_near(std::span<const double> zs, std::span<const double> ds,
                                     double noise_rms, const ContactOptions& o,
                                     const ContactPoint* near, double correlation,
                                     std::span<const double> noise, double baseline_from_z) {
  ContactPoint cp;
  const double rho = std::clamp(correlation, 0.0, 0.99);
  auto eff_ar1 = [&](double count) { return std::max(1.0, count * (1.0 - rho) / (1.0 + rho)); };
  // Effective count of a k-sample mean: from the spread of k-sample block means of the
  // baseline residuals (`noise`, else the far 30 % of the approach) when they hold 8 blocks
  // or more, else AR(1). They must be the residuals inside the baseline's own window:
  // outside it a curved far end's misfit would pass for correlated noise and make every
  // mean count as about one sample (LRCol0: the rise after the rov split then failed).
  std::vector<double> far_part(noise.begin(), noise.end());
  if (far_part.empty()) {
    const std::size_t n0 = std::min(zs.size(), ds.size()) * 3 / 10;
    const bool rev = zs.front() > zs.back();
    far_part.reserve(n0);
    for (std::size_t j = 0; j < n0; ++j) far_part.push_back(ds[rev ? ds.size() - 1 - j : j]);
  }
  auto eff = [&](double count) {
    const double e = baseline::block_effective_count(far_part, static_cast<std::size_t>(count), noise_rms);
    return e > 0.0 ? e : eff_ar1(count);
  };
  const std::size_t n = std::min(zs.size(), ds.size());
  const std::size_t m = std::max<std::size_t>(o.min_contact_points, 2);
  if (n < 2 * m + 2) return cp;
  const bool reversed = zs.front() > zs.back();  // surface-last order
  auto at = [&](std::size_t j) { return reversed ? n - 1 - j : j; };
  // Contact needs the deflection at the surface end clearly above the baseline.
  double tail = 0.0;
  for (std::size_t j = n - m; j < n; ++j) tail += ds[at(j)];
  tail /= static_cast<double>(m);
  if (!(tail > o.min_contact_sigma * noise_rms / std::sqrt(eff(static_cast<double>(m)))) || !(tail > 0.0))
    return cp;

  const double zc = zs[at(n / 2)];
  constexpr double kScale = 1e9;  // m -> nm inside
  std::size_t split = 0;
  // A previous estimate (before a baseline refit) narrows the search to its neighbourhood.
  std::size_t lo = 0, hi = n;
  if (near != nullptr && near->found) {
    const std::size_t j0 = reversed ? n - 1 - near->split : near->split;
    const std::size_t half = std::max<std::size_t>(10, n / 100);
    lo = j0 > half ? j0 - half : 0;
    hi = std::min(n, j0 + half + 1);
  }
  const std::size_t w = std::max<std::size_t>(
      5, static_cast<std::size_t>(o.rov_window_fraction * static_cast<double>(n)));
  const std::size_t pad = o.method == ContactMethod::ratio_of_variances ? w + 1 : 0;
  Prefix& P = tl_prefix;
  // The piecewise model's constant is the baseline: it starts where the baseline window
  // does (a window that leaves a curved far end out says nothing of that end).
  std::size_t j_base = 0;
  if (std::isfinite(baseline_from_z))
    while (j_base + 1 < n && zs[at(j_base)] < baseline_from_z) ++j_base;  // z grows toward the surface
  P.build(zs.first(n), ds.first(n), reversed, zc, kScale, lo > pad ? lo - pad : 0, hi + pad + 1, j_base);
  if (o.method == ContactMethod::piecewise) {
    // Piecewise model: constant on [0, j), free line on [j, n); least total SSE. The cost
    // changes by one residual per step, so a scan every 4th split and then every split
    // within 8 of the best finds the same minimum at a third of the cost.
    const std::size_t jlo = std::max({m, lo, j_base + m}), jhi = std::min(hi, n - m + 1);
    if (jlo >= jhi) return cp;
    auto cost = [&](std::size_t j) {
      double p, q;
      return P.sse_const(j_base, j) + P.line(j, n, p, q);
    };
    double best = std::numeric_limits<double>::infinity();
    const std::size_t stride = (jhi - jlo) > 64 ? 4 : 1;
    for (std::size_t j = jlo; j < jhi; j += stride) {
      const double c = cost(j);
      if (c < best) {
        best = c;
        split = j;
      }
    }
    if (stride > 1) {
      const std::size_t a = split > jlo + 8 ? split - 8 : jlo, b = std::min(jhi, split + 9);
      for (std::size_t j = a; j < b; ++j) {
        const double c = cost(j);
        if (c < best) {
          best = c;
          split = j;
        }
      }
    }
  } else {
    // Gavara (2016) ratio of variances: RoV(i) = var(d[i+1..i+N]) / var(d[i-N..i-1]).
    if (n < 2 * w + 3) return cp;
    const double floor_var = std::max(P.var_d(0, n) * 1e-12, 1e-300);
    // Windows of w samples make the ratio change slowly with i: scan every (w/8)-th i,
    // then every i within two strides of the best.
    const std::size_t ilo = std::max(w, lo);
    const std::size_t ihi = std::min(hi, n - 1 - w);  // i + w + 1 <= n - 1
    if (ilo >= ihi) return cp;
    auto rov = [&](std::size_t i) {
      return P.var_d(i + 1, i + 1 + w) / (P.var_d(i - w, i) + floor_var);
    };
    const std::size_t stride = std::max<std::size_t>(1, w / 8);
    double best = -1.0;
    for (std::size_t i = ilo; i < ihi; i += stride) {
      const double r = rov(i);
      if (r > best) {
        best = r;
        split = i;
      }
    }
    if (stride > 1) {
      const std::size_t a = split > ilo + 2 * stride ? split - 2 * stride : ilo;
      const std::size_t b = std::min(ihi, split + 2 * stride + 1);
      for (std::size_t i = a; i < b; ++i) {
        const double r = rov(i);
        if (r > best) {
          best = r;
          split = i;
        }
      }
    }
  }
  // A jump to contact: when the deflection dips significantly below the baseline next to
  // the split, the contact starts at the bottom of the jump, whatever the method found (the
  // ratio of variances reacts to the attractive tail before the jump). "Next to": from the
  // split until the contact line first rises above Q^-1(alpha) sigma; "significantly": below
  // -sigma x max_of_n_threshold(alpha, effective count of that stretch).
  const double z_up = gsl_cdf_ugaussian_Qinv(o.false_alarm);
  std::optional<std::size_t> jump = adjacent_jump(ds, at, split, n, noise_rms, z_up, o.false_alarm, eff);
  if (jump) split = *jump;
  // The method's split must be followed by a sustained rise (rise_test); else the
  // deviation-from-baseline point stands in, and failing that the contact is uncertain.
  const std::size_t wr = std::max(m, w);
  if (!jump && !rise_test(ds, at, split, n, wr, noise_rms, z_up, eff)) {
    const std::size_t from = split;
    // The deviation-from-baseline point starts a sustained significant rise by construction.
    const std::size_t dev = deviation_from_baseline(ds, at, n, wr, noise_rms, o.false_alarm, eff);
    // Its window [dev, dev + wr) is the first significant one: the smoothed deflection
    // crosses the threshold at the window's centre.
    const std::size_t dev_c = dev < n ? std::min(n - 1, dev + wr / 2) : n;
    if (dev_c < n && n - dev_c >= m) {
      cp.fallback = true;
      cp.note = fmt::format("contact: the {} split at z = {:.4g} um is not followed by a sustained rise; "
                            "the deviation-from-baseline point at z = {:.4g} um is used",
                            to_string(o.method), zs[at(from)] * 1e6, zs[at(dev_c)] * 1e6);
      split = dev_c;
    } else {
      cp.uncertain = true;
      cp.note = fmt::format("contact uncertain: the {} split at z = {:.4g} um is not followed by a "
                            "sustained rise, nor is a deviation-from-baseline point",
                            to_string(o.method), zs[at(from)] * 1e6);
    }
  }
  if (n - split < m) return cp;
  if (jump) cp.jump_index = at(split);
  double p, q;
  // (The prefix table may not hold the split after a fallback: direct sums.)
  line_direct(zs, ds, at, split, n, zc, kScale, p, q);
  if (!(q > 0.0)) return cp;  // deflection must grow toward the surface
  cp.split = at(split);
  // The quality figure: the slope of the upper half of the contact region, where the
  // contact is established (a curved, Hertz-like onset or a split a few samples early
  // would lower a slope fitted from the split).
  {
    // (Direct sums: the prefix table only holds the search window.)
    const std::size_t upper = split + (n - split) / 2;
    double qu = q;
    double pu = 0.0, qt = 0.0;
    if (n - upper >= m && line_direct(zs, ds, at, upper, n, zc, kScale, pu, qt)) qu = qt;
    cp.slope = qu;  // nm/nm: dimensionless
  }
  // After a jump to contact the first contact sample sits below the baseline; the zero
  // deflection point is then where the contact line crosses zero.
  const double first = ds[at(split)];
  const double thresh = std::max(3.0 * noise_rms, 0.0);
  std::size_t j_c = split;
  const double z_lo = std::min(zs[at(split)], zs[at(n - 1)]), z_hi = std::max(zs[at(split)], zs[at(n - 1)]);
  const double z_zero = zc + (-p / q) / kScale;  // z of zero deflection on the contact line
  if (first < -thresh && first < 0.0 && z_zero >= z_lo && z_zero <= z_hi) {
    cp.z_m = z_zero;
    const bool inc = zs[at(n - 1)] >= zs[at(0)];
    while (j_c < n && (inc ? zs[at(j_c)] < cp.z_m : zs[at(j_c)] > cp.z_m)) ++j_c;
    if (j_c >= n) j_c = n - 1;
  } else {
    cp.z_m = zs[at(split)];
  }
  cp.index = at(j_c);
  cp.found = true;
  return cp;
}

}  // namespace detail

std::vector<double> tip_sample_separation(std::span<const double> z, std::span<const double> d,
                                          double z_contact_m) {
  const std::size_t n = std::min(z.size(), d.size());
  std::vector<double> s(n);
  for (std::size_t i = 0; i < n; ++i) s[i] = (z_contact_m - z[i]) + d[i];
  return s;
}

}  // namespace afm::adhesion
