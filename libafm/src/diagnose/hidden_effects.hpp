// The hidden-effect evaluation of the diagnosis (issue 8 "Done when"): curves made by the
// quasi-static simulator with one effect present (several parameter values across their
// realistic range x noise seeds x baseline offsets), controls with none, and pairs of two
// effects; each is diagnosed from the base model and scored. Shared by the evaluation
// program (bench/diagnose_eval.cpp) and the reduced unit test (tests/diagnose/eval_test.cpp)
// so the two measure the same thing. Seeded and deterministic.
#pragma once

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <ctime>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "afm/diagnose.hpp"
#include "afm/simulate.hpp"

namespace afm::diagnose::eval {

struct Case {
  std::string group;                  ///< effect name, "control" or "pair"
  std::string label;                  ///< human description (parameter value, seed, offset)
  sim::SimulationParameters params;
  std::vector<sim::Effect> hidden;
  std::vector<std::string> expected;  ///< effects that must be named (first one first for singles)
  std::string parameter;              ///< parameter of expected[0] checked against its interval
  double truth = 0.0;
};

struct Outcome {
  bool named_first = false;     ///< singles: expected[0] named first; pairs: all named; controls: none
  bool exact = false;           ///< no effect named beyond the expected ones
  bool in_interval = false;     ///< truth inside [low95, high95] of the checked parameter
  bool shrink70 = false;        ///< final gap <= 30 % of the initial one
  double shrink_pct = 0.0;
  /// The same for the systematic gap (noise floor taken out, systematic_gap_nN).
  bool sys_shrink70 = false;
  double sys_shrink_pct = 0.0;
  std::size_t extra = 0;        ///< effects named beyond the expected ones
  bool has_value = false;       ///< the checked parameter was reported
  double rel_bias = 0.0;        ///< value / truth - 1 of the checked parameter
  double value = 0.0, low95 = 0.0, high95 = 0.0;
  std::vector<std::string> named;
  double wall_s = 0.0;
  double cpu_s = 0.0;           ///< process CPU time of the diagnosis (one thread)
  std::string error;            ///< non-empty when the diagnosis threw
  std::string first_trials;     ///< the first step's candidates: "effect dBIC reason; ..."
};

/// The thesis PC particle probe (R = 10 um, A = 0.111e-20 J, k = 0.31 N/m) in dry air.
inline sim::SimulationParameters pc_probe_in_air(std::uint64_t seed, double noise_m, double offset_m) {
  sim::SimulationParameters p;
  p.spring_constant_N_per_m = 0.31;
  p.tip_radius_m = 10e-6;
  p.hamaker_J = 0.111e-20;
  p.noise_m = noise_m;
  p.seed = seed;
  p.baseline_offset_m = offset_m;
  p.points = 2000;
  p.start_gap_m = 60e-9;
  p.press_travel_m = 40e-9;
  p.environment = "air";
  return p;
}

/// A sharp Si3N4 tip (R = 30 nm, k = 0.1 N/m) on a surface in water (A = 2e-20 J).
inline sim::SimulationParameters tip_in_water(std::uint64_t seed, double noise_m, double offset_m) {
  sim::SimulationParameters p = pc_probe_in_air(seed, noise_m, offset_m);
  p.tip_radius_m = 30e-9;
  p.hamaker_J = 2e-20;
  p.spring_constant_N_per_m = 0.1;
  p.environment = "water";
  return p;
}

/// A sharp tip (R = 30 nm, k = 0.485 N/m, A = 10e-20 J) in humid air.
inline sim::SimulationParameters tip_in_humid_air(std::uint64_t seed, double noise_m, double offset_m) {
  sim::SimulationParameters p = pc_probe_in_air(seed, noise_m, offset_m);
  p.tip_radius_m = 30e-9;
  p.spring_constant_N_per_m = 0.485;
  p.hamaker_J = 10e-20;
  p.start_gap_m = 40e-9;
  p.environment = "air";
  return p;
}

/// The evaluation set. `values` parameter values per effect (taken spread over the list of
/// realistic values below; all when values >= its size), `seeds` noise seeds each (each
/// with its own noise level and baseline offset), as many controls per environment, and
/// the pairs when `pairs`.
inline std::vector<Case> cases(std::size_t values, std::size_t seeds, bool pairs = true) {
  std::vector<Case> out;
  // Noise (m rms) and baseline offset (m) per seed index: realistic 0.05-0.2 nm.
  const std::array<double, 4> noise_air = {0.2e-9, 0.1e-9, 0.15e-9, 0.05e-9};
  const std::array<double, 4> noise_liquid = {0.05e-9, 0.1e-9, 0.08e-9, 0.15e-9};
  const std::array<double, 4> offsets = {5e-9, -20e-9, 30e-9, 0.0};
  auto pick = [&](std::size_t n_all, std::size_t i) {  // spread `values` picks over n_all
    if (values >= n_all) return i;
    return values == 1 ? n_all / 2 : (i * (n_all - 1)) / (values - 1);
  };
  std::uint64_t seed_base = 1000;
  auto add = [&](const std::string& group, const std::string& param, const std::vector<double>& realistic,
                 auto make_params, auto make_effect, const char* unit, double unit_scale) {
    const std::size_t nv = std::min(values, realistic.size());
    for (std::size_t v = 0; v < nv; ++v) {
      const double truth = realistic[pick(realistic.size(), v)];
      for (std::size_t s = 0; s < seeds; ++s) {
        Case c;
        c.group = group;
        const std::uint64_t seed = ++seed_base;
        c.params = make_params(seed, s);
        c.hidden = {make_effect(truth)};
        c.expected = {group};
        c.parameter = param;
        c.truth = truth;
        c.label = fmt::format("{} = {:.4g} {}, noise {:.2g} nm, offset {:+.0f} nm, seed {}", param,
                              truth * unit_scale, unit, c.params.noise_m * 1e9, c.params.baseline_offset_m * 1e9, seed);
        out.push_back(std::move(c));
      }
    }
  };
  auto air = [&](std::uint64_t seed, std::size_t s) {
    return pc_probe_in_air(seed, noise_air[s % 4], offsets[s % 4]);
  };
  auto water = [&](std::uint64_t seed, std::size_t s) {
    return tip_in_water(seed, noise_liquid[s % 4], offsets[s % 4]);
  };
  auto humid = [&](std::uint64_t seed, std::size_t s) {
    return tip_in_humid_air(seed, noise_air[s % 4], offsets[s % 4]);
  };

  // Asperity contact radius fraction a/R: 5 % (rough) to 60 % (nearly smooth); thesis 0.332.
  add("asperity", "fraction", {0.05, 0.15, 0.332, 0.6}, air,
      [](double f) -> sim::Effect {
        sim::Asperity a;
        a.fraction = f;
        return a;
      },
      "", 1.0);
  // Debye length 1-10 nm (100 mM to 1 mM), surface potential 30-80 mV (both surfaces).
  {
    const std::vector<double> debye = {1.5e-9, 3e-9, 6e-9, 10e-9};
    const std::vector<double> psi = {0.06, 0.04, 0.05, 0.03};
    add("double_layer", "debye_length_m", debye, water,
        [&](double l) -> sim::Effect {
          sim::DoubleLayer e;
          e.debye_length_m = l;
          const auto i = static_cast<std::size_t>(std::find(debye.begin(), debye.end(), l) - debye.begin());
          e.tip_potential_V = e.sample_potential_V = psi[i];
          return e;
        },
        "nm", 1e9);
  }
  // Meniscus volume (0.5-8) x 1e-24 m^3, i.e. bridges of about 80-200 nm.
  add("capillary", "volume_m3", {0.5e-24, 1e-24, 2e-24, 8e-24}, humid,
      [](double v) -> sim::Effect {
        sim::Capillary c;
        c.volume_m3 = v;
        return c;
      },
      "1e-24 m^3", 1e24);
  // Reduced modulus of a soft sample: 20 MPa (elastomer) to 500 MPa (glassy polymer film).
  add("contact_compliance", "reduced_modulus_Pa", {2e7, 5e7, 2e8, 5e8}, air,
      [](double e) -> sim::Effect {
        sim::ContactCompliance c;
        c.reduced_modulus_Pa = e;
        return c;
      },
      "MPa", 1e-6);
  // Drag on the lever + tip in water at 5 um/s: b = 6 pi eta R c with c = 1e3-1e4 gives
  // b = 5.7e-7 to 5.7e-6 N s/m, the range of cantilever bodies (Alcaraz et al. 2002).
  add("hydrodynamic_drag", "drag_coefficient", {1e3, 3e3, 6e3, 1e4},
      [&](std::uint64_t seed, std::size_t s) {
        auto p = water(seed, s);
        p.speed_m_per_s = 5e-6;
        return p;
      },
      [](double c) -> sim::Effect {
        sim::HydrodynamicDrag h;
        h.drag_coefficient = c;
        return h;
      },
      "", 1.0);
  // Optical crosstalk slope (deflection per piezo travel): 0.2 % to 2 %, either sign.
  add("virtual_deflection", "slope", {-0.01, 0.002, 0.005, 0.02}, air,
      [](double s) -> sim::Effect {
        sim::VirtualDeflection v;
        v.slope = s;
        return v;
      },
      "", 1.0);
  // Deflection drift 5-20 nm/s, either sign (the curve lasts about 0.2 s).
  add("thermal_drift", "deflection_rate_m_per_s", {-10e-9, 5e-9, 10e-9, 20e-9}, air,
      [](double r) -> sim::Effect {
        sim::ThermalDrift t;
        t.deflection_rate_m_per_s = r;
        return t;
      },
      "nm/s", 1e9);

  // Controls: no hidden effect, in each environment.
  for (std::size_t s = 0; s < seeds; ++s) {
    for (int env = 0; env < 3; ++env) {
      Case c;
      c.group = "control";
      const std::uint64_t seed = ++seed_base;
      c.params = env == 0 ? air(seed, s) : env == 1 ? water(seed, s) : humid(seed, s);
      c.label = fmt::format("{}, noise {:.2g} nm, offset {:+.0f} nm, seed {}",
                            env == 0 ? "PC probe, air" : env == 1 ? "tip in water" : "tip in humid air",
                            c.params.noise_m * 1e9, c.params.baseline_offset_m * 1e9, seed);
      out.push_back(std::move(c));
    }
  }
  if (!pairs) return out;
  // Pairs of two hidden effects: both must be named.
  {
    sim::Asperity a;
    a.fraction = 0.332;
    sim::VirtualDeflection v;
    v.slope = 0.01;
    sim::ThermalDrift t;
    t.deflection_rate_m_per_s = 10e-9;
    sim::DoubleLayer e;
    e.debye_length_m = 3e-9;
    e.tip_potential_V = e.sample_potential_V = 0.04;
    sim::ContactCompliance k;
    k.reduced_modulus_Pa = 5e7;
    struct P {
      std::vector<sim::Effect> fx;
      std::vector<std::string> names;
      bool liquid;
    };
    const std::vector<P> list = {{{a, v}, {"asperity", "virtual_deflection"}, false},
                                 {{a, t}, {"asperity", "thermal_drift"}, false},
                                 {{k, v}, {"contact_compliance", "virtual_deflection"}, false},
                                 {{e, v}, {"double_layer", "virtual_deflection"}, true}};
    for (const auto& pr : list)
      for (std::size_t s = 0; s < seeds; ++s) {
        Case c;
        c.group = "pair";
        const std::uint64_t seed = ++seed_base;
        c.params = pr.liquid ? water(seed, s) : air(seed, s);
        c.hidden = pr.fx;
        c.expected = pr.names;
        c.label = fmt::format("{} + {}, seed {}", pr.names[0], pr.names[1], seed);
        out.push_back(std::move(c));
      }
  }
  return out;
}

/// Diagnoses one case and scores it.
inline Outcome run(const Case& c, const Options& options = {}) {
  Outcome o;
  try {
    auto r = sim::simulate(c.params, c.hidden);
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    const Result res = diagnose(r.curve, options);
    o.cpu_s = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    o.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    o.named = res.missing_effects;
    if (!res.trials.empty())
      for (const auto& t : res.trials.front())
        o.first_trials += fmt::format("{}{} {:.1f} ({})", o.first_trials.empty() ? "" : "; ", t.effect, t.delta_bic, t.reason);
    auto named = [&](const std::string& e) {
      return std::find(o.named.begin(), o.named.end(), e) != o.named.end();
    };
    for (const auto& e : o.named)
      if (std::find(c.expected.begin(), c.expected.end(), e) == c.expected.end()) ++o.extra;
    if (c.expected.empty()) {
      o.named_first = o.named.empty();
      o.exact = o.named.empty();
      o.in_interval = true;
      o.shrink70 = true;
    } else {
      if (c.group == "pair") {
        o.named_first = true;
        for (const auto& e : c.expected) o.named_first = o.named_first && named(e);
      } else {
        o.named_first = !o.named.empty() && o.named.front() == c.expected.front();
      }
      o.exact = o.named_first && o.named.size() == c.expected.size();
      o.shrink_pct = res.initial.rms_nN > 0 ? 100.0 * (1.0 - res.final.rms_nN / res.initial.rms_nN) : 0.0;
      o.shrink70 = o.shrink_pct >= 70.0;
      const double sys0 = systematic_gap_nN(res.initial.rms_nN, res.noise_nN);
      const double sys1 = systematic_gap_nN(res.final.rms_nN, res.noise_nN);
      o.sys_shrink_pct = sys0 > 0 ? 100.0 * (1.0 - sys1 / sys0) : 0.0;
      o.sys_shrink70 = o.sys_shrink_pct >= 70.0;
      o.in_interval = c.parameter.empty();
      for (const auto& s : res.steps)
        if (s.effect == c.expected.front())
          for (const auto& p : s.parameters)
            if (p.name == c.parameter) {
              o.value = p.value;
              o.low95 = p.low95;
              o.high95 = p.high95;
              o.in_interval = c.truth >= p.low95 && c.truth <= p.high95;
              o.has_value = true;
              o.rel_bias = p.value / c.truth - 1.0;
            }
    }
  } catch (const std::exception& e) {
    o.error = e.what();
  }
  return o;
}

}  // namespace afm::diagnose::eval
