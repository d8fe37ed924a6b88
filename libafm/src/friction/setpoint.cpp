// The Ruan-Bhushan set-point method (Ruan & Bhushan 1994, J. Tribol. 116, 378; thesis
// eqs. 2.6-2.9 and 3.11): linear-region search, the two regressions, mu and its GUM
// uncertainty with sensitivities from automatic differentiation (ceres::Jet), and the
// synthetic-series generator. docs/friction.md documents the criteria.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>

#include <ceres/jet.h>
#include <fmt/format.h>
#include <gsl/gsl_cdf.h>

#include "afm/error.hpp"
#include "afm/friction.hpp"
#include "friction/geometry_kernel.hpp"
#include "friction/stats.hpp"

namespace afm::friction {

namespace {

// u = U95 / 1.96: a `_u95` value is read as the expanded uncertainty of a normal
// distribution at 95 % coverage (JCGM 100, 6.2).
constexpr double kNormal95 = 1.959963984540054;

struct Group {
  double setpoint = 0.0;
  std::vector<std::size_t> rows;
  double N0 = 0.0, dN = 0.0;
};

// p-value of linearity of y(x) over the readings of groups [begin, end): the lack-of-fit
// F test with the replicate (pure) error (Draper & Smith, Applied Regression Analysis,
// 3rd ed., sec. 2.1); without replicates, the t test of a quadratic term.
double linearity_p_value(const std::vector<Group>& g, std::size_t begin, std::size_t end,
                         const std::vector<double>& x_all, const std::vector<double>& y_all) {
  std::vector<double> x, y;
  double sspe = 0.0;
  std::size_t n = 0;
  for (std::size_t i = begin; i < end; ++i) {
    double m = 0.0;
    for (auto r : g[i].rows) m += y_all[r];
    m /= static_cast<double>(g[i].rows.size());
    for (auto r : g[i].rows) {
      x.push_back(x_all[r]);
      y.push_back(y_all[r]);
      sspe += (y_all[r] - m) * (y_all[r] - m);
      ++n;
    }
  }
  const std::size_t m = end - begin;
  const double dof_pe = static_cast<double>(n - m);
  const auto f = detail::fit_line(x, y);
  if (dof_pe >= 1.0 && sspe > 0.0) {
    const double ssr = f.residual_sd * f.residual_sd * f.dof();
    const double sslof = std::max(0.0, ssr - sspe);
    const double dof_lof = static_cast<double>(m) - 2.0;
    if (dof_lof < 1.0) return 1.0;
    const double F = (sslof / dof_lof) / (sspe / dof_pe);
    return detail::f_upper_tail(F, dof_lof, dof_pe);
  }
  if (n < 4) return 1.0;
  const double t = detail::quadratic_term_t(x, y);
  if (std::isinf(t)) return 0.0;
  return 2.0 * gsl_cdf_tdist_Q(std::fabs(t), static_cast<double>(n) - 3.0);
}

// p-value of the lowest-load group [begin] against the straight line through the readings
// of the groups above it, (begin, end): a two-sided t test of the group mean's residual
// from the extrapolated line, with the prediction variance s^2 (1/n_i + 1/N + (x_i -
// mean x)^2 / Sxx) and N - 2 degrees of freedom (Draper & Smith, sec. 3.3). Near the
// adhesion regime the friction rises faster than the line, so the first set-points miss it.
double end_point_p_value(const std::vector<Group>& g, std::size_t begin, std::size_t end,
                         const std::vector<double>& x_all, const std::vector<double>& y_all) {
  std::vector<double> x, y;
  for (std::size_t i = begin + 1; i < end; ++i) {
    for (auto r : g[i].rows) {
      x.push_back(x_all[r]);
      y.push_back(y_all[r]);
    }
  }
  const auto f = detail::fit_line(x, y);
  if (!(f.dof() > 0.0) || !(f.residual_sd > 0.0)) return 1.0;
  double mx = 0.0;
  for (double v : x) mx += v;
  mx /= static_cast<double>(x.size());
  double sxx = 0.0;
  for (double v : x) sxx += (v - mx) * (v - mx);
  double ybar = 0.0;
  for (auto r : g[begin].rows) ybar += y_all[r];
  const double ni = static_cast<double>(g[begin].rows.size());
  ybar /= ni;
  const double xi = g[begin].setpoint;
  const double pred = f.intercept + f.slope * xi;
  const double se = f.residual_sd *
                    std::sqrt(1.0 / ni + 1.0 / static_cast<double>(x.size()) + (xi - mx) * (xi - mx) / sxx);
  return 2.0 * gsl_cdf_tdist_Q(std::fabs(ybar - pred) / se, f.dof());
}

// mu over the groups [begin, end) and the variance of its slope part (delta method on
// mu = r b_dH / b_H0, r the fixed unit and geometry factor): what changes between two
// candidate linear ranges. The type-B terms are the same for every range and cancel in a
// difference.
struct RangeMu {
  double mu = 0.0, var_slopes = 0.0;
  bool ok = false;
};

RangeMu range_mu(const std::vector<Group>& g, std::size_t begin, std::size_t end,
                 const std::vector<double>& x_all, const std::vector<double>& h0_all,
                 const std::vector<double>& dh_all, double r) {
  std::vector<double> xs, yh, yd;
  for (std::size_t i = begin; i < end; ++i) {
    for (auto row : g[i].rows) {
      xs.push_back(x_all[row]);
      yh.push_back(h0_all[row]);
      yd.push_back(dh_all[row]);
    }
  }
  RangeMu out;
  const LineFit fh = detail::fit_line(xs, yh);
  const LineFit fd = detail::fit_line(xs, yd);
  if (!(fh.slope != 0.0) || !(fh.dof() > 0.0)) return out;
  const double cov = detail::slope_covariance(xs, yh, fh, yd, fd);
  out.mu = r * fd.slope / fh.slope;
  const double gh = -out.mu / fh.slope, gd = r / fh.slope;
  out.var_slopes = std::max(0.0, gh * gh * fh.slope_se * fh.slope_se + gd * gd * fd.slope_se * fd.slope_se +
                                     2.0 * gh * gd * cov);
  out.ok = std::isfinite(out.mu) && std::isfinite(out.var_slopes);
  return out;
}

// Variance of mu from the choice of the linear range's low end (the set-points nearest
// the adhesion regime, where friction rises faster than linearly and the end-point test
// has little power against a mild curvature). Each admissible narrower range [b, end),
// b > begin, keeping at least half of the chosen set-points and at least 3, gives mu_b
// (the spread over the admissible ranges, issue 15 item 11); under a straight line the
// difference mu_b - mu has variance V_b - V (nested least-squares fits: the narrower
// estimate is the wider plus independent noise), so (mu_b - mu)^2 - (V_b - V) estimates
// the squared bias of the chosen range. The largest such estimate is the range-choice
// variance; it is 0 when every difference is within its noise.
double range_choice_variance(const std::vector<Group>& g, std::size_t begin, std::size_t end,
                             const std::vector<double>& x_all, const std::vector<double>& h0_all,
                             const std::vector<double>& dh_all, double r) {
  const RangeMu chosen = range_mu(g, begin, end, x_all, h0_all, dh_all, r);
  if (!chosen.ok) return 0.0;
  double var = 0.0;
  for (std::size_t b = begin + 1; end - b >= 3 && 2 * (b - begin) <= end - begin; ++b) {
    const RangeMu alt = range_mu(g, b, end, x_all, h0_all, dh_all, r);
    if (!alt.ok) break;
    const double d = alt.mu - chosen.mu;
    var = std::max(var, d * d - std::max(0.0, alt.var_slopes - chosen.var_slopes));
  }
  return var;
}

std::string setpoint_label(double v, const SetpointSeries& s) {
  return fmt::format("{:g} {}", v / s.setpoint_unit_factor, s.setpoint_unit);
}

}  // namespace

void SetpointOptions::validate() const {
  if (!(lack_of_fit_alpha > 0.0 && lack_of_fit_alpha < 0.5)) {
    throw InvalidArgument(fmt::format(
        "SetpointOptions::lack_of_fit_alpha = {:g}. Violated constraint: 0 < alpha < 0.5",
        lack_of_fit_alpha));
  }
  if (linear_range && !(linear_range->first < linear_range->second)) {
    throw InvalidArgument(fmt::format(
        "--linear-range: {:g},{:g}. Violated constraint: lo < hi", linear_range->first,
        linear_range->second));
  }
}

namespace {

/// The readings' set-points, raw H0 and dH1 + dH2, and the loads N0 = k H0, dN (SI).
struct Readings {
  std::vector<double> x, h0, dh, N0, dN;
};

Readings readings_of(const SetpointSeries& s, double scale_H0, double scale_dH) {
  const double k = s.spring_constant_N_per_m;
  const std::size_t n_all = s.readings.size();
  Readings r{std::vector<double>(n_all), std::vector<double>(n_all), std::vector<double>(n_all),
             std::vector<double>(n_all), std::vector<double>(n_all)};
  for (std::size_t i = 0; i < n_all; ++i) {
    r.x[i] = s.readings[i].setpoint;
    r.h0[i] = s.readings[i].H0;
    r.dh[i] = s.readings[i].dH_sum;
    r.N0[i] = k * scale_H0 * r.h0[i];
    r.dN[i] = k * scale_dH * r.dh[i];
  }
  return r;
}

/// Readings grouped by set-point (equal within `tol`, 1e-9 of the set-point span), in
/// ascending load: the adhesion side first.
struct Grouping {
  std::vector<Group> groups;
  double tol = 0.0;
};

Grouping group_by_setpoint(const Readings& rd) {
  const auto& x = rd.x;
  const std::size_t n_all = x.size();
  std::vector<std::size_t> order(n_all);
  for (std::size_t i = 0; i < n_all; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return x[a] < x[b]; });
  const double span = x[order.back()] - x[order.front()];
  Grouping out;
  out.tol = std::max(std::fabs(span), std::fabs(x[order.back()])) * 1e-9;
  auto& groups = out.groups;
  for (auto i : order) {
    if (groups.empty() || std::fabs(x[i] - groups.back().setpoint) > out.tol) {
      groups.push_back(Group{x[i], {}, 0.0, 0.0});
    }
    groups.back().rows.push_back(i);
  }
  if (groups.size() < 3) {
    throw InvalidArgument(fmt::format(
        "friction setpoint: need at least 3 distinct set-points for the regressions, found {} "
        "({} readings)",
        groups.size(), n_all));
  }
  for (auto& g : groups) {
    for (auto r : g.rows) {
      g.N0 += rd.N0[r];
      g.dN += rd.dN[r];
    }
    g.N0 /= static_cast<double>(g.rows.size());
    g.dN /= static_cast<double>(g.rows.size());
  }
  std::stable_sort(groups.begin(), groups.end(), [](const Group& a, const Group& b) { return a.N0 < b.N0; });
  return out;
}

/// The linear region: groups [begin, end), and each group's regime.
struct LinearRange {
  std::size_t begin = 0, end = 0;
  std::vector<std::string> regime;
};

/// --linear-range: the groups whose set-point lies in it (contiguous in load, at least 3).
LinearRange given_range(const Grouping& gr, const SetpointSeries& s, const SetpointOptions& o,
                        SetpointResult& res) {
  const auto& groups = gr.groups;
  LinearRange r{0, groups.size(), std::vector<std::string>(groups.size())};
  res.range_method = "--linear-range";
  const double lo = o.linear_range->first * s.setpoint_unit_factor;
  const double hi = o.linear_range->second * s.setpoint_unit_factor;
  std::vector<std::size_t> inside;
  for (std::size_t i = 0; i < groups.size(); ++i) {
    const bool in = groups[i].setpoint >= lo - gr.tol && groups[i].setpoint <= hi + gr.tol;
    r.regime[i] = in ? "linear" : "outside --linear-range";
    if (in) inside.push_back(i);
  }
  if (inside.size() < 3) {
    throw InvalidArgument(fmt::format(
        "friction setpoint: --linear-range {:g},{:g} holds {} set-point{}; need at least 3",
        o.linear_range->first, o.linear_range->second, inside.size(), inside.size() == 1 ? "" : "s"));
  }
  r.begin = inside.front();
  r.end = inside.back() + 1;
  if (r.end - r.begin != inside.size()) {
    throw InvalidArgument("friction setpoint: the set-points in --linear-range are not contiguous in load");
  }
  for (std::size_t i = r.begin; i < r.end; ++i) {
    if (groups[i].N0 <= 0.0) {
      res.warnings.push_back("set-point " + setpoint_label(groups[i].setpoint, s) +
                             " in --linear-range has a non-positive normal load (adhesion regime)");
    }
  }
  return r;
}

/// Automatic: N0 > 0, then the lowest-load set-point dropped while it misses the line
/// through the others (docs/friction.md).
LinearRange auto_range(const std::vector<Group>& groups, const Readings& rd, const SetpointOptions& o,
                       SetpointResult& res) {
  LinearRange r{0, groups.size(), std::vector<std::string>(groups.size())};
  res.range_method = fmt::format("auto: N0 > 0, then the lowest-load set-point dropped while it misses "
                                 "the line through the others (t test, alpha {:g})", o.lack_of_fit_alpha);
  while (r.begin < groups.size() && groups[r.begin].N0 <= 0.0) {
    r.regime[r.begin] = "adhesion (N0 <= 0)";
    ++r.begin;
  }
  const std::size_t positive = groups.size() - r.begin;
  if (positive == 0) {
    throw InvalidArgument(fmt::format(
        "friction setpoint: all {} set-points are in the adhesion regime (normal load "
        "N0 = k H0 <= 0 at every set-point); the method needs set-points with a positive load",
        groups.size()));
  }
  if (positive < 3) {
    throw InvalidArgument(fmt::format(
        "friction setpoint: only {} set-point{} outside the adhesion regime (N0 > 0); need at least 3",
        positive, positive == 1 ? " is" : "s are"));
  }
  while (r.end - r.begin > 3 && end_point_p_value(groups, r.begin, r.end, rd.x, rd.dN) < o.lack_of_fit_alpha) {
    r.regime[r.begin] = "near-adhesion nonlinear";
    ++r.begin;
  }
  if (linearity_p_value(groups, r.begin, r.end, rd.x, rd.dN) < o.lack_of_fit_alpha) {
    res.warnings.push_back("dN1 + dN2 is not linear over the set-points used (lack-of-fit F test "
                           "at the same alpha); mu is a slope over a curved range");
  }
  for (std::size_t i = r.begin; i < r.end; ++i) r.regime[i] = "linear";
  return r;
}

/// The two regressions over the readings of the linear region (raw units).
struct Regressions {
  LineFit h0, dh;
  double cov_b = 0.0;  ///< covariance of the two slopes
  double lo = 0.0, hi = 0.0;  ///< set-point range used
};

Regressions regress(const std::vector<Group>& groups, const LinearRange& r, const Readings& rd) {
  std::vector<double> xs, ys_h0, ys_dh;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t i = r.begin; i < r.end; ++i) {
    lo = std::min(lo, groups[i].setpoint);
    hi = std::max(hi, groups[i].setpoint);
    for (auto row : groups[i].rows) {
      xs.push_back(rd.x[row]);
      ys_h0.push_back(rd.h0[row]);
      ys_dh.push_back(rd.dh[row]);
    }
  }
  Regressions f{detail::fit_line(xs, ys_h0), detail::fit_line(xs, ys_dh), 0.0, lo, hi};
  if (!(f.h0.slope != 0.0)) {
    throw InvalidArgument("friction setpoint: H0 does not change with the set-point (slope 0); "
                          "d setpoint / d N0 is undefined");
  }
  f.cov_b = detail::slope_covariance(xs, ys_h0, f.h0, ys_dh, f.dh);
  return f;
}

