// Contact point on the approach: piecewise constant + line fit, or the ratio of variances
// (Gavara 2016). Tip-sample separation.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <fmt/format.h>

#include "afm/adhesion.hpp"
#include "afm/error.hpp"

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
struct Prefix {
  std::vector<double> z, d, zz, zd, dd;
  void build(std::span<const double> zs, std::span<const double> ds, bool reversed, double zc,
             double scale) {
    const std::size_t n = zs.size();
    for (auto* v : {&z, &d, &zz, &zd, &dd}) v->assign(n + 1, 0.0);
    for (std::size_t j = 0; j < n; ++j) {
      const std::size_t i = reversed ? n - 1 - j : j;
      const double x = (zs[i] - zc) * scale, y = ds[i] * scale;
      z[j + 1] = z[j] + x;
      d[j + 1] = d[j] + y;
      zz[j + 1] = zz[j] + x * x;
      zd[j + 1] = zd[j] + x * y;
      dd[j + 1] = dd[j] + y * y;
    }
  }
  // Sum over [a, b).
  double sz(std::size_t a, std::size_t b) const { return z[b] - z[a]; }
  double sd(std::size_t a, std::size_t b) const { return d[b] - d[a]; }
  double szz(std::size_t a, std::size_t b) const { return zz[b] - zz[a]; }
  double szd(std::size_t a, std::size_t b) const { return zd[b] - zd[a]; }
  double sdd(std::size_t a, std::size_t b) const { return dd[b] - dd[a]; }
  double var_d(std::size_t a, std::size_t b) const {  // population variance over [a, b)
    const double n = static_cast<double>(b - a), m = sd(a, b) / n;
    return std::max(0.0, sdd(a, b) / n - m * m);
  }
  double sse_const(std::size_t a, std::size_t b) const {
    const double n = static_cast<double>(b - a), s = sd(a, b);
    return std::max(0.0, sdd(a, b) - s * s / n);
  }
  // Least-squares line y = p + q x over [a, b); returns its SSE.
  double line(std::size_t a, std::size_t b, double& p, double& q) const {
    const double n = static_cast<double>(b - a);
    const double mx = sz(a, b) / n, my = sd(a, b) / n;
    const double vxx = szz(a, b) - n * mx * mx, vxy = szd(a, b) - n * mx * my,
                 vyy = sdd(a, b) - n * my * my;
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
  Prefix& P = tl_prefix;
  P.build(zs.first(n), ds.first(n), reversed, zc, kScale);

  std::size_t split = 0;
  if (o.method == ContactMethod::piecewise) {
    // Piecewise model: constant on [0, j), free line on [j, n); least total SSE.
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = m; j + m <= n; ++j) {
      double p, q;
      const double cost = P.sse_const(0, j) + P.line(j, n, p, q);
      if (cost < best) {
        best = cost;
        split = j;
      }
    }
  } else {
    // Gavara (2016) ratio of variances: RoV(i) = var(d[i+1..i+N]) / var(d[i-N..i-1]).
    const std::size_t w = std::max<std::size_t>(
        5, static_cast<std::size_t>(o.rov_window_fraction * static_cast<double>(n)));
    if (n < 2 * w + 3) return cp;
    const double floor_var = std::max(P.var_d(0, n) * 1e-12, 1e-300);
    double best = -1.0;
    for (std::size_t i = w; i + w + 1 <= n - 1; ++i) {
      const double r = P.var_d(i + 1, i + 1 + w) / (P.var_d(i - w, i) + floor_var);
      if (r > best) {
        best = r;
        split = i;
      }
    }
  }
  if (n - split < m) return cp;
  double p, q;
  P.line(split, n, p, q);
  if (!(q > 0.0)) return cp;  // deflection must grow toward the surface
  cp.split = at(split);
  cp.slope = q;  // nm/nm: dimensionless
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

std::vector<double> tip_sample_separation(std::span<const double> z, std::span<const double> d,
                                          double z_contact_m) {
  const std::size_t n = std::min(z.size(), d.size());
  std::vector<double> s(n);
  for (std::size_t i = 0; i < n; ++i) s[i] = (z_contact_m - z[i]) + d[i];
  return s;
}

}  // namespace afm::adhesion
