// Hamaker constant from pull-off with GUM (autodiff sensitivities) and Monte Carlo.
#include "afm/hamaker.hpp"
#include "contact/hamaker_internal.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <span>
#include <string_view>

#include <ceres/jet.h>
#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/forces.hpp"

namespace afm::contact {

namespace {

constexpr int kMaxInputs = 5;
using Jet = ceres::Jet<double, kMaxInputs>;

// The measurand, one template for double (Monte Carlo) and Jet (GUM sensitivities).
// x = (D0, deflection, k, R) or, from_force, (D0, F, R).
template <class T>
T hamaker_measurand(Model model, bool from_force, const T* x, double effective_modulus_Pa) {
  const T& d0 = x[0];
  const T force = from_force ? x[1] : x[1] * x[2];  // F = k delta (thesis eq. 3.1)
  const T& radius = from_force ? x[2] : x[3];
  switch (model) {
    case Model::dmt:
      return hamaker_from_pulloff_force(force, radius, d0, T(kDmtCoefficient));
    case Model::jkr:
      return hamaker_from_pulloff_force(force, radius, d0, T(kJkrCoefficient));
    case Model::maugis_dugdale:
      return hamaker_maugis_dugdale(force, radius, d0, T(effective_modulus_Pa));
  }
  return T(0.0);
}

// Value and gradient of f at x by forward-mode automatic differentiation.
template <class F>
double autodiff(const F& f, std::span<const double> x, std::span<double> gradient) {
  if (x.size() > static_cast<std::size_t>(kMaxInputs) || gradient.size() != x.size()) {
    throw InvalidArgument("autodiff: too many inputs or gradient size mismatch");
  }
  std::array<Jet, kMaxInputs> xs{};
  for (std::size_t i = 0; i < x.size(); ++i) xs[i] = Jet(x[i], static_cast<int>(i));
  const Jet y = f(xs.data());
  for (std::size_t i = 0; i < x.size(); ++i) gradient[i] = y.v[static_cast<int>(i)];
  return y.a;
}

std::string si(double v, const char* unit) { return fmt::format("{:.6g} {}", v, unit); }

void require_positive(double v, const char* field, const char* unit) {
  if (!(v > 0.0) || !std::isfinite(v)) {
    throw InvalidArgument(fmt::format("HamakerRequest::{} = {}. Violated constraint: {} > 0",
                                      field, si(v, unit), field));
  }
}
void require_nonnegative(double v, const char* field, const char* unit) {
  if (!(v >= 0.0) || !std::isfinite(v)) {
    throw InvalidArgument(fmt::format("HamakerRequest::{} = {}. Violated constraint: {} >= 0",
                                      field, si(v, unit), field));
  }
}

}  // namespace

ModelChoice parse_model_choice(std::string_view t) {
  if (t == "auto") return ModelChoice::automatic;
  switch (parse_model(t)) {
    case Model::dmt: return ModelChoice::dmt;
    case Model::jkr: return ModelChoice::jkr;
    case Model::maugis_dugdale: return ModelChoice::maugis_dugdale;
  }
  return ModelChoice::dmt;
}

RegimeRule parse_regime_rule(std::string_view t) {
  if (t == "thesis") return RegimeRule::thesis;
  if (t == "map" || t == "johnson-greenwood") return RegimeRule::johnson_greenwood;
  throw InvalidArgument("regime rule: expected thesis or map, found '" + std::string(t) + "'");
}

std::string_view to_string(RegimeRule r) {
  return r == RegimeRule::thesis ? "thesis" : "johnson-greenwood";
}

void ElasticPair::validate() const {
  auto modulus = [](double e, const char* name) {
    if (!(e > 0.0) || !std::isfinite(e)) {
      throw InvalidArgument(fmt::format(
          "ElasticPair::{} = {} Pa. Violated constraint: 0 < {} < infinity", name, e, name));
    }
  };
  auto poisson = [](double nu, const char* name) {
    if (!(nu > -1.0 && nu < 0.5)) {
      throw InvalidArgument(fmt::format(
          "ElasticPair::{} = {}. Violated constraint: -1 < {} < 0.5 (isotropic solid)", name,
          nu, name));
    }
  };
  modulus(E1_Pa, "E1");
  poisson(nu1, "nu1");
  modulus(E2_Pa, "E2");
  poisson(nu2, "nu2");
}

double ElasticPair::effective_modulus_Pa() const {
  return forces::effective_modulus(E1_Pa, nu1, E2_Pa, nu2);
}

void HamakerRequest::validate() const {
  const bool has_deflection = deflection_m.has_value() || spring_constant_N_per_m.has_value();
  if (force_N && has_deflection) {
    throw InvalidArgument(
        "HamakerRequest: give either the force or the deflection with the spring constant, "
        "not both");
  }
  if (force_N) {
    require_positive(*force_N, "force_N", "N");
    require_nonnegative(force_u_N, "force_u_N", "N");
  } else {
    if (!deflection_m) throw InvalidArgument("HamakerRequest: the pull-off deflection (or force) is missing");
    if (!spring_constant_N_per_m)
      throw InvalidArgument("HamakerRequest: the spring constant is missing (needed with a deflection)");
    require_positive(*deflection_m, "deflection_m", "m");
    require_nonnegative(deflection_u_m, "deflection_u_m", "m");
    require_positive(*spring_constant_N_per_m, "spring_constant_N_per_m", "N/m");
    require_nonnegative(spring_constant_u_N_per_m, "spring_constant_u_N_per_m", "N/m");
  }
  require_positive(radius_m, "radius_m", "m");
  require_nonnegative(radius_u_m, "radius_u_m", "m");
  require_positive(cutoff_m, "cutoff_m", "m");
  require_nonnegative(cutoff_u_rel, "cutoff_u_rel", "");
  if (medium_reference_J) {
    require_positive(*medium_reference_J, "medium_reference_J", "J");
    require_nonnegative(medium_reference_u_J, "medium_reference_u_J", "J");
  }
  if (elastic) elastic->validate();
  if ((model == ModelChoice::maugis_dugdale || model == ModelChoice::automatic) && !elastic) {
    throw InvalidArgument(std::string("HamakerRequest: model ") +
                          (model == ModelChoice::automatic ? "auto" : "md") +
                          " needs the elastic constants E1, nu1, E2, nu2 (the Tabor / Maugis "
                          "parameter depends on them)");
  }
  if (monte_carlo) mc.validate();
}

double hamaker_value_and_gradient(Model model, bool from_force, std::span<const double> x,
                                  std::span<double> gradient, double effective_modulus_Pa) {
  if (x.size() != (from_force ? 3u : 4u)) {
    throw InvalidArgument(fmt::format("hamaker measurand: expected {} inputs, found {}",
                                      from_force ? 3 : 4, x.size()));
  }
  return autodiff([&](const Jet* xs) { return hamaker_measurand(model, from_force, xs, effective_modulus_Pa); },
                  x, gradient);
}

PropagatedValue combining_relation(double a132_J, double a132_u_J, double reference_J,
                                   double reference_u_J) {
  if (!(a132_J > 0.0) || !(reference_J > 0.0)) {
    throw InvalidArgument(fmt::format(
        "combining relation: A132 = {:.4g} J, A_ref = {:.4g} J. Violated constraint: both > 0",
        a132_J, reference_J));
  }
  std::vector<uncertainty::Input> in{{"A132", a132_J, a132_u_J, "J"},
                                     {"A_ref", reference_J, reference_u_J, "J"}};
  const std::array<double, 2> x{a132_J, reference_J};
  std::array<double, 2> g{};
  // Thesis eq. 3.9: A132 = sqrt(A_ref A131) => A131 = A132^2 / A_ref.
  const double v = autodiff([](const Jet* xs) { return xs[0] * xs[0] / xs[1]; }, x, g);
  PropagatedValue p;
  p.value = v;
  p.gum = uncertainty::propagate_gum(v, g, in);
  return p;
}

HamakerResult estimate_hamaker(const HamakerRequest& q) {
  q.validate();
  using uncertainty::make_input;
  HamakerResult r;
  r.stated = q.stated;
  const bool from_force = q.force_N.has_value();
  auto add = [&](const char* name, double v, double u, const char* unit, const char* what) {
    if (u > v) {
      r.warnings.push_back(fmt::format(
          "{}: the uncertainty {} exceeds the value {} (the first-order result is not "
          "meaningful; see the Monte Carlo interval)", what, si(u, unit), si(v, unit)));
    }
    if (u == 0.0) {
      // A measured input is never exact: an uncertainty of 0 is one nobody stated.
      r.warnings.push_back(fmt::format("{}: no uncertainty stated (taken as 0), so the 95 % "
                                       "interval leaves it out", what));
    }
    r.inputs.push_back(make_input(name, v, u, q.stated, unit));
  };
  add("D0", q.cutoff_m, q.cutoff_u_rel * q.cutoff_m, "m", "cut-off distance D0");
  if (from_force) {
    add("F", *q.force_N, q.force_u_N, "N", "pull-off force");
  } else {
    add("deflection", *q.deflection_m, q.deflection_u_m, "m", "pull-off deflection");
    add("k", *q.spring_constant_N_per_m, q.spring_constant_u_N_per_m, "N/m", "spring constant");
  }
  add("R", q.radius_m, q.radius_u_m, "m", "radius");
  r.pulloff_force_N = from_force ? *q.force_N : *q.deflection_m * *q.spring_constant_N_per_m;

  const double estar = q.elastic ? q.elastic->effective_modulus_Pa() : 0.0;
  const double a_dmt = hamaker_from_pulloff_force(r.pulloff_force_N, q.radius_m, q.cutoff_m,
                                                  kDmtCoefficient);
  switch (q.model) {
    case ModelChoice::dmt:
      r.model = Model::dmt;
      r.model_reason = "DMT as requested";
      break;
    case ModelChoice::jkr:
      r.model = Model::jkr;
      r.model_reason = "JKR as requested";
      break;
    case ModelChoice::maugis_dugdale:
      r.model = Model::maugis_dugdale;
      r.model_reason = "Maugis-Dugdale as requested";
      break;
    case ModelChoice::automatic: {
      if (q.rule == RegimeRule::thesis) {
        const double mu = tabor_parameter(a_dmt, q.radius_m, estar, q.cutoff_m, TaborConvention::thesis);
        const Regime g = regime_thesis_rule(mu);
        r.model = g == Regime::dmt ? Model::dmt : g == Regime::jkr ? Model::jkr : Model::maugis_dugdale;
        r.model_reason = fmt::format(
            "auto: Tabor parameter mu_T = {:.3f} (thesis convention, at the DMT estimate A = "
            "{:.4g}e-20 J, R = {:.4g} nm, E* = {:.4g} GPa) {}: {} (thesis rule: mu_T < 1 DMT, "
            "> 5 JKR)",
            mu, a_dmt / 1e-20, q.radius_m / 1e-9, estar / 1e9,
            g == Regime::dmt ? "< 1" : g == Regime::jkr ? "> 5" : "between 1 and 5",
            g == Regime::dmt ? "DMT" : g == Regime::jkr ? "JKR" : "Maugis-Dugdale");
      } else {
        const double lambda = maugis_parameter(a_dmt, q.radius_m, estar, q.cutoff_m);
        const Regime g = regime_johnson_greenwood(lambda);
        r.model = g == Regime::dmt ? Model::dmt : g == Regime::jkr ? Model::jkr : Model::maugis_dugdale;
        r.model_reason = fmt::format(
            "auto: Maugis parameter lambda = {:.3f} (at the DMT estimate A = {:.4g}e-20 J) {}: {} "
            "(Johnson-Greenwood map: lambda < 0.1 DMT, > 5 JKR)",
            lambda, a_dmt / 1e-20,
            g == Regime::dmt ? "< 0.1" : g == Regime::jkr ? "> 5" : "between 0.1 and 5",
            g == Regime::dmt ? "DMT" : g == Regime::jkr ? "JKR" : "Maugis-Dugdale");
      }
      break;
    }
  }

  std::vector<double> x;
  for (const auto& in : r.inputs) x.push_back(in.value);
  std::vector<double> grad(x.size());
  const double a = hamaker_value_and_gradient(r.model, from_force, x, grad, estar);
  const std::vector<double> corr = uncertainty::correlation_matrix(r.inputs, q.correlations);
  const bool correlated = !q.correlations.empty();
  r.hamaker.value = a;
  r.hamaker.gum = uncertainty::propagate_gum(a, grad, r.inputs,
                                             correlated ? std::span<const double>(corr)
                                                        : std::span<const double>());
  r.coefficient = 12.0 * q.cutoff_m * q.cutoff_m * r.pulloff_force_N / (a * q.radius_m);
  const Model model = r.model;
  auto model_fn = [model, from_force, estar](std::span<const double> xs) {
    return hamaker_measurand(model, from_force, xs.data(), estar);
  };
  if (q.monte_carlo) {
    r.hamaker.mc = uncertainty::propagate_monte_carlo(
        r.inputs, model_fn, q.mc, correlated ? std::span<const double>(corr) : std::span<const double>(),
        &r.hamaker.gum);
  }

  if (q.medium_reference_J) {
    // A131 = A132(x)^2 / A_ref (eq. 3.9), propagated from the raw inputs plus A_ref.
    std::vector<uncertainty::Input> in2 = r.inputs;
    in2.push_back(make_input("A_ref", *q.medium_reference_J, q.medium_reference_u_J, q.stated, "J"));
    std::vector<double> x2 = x;
    x2.push_back(*q.medium_reference_J);
    std::vector<double> g2(x2.size());
    const std::size_t n = x.size();
    const double v = autodiff(
        [&](const Jet* xs) {
          const Jet a132 = hamaker_measurand(model, from_force, xs, estar);
          return a132 * a132 / xs[n];
        },
        x2, g2);
    std::vector<double> corr2;
    if (correlated) {
      corr2.assign((n + 1) * (n + 1), 0.0);
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = 0; j < n; ++j) corr2[i * (n + 1) + j] = corr[i * n + j];
      corr2[(n + 1) * (n + 1) - 1] = 1.0;
    }
    PropagatedValue p;
    p.value = v;
    p.gum = uncertainty::propagate_gum(v, g2, in2, corr2);
    if (q.monte_carlo) {
      auto fn2 = [model, from_force, estar, n](std::span<const double> xs) {
        const double a132 = hamaker_measurand(model, from_force, xs.data(), estar);
        return a132 * a132 / xs[n];
      };
      p.mc = uncertainty::propagate_monte_carlo(in2, fn2, q.mc, corr2, &p.gum);
    }
    r.combined = std::move(p);
  }

