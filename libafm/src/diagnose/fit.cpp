// Fits of the diagnosis: BIC, the Ceres Levenberg-Marquardt polish with covariance, the
// bounded Nelder-Mead, the profile-likelihood intervals and the coarse grid of a candidate.
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <string_view>

#include <ceres/ceres.h>
#include <gsl/gsl_cdf.h>

#include "afm/error.hpp"
#include "afm/forces.hpp"
#include "diagnose/internal.hpp"

namespace afm::diagnose::detail {

// The alignment (shift, offset per curve) counts as fitted parameters too.
std::size_t free_parameters(const Model& m, std::size_t curves) {
  std::size_t n = 2 * curves + (m.fit_hamaker ? 1 : 0);
  for (const auto& t : m.terms) n += t.u.size();
  return n;
}

// BIC (Schwarz 1978) of a least-squares fit with n residuals and k free parameters. The
// residuals are prewhitened for AR(1) noise (Evaluator::residuals), so n is the number
// of independent samples.
double bic(double rss, std::size_t n, std::size_t k) {
  return static_cast<double>(n) * std::log(std::max(rss, 1e-300) / static_cast<double>(n)) +
         static_cast<double>(k) * std::log(static_cast<double>(n));
}

double effective_samples(std::size_t n, double rho) {
  const double r = std::clamp(rho, 0.0, 0.99);
  return static_cast<double>(n) * (1.0 - r) / (1.0 + r);
}

double lr_threshold(double alpha, std::size_t tests, std::size_t dk) {
  return gsl_cdf_chisq_Qinv(alpha / static_cast<double>(std::max<std::size_t>(tests, 1)),
                            static_cast<double>(std::max<std::size_t>(dk, 1)));
}

// ---------------------------------------------------------------- Ceres fit
namespace {
// All free parameters are gathered into one vector: [hamaker?][terms...].
struct Packing {
  static std::vector<double> pack(const Model& m) {
    std::vector<double> x;
    if (m.fit_hamaker) x.push_back(m.log10_hamaker);
    for (const auto& t : m.terms) x.insert(x.end(), t.u.begin(), t.u.end());
    for (const auto& a : m.alignment) x.insert(x.end(), a.begin(), a.end());
    return x;
  }
  static void unpack(const double* x, Model& m) {
    std::size_t i = 0;
    if (m.fit_hamaker) m.log10_hamaker = x[i++];
    for (auto& t : m.terms)
      for (auto& u : t.u) u = x[i++];
    for (auto& a : m.alignment) {
      a[0] = x[i++];
      a[1] = x[i++];
    }
  }
};

struct CostFunctor {
  const Evaluator* ev;
  Model templ;  // structure; values come from the parameter vector
  bool operator()(double const* const* params, double* residuals) const {
    Model m = templ;
    Packing::unpack(params[0], m);
    std::size_t off = 0;
    try {
      for (std::size_t c = 0; c < ev->curves->size(); ++c) {
        ev->residuals(m, c, residuals + off);
        off += (*ev->curves)[c].z.size();
      }
    } catch (const Error&) {
      return false;  // parameters the simulator rejects: Ceres shrinks the step
    }
    return true;
  }
};

}  // namespace

FitOutcome refine(const Evaluator& ev, const Model& start, int max_iterations) {
  Model m = start;
  std::vector<double> x = Packing::pack(m);
  const std::size_t n = total_points(*ev.curves);
  ceres::Problem problem;
  ceres::NumericDiffOptions nd;
  nd.relative_step_size = 1e-4;
  auto* cost = new ceres::DynamicNumericDiffCostFunction<CostFunctor, ceres::CENTRAL>(
      new CostFunctor{&ev, m}, ceres::TAKE_OWNERSHIP, nd);
  cost->AddParameterBlock(static_cast<int>(x.size()));
  cost->SetNumResiduals(static_cast<int>(n));
  problem.AddResidualBlock(cost, nullptr, x.data());
  std::size_t i = 0;
  if (m.fit_hamaker) {
    problem.SetParameterLowerBound(x.data(), 0, std::log10(1e-22));
    problem.SetParameterUpperBound(x.data(), 0, std::log10(1e-17));
    ++i;
  }
  for (const auto& t : m.terms) {
    for (std::size_t j = 0; j < t.u.size(); ++j, ++i) {
      problem.SetParameterLowerBound(x.data(), static_cast<int>(i), lower_internal(t.def->params[j]));
      problem.SetParameterUpperBound(x.data(), static_cast<int>(i), upper_internal(t.def->params[j]));
    }
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = max_iterations;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  so.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  FitOutcome out;
  Packing::unpack(x.data(), m);
  out.model = m;
  out.rss = 2.0 * summary.final_cost;
  out.sd_internal.assign(x.size(), std::numeric_limits<double>::quiet_NaN());
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;
  co.min_reciprocal_condition_number = 1e-14;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{x.data(), x.data()}};
  if (cov.Compute(blocks, &problem)) {
    std::vector<double> c(x.size() * x.size());
    cov.GetCovarianceBlock(x.data(), x.data(), c.data());
    // Scale by the residual variance (1 when the model fits to the noise).
    const double dof = std::max<double>(1.0, static_cast<double>(n) - static_cast<double>(x.size()));
    const double s2 = out.rss / dof;
    for (std::size_t k = 0; k < x.size(); ++k) {
      const double v = c[k * x.size() + k] * s2;
      if (v >= 0.0 && std::isfinite(v)) out.sd_internal[k] = std::sqrt(v);
    }
  }
  return out;
}

namespace {
// Bounded Nelder-Mead (Nelder & Mead 1965; Lagarias et al. 1998 coefficients) on the RSS
// in internal coordinates: derivative-free, so it is not misled by the jumps of the
// simulated curve (the RSS is piecewise constant in where a jump falls between samples).
// Bounds are enforced by clamping. Returns the best point and its RSS.
std::pair<std::vector<double>, double> nelder_mead(const std::function<double(const std::vector<double>&)>& f,
                                                   std::vector<double> x0, const std::vector<double>& step,
                                                   const std::vector<double>& lo, const std::vector<double>& hi,
                                                   std::size_t max_evals) {
  const std::size_t n = x0.size();
  auto clamp = [&](std::vector<double>& x) {
    for (std::size_t i = 0; i < n; ++i) x[i] = std::clamp(x[i], lo[i], hi[i]);
  };
  auto eval = [&](std::vector<double>& x) {
    clamp(x);
    const double v = f(x);
    return std::isfinite(v) ? v : std::numeric_limits<double>::infinity();
  };
  std::vector<std::vector<double>> pts(n + 1, x0);
  std::vector<double> val(n + 1);
  for (std::size_t i = 0; i < n; ++i) {
    pts[i + 1][i] += step[i];
    if (pts[i + 1][i] > hi[i]) pts[i + 1][i] = x0[i] - step[i];
  }
  std::size_t evals = 0;
  for (std::size_t i = 0; i <= n; ++i) {
    val[i] = eval(pts[i]);
    ++evals;
  }
  while (evals < max_evals) {
    std::vector<std::size_t> order(n + 1);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return val[a] < val[b]; });
    const std::size_t best = order.front(), worst = order.back(), second = order[n - 1];
    // Converged when the simplex spans less than 1e-3 in RSS (units of the noise variance,
    // i.e. in -2 ln likelihood): far below what the BIC (threshold 10) or a 95 % interval
    // (3.84) resolves.
    if (std::fabs(val[worst] - val[best]) <= std::max(1e-3, 1e-9 * std::fabs(val[best]))) break;
    std::vector<double> c(n, 0.0);
    for (std::size_t i = 0; i <= n; ++i)
      if (i != worst)
        for (std::size_t k = 0; k < n; ++k) c[k] += pts[i][k] / static_cast<double>(n);
    auto along = [&](double t) {
      std::vector<double> x(n);
      for (std::size_t k = 0; k < n; ++k) x[k] = c[k] + t * (pts[worst][k] - c[k]);
      return x;
    };
    auto xr = along(-1.0);
    const double fr = eval(xr);
    ++evals;
    if (fr < val[best]) {
      auto xe = along(-2.0);
      const double fe = eval(xe);
      ++evals;
      if (fe < fr) { pts[worst] = xe; val[worst] = fe; }
      else { pts[worst] = xr; val[worst] = fr; }
    } else if (fr < val[second]) {
      pts[worst] = xr;
      val[worst] = fr;
    } else {
      auto xc = fr < val[worst] ? along(-0.5) : along(0.5);
      const double fc = eval(xc);
      ++evals;
      if (fc < std::min(fr, val[worst])) {
        pts[worst] = xc;
        val[worst] = fc;
      } else {
        for (std::size_t i = 0; i <= n; ++i) {
          if (i == best) continue;
          for (std::size_t k = 0; k < n; ++k) pts[i][k] = pts[best][k] + 0.5 * (pts[i][k] - pts[best][k]);
          val[i] = eval(pts[i]);
          ++evals;
        }
      }
    }
  }
  const auto it = std::min_element(val.begin(), val.end());
  return {pts[static_cast<std::size_t>(it - val.begin())], *it};
}

}  // namespace