enum { kBH0, kBdH, kK, kZs, kLc, kHt, kTh, kInputs };

/// mu, its gradient over the 7 inputs (forward-mode automatic differentiation, ceres::Jet)
/// and the inputs' values and standard uncertainties.
struct MuInputs {
  std::array<double, kInputs> value{}, u{}, grad{};
  double mu = 0.0;
};

MuInputs mu_and_gradient(const SetpointSeries& s, const Regressions& f, double zs) {
  using J = ceres::Jet<double, kInputs>;
  MuInputs m;
  m.value = {f.h0.slope, f.dh.slope, s.spring_constant_N_per_m, zs,
             s.geometry.cantilever_length_m, s.geometry.tip_height_m, s.geometry.cantilever_angle_rad};
  std::array<J, kInputs> v;
  for (int i = 0; i < kInputs; ++i) v[static_cast<std::size_t>(i)] = J(m.value[static_cast<std::size_t>(i)], i);
  const J sH0 = s.H0_in_volts ? v[kZs] : J(1.0);
  const J sdH = s.dH_in_volts ? v[kZs] : J(1.0);
  const J mu = detail::ruan_bhushan_mu(v[kBH0], v[kBdH], v[kK], sH0, sdH, v[kLc], v[kHt], v[kTh]);
  m.mu = mu.a;
  for (int i = 0; i < kInputs; ++i) m.grad[static_cast<std::size_t>(i)] = mu.v[i];
  // Covariance of the inputs: the slopes' 2x2 block from the fits, the rest independent.
  m.u = {f.h0.slope_se,
         f.dh.slope_se,
         s.spring_constant_u95_N_per_m / kNormal95,
         (s.H0_in_volts || s.dH_in_volts) ? s.z_sensitivity_u95_m_per_V / kNormal95 : 0.0,
         s.geometry.cantilever_length_u95_m / kNormal95,
         s.geometry.tip_height_u95_m / kNormal95,
         s.geometry.cantilever_angle_u95_rad / kNormal95};
  return m;
}

