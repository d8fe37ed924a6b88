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
  void build(std::span<const double> zs, std::span<const double> ds, bool reversed, double zc,
             double scale, std::size_t store_lo, std::size_t store_hi) {
    n = zs.size();
    lo = store_lo;
    hi = std::min(store_hi, n);
    v.resize(hi - lo + 1);
    S acc;
    for (std::size_t j = 0; j < n; ++j) {
      if (j >= lo && j <= hi) v[j - lo] = acc;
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

}  // namespace

ContactPoint find_contact_point(std::span<const double> zs, std::span<const double> ds,
                                double noise_rms, const ContactOptions& o) {
  return detail::find_contact_point_near(zs, ds, noise_rms, o, nullptr);
}

namespace detail {

ContactPoint find_contact_point_near(std::span<const double> zs, std::span<const double> ds,
                                     double noise_rms, const ContactOptions& o,
                                     const ContactPoint* near) {
  ContactPoint cp;
  const std::size_t n = std::min(zs.size(), ds.size());
  const std::size_t m = std::max<std::size_t>(o.min_contact_points, 2);
  if (n < 2 * m + 2) return cp;
  const bool reversed = zs.front() > zs.back();  // surface-last order
  auto at = [&](std::size_t j) { return reversed ? n - 1 - j : j; };
  // Contact needs the deflection at the surface end clearly above the baseline.
  double tail = 0.0;
  for (std::size_t j = n - m; j < n; ++j) tail += ds[at(j)];
  tail /= static_cast<double>(m);
  if (!(tail > o.min_contact_sigma * noise_rms) || !(tail > 0.0)) return cp;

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
  P.build(zs.first(n), ds.first(n), reversed, zc, kScale, lo > pad ? lo - pad : 0, hi + pad + 1);
  if (o.method == ContactMethod::piecewise) {
    // Piecewise model: constant on [0, j), free line on [j, n); least total SSE. The cost
    // changes by one residual per step, so a scan every 4th split and then every split
    // within 8 of the best finds the same minimum at a third of the cost.
    const std::size_t jlo = std::max(m, lo), jhi = std::min(hi, n - m + 1);
    if (jlo >= jhi) return cp;
    auto cost = [&](std::size_t j) {
      double p, q;
      return P.sse_const(0, j) + P.line(j, n, p, q);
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
  // A jump to contact: when the deflection dips below the baseline after the split (by more
  // than 3 sigma), the contact starts at the bottom of the jump, whatever the method found
  // (the ratio of variances reacts to the attractive tail before the jump).
  {
    std::size_t jmin = split;
    for (std::size_t j = split; j < n; ++j)
      if (ds[at(j)] < ds[at(jmin)]) jmin = j;
    if (ds[at(jmin)] < -3.0 * noise_rms && ds[at(jmin)] < 0.0) split = jmin;
  }
  if (n - split < m) return cp;
  double p, q;
  P.line(split, n, p, q);
  if (!(q > 0.0)) return cp;  // deflection must grow toward the surface
  cp.split = at(split);
  // The quality figure: the slope of the upper half of the contact region, where the
  // contact is established (a curved, Hertz-like onset or a split a few samples early
  // would lower a slope fitted from the split).
  {
    // (Direct sums: the prefix table only holds the search window.)
    const std::size_t upper = split + (n - split) / 2;
    double qu = q;
    if (n - upper >= m) {
      double sx = 0, sy = 0, sxx = 0, sxy = 0;
      for (std::size_t j = upper; j < n; ++j) {
        const double x = (zs[at(j)] - zc) * kScale, y = ds[at(j)] * kScale;
        sx += x;
        sy += y;
        sxx += x * x;
        sxy += x * y;
      }
      const double k = static_cast<double>(n - upper);
      const double vxx = sxx - sx * sx / k;
      if (vxx > 0.0) qu = (sxy - sx * sy / k) / vxx;
    }
    cp.slope = qu;  // nm/nm: dimensionless
  }
  // After a jump to contact the first contact sample sits below the baseline; the zero
  // deflection point is then where the contact line crosses zero.
  const double first = ds[at(split)];
  const double thresh = std::max(3.0 * noise_rms, 0.0);
  std::size_t j_c = split;
  if (first < -thresh && first < 0.0) {
    const double x0 = -p / q;  // scaled z of zero deflection on the line
    cp.z_m = zc + x0 / kScale;
    while (j_c < n && zs[at(j_c)] < cp.z_m) ++j_c;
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
