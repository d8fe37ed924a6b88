// Candidate effects of the diagnosis and their functional forms (docs/diagnose.md,
// "Candidates and their forms"): parameters, bounds, no-effect values and the simulator
// effect each form stands for.
#include <algorithm>
#include <cmath>

#include "afm/contact.hpp"
#include "afm/error.hpp"
#include "diagnose/internal.hpp"

namespace afm::diagnose::detail {

const std::vector<CandidateDef>& candidate_defs() {
  static const std::vector<CandidateDef> defs = [] {
    std::vector<CandidateDef> d;
    d.push_back({"asperity",
                 {{"fraction", 1e-3, 1.0, true, 1.0}},
                 [](const std::vector<double>& v, const Prepared&) -> sim::Effect {
                   sim::Asperity a;
                   a.model = sim::RoughnessModel::asperity_bracket;
                   a.fraction = v[0];
                   return a;
                 },
                 false, false, "single_asperity", nullptr});
    // Double layer (Derjaguin; forces::double_layer_*): constant potential (Hogg-Healy-
    // Fuerstenau) or constant charge, equal potentials (repulsive) or opposite ones
    // (attractive), the Debye length free (a contaminated buffer is common) or tied to the
    // stated ionic strength.
    // Linear superposition (lsa, forces::double_layer_linear_superposition_force): the
    // weak-overlap law, one potential for both surfaces (only the product of the
    // tanh(e psi / 4kT) factors enters), at the temperature of the base model.
    auto dl = [](bool charge, bool opposite, bool tied, bool lsa = false) {
      std::vector<ParamDef> ps;
      if (!tied) ps.push_back({"debye_length_m", 0.3e-9, 300e-9, true, 0.3e-9});
      ps.push_back({"surface_potential_V", 1e-3, 0.3, true, 1e-3});
      std::string form = std::string(lsa ? "linear_superposition" : charge ? "constant_charge" : "constant_potential") +
                         (opposite ? "_opposite" : "") + (tied ? "_tied_debye" : "");
      CandidateDef c{"double_layer", ps,
                     [charge, opposite, tied, lsa](const std::vector<double>& v, const Prepared& p) -> sim::Effect {
                       sim::DoubleLayer e;
                       e.debye_length_m = tied ? p.debye_m.value_or(1e-9) : v[0];
                       e.tip_potential_V = v[tied ? 0 : 1];
                       e.sample_potential_V = opposite ? -e.tip_potential_V : e.tip_potential_V;
                       e.constant_charge = charge;
                       e.linear_superposition = lsa;
                       e.temperature_K = p.temperature_K;
                       return e;
                     },
                     true, false, form, nullptr};
      if (tied) c.available = [](const Prepared& p) { return p.debye_m.has_value(); };
      return c;
    };
    for (bool tied : {false, true})
      for (bool charge : {false, true}) d.push_back(dl(charge, false, tied));
    d.push_back(dl(false, true, false));
    for (bool tied : {false, true})
      for (bool opposite : {false, true}) d.push_back(dl(false, opposite, tied, true));
    // Capillary: constant-volume bridge, constant Kelvin radius from the stated humidity
    // (the contact angle free), empirical linear or exponential decay (amplitude free).
    d.push_back({"capillary",
                 {{"volume_m3", 1e-27, 1e-20, true, 1e-27}},
                 [](const std::vector<double>& v, const Prepared&) -> sim::Effect {
                   sim::Capillary c;
                   c.volume_m3 = v[0];
                   return c;
                 },
                 false, true, "constant_volume", nullptr});
    d.push_back({"capillary",
                 {{"cos_contact_angle", 1e-3, 1.0, true, 1e-3}},
                 [](const std::vector<double>& v, const Prepared& p) -> sim::Effect {
                   sim::Capillary c;
                   c.form = sim::CapillaryForm::kelvin;
                   c.contact_angle_rad = std::acos(std::clamp(v[0], 0.0, 1.0));
                   c.kelvin_radius_m = p.kelvin_radius_m.value_or(0.5e-9);
                   return c;
                 },
                 false, true, "kelvin", [](const Prepared& p) { return p.kelvin_radius_m.has_value(); }});
    for (const bool expo : {false, true})
      d.push_back({"capillary",
                   // Lower bound 0.1 nN: a water meniscus (gamma 0.072 N/m) on a tip of R >= 1 nm
                   // pulls 4 pi R gamma cos(theta) >= 0.09 nN for cos(theta) >= 0.1; less is no meniscus.
                   {{"amplitude_N", 1e-10, 1e-6, true, 1e-10},
                    {expo ? "decay_length_m" : "rupture_distance_m", 0.1e-9, 300e-9, true, 0.1e-9}},
                   [expo](const std::vector<double>& v, const Prepared&) -> sim::Effect {
                     sim::Capillary c;
                     c.form = expo ? sim::CapillaryForm::exponential : sim::CapillaryForm::linear;
                     c.amplitude_N = v[0];
                     c.range_m = v[1];
                     return c;
                   },
                   false, true, expo ? "exponential" : "linear", nullptr});
    // Elastic contact of a free E*: DMT (Hertz inside, vdW outside; Derjaguin, Muller &
    // Toporov 1975) or JKR (Johnson, Kendall & Roberts 1971; the neck held on the
    // retract), competing by BIC. The JKR law only where the Tabor parameter of the
    // fitted E* leaves the DMT regime (contact::regime_thesis_rule, mu >= 1): below, the
    // form is the DMT contact (a JKR law on a stiff contact is not physics, and its
    // 25 % smaller pull-off would stand in for an adhesion effect).
    for (const sim::ContactLaw law : {sim::ContactLaw::dmt, sim::ContactLaw::jkr})
      d.push_back({"contact_compliance",
                   {{"reduced_modulus_Pa", 1e5, 1e12, true, 1e12}},
                   [law](const std::vector<double>& v, const Prepared& p) -> sim::Effect {
                     sim::ContactCompliance c;
                     c.reduced_modulus_Pa = v[0];
                     const double mu = contact::tabor_parameter(p.base.hamaker_J, p.base.tip_radius_m, v[0],
                                                                p.base.cutoff_distance_m, contact::TaborConvention::thesis);
                     c.law = law == sim::ContactLaw::jkr && contact::regime_thesis_rule(mu) != contact::Regime::dmt
                                 ? sim::ContactLaw::jkr
                                 : sim::ContactLaw::dmt;
                     return c;
                   },
                   false, false, law == sim::ContactLaw::dmt ? "hertz_dmt" : "jkr", nullptr});
    d.push_back({"hydrodynamic_drag",
                 {{"drag_coefficient", 1.0, 1e7, true, 1.0}},
                 [](const std::vector<double>& v, const Prepared&) -> sim::Effect {
                   sim::HydrodynamicDrag h;
                   h.drag_coefficient = v[0];
                   return h;
                 },
                 true, false, "stokes_reynolds", nullptr});
    // Body drag plus a near-wall Reynolds term of its own radius (squeeze film under the
    // lever): b = 6 pi eta (R c + R_w^2 / D).
    d.push_back({"hydrodynamic_drag",
                 {{"drag_coefficient", 1.0, 1e7, true, 1.0}, {"wall_radius_m", 1e-9, 1e-4, true, 1e-9}},
                 [](const std::vector<double>& v, const Prepared&) -> sim::Effect {
                   sim::HydrodynamicDrag h;
                   h.drag_coefficient = v[0];
                   h.wall_radius_m = v[1];
                   return h;
                 },
                 true, false, "body_and_wall", nullptr});
    // The same with the near-wall gap offset by h (slip length, or the lever's squeeze
    // film above the apex): b = 6 pi eta (R c + R_w^2 / (D + h)).
    d.push_back({"hydrodynamic_drag",
                 {{"drag_coefficient", 1.0, 1e7, true, 1.0},
                  {"wall_radius_m", 1e-9, 1e-4, true, 1e-9},
                  {"wall_offset_m", 0.1e-9, 10e-6, true, 0.1e-9}},
                 [](const std::vector<double>& v, const Prepared&) -> sim::Effect {
                   sim::HydrodynamicDrag h;
                   h.drag_coefficient = v[0];
                   h.wall_radius_m = v[1];
                   h.wall_offset_m = v[2];
                   return h;
                 },
                 true, false, "body_and_offset_wall", nullptr});
    // The tip (or colloidal probe) alone: Stokes far field and its own Reynolds wall term
    // with the gap offset by h, b = 6 pi eta R (1 + R / (D + h)) (the "shifted plane" of a
    // rough or slipping surface; Vinogradova & Yakubov, Langmuir 19 (2003) 1227). For a
    // colloidal probe the sphere's drag is the whole effect: c = 1 is then the truth, at
    // the bound of the forms above. h at its upper bound is no wall term (no effect).
    d.push_back({"hydrodynamic_drag",
                 {{"wall_offset_m", 0.1e-9, 10e-6, true, 10e-6}},
                 [](const std::vector<double>& v, const Prepared& p) -> sim::Effect {
                   sim::HydrodynamicDrag h;
                   h.drag_coefficient = 1.0;
                   h.wall_radius_m = p.base.tip_radius_m;
                   h.wall_offset_m = v[0];
                   return h;
                 },
                 true, false, "sphere_offset_wall", nullptr});
    d.push_back({"virtual_deflection",
                 {{"slope", -0.05, 0.05, false, 0.0}},
                 [](const std::vector<double>& v, const Prepared&) -> sim::Effect {
                   sim::VirtualDeflection e;
                   e.slope = v[0];
                   return e;
                 },
                 false, false, "linear", nullptr});
    // Optical interference of the laser reflected by the sample with the one reflected by
    // the lever (Jaschke & Butt, Rev. Sci. Instrum. 66 (1995) 1258): a sinusoid in z of
    // period about half the laser wavelength (red 635-670 nm, infrared 830-860 nm, blue
    // 405 nm: 150-600 nm covers them), alone or on a linear slope.
    for (const bool with_slope : {false, true}) {
      std::vector<ParamDef> ps;
      if (with_slope) ps.push_back({"slope", -0.05, 0.05, false, 0.0});
      // Amplitude up to 5 nm of deflection: a larger sinusoid is not a ripple to fit but a
      // misaligned laser (an assumption of this form; larger fits stay unresolved).
      ps.push_back({"ripple_amplitude_m", 0.01e-9, 5e-9, true, 0.01e-9});
      ps.push_back({"ripple_period_m", 150e-9, 600e-9, true, 150e-9});
      // Two turns, so a phase near +-pi is not at a bound; none = the lower bound (a phase
      // has no no-effect value; the amplitude carries it).
      ps.push_back({"ripple_phase_rad", -6.283185307179586, 6.283185307179586, false, -6.283185307179586});
      d.push_back({"virtual_deflection", ps,
                   [with_slope](const std::vector<double>& v, const Prepared&) -> sim::Effect {
                     sim::VirtualDeflection e;
                     const std::size_t o = with_slope ? 1 : 0;
                     if (with_slope) e.slope = v[0];
                     e.amplitude_m = v[o];
                     e.period_m = v[o + 1];
                     e.phase_rad = v[o + 2];
                     return e;
                   },
                   false, false, with_slope ? "linear_and_ripple" : "ripple", nullptr});
    }
    d.push_back({"thermal_drift",
                 {{"deflection_rate_m_per_s", -50e-9, 50e-9, false, 0.0}},
                 [](const std::vector<double>& v, const Prepared&) -> sim::Effect {
                   sim::ThermalDrift t;
                   t.deflection_rate_m_per_s = v[0];
                   return t;
                 },
                 false, false, "constant_rate", nullptr});
    // Exponential settling after a thermal change (the drift dies out with time constant
    // tau): amplitude (1 - e^(-t/tau)), t from the first sample. tau at its upper bound is
    // a constant rate (not this form), at its lower bound a step (an offset).
    d.push_back({"thermal_drift",
                 {{"settling_amplitude_m", -20e-9, 20e-9, false, 0.0}, {"settling_time_s", 1e-3, 1e3, true, 1e3}},
                 [](const std::vector<double>& v, const Prepared&) -> sim::Effect {
                   sim::ThermalDrift t;
                   t.settling_amplitude_m = v[0];
                   t.settling_time_s = v[1];
                   return t;
                 },
                 false, false, "exponential_settling", nullptr});
    return d;
  }();
  return defs;
}

// The value of parameter k of candidate d at which the effect vanishes on curve p: the
// definition's, except for contact_compliance over an elastic base model (the stated E*).
double none_value(const CandidateDef& d, std::size_t k, const Prepared& p) {
  if (d.name == "contact_compliance" && p.base_e_star) return *p.base_e_star;
  return d.params[k].none;
}

// Every form of the candidate effect `name`.
std::vector<const CandidateDef*> defs_of(const std::string& name) {
  std::vector<const CandidateDef*> out;
  for (const auto& d : candidate_defs())
    if (d.name == name) out.push_back(&d);
  if (out.empty()) throw InvalidArgument("diagnose: unknown candidate '" + name + "'");
  return out;
}

}  // namespace afm::diagnose::detail