/// The uncertainty budget: one term per input, the range choice, the slopes' covariance.
void add_budget(const SetpointSeries& s, const MuInputs& m, double cov_b, double var, double var_range,
                SetpointResult& res) {
  const auto& g = m.grad;
  const char* names[kInputs] = {"slope H0 (raw)", "slope dH1+dH2 (raw)", "spring constant",
                                "z sensitivity", "cantilever length", "tip height", "cantilever angle"};
  for (std::size_t i = 0; i < kInputs; ++i) {
    if (i == kZs && !(s.H0_in_volts || s.dH_in_volts)) continue;
    UncertaintyTerm t;
    t.name = names[i];
    t.value = m.value[i];
    t.standard_uncertainty = m.u[i];
    t.sensitivity = g[i];
    const double c = g[i] * g[i] * t.standard_uncertainty * t.standard_uncertainty;
    t.variance_share = var > 0.0 ? c / var : 0.0;
    res.budget.push_back(t);
  }
  if (var_range > 0.0) {
    UncertaintyTerm t;
    t.name = "linear-range choice";
    t.value = res.mu;
    t.standard_uncertainty = std::sqrt(var_range);
    t.sensitivity = 1.0;
    t.variance_share = var_range / var;
    res.budget.push_back(t);
  }
  if (cov_b != 0.0 && var > 0.0) {
    UncertaintyTerm t;
    t.name = "slopes covariance";
    t.value = cov_b;
    t.variance_share = 2.0 * g[kBH0] * g[kBdH] * cov_b / var;
    res.budget.push_back(t);
  }
}

