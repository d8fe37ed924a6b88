// Quasi-static simulator (afm/simulate.hpp): cantilever equilibrium at each piezo
// position, stable-branch tracking by a descent search from the previous solution.
#include "afm/simulate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <fmt/format.h>

#include "afm/contact.hpp"
#include "afm/error.hpp"

namespace afm::sim {

namespace {

template <class... Ts>
struct overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
overloaded(Ts...) -> overloaded<Ts...>;

[[noreturn]] void violated(const char* field, double value, const char* rule) {
  throw InvalidArgument(fmt::format("SimulationParameters::{} = {}. Violated constraint: {}", field, value, rule));
}

/// The parameters and effects resolved into flat numbers once per curve.
struct Model {
  double k_eff = 0;
  double R = 0;
  double hamaker = 0, d_in = 0, d_out = 0;
  double vdw_radius = 0;    // radius in the vdW law (f R for the radius-fraction model)
  double asperity = 0;      // bracket asperity radius (0 = smooth)
  bool rigid = true;
  double contact_k = 0;
  bool hertz = false;
  double e_star = 0;
  // JKR contact (ContactLaw::jkr): work of adhesion W = A / (12 pi D0^2) and the least JKR
  // depth (negative: the neck the retract holds before the jump; contact::jkr_depth at
  // contact::jkr_min_depth_radius).
  bool jkr = false;
  double jkr_w = 0, jkr_a_min = 0, jkr_min_depth = 0;
  struct Edl {
    double debye, psi1, psi2, eps_r;
    bool constant_charge;
    bool linear_superposition;
    double temperature_K;
    double lsa_contact_N = 0.0;  // linear superposition: the force at D = 0 (its e^(-kappa D) factor is 1)
  };
  std::vector<Edl> edl;
  std::vector<Capillary> capillary;
  bool drag = false;
  HydrodynamicDrag drag_params;
  VirtualDeflection virtual_deflection;
  ThermalDrift drift;
};

Model resolve(const SimulationParameters& p, std::span<const Effect> effects) {
  Model m;
  m.k_eff = p.effective_stiffness();
  m.R = p.tip_radius_m;
  m.hamaker = p.hamaker_J;
  m.d_in = p.cutoff_distance_m;
  m.d_out = p.outer_cutoff_m;
  m.vdw_radius = p.tip_radius_m;
  m.rigid = p.contact_stiffness_N_per_m == 0.0;
  m.contact_k = p.contact_stiffness_N_per_m;
  for (const auto& e : effects) {
    std::visit(overloaded{
                   [&](const Asperity& a) {
                     if (a.model == RoughnessModel::radius_fraction) {
                       m.vdw_radius = forces::contact_radius_fraction_radius(a.fraction, p.tip_radius_m);
                       m.asperity = 0;
                     } else {
                       m.asperity = a.radius_m ? *a.radius_m : a.fraction * p.tip_radius_m;
                     }
                   },
                   [&](const DoubleLayer& d) {
                     m.edl.push_back({d.debye_length(), d.tip_potential_V, d.sample_potential_V,
                                      d.relative_permittivity, d.constant_charge, d.linear_superposition,
                                      d.temperature_K});
                     if (d.linear_superposition)  // the tanh factors once, not at every gap
                       m.edl.back().lsa_contact_N = forces::double_layer_linear_superposition_force(
                           p.tip_radius_m, 0.0, d.debye_length(), d.tip_potential_V, d.sample_potential_V,
                           d.relative_permittivity, d.temperature_K);
                   },
                   [&](const Capillary& c) { m.capillary.push_back(c); },
                   [&](const ContactCompliance& c) {
                     m.hertz = true;
                     m.rigid = false;
                     m.e_star = c.reduced_modulus_Pa;
                     m.jkr = c.law == ContactLaw::jkr;
                   },
                   [&](const HydrodynamicDrag& d) {
                     m.drag = true;
                     m.drag_params = d;
                   },
                   [&](const VirtualDeflection& v) { m.virtual_deflection = v; },
                   [&](const ThermalDrift& t) { m.drift = t; },
               },
               e);
  }
  if (m.jkr) {
    m.jkr_w = forces::work_of_adhesion(m.hamaker, m.d_in);
    m.jkr_a_min = contact::jkr_min_depth_radius(m.e_star, m.R, m.jkr_w);
    m.jkr_min_depth = contact::jkr_depth(m.e_star, m.R, m.jkr_w, m.jkr_a_min);
  }
  return m;
}

// JKR force at depth delta on the stable branch (a above the least-depth radius a_min):
// the kernels contact::jkr_depth and contact::jkr_force_at_radius, with the contact radius
// found by Newton from the right (the depth is convex and increasing in a above a_min, so
// Newton from a point past the root descends onto it monotonically in a few steps; the
// bisection of contact::jkr_force costs ~50 depth evaluations at every force evaluation).
double jkr_contact_force(const Model& m, double delta) {
  const double E = m.e_star, R = m.R, W = m.jkr_w;
  auto g = [&](double a) { return contact::jkr_depth(E, R, W, a) - delta; };
  auto dg = [&](double a) { return 2.0 * a / R - 0.5 * std::sqrt(2.0 * forces::kPi * W / (E * a)); };
  if (g(m.jkr_a_min) >= 0.0) return contact::jkr_force_at_radius(E, R, W, m.jkr_a_min);
  double a = 2.0 * m.jkr_a_min + std::sqrt(R * std::fabs(delta));
  while (g(a) < 0.0) a *= 2.0;
  for (int it = 0; it < 100; ++it) {
    const double step = g(a) / dg(a);
    if (!(step > 1e-15 * a)) break;  // converged (or rounding at the root)
    a = std::max(a - step, m.jkr_a_min);
  }
  return contact::jkr_force_at_radius(E, R, W, a);
}

// The tip-sample force at gap D (overlap D < 0). `retract`: the JKR neck (contact while
// the depth -D is above the least JKR depth) exists on the retract only; the approach makes
// contact at D = 0 (Johnson, Kendall & Roberts 1971; the hysteresis of Johnson 1985 ch. 5.5).
double force(const Model& m, double D, bool retract = false) {
  const bool jkr_contact = m.jkr && (D < 0.0 || (retract && -D >= m.jkr_min_depth));
  double F = jkr_contact ? jkr_contact_force(m, -D)
                         : forces::mfix_vdw_sphere_wall_force(m.hamaker, m.vdw_radius, D, m.d_in, m.d_out, m.asperity);
  if (D < 0.0 && !m.rigid && !jkr_contact) {
    F += m.hertz ? forces::hertz_force(m.e_star, m.R, -D) : m.contact_k * (-D);
  }
  for (const auto& e : m.edl) {
    // The double layer is evaluated no closer than the contact distance D0.
    const double De = std::max(D, m.d_in);
    F += e.linear_superposition ? e.lsa_contact_N * std::exp(-De / e.debye)
         : e.constant_charge
             ? forces::double_layer_constant_charge_force(m.R, De, e.debye, e.psi1, e.psi2, e.eps_r)
             : forces::double_layer_constant_potential_force(m.R, De, e.debye, e.psi1, e.psi2, e.eps_r);
  }
  for (const auto& c : m.capillary) {
    switch (c.form) {
      case CapillaryForm::constant_volume:
        F += forces::capillary_bridge_force(m.R, D, c.surface_tension_N_per_m, c.contact_angle_rad, c.volume_m3);
        break;
      case CapillaryForm::kelvin:
        F += forces::capillary_kelvin_force(m.R, D, c.surface_tension_N_per_m, c.contact_angle_rad, c.kelvin_radius_m);
        break;
      case CapillaryForm::linear: F += forces::capillary_linear_force(D, c.amplitude_N, c.range_m); break;
      case CapillaryForm::exponential: F += forces::capillary_exponential_force(D, c.amplitude_N, c.range_m); break;
    }
  }
  return F;
}

/// Most attractive force over non-overlapping gaps (for the automatic retract range).
double max_attraction(const Model& m) {
  double fmin = std::min(0.0, force(m, 0.0));
  if (m.jkr) fmin = std::min(fmin, force(m, -m.jkr_min_depth, true));
  const double lo = m.d_in * 0.5, hi = std::max(std::min(m.d_out, 1e-5), m.d_in * 2);
  const int n = 400;
  for (int i = 0; i <= n; ++i) {
    const double D = lo * std::pow(hi / lo, double(i) / n);
    fmin = std::min(fmin, force(m, D));
  }
  return -fmin;
}

double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace

double DoubleLayer::debye_length() const {
  if (debye_length_m) return *debye_length_m;
  if (ionic_strength_mol_per_L) return forces::debye_length_m(*ionic_strength_mol_per_L);
  throw InvalidArgument("DoubleLayer: give debye_length_m or ionic_strength_mol_per_L");
}

const char* to_string(ContactLaw l) { return l == ContactLaw::jkr ? "jkr" : "dmt"; }

const char* to_string(CapillaryForm f) {
  switch (f) {
    case CapillaryForm::constant_volume: return "constant_volume";
    case CapillaryForm::kelvin: return "kelvin";
    case CapillaryForm::linear: return "linear";
    case CapillaryForm::exponential: return "exponential";
  }
  return "?";
}

double Capillary::rupture_distance() const {
  switch (form) {
    case CapillaryForm::constant_volume: return forces::capillary_rupture_distance(volume_m3, contact_angle_rad);
    case CapillaryForm::kelvin: return 2.0 * kelvin_radius_m * std::cos(contact_angle_rad);
    case CapillaryForm::linear: return range_m;
    case CapillaryForm::exponential: return 30.0 * range_m;
  }
  return 0.0;
}

const std::vector<std::string>& effect_names() {
  static const std::vector<std::string> names = {"asperity",           "double_layer",      "capillary",
                                                 "contact_compliance", "hydrodynamic_drag", "virtual_deflection",
                                                 "thermal_drift"};
  static_assert(std::variant_size_v<Effect> == 7, "one name per Effect alternative");
  return names;
}

const char* effect_name(const Effect& e) { return effect_names()[e.index()].c_str(); }

double SimulationParameters::effective_stiffness() const {
  if (series_stiffness_N_per_m == 0.0) return spring_constant_N_per_m;
  return 1.0 / (1.0 / spring_constant_N_per_m + 1.0 / series_stiffness_N_per_m);
}

void SimulationParameters::validate(std::span<const Effect> effects) const {
  auto positive = [](const char* f, double v) {
    if (!(v > 0.0) || !std::isfinite(v)) violated(f, v, fmt::format("{} > 0 and finite", f).c_str());
  };
  auto non_negative = [](const char* f, double v) {
    if (!(v >= 0.0) || !std::isfinite(v)) violated(f, v, fmt::format("{} >= 0 and finite", f).c_str());
  };
  positive("spring_constant_N_per_m", spring_constant_N_per_m);
  positive("tip_radius_m", tip_radius_m);
  non_negative("hamaker_J", hamaker_J);
  positive("cutoff_distance_m", cutoff_distance_m);
  positive("speed_m_per_s", speed_m_per_s);
  if (retract_speed_m_per_s) positive("retract_speed_m_per_s", *retract_speed_m_per_s);
  non_negative("start_gap_m", start_gap_m);
  non_negative("press_travel_m", press_travel_m);
  if (retract_beyond_m) non_negative("retract_beyond_m", *retract_beyond_m);
  non_negative("min_retract_beyond_m", min_retract_beyond_m);
  non_negative("contact_stiffness_N_per_m", contact_stiffness_N_per_m);
  non_negative("series_stiffness_N_per_m", series_stiffness_N_per_m);
  non_negative("noise_m", noise_m);
  if (!std::isfinite(baseline_offset_m)) violated("baseline_offset_m", baseline_offset_m, "finite");
  if (!(outer_cutoff_m > cutoff_distance_m))
    throw InvalidArgument(fmt::format(
        "SimulationParameters::outer_cutoff_m = {} and cutoff_distance_m = {}. Violated constraint: "
        "outer_cutoff_m > cutoff_distance_m",
        outer_cutoff_m, cutoff_distance_m));
  if (points < 20 || points > 10'000'000)
    violated("points", double(points), "20 <= points <= 1e7");
  if (start_gap_m + press_travel_m <= 0.0)
    violated("press_travel_m", press_travel_m, "start_gap_m + press_travel_m > 0");
  int n_asperity = 0, n_compliance = 0, n_drag = 0;
  for (const auto& e : effects) {
    std::visit(overloaded{
                   [&](const Asperity& a) {
                     ++n_asperity;
                     if (a.radius_m && !(*a.radius_m >= 0.0))
                       throw InvalidArgument(fmt::format("asperity.radius_m = {}. Violated constraint: >= 0", *a.radius_m));
                     if (a.radius_m && a.model == RoughnessModel::radius_fraction)
                       throw InvalidArgument("asperity.radius_m and asperity.model = radius_fraction: the radius-fraction model takes asperity.fraction only");
                     if (!(a.fraction > 0.0 && a.fraction <= 1.0))
                       throw InvalidArgument(fmt::format("asperity.fraction = {}. Violated constraint: 0 < fraction <= 1", a.fraction));
                   },
                   [&](const DoubleLayer& d) {
                     const double l = d.debye_length();
                     if (!(l > 0.0) || !std::isfinite(l))
                       throw InvalidArgument(fmt::format("double_layer: Debye length = {} m. Violated constraint: > 0", l));
                     if (!(d.relative_permittivity > 0.0))
                       throw InvalidArgument(fmt::format("double_layer.relative_permittivity = {}. Violated constraint: > 0", d.relative_permittivity));
                     if (d.linear_superposition && !(d.temperature_K > 0.0 && std::isfinite(d.temperature_K)))
                       throw InvalidArgument(fmt::format("double_layer.temperature_K = {}. Violated constraint: > 0", d.temperature_K));
                   },
                   [&](const Capillary& c) {
                     if (c.form != CapillaryForm::constant_volume &&
                         !(c.kelvin_radius_m > 0.0 && c.amplitude_N >= 0.0 && c.range_m > 0.0 &&
                           std::isfinite(c.kelvin_radius_m + c.amplitude_N + c.range_m)))
                       throw InvalidArgument(fmt::format("capillary.kelvin_radius_m = {}, amplitude_N = {}, range_m = {}. "
                                                         "Violated constraint: kelvin_radius_m > 0, amplitude_N >= 0, range_m > 0",
                                                         c.kelvin_radius_m, c.amplitude_N, c.range_m));
                     if (!(c.volume_m3 > 0.0) || !(c.surface_tension_N_per_m >= 0.0))
                       throw InvalidArgument(fmt::format("capillary.volume_m3 = {}, capillary.surface_tension_N_per_m = {}. Violated constraint: volume > 0, surface tension >= 0",
                                                         c.volume_m3, c.surface_tension_N_per_m));
                   },
                   [&](const ContactCompliance& c) {
                     ++n_compliance;
                     if (!(c.reduced_modulus_Pa > 0.0))
                       throw InvalidArgument(fmt::format("contact_compliance.reduced_modulus_Pa = {}. Violated constraint: > 0", c.reduced_modulus_Pa));
                   },
                   [&](const HydrodynamicDrag& d) {
                     ++n_drag;
                     if (!(d.wall_offset_m >= 0.0 && std::isfinite(d.wall_offset_m)))
                       throw InvalidArgument(fmt::format("hydrodynamic_drag.wall_offset_m = {}. Violated constraint: >= 0", d.wall_offset_m));
                     if (d.wall_radius_m && !(*d.wall_radius_m > 0.0 && std::isfinite(*d.wall_radius_m)))
                       throw InvalidArgument(fmt::format("hydrodynamic_drag.wall_radius_m = {}. Violated constraint: > 0", *d.wall_radius_m));
                     if (!(d.viscosity_Pa_s >= 0.0) || !(d.drag_coefficient >= 0.0))
                       throw InvalidArgument(fmt::format("hydrodynamic_drag.viscosity_Pa_s = {}, drag_coefficient = {}. Violated constraint: both >= 0",
                                                         d.viscosity_Pa_s, d.drag_coefficient));
                   },
                   [&](const VirtualDeflection& v) {
                     if (v.amplitude_m != 0.0 && !(v.period_m > 0.0))
                       throw InvalidArgument(fmt::format("virtual_deflection.period_m = {} with amplitude_m = {}. Violated constraint: period > 0", v.period_m, v.amplitude_m));
                   },
                   [&](const ThermalDrift& t) {
                     if (t.settling_amplitude_m != 0.0 && !(t.settling_time_s > 0.0 && std::isfinite(t.settling_time_s)))
                       throw InvalidArgument(fmt::format("thermal_drift.settling_time_s = {} with settling_amplitude_m = {}. "
                                                         "Violated constraint: settling time > 0",
                                                         t.settling_time_s, t.settling_amplitude_m));
                   },
               },
               e);
  }
  if (n_asperity > 1) throw InvalidArgument("effects: asperity given more than once");
  if (n_compliance > 1) throw InvalidArgument("effects: contact_compliance given more than once");
  if (n_drag > 1) throw InvalidArgument("effects: hydrodynamic_drag given more than once");
}

double surface_force(const SimulationParameters& p, std::span<const Effect> effects, double gap_m) {
  return force(resolve(p, effects), gap_m);
}

SimulationResult simulate(const SimulationParameters& p, std::span<const Effect> effects) {
  p.validate(effects);
  const Model m = resolve(p, effects);
  SimulationResult res;

  const double v_app = p.speed_m_per_s;
  const double v_ret = p.retract_speed_m_per_s.value_or(p.speed_m_per_s);
  const double z_max = p.start_gap_m + p.press_travel_m;
  double beyond = 0;
  if (p.retract_beyond_m) {
    beyond = *p.retract_beyond_m;
  } else {
    double rupture = 0;
    for (const auto& c : m.capillary) rupture = std::max(rupture, c.rupture_distance());
    if (m.jkr) rupture = std::max(rupture, -m.jkr_min_depth);  // the JKR neck
    beyond = std::max(1.3 * max_attraction(m) / m.k_eff + 5e-9 + rupture, p.min_retract_beyond_m);
  }
  const double z_min = -beyond;
  const double L_app = z_max, L_ret = z_max - z_min;
  std::size_t n_app = std::max<std::size_t>(10, static_cast<std::size_t>(std::llround(double(p.points) * L_app / (L_app + L_ret))));
  n_app = std::min(n_app, p.points - 10);
  const std::size_t n_ret = p.points - n_app;

  Segment app, ret;
  app.kind = SegmentKind::approach;
  app.label = "extend";
  ret.kind = SegmentKind::retract;
  ret.label = "retract";
  for (Segment* s : {&app, &ret}) s->deflection_unit = DeflectionUnit::metre;
  app.z_m.resize(n_app);
  ret.z_m.resize(n_ret);
  app.time_s.resize(n_app);
  ret.time_s.resize(n_ret);
  const double t_app = L_app / v_app;
  for (std::size_t i = 0; i < n_app; ++i) {
    app.z_m[i] = L_app * double(i) / double(n_app - 1);
    app.time_s[i] = app.z_m[i] / v_app;
  }
  for (std::size_t i = 0; i < n_ret; ++i) {
    ret.z_m[i] = z_max - L_ret * double(i) / double(n_ret - 1);
    ret.time_s[i] = t_app + (z_max - ret.z_m[i]) / v_ret;
  }
  app.duration_s = t_app;
  ret.duration_s = L_ret / v_ret;

  // Branch tracking. D_prev is the previous solution (the tip starts moving with the base).
  const double k = m.k_eff;
  double D_prev = p.start_gap_m + L_app / double(n_app - 1);
  double t_prev = -(L_app / double(n_app - 1)) / v_app;
  std::size_t evals = 0;
  // Deepest overlap searched: beyond any the curve can reach (the press travel plus the
  // deflection the adhesion can pull, plus R/2). It was R/2 alone, which clamped a soft
  // sample under a sharp tip (15 MPa, R = 25 nm: 39 nm of indentation) to a hard wall.
  const double D_floor = m.rigid ? 0.0 : -(0.5 * m.R + p.press_travel_m + 1.3 * max_attraction(m) / m.k_eff);

  bool retracting = false;
  auto solve = [&](double z, double t) -> double {
    const double D_free = p.start_gap_m - z + m.drift.gap_rate_m_per_s * t;
    const double dt = t - t_prev;
    auto g = [&](double D) {
      ++evals;
      double G = k * (D - D_free) - force(m, D, retracting);
      if (m.drag && dt > 0.0) {
        const auto& dp = m.drag_params;
        const double b =
            dp.wall_radius_m
                ? forces::sphere_drag_coefficient(dp.viscosity_Pa_s, m.R, 0.0, dp.drag_coefficient) +
                      (dp.wall_term ? forces::reynolds_drag_coefficient(dp.viscosity_Pa_s, *dp.wall_radius_m, D, dp.wall_offset_m) : 0.0)
                : forces::sphere_drag_coefficient(dp.viscosity_Pa_s, m.R, dp.wall_term ? D : 0.0, dp.drag_coefficient);
        G -= forces::drag_force(b, -(D - D_prev) / dt);
      }
      return G;
    };
    double D = std::max(D_prev, D_floor);
    double gD = g(D);
    if (gD == 0.0) return D;
    const double dir = gD > 0.0 ? -1.0 : 1.0;
    const double scale = std::max(std::abs(D), m.d_in);
    double step = std::min(std::abs(gD) / k, 0.2 * scale);
    step = std::max(step, 1e-15);
    double a = D, ga = gD, b = D, gb = gD;
    bool bracketed = false;
    for (int it = 0; it < 400; ++it) {
      double Dn = D + dir * step;
      if (Dn <= D_floor) {
        Dn = D_floor;
        const double gn = g(Dn);
        if (gn >= 0.0) return D_floor;  // pressed onto the hard wall (or the floor)
        b = Dn;
        gb = gn;
        a = D;
        ga = gD;
        bracketed = true;
        break;
      }
      const double gn = g(Dn);
      if ((gn > 0.0) != (gD > 0.0) || gn == 0.0) {
        a = D;
        ga = gD;
        b = Dn;
        gb = gn;
        bracketed = true;
        break;
      }
      D = Dn;
      gD = gn;
      const double sc = std::max(std::abs(D), m.d_in);
      step = std::min(std::max(2.0 * step, std::abs(gD) / k), 0.2 * sc);
    }
    if (!bracketed) throw Error("simulate: no equilibrium found (the force law has no stable branch)");
    // Illinois regula falsi with bisection safeguard.
    int side = 0;
    for (int it = 0; it < 200; ++it) {
      if (gb == 0.0) return b;
      const double tol = 1e-16 + 1e-13 * std::abs(b);
      if (std::abs(b - a) <= tol) break;
      double c = b - gb * (b - a) / (gb - ga);
      const double lo = std::min(a, b), hi = std::max(a, b);
      if (!(c > lo && c < hi) || it % 8 == 7) c = 0.5 * (a + b);
      const double gc = g(c);
      if ((gc > 0.0) == (gb > 0.0)) {
        b = c;
        gb = gc;
        if (side == -1) ga *= 0.5;
        side = -1;
      } else {
        a = b;
        ga = gb;
        b = c;
        gb = gc;
        side = +1;
      }
    }
    return b;
  };

  std::vector<double> d_app(n_app), d_ret(n_ret);
  std::vector<double> gap_app(n_app);
  for (std::size_t i = 0; i < n_app; ++i) {
    const double D = solve(app.z_m[i], app.time_s[i]);
    const double D_free = p.start_gap_m - app.z_m[i] + m.drift.gap_rate_m_per_s * app.time_s[i];
    d_app[i] = D - D_free;
    gap_app[i] = D;
    D_prev = D;
    t_prev = app.time_s[i];
  }
  retracting = true;
  for (std::size_t i = 0; i < n_ret; ++i) {
    const double D = solve(ret.z_m[i], ret.time_s[i]);
    const double D_free = p.start_gap_m - ret.z_m[i] + m.drift.gap_rate_m_per_s * ret.time_s[i];
    d_ret[i] = D - D_free;
    D_prev = D;
    t_prev = ret.time_s[i];
  }
  res.force_evaluations = evals;

  // Noiseless diagnostics.
  std::size_t first_contact = n_app;
  for (std::size_t i = 0; i < n_app; ++i) {
    if (gap_app[i] <= m.d_in) {
      first_contact = i;
      break;
    }
  }
  double min_app = 0.0;
  for (double d : d_app) min_app = std::min(min_app, d);
  res.snap_in_deflection_m = -min_app;
  if (first_contact > 0 && first_contact < n_app) res.snap_in_z_m = app.z_m[first_contact - 1];
  res.pulloff_deflection_m = -std::min(0.0, *std::min_element(d_ret.begin(), d_ret.end()));

  // Measured signal: artefacts and noise on top of the physical deflection.
  std::mt19937_64 rng(p.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  auto measured = [&](double d, double z, double t) {
    double out = d + p.baseline_offset_m + m.virtual_deflection.slope * z +
                 m.drift.deflection_rate_m_per_s * t;
    if (m.virtual_deflection.amplitude_m != 0.0)
      out += m.virtual_deflection.amplitude_m *
             std::sin(2.0 * forces::kPi * z / m.virtual_deflection.period_m + m.virtual_deflection.phase_rad);
    if (m.drift.settling_amplitude_m != 0.0)
      out += m.drift.settling_amplitude_m * (1.0 - std::exp(-t / m.drift.settling_time_s));
    if (p.noise_m > 0.0) out += p.noise_m * noise(rng);
    return out;
  };
  app.deflection.resize(n_app);
  ret.deflection.resize(n_ret);
  for (std::size_t i = 0; i < n_app; ++i) app.deflection[i] = measured(d_app[i], app.z_m[i], app.time_s[i]);
  for (std::size_t i = 0; i < n_ret; ++i) ret.deflection[i] = measured(d_ret[i], ret.z_m[i], ret.time_s[i]);

  ForceCurve& c = res.curve;
  c.segments.push_back(std::move(app));
  c.segments.push_back(std::move(ret));
  Metadata& md = c.meta;
  md.spring_constant_N_per_m = p.spring_constant_N_per_m;
  md.tip_radius_m = p.tip_radius_m;
  md.velocity_m_per_s = v_app;
  if (p.retract_speed_m_per_s) md.retract_velocity_m_per_s = v_ret;
  md.hamaker_J = p.hamaker_J;
  md.cutoff_distance_m = p.cutoff_distance_m;
  md.probe = p.probe;
  md.sample = p.sample;
  md.environment = p.environment;
  md.ph = p.ph;
  if (p.ionic_strength_mol_per_L) md.ionic_strength_mol_per_m3 = *p.ionic_strength_mol_per_L * 1000.0;
  md.humidity = p.humidity;
  md.instrument = "simulation";
  md.software = "libafm quasi-static simulator";
  md.format = "native";
  std::string list;
  for (const auto& e : effects) {
    if (!list.empty()) list += ',';
    list += effect_name(e);
  }
  md.extra["simulation.model"] = "quasi-static";
  md.extra["simulation.effects"] = list.empty() ? "none" : list;
  md.extra["simulation.outer_cutoff_nm"] = fmt::format("{:.10g}", p.outer_cutoff_m * 1e9);
  if (m.asperity > 0) md.extra["simulation.asperity_radius_nm"] = fmt::format("{:.10g}", m.asperity * 1e9);
  if (m.vdw_radius != m.R) md.extra["simulation.vdw_radius_nm"] = fmt::format("{:.10g}", m.vdw_radius * 1e9);
  if (p.series_stiffness_N_per_m > 0)
    md.extra["simulation.series_stiffness_N_per_m"] = fmt::format("{:.10g}", p.series_stiffness_N_per_m);
  if (p.noise_m > 0) md.extra["simulation.noise_nm"] = fmt::format("{:.10g}", p.noise_m * 1e9);
  if (p.noise_m > 0) md.extra["simulation.seed"] = std::to_string(p.seed);
  return res;
}

SimplePulloff simple_pulloff(const ForceCurve& curve) {
  SimplePulloff out;
  auto ir = curve.index_of(SegmentKind::retract);
  if (!ir) throw InvalidArgument("pull-off: the curve has no retract segment");
  {
    const auto d = curve.deflection_m(*ir);
    if (d.size() < 5) throw InvalidArgument("pull-off: the retract segment has fewer than 5 points");
    const std::size_t n = std::max<std::size_t>(1, d.size() / 5);
    const double base = median_of(std::vector<double>(d.end() - static_cast<std::ptrdiff_t>(n), d.end()));
    out.pulloff_deflection_m = base - *std::min_element(d.begin(), d.end());
  }
  if (auto ia = curve.index_of(SegmentKind::approach)) {
    const auto d = curve.deflection_m(*ia);
    if (d.size() >= 5) {
      const std::size_t n = std::max<std::size_t>(1, d.size() / 5);
      const double base = median_of(std::vector<double>(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(n)));
      out.snap_in_deflection_m = base - *std::min_element(d.begin(), d.end());
    }
  }
  return out;
}

}  // namespace afm::sim
