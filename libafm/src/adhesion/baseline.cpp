// Robust baseline line fit (ordinary least squares with sigma clipping).
#include "afm/baseline.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <gsl/gsl_cdf.h>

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

LineFit fit(std::span<const double> z_all, std::span<const double> d_all, double z_lo, double z_hi,
            bool tilt, double clip_sigma, int clip_iterations) {
  LineFit f;
  f.z_lo_m = z_lo;
  f.z_hi_m = z_hi;
  const std::size_t n_all = std::min(z_all.size(), d_all.size());
  if (n_all == 0) return f;
  // First pass: sums over the window, and its index span. Later passes run over that span
  // only, without the window test when the window is contiguous (monotonic z).
  double z0 = 0.0, d0 = 0.0;
  std::size_t first = n_all, last = 0;
  Sums s;
  for (std::size_t i = 0; i < n_all; ++i) {
    if (z_all[i] < z_lo || z_all[i] > z_hi) continue;
    if (first == n_all) {
      // Centre on the first in-region sample for precision (z ~ 1e-5 m, d ~ 1e-9 m).
      z0 = z_all[i];
      d0 = d_all[i];
      first = i;
    }
    last = i;
    const double zz = z_all[i] - z0, dd = d_all[i] - d0;
    s.n += 1;
    s.sz += zz;
    s.sd += dd;
    s.szz += zz * zz;
    s.szd += zz * dd;
  }
  f.points = static_cast<std::size_t>(s.n);
  double a = 0, b = 0;
  if (!solve(s, z0, d0, tilt, a, b)) return f;
  const std::span<const double> z = z_all.subspan(first, last - first + 1);
  const std::span<const double> d = d_all.subspan(first, last - first + 1);
  const std::size_t n = z.size();
  const bool contiguous = f.points == n;
  std::size_t kept = f.points;
  // Residual rms of the points within `limit` of the line (a, b); with `next`, also the
  // sums for the refit over those points.
  auto pass = [&](double limit, Sums* next) {
    double ss = 0.0;
    std::size_t m = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!contiguous && (z[i] < z_lo || z[i] > z_hi)) continue;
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
  double rms = pass(std::numeric_limits<double>::infinity(), nullptr);
  double final_limit = std::numeric_limits<double>::infinity();
  for (int it = 0; it < clip_iterations && rms > 0.0; ++it) {
    const double limit = clip_sigma * rms;
    final_limit = limit;
    Sums next;
    pass(limit, &next);
    if (kept == f.points && it == 0) break;  // nothing beyond the limit: plain fit stands
    double a2 = 0, b2 = 0;
    if (!solve(next, z0, d0, tilt, a2, b2)) break;
    const std::size_t before = kept;
    a = a2;
    b = b2;
    rms = pass(limit, nullptr);
    if (kept == before) break;  // the kept set is stable
  }
  f.offset = a;
  f.slope = b;
  f.noise_rms = rms;
  f.kept = kept;
  f.valid = true;
  f.tilted = tilt;
  std::vector<double> res;
  res.reserve(kept);
  for (std::size_t i = 0; i < n; ++i) {
    if (!contiguous && (z[i] < z_lo || z[i] > z_hi)) continue;
    const double r = d[i] - (a + b * z[i]);
    if (std::abs(r) <= final_limit) res.push_back(r);
  }
  const NoiseStats ns = noise_stats(res);
  f.sigma = ns.sigma > 0.0 ? ns.sigma : rms;
  f.correlation = ns.correlation;
  return f;
}

double LineFit::effective_count(double n) const {
  const double rho = std::clamp(correlation, 0.0, 0.99);
  return std::max(1.0, n * (1.0 - rho) / (1.0 + rho));
}

NoiseStats noise_stats(std::span<const double> r) {
  NoiseStats out;
  const std::size_t n = r.size();
  if (n < 3) return out;
  std::vector<double> a(r.begin(), r.end());
  const auto mid = a.begin() + static_cast<std::ptrdiff_t>(n / 2);
  std::nth_element(a.begin(), mid, a.end());
  const double med = *mid;
  for (double& v : a) v = std::abs(v - med);
  std::nth_element(a.begin(), mid, a.end());
  out.sigma = 1.4826 * *mid;  // MAD of a normal sample (Hampel 1974)
  double mean = 0.0;
  for (double v : r) mean += v;
  mean /= static_cast<double>(n);
  double c0 = 0.0, c1 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    c0 += (r[i] - mean) * (r[i] - mean);
    if (i + 1 < n) c1 += (r[i] - mean) * (r[i + 1] - mean);
  }
  out.correlation = c0 > 0.0 ? std::clamp(c1 / c0, 0.0, 0.99) : 0.0;
  return out;
}