/// mu with its combined standard uncertainty (GUM, JCGM 100), effective degrees of
/// freedom, 95 % interval and budget.
void propagate(const SetpointSeries& s, const SetpointOptions& o, const Grouping& gr, const LinearRange& r,
               const Readings& rd, const Regressions& f, double scale_H0, double scale_dH,
               SetpointResult& res) {
  const MuInputs m = mu_and_gradient(s, f, s.z_sensitivity_m_per_V.value_or(1.0));
  const auto& g = m.grad;
  const auto& u = m.u;
  const double var_slopes = g[kBH0] * g[kBH0] * u[kBH0] * u[kBH0] +
                            g[kBdH] * g[kBdH] * u[kBdH] * u[kBdH] +
                            2.0 * g[kBH0] * g[kBdH] * f.cov_b;
  double var = std::max(0.0, var_slopes);
  for (std::size_t i = kK; i <= kTh; ++i) var += g[i] * g[i] * u[i] * u[i];
  // The automatic range is itself uncertain near the adhesion regime (issue 15, item 11).
  const double var_range =
      o.linear_range ? 0.0
                     : range_choice_variance(gr.groups, r.begin, r.end, rd.x, rd.h0, rd.dh,
                                             (scale_dH / scale_H0) * detail::ruan_bhushan_geometry_factor(
                                                                         m.value[kLc], m.value[kHt], m.value[kTh]));
  var += var_range;
  const double uc = std::sqrt(var);
  // Welch-Satterthwaite (JCGM 100, G.4): the slope term has n - 2 degrees of freedom, the
  // type-B terms infinitely many.
  const double dof_s = f.h0.dof();
  double nu = std::numeric_limits<double>::infinity();
  // The range-choice term is a squared bias estimated from one difference of two slopes,
  // (mu_b - mu)^2 - (V_b - V): a variance from one squared deviation, 1 degree of freedom
  // (JCGM 100, G.4.2; the nested alternatives are nearly the same comparison). Counted as
  // infinitely many, the interval covered the true mu 92.9 % of the time on the
  // (N + F_adh)^(2/3) series (tests/friction/setpoint_range_test.cpp); with 1, 96.1 %.
  constexpr double kRangeChoiceDof = 1.0;
  if (var_slopes > 0.0 && dof_s > 0.0)
    nu = var * var / (var_slopes * var_slopes / dof_s + var_range * var_range / kRangeChoiceDof);
  if (!(dof_s > 0.0)) {
    throw InvalidArgument("friction setpoint: the linear region has only 2 readings; no degrees of "
                          "freedom are left for the slope uncertainty");
  }
  const double k = s.spring_constant_N_per_m;
  res.mu = m.mu;
  res.standard_uncertainty = uc;
  res.effective_dof = nu;
  res.coverage_factor = detail::t_quantile(0.95, nu);
  res.u95 = res.coverage_factor * uc;
  res.slope_N0 = k * scale_H0 * f.h0.slope;
  res.slope_dN = k * scale_dH * f.dh.slope;
  res.slope_N0_se = std::fabs(k * scale_H0) * f.h0.slope_se;
  res.slope_dN_se = std::fabs(k * scale_dH) * f.dh.slope_se;
  res.slopes_correlation = (f.h0.slope_se > 0.0 && f.dh.slope_se > 0.0)
                               ? f.cov_b / (f.h0.slope_se * f.dh.slope_se) : 0.0;
  res.linear_range = {f.lo / s.setpoint_unit_factor, f.hi / s.setpoint_unit_factor};
  add_budget(s, m, f.cov_b, var, var_range, res);
}

