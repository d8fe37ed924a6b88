// Contact-mechanics fits of a force curve (afm/fit.hpp): one Ceres problem per model on the
// shared kernels of afm/contact.hpp and afm/forces.hpp; the covariance s^2 (J^T J)^-1 from
// the Jacobian of the same functor (ceres::Jet), s^2 = RSS / (n - p).
#include "afm/fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>
#include <ceres/ceres.h>
#include <fmt/format.h>

#include "afm/contact.hpp"
#include "afm/error.hpp"
#include "afm/stats.hpp"
#include "core/solver_options.hpp"
#include "internal.hpp"

namespace afm::fit {

namespace {

constexpr Model kAllModels[] = {Model::hertz, Model::sphere,      Model::cone, Model::pyramid,
                                Model::blunted_cone, Model::dmt, Model::jkr, Model::automatic,
                                Model::jkr_two_point, Model::md};

/// md's Maugis parameter: fixed, or lambda = 1.157 mu(W) from E*, W, R and D0 (in T, so that
/// the fit sees its dependence on E* and W).
template <class T>
T md_lambda_T(const Options& o, const T& E, const T& W) {
  if (o.maugis_lambda) return T(*o.maugis_lambda);
  const T D0(o.cutoff_m);
  return contact::maugis_parameter(forces::hamaker_from_work_of_adhesion(W, D0), T(o.radius_m.value_or(0.0)), E, D0);
}

/// The model force in T at indentation delta (E*, W in T; geometry in double).
template <class T>
T force_T(Model m, const Options& o, const T& E, const T& W, const T& delta) {
  const T R(o.radius_m.value_or(0.0)), angle(o.half_angle_rad.value_or(0.0));
  auto thick = [&](const T& f) {
    if (!o.thickness_m) return f;
    return f * contact::dimitriadis_factor(R, delta, *o.thickness_m, o.sample_poisson, o.bonded);
  };
  switch (m) {
    case Model::hertz: return thick(forces::hertz_force(E, R, delta));
    case Model::sphere: return thick(contact::sneddon_sphere_force(E, R, delta));
    case Model::cone: return contact::sneddon_cone_force(E, angle, delta);
    case Model::pyramid: return contact::bilodeau_pyramid_force(E, angle, delta);
    case Model::blunted_cone: return contact::briscoe_blunted_cone_force(E, R, angle, delta);
    case Model::dmt:
      // In contact only: the fitted retract samples end at the snap-off (delta = 0).
      return forces::hertz_force(E, R, delta) - 2.0 * forces::kPi * R * W;
    case Model::jkr:
    case Model::jkr_two_point: return contact::jkr_force(E, R, W, delta);
    case Model::md: return contact::md_force(E, R, W, md_lambda_T(o, E, W), delta);
    case Model::automatic: break;
  }
  return T(0.0);
}

/// Scaled parameters p = (ln(E*/E_s), (z_c - z_c0)/L, W/W_s); residuals (F_i - F(delta_i))/F_s.
struct Scales {
  double E = 1.0, L = 1.0, W = 1.0, F = 1.0, zc0 = 0.0;
};

/// The noise is on the deflection d, which enters both F = k d and delta = z - z_c - d: a
/// residual's standard deviation is sigma_d (k + S_i), S_i = dF/d(delta) the contact
/// stiffness there (effective variance, Orear 1982, Am. J. Phys. 50, 912). The weights
/// w_i = k / (k + S_i) make the weighted residuals deflection errors times k, of equal
/// variance (k sigma_d)^2, so that s^2 (J^T J)^-1 is the covariance.
struct Residuals {
  const std::vector<double>* z;
  const std::vector<double>* d;
  const std::vector<double>* w;
  double k;
  Model model;
  const Options* o;
  Scales s;
  template <class T>
  bool operator()(const T* const p, T* r) const {
    using std::exp;
    const T E = s.E * exp(p[0]);
    const T zc = s.zc0 + s.L * p[1];
    const T W = s.W * p[2];
    for (std::size_t i = 0; i < z->size(); ++i) {
      const T delta = ((*z)[i] - zc) - (*d)[i];
      r[i] = (k * (*d)[i] - force_T(model, *o, E, W, delta)) * ((*w)[i] / s.F);
    }
    return true;
  }
};

bool needs_radius(Model m) { return m != Model::cone && m != Model::pyramid; }
bool needs_angle(Model m) {
  return m == Model::cone || m == Model::pyramid || m == Model::blunted_cone;
}

void check_geometry(Model m, const Options& o) {
  if (needs_radius(m) && !o.radius_m)
    throw InvalidArgument(fmt::format("fit model {} needs the tip radius (--tip-radius or the file's tip radius)",
                                      to_string(m)));
  if (needs_angle(m) && !o.half_angle_rad)
    throw InvalidArgument(fmt::format("fit model {} needs the half-opening angle (--half-angle)", to_string(m)));
  if (o.thickness_m && m != Model::hertz && m != Model::sphere)
    throw InvalidArgument(fmt::format("--thickness (Dimitriadis) applies to hertz and sphere only, not {}",
                                      to_string(m)));
}

/// The samples of the branch in the fit range (by the initial contact point).
struct Selection {
  std::vector<double> z, d;
  double max_delta = 0.0;
};

Selection select_range(const BranchData& b, const Options& o) {
  const std::size_t n = std::min(b.z_m.size(), b.deflection_m.size());
  const std::size_t end = b.end_index ? std::min(n, *b.end_index + 1) : n;
  double fmax = 0.0;
  for (std::size_t i = 0; i < end; ++i) fmax = std::max(fmax, b.deflection_m[i]);
  auto in_contact_range = [&](std::size_t i, double delta) {
    if (o.max_indentation_m && delta > *o.max_indentation_m) return false;
    if (o.max_force_fraction && b.deflection_m[i] > *o.max_force_fraction * fmax) return false;
    return true;
  };
  Selection s;
  for (std::size_t i = 0; i < end; ++i) {
    const double delta = b.z_m[i] - b.contact_z_m - b.deflection_m[i];
    if ((delta > 0.0 || b.branch == Branch::retract) && in_contact_range(i, delta))
      s.max_delta = std::max(s.max_delta, delta);
  }
  // Approach: the contact part plus as much indentation-equivalent depth of baseline before
  // the contact point, so that a free contact point is determined from both sides.
  for (std::size_t i = 0; i < end; ++i) {
    const double delta = b.z_m[i] - b.contact_z_m - b.deflection_m[i];
    const bool keep = b.branch == Branch::retract ? in_contact_range(i, delta)
                                                  : (delta > 0.0 ? in_contact_range(i, delta)
                                                                 : delta >= -s.max_delta);
    if (!keep) continue;
    s.z.push_back(b.z_m[i]);
    s.d.push_back(b.deflection_m[i]);
  }
  return s;
}

/// Initial E* (and W): linear least squares of F on the unit-modulus shape at z_c0.
Scales initial_scales(Model m, const Options& o, const Selection& s, const BranchData& b) {
  Scales sc;
  sc.zc0 = b.contact_z_m;
  sc.L = s.max_delta > 0.0 ? s.max_delta : 1e-9;
  double fmin = 0.0, fabs_max = 0.0;
  for (double d : s.d) {
    fabs_max = std::max(fabs_max, std::fabs(b.spring_constant_N_per_m * d));
    fmin = std::min(fmin, b.spring_constant_N_per_m * d);
  }
  sc.F = fabs_max > 0.0 ? fabs_max : 1e-12;
  const double R = o.radius_m.value_or(1.0);
  // Start W from the pull-off, F = c pi R W; md: the middle of its 1.5..2 range.
  const double c = m == Model::jkr ? contact::kJkrCoefficient : m == Model::md ? 1.75 : contact::kDmtCoefficient;
  if (is_adhesive(m)) sc.W = std::max(-fmin, 1e-3 * sc.F) / (c * forces::kPi * R);
  const Model shape = is_adhesive(m) ? Model::hertz : m;
  double num = 0.0, den = 0.0;
  for (std::size_t i = 0; i < s.z.size(); ++i) {
    const double delta = s.z[i] - sc.zc0 - s.d[i];
    const double g = force_T(shape, o, 1.0, 0.0, delta);
    num += g * (b.spring_constant_N_per_m * s.d[i] - fmin);
    den += g * g;
  }
  sc.E = den > 0.0 && num > 0.0 ? num / den : 1e6;
  return sc;
}

struct Solved {
  double p[3] = {0.0, 0.0, 0.0};
  bool converged = false;
  double rss_scaled = 0.0;   ///< weighted
  double rss_plain_N2 = 0.0; ///< unweighted, N^2
  Eigen::MatrixXd jacobian;  ///< n x 3, scaled
  std::vector<double> weights;
  std::string message;
};

Solved solve_weighted(Model m, const Options& o, const Selection& s, const BranchData& b, const Scales& sc,
                      const std::vector<double>& w, const double* start) {
  Solved out;
  std::copy(start, start + 3, out.p);
  out.weights = w;
  const Residuals functor{&s.z, &s.d, &out.weights, b.spring_constant_N_per_m, m, &o, sc};
  ceres::Problem problem;
  auto* cost = new ceres::AutoDiffCostFunction<Residuals, ceres::DYNAMIC, 3>(
      new Residuals(functor), static_cast<int>(s.z.size()));
  problem.AddResidualBlock(cost, nullptr, out.p);
  std::vector<int> fixed;
  if (!o.contact_point_free) fixed.push_back(1);
  if (!is_adhesive(m)) fixed.push_back(2);
  if (!fixed.empty()) problem.SetManifold(out.p, new ceres::SubsetManifold(3, fixed));
  if (is_adhesive(m)) problem.SetParameterLowerBound(out.p, 2, 0.0);
  problem.SetParameterLowerBound(out.p, 0, -40.0);
  problem.SetParameterUpperBound(out.p, 0, 40.0);
  const ceres::Solver::Options so = dense_solver_options({.function = 1e-12, .gradient = 1e-14, .parameter = 1e-12});
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  out.converged = summary.IsSolutionUsable() && summary.termination_type == ceres::CONVERGENCE;
  out.message = summary.message;
  // Jacobian of the same functor in Jet at the solution.
  using J = ceres::Jet<double, 3>;
  const J pj[3] = {J(out.p[0], 0), J(out.p[1], 1), J(out.p[2], 2)};
  std::vector<J> r(s.z.size());
  functor(pj, r.data());
  out.jacobian.resize(static_cast<Eigen::Index>(r.size()), 3);
  for (std::size_t i = 0; i < r.size(); ++i) {
    out.rss_scaled += r[i].a * r[i].a;
    const double plain = r[i].a * sc.F / out.weights[i];
    out.rss_plain_N2 += plain * plain;
    for (int c = 0; c < 3; ++c) out.jacobian(static_cast<Eigen::Index>(i), c) = r[i].v[c];
  }
  return out;
}

/// w_i = k / (k + S_i) at the parameters p (S_i by a central difference of the model),
/// k + S_i kept above k/10 (beyond the JKR instability the lever has left).
std::vector<double> lever_weights(Model m, const Options& o, const Selection& s, double k, const Scales& sc,
                                  const double* p) {
  const double E = sc.E * std::exp(p[0]), zc = sc.zc0 + sc.L * p[1], W = sc.W * p[2];
  const double h = 1e-4 * sc.L;
  std::vector<double> w(s.z.size());
  for (std::size_t i = 0; i < w.size(); ++i) {
    const double delta = (s.z[i] - zc) - s.d[i];
    const double S = (force_T(m, o, E, W, delta + h) - force_T(m, o, E, W, delta - h)) / (2.0 * h);
    w[i] = k / std::max(k + S, 0.1 * k);
  }
  return w;
}

/// An unweighted fit, then one refit with the lever weights of its solution.
Solved solve(Model m, const Options& o, const Selection& s, const BranchData& b, const Scales& sc) {
  const double start[3] = {0.0, 0.0, is_adhesive(m) ? 1.0 : 0.0};
  const Solved first = solve_weighted(m, o, s, b, sc, std::vector<double>(s.z.size(), 1.0), start);
  return solve_weighted(m, o, s, b, sc, lever_weights(m, o, s, b.spring_constant_N_per_m, sc, first.p), first.p);
}

/// Standard uncertainties of the free scaled parameters (0 for fixed ones).
std::vector<double> parameter_sd(const Solved& sv, const std::vector<int>& free_cols, double s2) {
  Eigen::MatrixXd Jf(sv.jacobian.rows(), static_cast<Eigen::Index>(free_cols.size()));
  for (std::size_t c = 0; c < free_cols.size(); ++c) Jf.col(static_cast<Eigen::Index>(c)) = sv.jacobian.col(free_cols[c]);
  const Eigen::MatrixXd cov = s2 * (Jf.transpose() * Jf).completeOrthogonalDecomposition().pseudoInverse();
  std::vector<double> sd(3, 0.0);
  for (std::size_t c = 0; c < free_cols.size(); ++c)
    sd[static_cast<std::size_t>(free_cols[c])] = std::sqrt(std::max(0.0, cov(static_cast<Eigen::Index>(c), static_cast<Eigen::Index>(c))));
  return sd;
}

}  // namespace

void derived_quantities(Result& r, const Options& o) {
  const double Es = r.reduced_modulus_Pa.value, nu = o.sample_poisson;
  const double Ep = o.probe_youngs_modulus_Pa.value_or(std::numeric_limits<double>::infinity());
  const double E = forces::sample_modulus_from_reduced(Es, nu, Ep, o.probe_poisson);
  const double c = std::isinf(Ep) ? 0.0 : (1.0 - o.probe_poisson * o.probe_poisson) / Ep;
  const double dE = (1.0 - nu * nu) / (Es * Es * (1.0 / Es - c) * (1.0 / Es - c));
  r.youngs_modulus_Pa = {E, dE * r.reduced_modulus_Pa.u95};
  if (!(E > 0.0) || !std::isfinite(E))
    r.notes.push_back("the probe modulus is too low for this E*: the sample modulus is not defined");
  if (!r.work_of_adhesion_J_per_m2 || !r.radius_m) return;
  const double W = r.work_of_adhesion_J_per_m2->value;
  const double A = forces::hamaker_from_work_of_adhesion(W, o.cutoff_m);
  r.hamaker_from_work_J = Estimate{A, forces::hamaker_from_work_of_adhesion(r.work_of_adhesion_J_per_m2->u95, o.cutoff_m)};
  if (!(A > 0.0)) return;
  r.tabor_parameter = contact::tabor_parameter(A, *r.radius_m, Es, o.cutoff_m, contact::TaborConvention::thesis);
  r.maugis_lambda = contact::maugis_parameter(A, *r.radius_m, Es, o.cutoff_m);
  r.regime = std::string(contact::to_string(contact::regime_thesis_rule(*r.tabor_parameter)));
}

namespace {

Result fit_one(Model m, const BranchData& b, const Options& o, const Selection& s) {
  check_geometry(m, o);
  // Sneddon's sphere needs a < R; at delta = R the contact radius is already 0.83 R.
  if (m == Model::sphere && s.max_delta > *o.radius_m)
    throw InvalidArgument(fmt::format("fit model sphere: indentation {:.4g} nm exceeds the radius {:.4g} nm "
                                      "(Sneddon's sphere holds for a contact radius below R); use --max-indentation",
                                      s.max_delta / 1e-9, *o.radius_m / 1e-9));
  const Scales sc = initial_scales(m, o, s, b);
  const Solved sv = solve(m, o, s, b, sc);
  std::vector<int> free_cols{0};
  if (o.contact_point_free) free_cols.push_back(1);
  if (is_adhesive(m)) free_cols.push_back(2);
  const std::size_t n = s.z.size(), p = free_cols.size();
  Result r;
  r.model = m;
  r.branch = b.branch;
  r.converged = sv.converged;
  r.points = n;
  r.parameters = p;
  r.contact_point_free = o.contact_point_free;
  r.radius_m = o.radius_m;
  r.half_angle_rad = o.half_angle_rad;
  const double ndf = static_cast<double>(n - p);
  const double s2 = sv.rss_scaled / ndf;
  const std::vector<double> sd = parameter_sd(sv, free_cols, s2);
  const double t = stats::t_quantile_975(n - p);
  const double E = sc.E * std::exp(sv.p[0]);
  r.reduced_modulus_Pa = {E, t * E * sd[0]};
  r.contact_point_z_m = {sc.zc0 + sc.L * sv.p[1], t * sc.L * sd[1]};
  if (is_adhesive(m)) r.work_of_adhesion_J_per_m2 = Estimate{sc.W * sv.p[2], t * sc.W * sd[2]};
  r.rss_N2 = sv.rss_scaled * sc.F * sc.F;
  r.residual_rms_N = std::sqrt(sv.rss_plain_N2 / static_cast<double>(n));
  const double sigmaF = b.noise_m * b.spring_constant_N_per_m;
  if (sigmaF > 0.0) r.chi2_per_ndf = r.rss_N2 / (sigmaF * sigmaF * ndf);
  // -2 ln L of independent normal errors sigma / w_i, sigma^2 at its estimate RSS_w / n.
  double log_w = 0.0;
  for (double w : sv.weights) log_w += std::log(w);
  const double m2lnL = static_cast<double>(n) * std::log(std::max(r.rss_N2 / static_cast<double>(n), 1e-300)) - 2.0 * log_w;
  r.aic = m2lnL + 2.0 * static_cast<double>(p);
  r.bic = m2lnL + static_cast<double>(p) * std::log(static_cast<double>(n));
  auto [zlo, zhi] = std::minmax_element(s.z.begin(), s.z.end());
  r.fit_z_lo_m = *zlo;
  r.fit_z_hi_m = *zhi;
  for (std::size_t i = 0; i < n; ++i)
    r.max_indentation_m = std::max(r.max_indentation_m, s.z[i] - r.contact_point_z_m.value - s.d[i]);
  if (!sv.converged) r.notes.push_back("the fit did not converge: " + sv.message);
  derived_quantities(r, o);
  if (m == Model::md && o.maugis_lambda) {
    if (r.maugis_lambda)
      r.notes.push_back(fmt::format("md: lambda fixed at {:.4g}; the fitted E* and W with D0 give {:.4g}",
                                    *o.maugis_lambda, *r.maugis_lambda));
    r.maugis_lambda = *o.maugis_lambda;
  }
  return r;
}

std::vector<Model> auto_candidates(const Options& o, Branch branch) {
  std::vector<Model> c;
  if (branch == Branch::retract) {
    if (o.radius_m) c = {Model::dmt, Model::jkr, Model::md};
  } else {
    if (o.radius_m) c = {Model::hertz, Model::sphere};
    if (o.half_angle_rad) {
      c.push_back(Model::cone);
      c.push_back(Model::pyramid);
    }
    if (o.radius_m && o.half_angle_rad) c.push_back(Model::blunted_cone);
  }
  if (c.empty())
    throw InvalidArgument("--model auto needs the tip radius (--radius) and/or the half-opening angle (--half-angle)");
  return c;
}

Result fit_auto(const BranchData& b, const Options& o, const Selection& s) {
  std::vector<Result> fits;
  std::vector<Candidate> cands;
  for (Model m : auto_candidates(o, b.branch)) {
    try {
      fits.push_back(fit_one(m, b, o, s));
    } catch (const InvalidArgument& e) {  // a law that does not apply to this range
      fits.emplace_back();
      fits.back().model = m;
      fits.back().notes.push_back(e.what());
      const double inf = std::numeric_limits<double>::infinity();
      cands.push_back({m, false, inf, inf, inf, e.what()});
      continue;
    }
    const Result& f = fits.back();
    cands.push_back({m, f.converged, f.rss_N2, f.aic, f.bic, f.notes.empty() ? "" : f.notes.front()});
  }
  auto score = [&](const Candidate& c) { return o.criterion == Criterion::aic ? c.aic : c.bic; };
  // Candidates run from the simplest law; a later one must lower the criterion by more than
  // 2 to be chosen (less is "not worth more than a bare mention", Kass & Raftery 1995,
  // J. Am. Stat. Assoc. 90, 773), so that laws identical in the fitted range (a blunted
  // cone whose cap holds the whole contact is Hertz) keep the simpler one.
  constexpr double kMinImprovement = 2.0;
  std::size_t best = 0;
  for (std::size_t i = 1; i < cands.size(); ++i)
    if ((cands[i].converged && !cands[best].converged) ||
        (cands[i].converged == cands[best].converged && score(cands[i]) < score(cands[best]) - kMinImprovement))
      best = i;
  std::string reason = fmt::format("lowest {} on the same {} samples (a later model must improve it by > 2):",
                                   to_string(o.criterion), s.z.size());
  for (std::size_t i = 0; i < cands.size(); ++i)
    reason += !std::isfinite(score(cands[i]))
                  ? fmt::format(" {} (not applicable: {})", to_string(cands[i].model), cands[i].note)
                  : fmt::format(" {} {:.1f}{}{}", to_string(cands[i].model), score(cands[i]),
                                i == best ? " (chosen)" : fmt::format(" (+{:.1f})", score(cands[i]) - score(cands[best])),
                                cands[i].converged ? "" : " not converged");
  Result r = std::move(fits[best]);
  r.model_reason = reason;
  r.candidates = std::move(cands);
  return r;
}

}  // namespace

std::string_view to_string(Model m) {
  switch (m) {
    case Model::hertz: return "hertz";
    case Model::sphere: return "sphere";
    case Model::cone: return "cone";
    case Model::pyramid: return "pyramid";
    case Model::blunted_cone: return "blunted-cone";
    case Model::dmt: return "dmt";
    case Model::jkr: return "jkr";
    case Model::automatic: return "auto";
    case Model::jkr_two_point: return "jkr-two-point";
    case Model::md: return "md";
  }
  return "?";
}

Model parse_model(std::string_view text) {
  for (Model m : kAllModels)
    if (text == to_string(m)) return m;
  throw InvalidArgument(fmt::format("--model: unknown fit model '{}' (expected hertz, sphere, cone, pyramid, "
                                    "blunted-cone, dmt, jkr, md, jkr-two-point or auto)", text));
}

bool is_adhesive(Model m) {
  return m == Model::dmt || m == Model::jkr || m == Model::md || m == Model::jkr_two_point;
}

std::string_view to_string(Branch b) { return b == Branch::approach ? "approach" : "retract"; }

std::string_view to_string(Criterion c) { return c == Criterion::aic ? "AIC" : "BIC"; }

Criterion parse_criterion(std::string_view text) {
  if (text == "aic" || text == "AIC") return Criterion::aic;
  if (text == "bic" || text == "BIC") return Criterion::bic;
  throw InvalidArgument(fmt::format("--criterion: expected aic or bic, found '{}'", text));
}

void Options::validate() const {
  auto positive = [](const std::optional<double>& v, const char* what) {
    if (v && !(*v > 0.0 && std::isfinite(*v)))
      throw InvalidArgument(fmt::format("fit: {} must be > 0 and finite", what));
  };
  positive(radius_m, "the tip radius");
  positive(max_indentation_m, "the maximum indentation");
  positive(thickness_m, "the sample thickness");
  positive(probe_youngs_modulus_Pa, "the probe Young's modulus");
  if (half_angle_rad && !(*half_angle_rad > 0.0 && *half_angle_rad < forces::kPi / 2))
    throw InvalidArgument("fit: the half-opening angle must be in (0, 90) deg");
  if (max_force_fraction && !(*max_force_fraction > 0.0 && *max_force_fraction <= 1.0))
    throw InvalidArgument("fit: the force fraction must be in (0, 1]");
  if (!(sample_poisson > -1.0 && sample_poisson <= 0.5) || !(probe_poisson > -1.0 && probe_poisson <= 0.5))
    throw InvalidArgument("fit: a Poisson ratio must be in (-1, 0.5]");
  if (!(cutoff_m > 0.0)) throw InvalidArgument("fit: the cut-off distance D0 must be > 0");
  positive(maugis_lambda, "the Maugis parameter lambda");
}

std::vector<double> indentation_m(std::span<const double> z_m, std::span<const double> deflection_m,
                                  double contact_z_m) {
  std::vector<double> out(std::min(z_m.size(), deflection_m.size()));
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = (z_m[i] - contact_z_m) - deflection_m[i];
  return out;
}

double model_force_N(Model model, const Options& options, double reduced_modulus_Pa,
                     double work_of_adhesion_J_per_m2, double indentation) {
  return force_T(model, options, reduced_modulus_Pa, work_of_adhesion_J_per_m2, indentation);
}

Result fit_branch(const BranchData& data, const Options& o) {
  o.validate();
  if (!(data.spring_constant_N_per_m > 0.0)) throw InvalidArgument("fit: the spring constant must be > 0");
  if (o.model == Model::jkr_two_point) return jkr_two_point_result(data, o);
  const Selection s = select_range(data, o);
  const std::size_t p = 1 + (o.contact_point_free ? 1 : 0) + (is_adhesive(o.model) ? 1 : 0);
  if (s.z.size() < p + 3 || !(s.max_delta > 0.0))
    throw InvalidArgument(fmt::format("fit: {} samples in the fit range on the {} (at least {} in contact needed)",
                                      s.z.size(), to_string(data.branch), p + 3));
  if (o.model == Model::automatic) return fit_auto(data, o, s);
  return fit_one(o.model, data, o, s);
}

}  // namespace afm::fit
