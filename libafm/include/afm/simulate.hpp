// Quasi-static force-curve simulator: the cantilever in equilibrium with the tip-sample
// force at every piezo position, following the stable branch (snap-in and snap-off come
// out as jumps). The force laws are the ones of afm/forces.hpp that the DEM solver uses.
//
// A pure function, double only, no state: model parameters + a list of effects in, a
// ForceCurve out, in well under a millisecond per 2000-point curve, so that the
// diagnosis can call it inside a fit loop with parameters varied.
//
// Geometry and conventions (those of afm/curve.hpp): piezo position z increases toward
// the sample, z = 0 at the start of the approach where the undeflected gap is
// start_gap_m; deflection d is positive when the cantilever bends away from the sample.
// Tip-sample gap D = start_gap_m - z + d (plus drift). Equilibrium:
//     k_eff d = F_s(D)      (F_s: the sum of the pair forces, repulsion positive)
// and the branch is stable while k_eff > dF_s/dD.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "afm/curve.hpp"
#include "afm/forces.hpp"

namespace afm::sim {

/// How roughness reduces the van der Waals force (the two options side by side; see
/// forces::asperity_bracket and forces::contact_radius_fraction_radius).
enum class RoughnessModel {
  asperity_bracket,  ///< MFiX/Rabinovich bracket with asperity radius a (0.249 at a = 0.332 R)
  radius_fraction,   ///< vdW of a sphere of radius f R (0.332 at f = 0.332)
};

/// Roughness: an asperity radius (or a fraction of the tip radius).
struct Asperity {
  RoughnessModel model = RoughnessModel::asperity_bracket;
  double fraction = 0.332;             ///< a / R (thesis 33.2 %), used when radius_m is unset
  std::optional<double> radius_m;      ///< absolute asperity radius a (bracket model only)
};

/// Electrostatic double layer (liquid), Derjaguin approximation.
struct DoubleLayer {
  double tip_potential_V = -0.05;
  double sample_potential_V = -0.05;
  std::optional<double> debye_length_m;      ///< else from ionic_strength_mol_per_L
  std::optional<double> ionic_strength_mol_per_L;
  bool constant_charge = false;              ///< false: constant potential (HHF)
  /// Linear superposition approximation (forces::double_layer_linear_superposition_force);
  /// overrides constant_charge.
  bool linear_superposition = false;
  double relative_permittivity = 78.5;       ///< water at 25 C
  double temperature_K = 298.15;             ///< of the linear superposition law (kT/e)
  /// kappa^-1 from the explicit length or from the ionic strength (0.304 nm/sqrt(I[M])).
  double debye_length() const;
};

/// Functional form of the capillary force (forces.hpp kernels).
enum class CapillaryForm {
  constant_volume,  ///< bridge of fixed volume (capillary_bridge_force), rupture (1 + theta/2) V^(1/3)
  kelvin,           ///< constant Kelvin radius (capillary_kelvin_force), rupture 2 r_K cos theta
  linear,           ///< empirical linear decay to a rupture distance (capillary_linear_force)
  exponential,      ///< empirical exponential decay (capillary_exponential_force)
};
/// "constant_volume", "kelvin", "linear", "exponential".
const char* to_string(CapillaryForm f);

/// Capillary meniscus (humid air). Default: constant-volume bridge with a rupture distance.
struct Capillary {
  double surface_tension_N_per_m = 0.072;  ///< water
  double contact_angle_rad = 0.0;
  double volume_m3 = 1e-24;                ///< bridge volume (1e-24 m^3 = (100 nm)^3), constant_volume form
  CapillaryForm form = CapillaryForm::constant_volume;
  double kelvin_radius_m = 0.5e-9;         ///< kelvin form (forces::kelvin_radius_m of the humidity)
  double amplitude_N = 1e-9;               ///< linear / exponential forms: F(0) = -amplitude
  double range_m = 5e-9;                   ///< linear: rupture distance; exponential: decay length
  /// Gap beyond which the force is zero (exponential: 30 decay lengths).
  double rupture_distance() const;
};

/// Contact law of the elastic contact: DMT (Hertz inside the contact, the vdW plateau
/// outside) or JKR (contact::jkr_force inside, with the work of adhesion
/// W = A / (12 pi D0^2) of the Hamaker constant; the neck holds on the retract down to the
/// least JKR depth, then the tip jumps to the vdW law outside).
enum class ContactLaw { dmt, jkr };
const char* to_string(ContactLaw l);  ///< "dmt", "jkr"

/// Elastic tip-sample contact, replacing the default contact stiffness.
struct ContactCompliance {
  double reduced_modulus_Pa = 1e9;  ///< E*, e.g. forces::effective_modulus(E1, nu1, E2, nu2)
  ContactLaw law = ContactLaw::dmt;
};

/// Hydrodynamic drag on the tip: b = 6 pi eta R (c + R/D) times the tip speed.
struct HydrodynamicDrag {
  double viscosity_Pa_s = 1.0e-3;  ///< water
  double drag_coefficient = 1.0;   ///< c: far-field multiple of Stokes (cantilever body)
  bool wall_term = true;           ///< include the Reynolds R/D near-wall term
  /// Radius R_w of the near-wall term 6 pi eta R_w^2 / D (forces::reynolds_drag_coefficient)
  /// when it is not the tip radius (the cantilever body's squeeze film); unset: R.
  std::optional<double> wall_radius_m;
  /// With wall_radius_m: the near-wall term's gap is D + wall_offset_m (slip length or
  /// squeeze-film height; forces::reynolds_drag_coefficient).
  double wall_offset_m = 0.0;
};

/// Optical artefact: a deflection linear in z and/or an interference sinusoid.
struct VirtualDeflection {
  double slope = 0.0;          ///< deflection per unit z (m/m)
  double amplitude_m = 0.0;    ///< interference amplitude
  double period_m = 300e-9;    ///< interference period in z (about lambda/2)
  double phase_rad = 0.0;      ///< interference phase: amplitude sin(2 pi z / period + phase)
};

/// Thermal drift during the curve: of the deflection signal and of the sample (gap).
struct ThermalDrift {
  double deflection_rate_m_per_s = 0.0;
  double gap_rate_m_per_s = 0.0;  ///< sample moving toward the tip positive
  /// Exponential settling of the deflection signal: amplitude (1 - e^(-t / settling_time_s)),
  /// t from the start of the approach (a drift that dies out after a thermal change).
  double settling_amplitude_m = 0.0;
  double settling_time_s = 1.0;
};

using Effect = std::variant<Asperity, DoubleLayer, Capillary, ContactCompliance, HydrodynamicDrag,
                            VirtualDeflection, ThermalDrift>;
/// The effect vocabulary, in the order of the Effect alternatives: "asperity",
/// "double_layer", "capillary", "contact_compliance", "hydrodynamic_drag",
/// "virtual_deflection", "thermal_drift". The one table of names that the simulator, the
/// DEM check and the diagnosis (its candidate list) use.
const std::vector<std::string>& effect_names();
/// effect_names()[e.index()].
const char* effect_name(const Effect& e);

struct SimulationParameters {
  double spring_constant_N_per_m = 0.31;
  double tip_radius_m = 10e-6;
  double hamaker_J = 0.111e-20;                           ///< tip-sample
  double cutoff_distance_m = forces::kDefaultCutoff_m;    ///< inner cut-off D0
  double outer_cutoff_m = 1e-6;                           ///< vdW off beyond this gap
  /// Tip-sample contact stiffness when in overlap (linear spring); 0 = rigid (hard wall).
  double contact_stiffness_N_per_m = 0.0;
  /// Extra compliance in series with the cantilever, 1/k_eff = 1/k + 1/series (the
  /// model-particle contacts of the DEM three-particle model); 0 = none.
  double series_stiffness_N_per_m = 0.0;
  double speed_m_per_s = 1e-6;
  std::optional<double> retract_speed_m_per_s;   ///< default: speed_m_per_s
  double start_gap_m = 10e-9;      ///< undeflected gap at z = 0
  double press_travel_m = 20e-9;   ///< piezo travel beyond the undeflected contact
  /// Retract ends at z = -retract_beyond_m; default: 1.3 x the predicted pull-off
  /// deflection + 5 nm, so the tip always separates.
  std::optional<double> retract_beyond_m;
  /// With the automatic retract end: retract at least to z = -min_retract_beyond_m (the
  /// diagnosis covers the measured range in one simulation, and still goes farther when
  /// the model adheres longer). 0 = the automatic end alone.
  double min_retract_beyond_m = 0.0;
  std::size_t points = 2000;       ///< approach + retract
  double noise_m = 0.0;            ///< Gaussian deflection noise (standard deviation)
  std::uint64_t seed = 1;
  double baseline_offset_m = 0.0;  ///< added to every deflection sample
  // Metadata carried into the curve.
  std::string probe = "simulated sphere", sample = "simulated plane", environment = "air";
  std::optional<double> ph, ionic_strength_mol_per_L, humidity;

