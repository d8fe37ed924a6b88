// Summary statistics with a Student-t or z 95 % interval, and Gaussian-mixture population
// detection (EM; number of components by BIC, Schwarz 1978).
#include "afm/stats.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "core/t_quantile.hpp"

namespace afm::stats {

const char* to_string(Coverage c) { return c == Coverage::z ? "z" : "t"; }

Coverage parse_coverage(const std::string& text) {
  if (text == "t" || text == "student-t" || text == "student") return Coverage::student_t;
  if (text == "z" || text == "normal") return Coverage::z;
  throw InvalidArgument("coverage: expected t or z, found '" + text + "'");
}

double t_quantile_975(std::size_t dof) {
  if (dof < 1) throw InvalidArgument("t_quantile_975: dof = 0. Violated constraint: dof >= 1");
  return t_quantile(0.95, static_cast<double>(dof));
}

double coverage_factor(Coverage c, std::size_t n) {
  if (n < 2) return std::numeric_limits<double>::quiet_NaN();
  return c == Coverage::z ? 1.96 : t_quantile_975(n - 1);
}

Summary summarize(std::span<const double> v, Coverage c) {
  Summary s;
  s.n = v.size();
  if (s.n == 0) return s;
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(s.n);
  if (s.n < 2) return s;
  double ss = 0.0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.sd = std::sqrt(ss / static_cast<double>(s.n - 1));
  s.factor = coverage_factor(c, s.n);
  s.ci95 = s.factor * s.sd / std::sqrt(static_cast<double>(s.n));
  return s;
}

void MixtureOptions::validate() const {
  auto fail = [](const std::string& s) { throw InvalidArgument("MixtureOptions::" + s); };
  if (max_components < 1 || max_components > 8)
    fail(fmt::format("max_components = {}. Violated constraint: 1 <= max_components <= 8",
                     max_components));
  if (fixed_components > 8)
    fail(fmt::format("fixed_components = {}. Violated constraint: 0 <= fixed_components <= 8",
                     fixed_components));
  if (!(min_bic_improvement >= 0.0))
    fail(fmt::format("min_bic_improvement = {}. Violated constraint: >= 0", min_bic_improvement));
  if (!(min_separation >= 0.0))
    fail(fmt::format("min_separation = {}. Violated constraint: >= 0", min_separation));
  if (!(min_fraction >= 0.0 && min_fraction < 0.5))
    fail(fmt::format("min_fraction = {}. Violated constraint: 0 <= min_fraction < 0.5", min_fraction));
  if (max_iterations < 1) fail("max_iterations = 0. Violated constraint: >= 1");
  if (!(tolerance > 0.0)) fail(fmt::format("tolerance = {}. Violated constraint: > 0", tolerance));
}

namespace {

constexpr double kLog2Pi = 1.8378770664093454836;

struct Component {
  double w, mu, var;
};

struct Fit {
  std::vector<Component> comp;
  double loglik = -std::numeric_limits<double>::infinity();
};

double log_normal(double x, const Component& c) {
  const double r = x - c.mu;
  return -0.5 * (kLog2Pi + std::log(c.var) + r * r / c.var);
}

// EM for a 1-D mixture from an initial guess. var_floor keeps a component from
// collapsing onto a single value.
Fit em(std::span<const double> x, std::vector<Component> comp, double var_floor,
       const MixtureOptions& o) {
  const std::size_t n = x.size(), k = comp.size();
  std::vector<double> resp(n * k);
  Fit f;
  double prev = -std::numeric_limits<double>::infinity();
  for (std::size_t it = 0; it < o.max_iterations; ++it) {
    // E step (log-sum-exp).
    double ll = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      double mx = -std::numeric_limits<double>::infinity();
      for (std::size_t j = 0; j < k; ++j) {
        resp[i * k + j] = std::log(comp[j].w) + log_normal(x[i], comp[j]);
        mx = std::max(mx, resp[i * k + j]);
      }
      double s = 0.0;
      for (std::size_t j = 0; j < k; ++j) s += std::exp(resp[i * k + j] - mx);
      const double lse = mx + std::log(s);
      ll += lse;
      for (std::size_t j = 0; j < k; ++j) resp[i * k + j] = std::exp(resp[i * k + j] - lse);
    }
    // M step.
    for (std::size_t j = 0; j < k; ++j) {
      double nj = 0.0, sx = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        nj += resp[i * k + j];
        sx += resp[i * k + j] * x[i];
      }
      if (nj < 1e-12) {  // an empty component: keep it tiny where it is
        comp[j].w = 1e-12;
        continue;
      }
      const double mu = sx / nj;
      double sv = 0.0;
      for (std::size_t i = 0; i < n; ++i) sv += resp[i * k + j] * (x[i] - mu) * (x[i] - mu);
      comp[j] = {nj / static_cast<double>(n), mu, std::max(sv / nj, var_floor)};
    }
    f.loglik = ll;
    if (std::abs(ll - prev) <= o.tolerance * std::abs(ll)) break;
    prev = ll;
  }
  f.comp = std::move(comp);
  return f;
}