/// One result row per set-point: loads, friction, used or why not.
void add_groups(const SetpointSeries& s, const std::vector<Group>& groups, const LinearRange& r,
                SetpointResult& res) {
  for (std::size_t i = 0; i < groups.size(); ++i) {
    SetpointGroup sg;
    sg.setpoint = groups[i].setpoint / s.setpoint_unit_factor;
    sg.readings = groups[i].rows.size();
    sg.N0_mean_N = groups[i].N0;
    sg.dN_mean_N = groups[i].dN;
    sg.friction_mean_N = groups[i].dN * res.geometry_factor;
    sg.used = i >= r.begin && i < r.end;
    sg.regime = r.regime[i];
    if (sg.used) res.points_used += sg.readings;
    else res.points_excluded += sg.readings;
    if (!sg.used && r.regime[i] != "outside --linear-range") res.adhesion_setpoints.push_back(sg.setpoint);
    res.groups.push_back(sg);
  }
  std::sort(res.adhesion_setpoints.begin(), res.adhesion_setpoints.end());
}

}  // namespace

SetpointResult analyze_setpoints(const SetpointSeries& s, const SetpointOptions& o) {
  s.validate();
  o.validate();
  const double zs = s.z_sensitivity_m_per_V.value_or(1.0);
  const double scale_H0 = s.H0_in_volts ? zs : 1.0;
  const double scale_dH = s.dH_in_volts ? zs : 1.0;
  const Readings rd = readings_of(s, scale_H0, scale_dH);
  const Grouping gr = group_by_setpoint(rd);

  SetpointResult res;
  res.warnings = s.warnings;
  res.geometry_factor = geometry_factor(s.geometry);
  const LinearRange r = o.linear_range ? given_range(gr, s, o, res) : auto_range(gr.groups, rd, o, res);
  const Regressions f = regress(gr.groups, r, rd);
  propagate(s, o, gr, r, rd, f, scale_H0, scale_dH, res);
  add_groups(s, gr.groups, r, res);
  if (!(res.mu > 0.0)) {
    res.warnings.push_back("mu is not positive: dN1 + dN2 falls as the load rises; check the sign "
                           "convention of dH1 and dH2 (both corrections positive)");
  }
  return res;
}