// Derivative-free fit of every free parameter of `m` (bounds from the definitions), then
// a Levenberg-Marquardt polish with covariance when `polish`.
FitOutcome fit_model(const Evaluator& ev, const Model& m, std::size_t max_evals, bool restart) {
  std::vector<double> x = Packing::pack(m), lo(x.size()), hi(x.size()), step(x.size());
  std::size_t i = 0;
  if (m.fit_hamaker) {
    lo[i] = std::log10(1e-22);
    hi[i] = std::log10(1e-17);
    step[i++] = 0.1;
  }
  for (const auto& t : m.terms)
    for (std::size_t j = 0; j < t.u.size(); ++j, ++i) {
      lo[i] = lower_internal(t.def->params[j]);
      hi[i] = upper_internal(t.def->params[j]);
      step[i] = 0.05 * (hi[i] - lo[i]);
    }
  Model work = m;
  auto f = [&](const std::vector<double>& v) {
    Packing::unpack(v.data(), work);
    try {
      return ev.rss(work);
    } catch (const Error&) {
      return std::numeric_limits<double>::infinity();
    }
  };
  auto [best, rss] = nelder_mead(f, x, step, lo, hi, max_evals);
  // One restart from the best point with smaller steps (Nelder-Mead can stall).
  if (restart) {
    for (auto& st : step) st *= 0.25;
    auto [best2, rss2] = nelder_mead(f, best, step, lo, hi, max_evals / 2);
    if (rss2 < rss) {
      best = best2;
      rss = rss2;
    }
  }
  FitOutcome out;
  out.model = m;
  Packing::unpack(best.data(), out.model);
  out.rss = rss;
  return out;
}