// Deterministic starts: equal-count quantile groups of the sorted data, and k-means++-like
// starts from the extremes (first = min, next = farthest from those chosen).
std::vector<std::vector<Component>> starts(std::span<const double> sorted, std::size_t k,
                                           double var_floor) {
  std::vector<std::vector<Component>> out;
  const std::size_t n = sorted.size();
  std::vector<Component> q;
  for (std::size_t j = 0; j < k; ++j) {
    const std::size_t a = j * n / k, b = (j + 1) * n / k;
    double m = 0.0;
    for (std::size_t i = a; i < b; ++i) m += sorted[i];
    m /= static_cast<double>(b - a);
    double v = 0.0;
    for (std::size_t i = a; i < b; ++i) v += (sorted[i] - m) * (sorted[i] - m);
    v = std::max(v / static_cast<double>(b - a), var_floor);
    q.push_back({1.0 / static_cast<double>(k), m, v});
  }
  out.push_back(q);
  std::vector<double> centres{sorted.front()};
  while (centres.size() < k) {
    double best = -1.0, pick = sorted.front();
    for (double x : sorted) {
      double dmin = std::numeric_limits<double>::infinity();
      for (double c : centres) dmin = std::min(dmin, std::abs(x - c));
      if (dmin > best) {
        best = dmin;
        pick = x;
      }
    }
    centres.push_back(pick);
  }
  std::sort(centres.begin(), centres.end());
  const double total_var = [&] {
    double m = std::accumulate(sorted.begin(), sorted.end(), 0.0) / static_cast<double>(n), v = 0;
    for (double x : sorted) v += (x - m) * (x - m);
    return v / static_cast<double>(n);
  }();
  std::vector<Component> e;
  for (double c : centres)
    e.push_back({1.0 / static_cast<double>(k), c,
                 std::max(total_var / static_cast<double>(k * k), var_floor)});
  out.push_back(e);
  return out;
}

std::vector<std::size_t> assign(std::span<const double> x, const std::vector<Component>& comp) {
  std::vector<std::size_t> m(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    double best = -std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < comp.size(); ++j) {
      const double l = std::log(comp[j].w) + log_normal(x[i], comp[j]);
      if (l > best) {
        best = l;
        m[i] = j;
      }
    }
  }
  return m;
}

// The over-splitting guards; empty string when the fit passes.
std::string guard(const Fit& f, std::span<const double> x, const MixtureOptions& o) {
  const std::size_t k = f.comp.size();
  std::vector<Component> c = f.comp;
  std::sort(c.begin(), c.end(), [](const Component& a, const Component& b) { return a.mu < b.mu; });
  for (std::size_t j = 0; j + 1 < k; ++j) {
    const double D = std::sqrt(2.0) * std::abs(c[j + 1].mu - c[j].mu) / std::sqrt(c[j].var + c[j + 1].var);
    if (D < o.min_separation)
      return fmt::format("{} components: Ashman D = {:.2f} < {} between two of them", k, D,
                         o.min_separation);
  }
  const auto m = assign(x, f.comp);
  const double need = std::max(static_cast<double>(o.min_members),
                               o.min_fraction * static_cast<double>(x.size()));
  for (std::size_t j = 0; j < k; ++j) {
    const auto cnt = static_cast<double>(std::count(m.begin(), m.end(), j));
    if (cnt < need)
      return fmt::format("{} components: one holds {} values (< {})", k, cnt, need);
  }
  return {};
}

}  // namespace