  if (q.elastic) {
    r.tabor = tabor_parameter(a, q.radius_m, estar, q.cutoff_m, TaborConvention::thesis);
    r.tabor_work_of_adhesion =
        tabor_parameter(a, q.radius_m, estar, q.cutoff_m, TaborConvention::work_of_adhesion);
    r.maugis_lambda = maugis_parameter(a, q.radius_m, estar, q.cutoff_m);
    r.regime_thesis = regime_thesis_rule(*r.tabor);
    r.regime_map = regime_johnson_greenwood(*r.maugis_lambda);
  }
  return r;
}

std::vector<PulloffGroup> split_populations(const std::vector<PulloffGroup>& groups) {
  std::vector<PulloffGroup> out;
  for (const auto& g : groups) {
    if (g.populations.size() < 2) {
      out.push_back(g);
      continue;
    }
    for (const auto& p : g.populations) {
      PulloffGroup row = g;
      row.populations.clear();
      row.population = p.label;
      row.n = p.n;
      row.mean_deflection_m = p.mean_deflection_m;
      row.ci95_deflection_m = p.ci95_deflection_m;
      row.mean_force_N.reset();
      row.ci95_force_N.reset();
      row.single_curve = p.n == 1;
      row.curve_noise_m.reset();
      out.push_back(std::move(row));
    }
  }
  return out;
}

}  // namespace afm::contact