// 95 % profile interval of one internal coordinate (index k of the packed vector), the
// others held at the optimum: where RSS rises by 3.84 s^2 above its minimum, s^2 the
// residual variance per point (Wilks; Bates & Watts 1988 ch. 6). Robust to the jumps of
// the simulated curve, unlike a Jacobian-based covariance. Returns [low, high].
std::pair<double, double> profile_interval(const Evaluator& ev, const Model& m, std::size_t k, double rss_min,
                                           double lo_bound, double hi_bound, std::size_t n) {
  const std::vector<double> x0 = Packing::pack(m);
  const double dof = std::max<double>(1.0, static_cast<double>(n) - static_cast<double>(x0.size()));
  const double target = rss_min + 3.84 * rss_min / dof;
  Model work = m;
  auto rss_at = [&](double u) {
    std::vector<double> x = x0;
    x[k] = u;
    Packing::unpack(x.data(), work);
    try {
      return ev.rss(work);
    } catch (const Error&) {
      return std::numeric_limits<double>::infinity();
    }
  };
  auto side = [&](double bound) {
    double inside = x0[k], outside = bound;
    if (rss_at(bound) < target) return bound;  // flat out to the bound
    // Expand from a small step first so a narrow valley is not missed.
    double step = 1e-4 * std::max(1.0, std::fabs(bound - inside));
    while (std::fabs(step) < std::fabs(bound - inside)) {
      const double u = inside + (bound > inside ? step : -step);
      if (rss_at(u) >= target) {
        outside = u;
        break;
      }
      inside = u;
      step *= 4.0;
    }
    for (int it = 0; it < 14; ++it) {
      const double mid = 0.5 * (inside + outside);
      (rss_at(mid) < target ? inside : outside) = mid;
    }
    return 0.5 * (inside + outside);
  };
  return {side(lo_bound), side(hi_bound)};
}

