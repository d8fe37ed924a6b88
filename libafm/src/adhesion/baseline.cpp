// Robust baseline line fit (ordinary least squares with sigma clipping).
#include "afm/baseline.hpp"

#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "afm/error.hpp"

namespace afm::baseline {

const char* to_string(Region r) { return r == Region::fixed ? "fixed" : "auto"; }

Region parse_region(const std::string& text) {
  if (text == "auto" || text == "automatic") return Region::automatic;
  if (text == "fixed") return Region::fixed;
  throw InvalidArgument("baseline region: expected auto or fixed, found '" + text + "'");
}

void Options::validate() const {
  auto fail = [](const std::string& what) { throw InvalidArgument("baseline::Options::" + what); };
  if (!(fraction > 0.0 && fraction <= 1.0))
    fail(fmt::format("fraction = {}. Violated constraint: 0 < fraction <= 1", fraction));
  if (!(fixed_fraction > 0.0 && fixed_fraction <= 1.0))
    fail(fmt::format("fixed_fraction = {}. Violated constraint: 0 < fixed_fraction <= 1",
                     fixed_fraction));
  if (z_from_m.has_value() != z_to_m.has_value())
    fail("z_from_m / z_to_m: give both or neither");
  if (z_from_m && !(std::isfinite(*z_from_m) && std::isfinite(*z_to_m) && *z_from_m < *z_to_m))
    fail(fmt::format("z_from_m = {}, z_to_m = {}. Violated constraint: finite, z_from_m < z_to_m",
                     *z_from_m, *z_to_m));
  if (min_points < 2) fail(fmt::format("min_points = {}. Violated constraint: min_points >= 2", min_points));
  if (!(clip_sigma > 0.0))
    fail(fmt::format("clip_sigma = {}. Violated constraint: clip_sigma > 0", clip_sigma));
  if (clip_iterations < 0 || clip_iterations > 20)
    fail(fmt::format("clip_iterations = {}. Violated constraint: 0 <= clip_iterations <= 20",
                     clip_iterations));
}

namespace {

struct Sums {
  double n = 0, sz = 0, sd = 0, szz = 0, szd = 0;
};

// Solves the (tilted or flat) line from centred sums; returns false when degenerate.
bool solve(const Sums& s, double z0, double d0, bool tilt, double& a, double& b) {
  if (s.n < (tilt ? 2.0 : 1.0)) return false;
  const double mz = s.sz / s.n, md = s.sd / s.n;
  b = 0.0;
  if (tilt) {
    const double vzz = s.szz - s.n * mz * mz;
    if (!(vzz > 0.0)) return false;
    b = (s.szd - s.n * mz * md) / vzz;
  }
  // Sums are of (z - z0), (d - d0): offset back at z = 0.
  a = (md + d0) - b * (mz + z0);
  return true;
}

}  // namespace

LineFit fit(std::span<const double> z, std::span<const double> d, double z_lo, double z_hi,
            bool tilt, double clip_sigma, int clip_iterations) {
  LineFit f;
  f.z_lo_m = z_lo;
  f.z_hi_m = z_hi;
  const std::size_t n = std::min(z.size(), d.size());
  if (n == 0) return f;
  // Centre on the first in-region sample for numerical stability (z ~ 1e-5 m, d ~ 1e-9).
  double z0 = 0.0, d0 = 0.0;
  bool have0 = false;
  Sums s;
  for (std::size_t i = 0; i < n; ++i) {
    if (z[i] < z_lo || z[i] > z_hi) continue;
    if (!have0) {
      z0 = z[i];
      d0 = d[i];
      have0 = true;
    }
    const double zz = z[i] - z0, dd = d[i] - d0;
    s.n += 1;
    s.sz += zz;
    s.sd += dd;
    s.szz += zz * zz;
    s.szd += zz * dd;
  }
  f.points = static_cast<std::size_t>(s.n);
  double a = 0, b = 0;
  if (!solve(s, z0, d0, tilt, a, b)) return f;
  double rms = 0.0;
  std::size_t kept = f.points;
  auto residual_rms = [&](double limit, Sums* next) {
    double ss = 0.0;
    std::size_t m = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (z[i] < z_lo || z[i] > z_hi) continue;
      const double r = d[i] - (a + b * z[i]);
      if (std::abs(r) > limit) continue;
      ss += r * r;
      ++m;
      if (next != nullptr) {
        const double zz = z[i] - z0, dd = d[i] - d0;
        next->n += 1;
        next->sz += zz;
        next->sd += dd;
        next->szz += zz * zz;
        next->szd += zz * dd;
      }
    }
    const double dof = static_cast<double>(m) - (tilt ? 2.0 : 1.0);
    kept = m;
    return dof > 0 ? std::sqrt(ss / dof) : 0.0;
  };
  rms = residual_rms(std::numeric_limits<double>::infinity(), nullptr);
  for (int it = 0; it < clip_iterations && rms > 0.0; ++it) {
    const std::size_t before = kept;
    Sums next;
    const double limit = clip_sigma * rms;
    residual_rms(limit, &next);
    double a2 = 0, b2 = 0;
    if (!solve(next, z0, d0, tilt, a2, b2)) break;
    a = a2;
    b = b2;
    rms = residual_rms(limit, nullptr);
    if (kept == before) break;  // nothing clipped: converged
  }
  f.offset = a;
  f.slope = b;
  f.noise_rms = rms;
  f.kept = kept;
  f.valid = true;
  return f;
}

void subtract(const LineFit& f, std::span<const double> z, std::span<double> d) {
  const std::size_t n = std::min(z.size(), d.size());
  for (std::size_t i = 0; i < n; ++i) d[i] -= f.offset + f.slope * z[i];
}

}  // namespace afm::baseline