double block_effective_count(std::span<const double> r, std::size_t k, double sigma) {
  if (k < 1 || !(sigma > 0.0) || r.size() < 8 * k) return 0.0;
  if (k == 1) return 1.0;
  std::vector<double> means;
  for (std::size_t b = 0; (b + 1) * k <= r.size(); ++b) {
    double s = 0.0;
    for (std::size_t i = b * k; i < (b + 1) * k; ++i) s += r[i];
    means.push_back(s / static_cast<double>(k));
  }
  const NoiseStats ns = noise_stats(means);
  // The block means vary about a common level only for a flat residual; their spread about
  // the median is what the MAD measures.
  if (!(ns.sigma > 0.0)) return static_cast<double>(k);
  return std::clamp(sigma * sigma / (ns.sigma * ns.sigma), 1.0, static_cast<double>(k));
}

namespace {

// Lack-of-fit: chi-square of 8 block means of the residuals (each block's mean against
// sigma / sqrt(effective count)); its upper-tail p-value.
double lack_of_fit_p(std::span<const double> z, std::span<const double> d, const LineFit& f,
                     std::span<const double> reference, const NoiseStats& ref) {
  const double ref_sigma = ref.sigma;
  std::vector<double> res;
  for (std::size_t i = 0; i < z.size(); ++i)
    if (z[i] >= f.z_lo_m && z[i] <= f.z_hi_m) res.push_back(d[i] - f.at(z[i]));
  constexpr std::size_t kBlocks = 8;
  if (res.size() < 4 * kBlocks || !(f.sigma > 0.0)) return 1.0;
  // Clipped outliers stay out of the block means too (they are single spikes).
  const double limit = 4.0 * f.sigma;
  double chi2 = 0.0;
  for (std::size_t b = 0; b < kBlocks; ++b) {
    const std::size_t lo = b * res.size() / kBlocks, hi = (b + 1) * res.size() / kBlocks;
    double s = 0.0;
    std::size_t m = 0;
    for (std::size_t i = lo; i < hi; ++i)
      if (std::abs(res[i]) <= limit) {
        s += res[i];
        ++m;
      }
    if (m == 0) continue;
    const double mean = s / static_cast<double>(m);
    double e = block_effective_count(reference, m, ref_sigma);
    // Too few reference blocks: the AR(1) count of the window's own correlation. (Open,
    // issue 15 item 7: that correlation holds the window's misfit, which weakens the test;
    // the reference's correlation instead fails the far windows of X60_3_x4_0140 and the
    // CellHesion curve, whose retract baselines curve toward the surface, and moves their
    // pull-offs off the SOURCES.md oracles (X60 0140: 1.45 -> 1.30 nN, oracle 1.52; measured,
    // not kept until that is understood.)
    if (!(e > 0.0)) e = f.effective_count(static_cast<double>(m));
    chi2 += mean * mean * e / (f.sigma * f.sigma);
  }
  const double dof = static_cast<double>(kBlocks) - (f.tilted ? 2.0 : 1.0);
  return gsl_cdf_chisq_Q(chi2, dof);
}

double sse(std::span<const double> z, std::span<const double> d, const LineFit& f) {
  double s = 0.0;
  const double limit = 4.0 * f.sigma;
  for (std::size_t i = 0; i < z.size(); ++i) {
    if (z[i] < f.z_lo_m || z[i] > f.z_hi_m) continue;
    const double r = d[i] - f.at(z[i]);
    if (std::abs(r) <= limit) s += r * r;
  }
  return s;
}

}  // namespace