  /// Names the first field out of its domain: "SimulationParameters::tip_radius_m = -1.
  /// Violated constraint: tip_radius_m > 0". Effects are validated with it.
  void validate(std::span<const Effect> effects = {}) const;
  /// Effective lever stiffness, k in series with series_stiffness_N_per_m.
  double effective_stiffness() const;
};

/// Diagnostics of a simulated curve.
struct SimulationResult {
  ForceCurve curve;
  double pulloff_deflection_m = 0;   ///< noiseless: -(min retract deflection)
  double snap_in_deflection_m = 0;   ///< noiseless: -(min approach deflection), the jump-to-contact
  std::optional<double> snap_in_z_m; ///< piezo position of the last stable approach point
  std::size_t force_evaluations = 0;
};

/// Tip-sample force F_s(D) of the model (repulsion positive), without drag: the vdW
/// cohesion (MFiX sphere-wall form), roughness, double layer, capillary and contact.
double surface_force(const SimulationParameters& p, std::span<const Effect> effects, double gap_m);

/// Simulates one approach-retract curve. Throws InvalidArgument on bad parameters.
SimulationResult simulate(const SimulationParameters& p, std::span<const Effect> effects = {});

/// Pull-off by the simple internal rule: retract baseline (median of the last 20 % of the
/// retract) minus the retract minimum; same on the approach for snap-in. Metres.
struct SimplePulloff {
  double pulloff_deflection_m = 0;
  double snap_in_deflection_m = 0;
};
SimplePulloff simple_pulloff(const ForceCurve& curve);

}  // namespace afm::sim