// ---------------------------------------------------------------------------------------
// Generator

namespace {

// Box-Muller on mt19937_64 (whose output the C++ standard fixes), so a seed gives the same
// series with every standard library.
class Normal {
 public:
  explicit Normal(unsigned long long seed) : rng_(seed) {}
  double operator()() {
    if (have_) {
      have_ = false;
      return spare_;
    }
    double u1 = 0.0;
    do {
      u1 = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
    } while (u1 <= 0.0);
    const double u2 = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * 3.14159265358979323846 * u2);
    have_ = true;
    return r * std::cos(2.0 * 3.14159265358979323846 * u2);
  }

 private:
  std::mt19937_64 rng_;
  bool have_ = false;
  double spare_ = 0.0;
};

double round_to(double v, double q) { return std::round(v / q) * q; }

}  // namespace

SetpointSeries generate_setpoint_series(const SetpointGeneratorOptions& o, unsigned long long seed) {
  o.geometry.validate();
  if (!(o.mu > 0.0) || !(o.spring_constant_N_per_m > 0.0) || !(o.z_sensitivity_m_per_V > 0.0) ||
      o.setpoints < 3 || o.readings_per_setpoint < 1 || !(o.nonlinear_span_V > 0.0) ||
      !(o.adhesion_V >= 0.0)) {
    throw InvalidArgument("friction generator: need mu > 0, k > 0, z sensitivity > 0, >= 3 set-points, "
                          ">= 1 reading each, nonlinear span > 0, adhesion >= 0");
  }
  Normal z(seed);
  auto draw = [&](double nominal, double u95) { return nominal + z() * u95 / kNormal95; };
  // The truth behind the nominal values written to the file.
  const double k_t = draw(o.spring_constant_N_per_m, o.spring_constant_u95_N_per_m);
  const double zs_t = draw(o.z_sensitivity_m_per_V, o.z_sensitivity_u95_m_per_V);
  const double Lc_t = draw(o.geometry.cantilever_length_m, o.geometry.cantilever_length_u95_m);
  const double ht_t = draw(o.geometry.tip_height_m, o.geometry.tip_height_u95_m);
  const double th_t = draw(o.geometry.cantilever_angle_rad, o.geometry.cantilever_angle_u95_rad);
  const double G_t = detail::ruan_bhushan_geometry_factor(Lc_t, ht_t, th_t);

  SetpointSeries s;
  s.source = fmt::format("generated (mu {:g}, seed {})", o.mu, seed);
  s.spring_constant_N_per_m = o.spring_constant_N_per_m;
  s.spring_constant_u95_N_per_m = o.spring_constant_u95_N_per_m;
  s.z_sensitivity_m_per_V = o.z_sensitivity_m_per_V;
  s.z_sensitivity_u95_m_per_V = o.z_sensitivity_u95_m_per_V;
  s.geometry = o.geometry;
  s.probe = o.probe;
  s.sample = o.sample;
  s.environment = o.environment;
  // Friction against the load above pull-off, x = (H0 + adhesion) in volts of deflection:
  // f = mu x + E0 [1 - (1 - x/xt)^3] for x < xt, mu x + E0 beyond, E0 = c mu xt. The rise
  // is (1 + 3c) mu steep at pull-off and joins the Amontons line smoothly (C2) at xt.
  const double xt = o.nonlinear_span_V;
  const double E0 = o.nonlinear_excess * o.mu * xt;
  for (std::size_t i = 0; i < o.setpoints; ++i) {
    const double sp = round_to(o.setpoint_first_V + static_cast<double>(i) * o.setpoint_step_V, 1e-9);
    const double H0_true = o.deflection_per_setpoint * sp;
    const double xv = std::max(0.0, H0_true + o.adhesion_V);
    double f_V = o.mu * xv + E0;
    if (xv < xt) f_V = o.mu * xv + E0 * (1.0 - std::pow(1.0 - xv / xt, 3));
    // friction as a force, then dN1 + dN2 = f / G (eq. 2.7) and dH = dN / k (eq. 2.6).
    const double f_N = f_V * zs_t * k_t;
    const double dH_sum_V = f_N / G_t / k_t / zs_t;
    for (std::size_t r = 0; r < o.readings_per_setpoint; ++r) {
      SetpointReading rd;
      rd.setpoint = sp;
      rd.H0 = round_to(H0_true + z() * o.H0_noise_V, 1e-7);
      const double d1 = round_to(0.55 * dH_sum_V + z() * o.dH_noise_V, 1e-8);
      const double d2 = round_to(0.45 * dH_sum_V + z() * o.dH_noise_V, 1e-8);
      rd.dH1 = d1;
      rd.dH2 = d2;
      rd.dH_sum = d1 + d2;
      s.readings.push_back(rd);
    }
  }
  return s;
}