std::vector<Window> candidate_windows(double z_far, double z_near) {
  std::vector<Window> out;
  const double range = z_near - z_far;
  if (!(range > 0.0)) return out;
  // Near end 0.9 R: d = 0.1 R past it, d <= L / 5 for every length L >= 0.5 R (a fifth,
  // not a quarter: a contact or snap-off that moves by a few samples after the refit must
  // not break the bound).
  constexpr double kNear = 0.9;
  out.push_back({z_far, z_far + kNear * range});
  for (double length : {0.8, 0.7, 0.6, 0.5})
    out.push_back({z_far + (kNear - length) * range, z_far + kNear * range});
  return out;
}

namespace {

// Residuals of a tilted line over w, in segment order (empty when the fit fails).
std::vector<double> window_residuals(std::span<const double> z, std::span<const double> d, const Window& w,
                                     double clip_sigma, int clip_iterations) {
  std::vector<double> out;
  const LineFit f = fit(z, d, w.lo_m, w.hi_m, true, clip_sigma, clip_iterations);
  if (!f.valid) return out;
  for (std::size_t i = 0; i < z.size(); ++i)
    if (z[i] >= f.z_lo_m && z[i] <= f.z_hi_m) out.push_back(d[i] - f.at(z[i]));
  return out;
}

// The lack-of-fit test needs 8 blocks of at least 4 samples.
constexpr std::size_t kMinWindowPoints = 32;

}  // namespace

Selection select(std::span<const double> z, std::span<const double> d, std::span<const Window> windows,
                 const std::optional<Window>& fallback, bool allow_tilt, double clip_sigma, int clip_iterations,
                 double alpha, std::span<const double> given) {
  std::vector<double> local;
  if (given.size() < 3 && !windows.empty())
    local = window_residuals(z, d, windows.back(), clip_sigma, clip_iterations);
  const std::span<const double> reference = given.size() >= 3 ? given : std::span<const double>(local);
  const NoiseStats ref = noise_stats(reference);
  // The model on window w (flat, or tilted by the F test) and whether it passes the
  // lack-of-fit test.
  auto model = [&](const Window& w, bool& passes, double& p_fit) {
    Selection out;
    passes = false;
    LineFit flat = fit(z, d, w.lo_m, w.hi_m, false, clip_sigma, clip_iterations);
    if (!flat.valid) return out;
    out.fit = flat;
    if (allow_tilt) {
      LineFit tilted = fit(z, d, w.lo_m, w.hi_m, true, clip_sigma, clip_iterations);
      if (tilted.valid) {
        // F test of the nested models on the same sample set (the flat fit's clipping
        // limit), with the effective count for the correlated noise.
        const double s_flat = sse(z, d, flat), s_tilt = sse(z, d, tilted);
        LineFit corr = tilted;
        if (reference.size() >= 3) corr.correlation = ref.correlation;
        const double n_eff = corr.effective_count(static_cast<double>(tilted.kept));
        if (n_eff > 3.0 && s_tilt > 0.0) {
          const double F = (s_flat - s_tilt) / (s_tilt / static_cast<double>(tilted.kept)) *
                           (n_eff - 2.0) / static_cast<double>(tilted.kept);
          out.f_test_p = F > 0.0 ? gsl_cdf_fdist_Q(F, 1.0, n_eff - 2.0) : 1.0;
        }
        if (out.f_test_p < alpha) out.fit = tilted;
      }
    }
    p_fit = lack_of_fit_p(z, d, out.fit, reference, ref);
    passes = p_fit >= alpha;
    return out;
  };
  bool have = false;
  Selection best;
  double best_p = -1.0;
  for (const Window& w : windows) {
    bool passes = false;
    double p_fit = 0.0;
    Selection s = model(w, passes, p_fit);
    if (!s.fit.valid) continue;
    if (have && s.fit.points < kMinWindowPoints) continue;
    have = true;
    if (passes) return s;
    if (p_fit > best_p) {
      best = s;
      best_p = p_fit;
    }
  }
  if (fallback) {
    bool passes = false;
    double p_fit = 0.0;
    best = model(*fallback, passes, p_fit);
  }
  best.lack_of_fit = true;
  return best;
}

void subtract(const LineFit& f, std::span<const double> z, std::span<double> d) {
  const std::size_t n = std::min(z.size(), d.size());
  for (std::size_t i = 0; i < n; ++i) d[i] -= f.offset + f.slope * z[i];
}

}  // namespace afm::baseline