// Best point of a coarse grid over the parameters of term `ti` of `m` (the rest held):
// grid_points per parameter (half as many per parameter for two), plus the no-effect value
// of a linear parameter (0: no slope, no drift; so the grid's best is never worse than the
// model without the term) and, for the double layer, the Debye length of a known ionic
// strength (0.304 nm / sqrt(I[M])). Returns the point and its RSS (inf: all rejected).
std::pair<std::vector<double>, double> grid_best(const Evaluator& ev, Model m, std::size_t ti, const Options& o,
                                                 const Metadata& meta) {
  const CandidateDef* d = m.terms[ti].def;
  const std::size_t np = d->params.size();
  const std::size_t per_dim = np == 1 ? o.grid_points : std::max<std::size_t>(4, o.grid_points / 2);
  std::vector<double> best_u(np);
  double best_rss = std::numeric_limits<double>::infinity();
  auto try_point = [&](const std::vector<double>& u) {
    m.terms[ti].u = u;
    double r = std::numeric_limits<double>::infinity();
    try {
      r = ev.rss(m);
    } catch (const Error&) {
    }
    if (r < best_rss) {
      best_rss = r;
      best_u = u;
    }
  };
  if (d->name == "double_layer" && meta.ionic_strength_mol_per_m3 && std::string_view(d->params[0].name) == "debye_length_m") {
    const double debye = forces::debye_length_m(*meta.ionic_strength_mol_per_m3 / 1000.0);
    if (debye > d->params[0].lo && debye < d->params[0].hi)
      for (std::size_t g = 0; g < per_dim; ++g) {
        const double lo = lower_internal(d->params[1]), hi = upper_internal(d->params[1]);
        try_point({to_internal(d->params[0], debye), lo + (hi - lo) * (static_cast<double>(g) + 0.5) / static_cast<double>(per_dim)});
      }
  }
  if (np == 1 && !d->params[0].log && d->params[0].lo < 0.0 && d->params[0].hi > 0.0) try_point({0.0});
  if (np == 1) {  // the no-effect value of this curve (a stated E*) when inside the range
    const double none = none_value(*d, 0, ev.curves->front());
    if (none > d->params[0].lo && none < d->params[0].hi) try_point({to_internal(d->params[0], none)});
  }
  std::vector<std::size_t> idx(np, 0);
  while (true) {
    std::vector<double> u(np);
    for (std::size_t k = 0; k < np; ++k) {
      const double lo = lower_internal(d->params[k]), hi = upper_internal(d->params[k]);
      u[k] = lo + (hi - lo) * (static_cast<double>(idx[k]) + 0.5) / static_cast<double>(per_dim);
    }
    try_point(u);
    std::size_t k = 0;
    while (k < np && ++idx[k] == per_dim) idx[k++] = 0;
    if (k == np) break;
  }
  return {best_u, best_rss};
}

}  // namespace afm::diagnose::detail