std::vector<LoadPoint> generate_load_series(const LoadGeneratorOptions& o, unsigned long long seed) {
  if (o.points < 2 || !(o.load_max_N > o.load_min_N) || !(o.load_min_N >= -o.Lc_N) || !(o.noise_N >= 0.0)) {
    throw InvalidArgument("friction load generator: need >= 2 points, load_max > load_min >= -Lc, noise >= 0");
  }
  Normal z(seed);
  std::vector<LoadPoint> out;
  for (std::size_t i = 0; i < o.points; ++i) {
    const double L = o.load_min_N + (o.load_max_N - o.load_min_N) * static_cast<double>(i) /
                                        static_cast<double>(o.points - 1);
    out.push_back({L, cos_friction_N(o.f0_N, o.Lc_N, o.alpha, L) + z() * o.noise_N});
  }
  return out;
}

std::vector<ShearPoint> generate_direct_shear(const ShearGeneratorOptions& o, unsigned long long seed) {
  if (o.normal_stress_Pa.size() < 2 || o.replicates < 1 || !(o.noise_Pa >= 0.0)) {
    throw InvalidArgument("friction shear generator: need >= 2 normal stresses, >= 1 replicate, noise >= 0");
  }
  Normal z(seed);
  std::vector<ShearPoint> out;
  for (double sn : o.normal_stress_Pa) {
    for (std::size_t r = 0; r < o.replicates; ++r) {
      out.push_back({sn, o.cohesion_Pa + o.mu * sn + z() * o.noise_Pa});
    }
  }
  return out;
}

}  // namespace afm::friction