MixtureResult detect_populations(std::span<const double> x, const MixtureOptions& o, Coverage cov) {
  o.validate();
  MixtureResult res;
  const std::size_t n = x.size();
  const std::size_t kmax = o.fixed_components > 0 ? o.fixed_components : o.max_components;
  res.bic.assign(kmax, std::numeric_limits<double>::quiet_NaN());
  std::vector<double> sorted(x.begin(), x.end());
  std::sort(sorted.begin(), sorted.end());
  auto single = [&](const std::string& why) {
    res.components = 1;
    res.membership.assign(n, 0);
    Population p;
    p.label = "A";
    p.summary = summarize(x, cov);
    p.weight = 1.0;
    p.fit_mean = p.summary.mean;
    p.fit_sd = p.summary.sd;
    res.populations = {p};
    res.reason = why;
    return res;
  };
  if (n == 0) return single("no values");
  const double range = sorted.back() - sorted.front();
  if (!(range > 0.0)) return single("all values equal");
  if (o.fixed_components == 1) return single("one population requested");
  const double var_floor = std::pow(1e-3 * range, 2);
  std::vector<Fit> fits(kmax + 1);
  for (std::size_t k = 1; k <= kmax; ++k) {
    if (n < 3 * k) break;  // 3k - 1 parameters
    Fit best;
    for (auto& s : starts(sorted, k, var_floor)) {
      Fit f = em(x, s, var_floor, o);
      if (f.loglik > best.loglik) best = std::move(f);
    }
    const double p = 3.0 * static_cast<double>(k) - 1.0;
    res.bic[k - 1] = -2.0 * best.loglik + p * std::log(static_cast<double>(n));
    fits[k] = std::move(best);
  }
  std::size_t chosen = 1;
  if (o.fixed_components > 0) {
    chosen = o.fixed_components;
    if (fits[chosen].comp.empty())
      return single(fmt::format("{} values are too few for {} components", n, chosen));
    res.reason = fmt::format("{} components requested", chosen);
  } else {
    // Candidates by increasing BIC; the first that beats k = 1 by min_bic_improvement and
    // passes the separation and size guards.
    std::vector<std::size_t> order;
    for (std::size_t k = 2; k <= kmax; ++k)
      if (std::isfinite(res.bic[k - 1])) order.push_back(k);
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return res.bic[a - 1] < res.bic[b - 1]; });
    std::string why = "1 component: no mixture lowers the BIC enough";
    for (std::size_t k : order) {
      if (res.bic[0] - res.bic[k - 1] < o.min_bic_improvement) {
        why = fmt::format("1 component: best mixture ({} components) improves the BIC by {:.1f} only (needs >= {})",
                          k, res.bic[0] - res.bic[k - 1], o.min_bic_improvement);
        break;
      }
      const std::string g = guard(fits[k], x, o);
      if (g.empty()) {
        chosen = k;
        why = fmt::format("{} components: BIC {:.1f} vs {:.1f} for 1, separated (Ashman D >= {})", k,
                          res.bic[k - 1], res.bic[0], o.min_separation);
        break;
      }
      why = "1 component: rejected " + g;
    }
    if (chosen == 1) return single(why);
    res.reason = why;
  }
  // Components by decreasing mean; hard membership.
  std::vector<Component> comp = fits[chosen].comp;
  std::sort(comp.begin(), comp.end(), [](const Component& a, const Component& b) { return a.mu > b.mu; });
  res.components = chosen;
  res.membership = assign(x, comp);
  for (std::size_t j = 0; j < chosen; ++j) {
    std::vector<double> members;
    for (std::size_t i = 0; i < n; ++i)
      if (res.membership[i] == j) members.push_back(x[i]);
    Population p;
    p.label = std::string(1, static_cast<char>('A' + j));
    p.summary = summarize(members, cov);
    p.weight = comp[j].w;
    p.fit_mean = comp[j].mu;
    p.fit_sd = std::sqrt(comp[j].var);
    res.populations.push_back(p);
  }
  return res;
}

}  // namespace afm::stats
