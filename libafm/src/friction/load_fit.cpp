// Friction against load: Amontons with an adhesion offset (linear least squares) and the
// single-asperity f = tau pi a(L)^2 with DMT, JKR or COS contact areas (Ceres nonlinear
// least squares; covariance s^2 (J^T J)^-1 with J from the same autodiff functor).
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <Eigen/Dense>
#include <ceres/ceres.h>
#include <fmt/format.h>

#include "afm/contact.hpp"
#include "afm/error.hpp"
#include "afm/friction.hpp"
#include "afm/units.hpp"
#include "core/solver_options.hpp"
#include "core/text.hpp"
#include "friction/contact_area.hpp"
#include "friction/stats.hpp"
#include "friction/table_io.hpp"

namespace afm::friction {

const char* to_string(LoadModel m) {
  switch (m) {
    case LoadModel::amontons: return "amontons";
    case LoadModel::dmt: return "dmt";
    case LoadModel::jkr: return "jkr";
    case LoadModel::cos: return "cos";
  }
  return "?";
}

LoadModel parse_load_model(std::string_view name) {
  if (name == "amontons") return LoadModel::amontons;
  if (name == "dmt") return LoadModel::dmt;
  if (name == "jkr") return LoadModel::jkr;
  if (name == "cos") return LoadModel::cos;
  throw InvalidArgument("unknown friction-load model '" + std::string(name) +
                        "' (expected amontons, dmt, jkr or cos)");
}

double cos_friction_N(double f0_N, double Lc_N, double alpha, double load_N) {
  if (!(Lc_N > 0.0) || !(alpha >= 0.0 && alpha <= 1.0) || load_N < -Lc_N) {
    throw InvalidArgument(fmt::format(
        "COS friction: need Lc > 0, 0 <= alpha <= 1 and L >= -Lc (Lc {:g} N, alpha {:g}, L {:g} N)",
        Lc_N, alpha, load_N));
  }
  return detail::cos_friction(f0_N, Lc_N, alpha, load_N);
}

std::vector<LoadPoint> parse_load_series(std::string_view text, const std::string& file) {
  const auto t = detail::parse_unit_table(
      text, file,
      {{"load_", units::dim::force, "load_nN"}, {"friction_", units::dim::force, "friction_nN"}},
      "friction load series");
  std::vector<LoadPoint> out;
  for (std::size_t i = 0; i < t.lines.size(); ++i) out.push_back({t.columns[0][i], t.columns[1][i]});
  return out;
}

std::vector<LoadPoint> read_load_series(const std::filesystem::path& path) {
  return parse_load_series(text::load_text(path.string(), "friction load series"), path.string());
}

void LoadFitOptions::validate() const {
  if (models.empty()) throw InvalidArgument("LoadFitOptions::models is empty");
  if (pulloff_N && !(*pulloff_N > 0.0))
    throw InvalidArgument("--pulloff: the pull-off force magnitude must be > 0");
  if (!(pulloff_u95_N >= 0.0)) throw InvalidArgument("--pulloff-u95 must be >= 0");
  if (tip_radius_m && !(*tip_radius_m > 0.0)) throw InvalidArgument("--tip-radius must be > 0");
  if (reduced_modulus_Pa && !(*reduced_modulus_Pa > 0.0))
    throw InvalidArgument("--reduced-modulus must be > 0");
}

const FitParameter* LoadFit::find(std::string_view name) const {
  for (const auto& p : parameters)
    if (p.name == name) return &p;
  return nullptr;
}

namespace {

// Residual of the COS-family model in scaled units (forces / scale). alpha is fixed for
// DMT (0) and JKR (1) and free for COS.
template <bool FreeAlpha>
struct CosResidual {
  double load, friction, fixed_alpha;
  template <class T>
  bool operator()(const T* const p, T* r) const {
    T alpha;
    if constexpr (FreeAlpha) alpha = p[2];
    else alpha = T(fixed_alpha);
    r[0] = T(friction) - detail::cos_friction(p[0], p[1], alpha, T(load));
    return true;
  }
};

void finish_information(LoadFit& f, std::size_t n, std::size_t p, double ssr) {
  f.n = n;
  f.p = p;
  f.ssr = ssr;
  const double dn = static_cast<double>(n);
  const double s = std::max(ssr, std::numeric_limits<double>::min()) / dn;
  f.aic = dn * std::log(s) + 2.0 * static_cast<double>(p);
  f.bic = dn * std::log(s) + static_cast<double>(p) * std::log(dn);
}

LoadFit fit_amontons(const std::vector<LoadPoint>& d) {
  LoadFit f;
  f.model = LoadModel::amontons;
  std::vector<double> x, y;
  for (const auto& p : d) {
    x.push_back(p.load_N);
    y.push_back(p.friction_N);
  }
  const auto lf = detail::fit_line(x, y);
  const double n = static_cast<double>(x.size());
  double mx = 0.0;
  for (double v : x) mx += v;
  mx /= n;
  // cov(intercept, slope) = -mean(x) s^2 / Sxx.
  const double cov_ab = lf.slope_se > 0.0 ? -mx * lf.slope_se * lf.slope_se : 0.0;
  const double mu = lf.slope, b = lf.intercept;
  // f = mu (L + L_adh): L_adh = b / mu; first-order (delta-method) variance.
  const double Ladh = b / mu;
  const double ga = 1.0 / mu, gb = -b / (mu * mu);
  const double var_L = ga * ga * lf.intercept_se * lf.intercept_se + gb * gb * lf.slope_se * lf.slope_se +
                       2.0 * ga * gb * cov_ab;
  const double t = detail::t_quantile(0.95, lf.dof());
  f.parameters = {{"mu", mu, t * lf.slope_se}, {"L_adh_N", Ladh, t * std::sqrt(std::max(0.0, var_L))}};
  f.adhesion_offset_N = Ladh;
  f.adhesion_offset_u95_N = f.parameters[1].u95;
  f.converged = true;
  f.message = "linear least squares";
  finish_information(f, x.size(), 2, lf.residual_sd * lf.residual_sd * lf.dof());
  return f;
}

LoadFit fit_cos_family(const std::vector<LoadPoint>& d, LoadModel model, const LoadFitOptions& o) {
  LoadFit f;
  f.model = model;
  const bool free_alpha = model == LoadModel::cos;
  const double fixed_alpha = model == LoadModel::jkr ? 1.0 : 0.0;
  const std::size_t p = free_alpha ? 3 : 2;
  const std::size_t n = d.size();
  if (n < p + 1) {
    f.message = fmt::format("needs at least {} points, have {}", p + 1, n);
    return f;
  }
  double fs = 0.0, ls = 0.0, Lmin = std::numeric_limits<double>::infinity();
  for (const auto& q : d) {
    fs = std::max(fs, std::fabs(q.friction_N));
    ls = std::max(ls, std::fabs(q.load_N));
    Lmin = std::min(Lmin, q.load_N);
  }
  if (!(fs > 0.0) || !(ls > 0.0)) {
    f.message = "friction and load must not all be zero";
    return f;
  }
  // Lc must exceed -min(L) so that 1 + L/Lc >= 0 at every point.
  const double lc_lower = std::max(0.0, -Lmin / ls) * (1.0 + 1e-9) + 1e-9;
  // Start from the Amontons line: its intercept over the slope approximates Lc.
  double lc0 = 0.5;
  double f00 = 0.5;
  try {
    const auto a = fit_amontons(d);
    if (a.parameters[0].value > 0.0) {
      lc0 = std::max(a.adhesion_offset_N / ls, 0.05);
      f00 = std::max(a.parameters[0].value * a.adhesion_offset_N / fs, 0.01);
    }
  } catch (const Error&) {
  }
  lc0 = std::max(lc0, lc_lower * 1.5);
  std::array<double, 3> par{f00, lc0, 0.5};
  ceres::Problem problem;
  for (const auto& q : d) {
    auto* cost = free_alpha
                     ? static_cast<ceres::CostFunction*>(new ceres::AutoDiffCostFunction<CosResidual<true>, 1, 3>(
                           new CosResidual<true>{q.load_N / ls, q.friction_N / fs, fixed_alpha}))
                     : new ceres::AutoDiffCostFunction<CosResidual<false>, 1, 2>(
                           new CosResidual<false>{q.load_N / ls, q.friction_N / fs, fixed_alpha});
    problem.AddResidualBlock(cost, nullptr, par.data());
  }
  problem.SetParameterLowerBound(par.data(), 0, 0.0);
  problem.SetParameterLowerBound(par.data(), 1, lc_lower);
  if (free_alpha) {
    problem.SetParameterLowerBound(par.data(), 2, 0.0);
    problem.SetParameterUpperBound(par.data(), 2, 1.0);
  }
  const ceres::Solver::Options so = dense_solver_options({.function = 1e-14, .gradient = 1e-14, .parameter = 1e-12});
  ceres::Solver::Summary sum;
  ceres::Solve(so, &problem, &sum);
  f.converged = sum.IsSolutionUsable() && sum.termination_type == ceres::CONVERGENCE;
  f.message = sum.message;

  // Jacobian at the solution, by the same functor with Jets; covariance s^2 (J^T J)^-1.
  using J = ceres::Jet<double, 3>;
  Eigen::MatrixXd Jm(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(p));
  double ssr = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const J pj[3] = {J(par[0], 0), J(par[1], 1), J(par[2], 2)};
    J r;
    if (free_alpha) CosResidual<true>{d[i].load_N / ls, d[i].friction_N / fs, fixed_alpha}(pj, &r);
    else CosResidual<false>{d[i].load_N / ls, d[i].friction_N / fs, fixed_alpha}(pj, &r);
    ssr += r.a * r.a;
    for (std::size_t j = 0; j < p; ++j) Jm(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = r.v[static_cast<Eigen::Index>(j)];
  }
  const double dof = static_cast<double>(n - p);
  const double s2 = ssr / dof;
  Eigen::MatrixXd JtJ = Jm.transpose() * Jm;
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(JtJ);
  Eigen::MatrixXd cov = cod.pseudoInverse() * s2;
  if (cod.rank() < static_cast<Eigen::Index>(p)) {
    f.message += "; the parameters are not all identifiable (singular J^T J), uncertainties are lower bounds";
  }
  const double t = detail::t_quantile(0.95, dof);
  const double scales[3] = {fs, ls, 1.0};
  const char* names[3] = {"f0_N", "Lc_N", "alpha"};
  for (std::size_t j = 0; j < p; ++j) {
    const auto jj = static_cast<Eigen::Index>(j);
    f.parameters.push_back({names[j], par[j] * scales[j], t * std::sqrt(std::max(0.0, cov(jj, jj))) * scales[j]});
  }
  if (free_alpha && (par[2] <= 1e-9 || par[2] >= 1.0 - 1e-9)) {
    f.message += fmt::format("; alpha at its bound {:g}", par[2]);
  }
  f.adhesion_offset_N = par[1] * ls;
  f.adhesion_offset_u95_N = f.parameters[1].u95;
  // Interfacial shear strength tau = f0 / (pi a0^2) where the tip radius and modulus are
  // known (DMT: Lc = 2 pi W R; JKR: Lc = (3/2) pi W R), uncertainty through Jets of (f0, Lc).
  if (o.tip_radius_m && o.reduced_modulus_Pa && !free_alpha) {
    using J2 = ceres::Jet<double, 2>;
    const J2 f0(par[0] * fs, 0), Lc(par[1] * ls, 1);
    const J2 R(*o.tip_radius_m), Es(*o.reduced_modulus_Pa);
    const J2 a0 =
        model == LoadModel::dmt
            ? contact::dmt_contact_radius(
                  R, Es, contact::work_of_adhesion_from_pulloff(Lc, R, J2(contact::kDmtCoefficient)), J2(0.0))
            : contact::jkr_contact_radius(
                  R, Es, contact::work_of_adhesion_from_pulloff(Lc, R, J2(contact::kJkrCoefficient)), J2(0.0));
    const J2 tau = f0 / (contact::kPi * a0 * a0);
    // cov is in scaled parameters (value / scale): d tau / d scaled = d tau / d value * scale.
    const double gs0 = tau.v[0] * fs, gs1 = tau.v[1] * ls;
    const double var_s = gs0 * gs0 * cov(0, 0) + gs1 * gs1 * cov(1, 1) + 2.0 * gs0 * gs1 * cov(0, 1);
    f.parameters.push_back({"tau_Pa", tau.a, t * std::sqrt(std::max(0.0, var_s))});
  }
  finish_information(f, n, p, ssr * fs * fs);
  return f;
}

}  // namespace

LoadAnalysis fit_load_dependence(const std::vector<LoadPoint>& data, const LoadFitOptions& o) {
  o.validate();
  if (data.size() < 3) {
    throw InvalidArgument(fmt::format("friction load fit: need at least 3 (load, friction) points, found {}",
                                      data.size()));
  }
  LoadAnalysis a;
  double best_aic = std::numeric_limits<double>::infinity(), best_bic = best_aic;
  for (auto m : o.models) {
    LoadFit f = m == LoadModel::amontons ? fit_amontons(data) : fit_cos_family(data, m, o);
    if (f.converged && o.pulloff_N) {
      const double U = std::hypot(f.adhesion_offset_u95_N, o.pulloff_u95_N);
      f.agrees_with_pulloff = std::fabs(f.adhesion_offset_N - *o.pulloff_N) <= U;
    }
    if (f.converged && f.aic < best_aic) {
      best_aic = f.aic;
      a.preferred_aic = to_string(m);
    }
    if (f.converged && f.bic < best_bic) {
      best_bic = f.bic;
      a.preferred_bic = to_string(m);
    }
    a.fits.push_back(std::move(f));
  }
  return a;
}

}  // namespace afm::friction
