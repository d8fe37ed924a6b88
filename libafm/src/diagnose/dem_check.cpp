// DEM check of a diagnosis (afm/diagnose.hpp, `afm diagnose --model dem`): every stage's
// quasi-static model re-simulated with the DEM (afm/dem.hpp) and compared with the
// measurement by the diagnosis' own gap (diagnose/gap_hook.hpp).
//
// The DEM scenario is the direct AFM model of thesis section 5.3.1 (Lomboy 2012): the tip
// particle on an ideal cantilever spring (a Bond) from a kinematic piezo particle, above
// the sample wall; the tip-wall pair carries the stage's force laws in its slots.
//
// Speed. The DEM resolves the tip's inertia, so it is run at the speed where inertia and
// the (numerical) bond damping are negligible at the resolution of the measurement: after
// a disturbance (the snap-in and snap-off jumps) the tip settles to 1e-3 within
// settle_fraction of the measured sample spacing dz. With omega = sqrt(k/m) and damping
// ratio zeta the settling time is t_s = 9.23/omega at critical damping (the 1e-3 point of
// (1 + omega t) e^(-omega t)), 6.91/(zeta omega) underdamped, 6.91/(omega (zeta -
// sqrt(zeta^2 - 1))) overdamped (the slow root), so v = settle_fraction dz / t_s. The bond
// damping then shifts the deflection by c v/k = 2 zeta v/omega (~0.11 dz at zeta = 1,
// settle_fraction = 0.5) with opposite signs on approach and retract. The time step is
// 0.9 t_c/steps_per_contact of the stiffest contact (t_c = pi sqrt(m/k), MFiX: 50), which
// the DEM's own check (System::validate) confirms, so the step count is about
// 2e4 per measured sample whatever the mass: the count is bounded by
// DemCheckOptions::max_steps (refused with the count named). Speed-dependent forces (the
// drag) are scaled so their force is the one at the measured speed; the artefacts over
// time (drift) use the measured time axis.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "afm/dem.hpp"
#include "afm/diagnose.hpp"
#include "afm/error.hpp"
#include "afm/forces.hpp"
#include "afm/simulate.hpp"
#include "diagnose/gap_hook.hpp"

namespace afm::diagnose {

namespace {

constexpr int kTip = 0, kPiezo = 1, kWall = 2;
constexpr double kTipWallRestitution = 0.5;  // PulloffScenario's tip-wall default

bool is_artefact(const sim::Effect& e) {
  return std::holds_alternative<sim::VirtualDeflection>(e) || std::holds_alternative<sim::ThermalDrift>(e);
}

std::vector<sim::Effect> physical_effects(const std::vector<sim::Effect>& effects) {
  std::vector<sim::Effect> out;
  for (const auto& e : effects) {
    if (const auto* t = std::get_if<sim::ThermalDrift>(&e)) {
      if (t->gap_rate_m_per_s != 0.0) {  // the sample drift moves the gap: physics, kept
        sim::ThermalDrift g;
        g.gap_rate_m_per_s = t->gap_rate_m_per_s;
        out.push_back(g);
      }
      continue;
    }
    if (!is_artefact(e)) out.push_back(e);
  }
  return out;
}

double tip_mass(const sim::SimulationParameters& sp, const DemCheckOptions& o) {
  return forces::sphere_mass(o.particle_density_kg_per_m3, sp.tip_radius_m);
}

// Settling time of the tip on its spring to 1e-3 of a disturbance (see the file comment).
double settle_time(double omega, double zeta) {
  double t = 9.23 / omega;
  if (zeta < 1.0) t = std::max(t, 6.91 / (zeta * omega));
  else if (zeta > 1.0) t = std::max(t, 6.91 / (omega * (zeta - std::sqrt(zeta * zeta - 1.0))));
  return t;
}

// Mean sample spacing of the measured approach (the resolution the DEM must match).
double measured_spacing(const ForceCurve& measured) {
  const Segment* a = measured.find(SegmentKind::approach);
  if (a == nullptr || a->size() < 2) throw InvalidArgument("DEM check: the measured curve has no approach segment");
  const auto [lo, hi] = std::minmax_element(a->z_m.begin(), a->z_m.end());
  const double dz = (*hi - *lo) / static_cast<double>(a->size() - 1);
  if (!(dz > 0.0)) throw InvalidArgument("DEM check: the measured approach has no z extent");
  return dz;
}

struct StageSetup {
  dem::PairModel tip_wall;
  double contact_k = 0.0;  // the stiffness the time step must resolve
  std::vector<std::string> unmapped;
};

StageSetup map_effects(const sim::SimulationParameters& sp, const std::vector<sim::Effect>& effects,
                       const DemCheckOptions& o, double speed_ratio) {
  StageSetup s;
  const double k = sp.effective_stiffness();
  dem::VdwCohesion vdw;
  vdw.hamaker_J = sp.hamaker_J;
  vdw.inner_cutoff_m = sp.cutoff_distance_m;
  vdw.outer_cutoff_m = sp.outer_cutoff_m;
  s.contact_k = sp.contact_stiffness_N_per_m > 0.0 ? sp.contact_stiffness_N_per_m : o.contact_stiffness_ratio * k;
  s.tip_wall.normal = dem::LinearNormal{s.contact_k, kTipWallRestitution};
  const double range = sp.start_gap_m + sp.press_travel_m + sp.retract_beyond_m.value_or(0.0) +
                       sp.min_retract_beyond_m + 10e-6;
  for (const auto& e : effects) {
    if (const auto* a = std::get_if<sim::Asperity>(&e)) {
      if (a->model == sim::RoughnessModel::radius_fraction) vdw.radius_fraction = a->fraction;
      else vdw.asperity_radius_m = a->radius_m ? *a->radius_m : a->fraction * sp.tip_radius_m;
    } else if (const auto* dl = std::get_if<sim::DoubleLayer>(&e)) {
      dem::DoubleLayerForce f;
      f.debye_length_m = dl->debye_length();
      f.potential_i_V = dl->tip_potential_V;
      f.potential_j_V = dl->sample_potential_V;
      f.relative_permittivity = dl->relative_permittivity;
      f.constant_charge = dl->constant_charge;
      s.tip_wall.extras.push_back(f);
      if (dl->linear_superposition)
        s.unmapped.push_back("double_layer in the linear superposition form: the DEM has the constant-potential and "
                             "constant-charge laws only (constant potential used)");
      if (sp.cutoff_distance_m != forces::kDefaultCutoff_m)
        s.unmapped.push_back(fmt::format(
            "double_layer: the DEM evaluates it no closer than {:.4g} m, the quasi-static model no closer than D0 = "
            "{:.4g} m",
            forces::kDefaultCutoff_m, sp.cutoff_distance_m));
    } else if (const auto* c = std::get_if<sim::Capillary>(&e)) {
      if (c->form == sim::CapillaryForm::constant_volume)
        s.tip_wall.extras.push_back(dem::CapillaryForce{c->surface_tension_N_per_m, c->contact_angle_rad, c->volume_m3});
      else
        s.unmapped.push_back(fmt::format("capillary ({} form): the DEM has the constant-volume bridge only",
                                         sim::to_string(c->form)));
    } else if (const auto* cc = std::get_if<sim::ContactCompliance>(&e)) {
      s.tip_wall.normal = dem::HertzNormal{cc->reduced_modulus_Pa, kTipWallRestitution};
      if (cc->law == sim::ContactLaw::jkr)
        s.unmapped.push_back("contact_compliance in the JKR law: the DEM has the Hertz contact with the vdW "
                             "cohesion (DMT) only (DMT used)");
      // The DEM's time-step check skips Hertz contacts: resolve the Hertz stiffness at
      // the largest load (the press plus the adhesion).
      const double F = k * sp.press_travel_m - sim::surface_force(sp, effects, 0.0);
      const double overlap = std::cbrt(
          std::pow(3.0 * std::max(F, 1e-15) / (4.0 * cc->reduced_modulus_Pa * std::sqrt(sp.tip_radius_m)), 2.0));
      s.contact_k = forces::hertz_stiffness(cc->reduced_modulus_Pa, sp.tip_radius_m, overlap);
    } else if (const auto* h = std::get_if<sim::HydrodynamicDrag>(&e)) {
      dem::DragForce dr;
      // F = b v: at the DEM speed the viscosity is scaled so that the force is the one
      // at the measured speed.
      dr.viscosity_Pa_s = h->viscosity_Pa_s * speed_ratio;
      dr.drag_coefficient = h->drag_coefficient;
      dr.range_m = range;
      s.tip_wall.extras.push_back(dr);
      if (!h->wall_term)
        s.unmapped.push_back("hydrodynamic_drag without the R/D wall term: the DEM's drag always has it");
      if (h->wall_radius_m)
        s.unmapped.push_back("hydrodynamic_drag with a wall radius other than the tip radius (or a wall offset): the "
                             "DEM's wall term uses R and the bare gap");
      if (sp.retract_speed_m_per_s && *sp.retract_speed_m_per_s != sp.speed_m_per_s)
        s.unmapped.push_back(
            "hydrodynamic_drag at a retract speed unlike the approach speed: the DEM drag is scaled to the approach "
            "speed on both segments");
    } else if (const auto* t = std::get_if<sim::ThermalDrift>(&e)) {
      if (t->gap_rate_m_per_s != 0.0)
        s.unmapped.push_back(
            "thermal_drift of the gap (sample motion): not in the DEM scenario (the deflection drift is added to the "
            "signal)");
    }  // VirtualDeflection: an artefact, added to the signal
  }
  s.tip_wall.cohesion = vdw;
  return s;
}

// z (midpoint) of the largest jump between neighbouring samples of a segment.
double jump_z(const ForceCurve& c, SegmentKind kind) {
  const Segment* r = c.find(kind);
  std::size_t best = 1;
  for (std::size_t i = 1; i < r->size(); ++i)
    if (std::fabs(r->deflection[i] - r->deflection[i - 1]) > std::fabs(r->deflection[best] - r->deflection[best - 1]))
      best = i;
  return 0.5 * (r->z_m[best] + r->z_m[best - 1]);
}

// One stretch of the piezo motion at one speed: approach (z rising) or retract.
struct Leg {
  bool approach = true;
  double z_from = 0.0, z_to = 0.0, speed = 0.0;
  std::size_t steps = 0, every = 1;  // steps, and steps between curve samples
};

struct Planned {
  sim::SimulationResult qs;            // quasi-static curve of the stage (artefacts included)
  std::vector<sim::Effect> physical;   // the effects the DEM carries as forces
  StageSetup setup;
  double dt = 0.0, speed = 0.0, z_max = 0.0, z_min = 0.0;
  std::vector<Leg> legs;
  std::size_t steps = 0;
  bool slowed = false;                 // slow windows around the jumps
};

// The legs from z_from to z_to at `speed`, at speed / slowdown within `half_width` of
// z_jump (the quasi-static jump), sampled every `spacing` of z.
void add_legs(Planned& p, bool approach, double z_from, double z_to, double z_jump, double half_width,
              double slowdown, double spacing) {
  std::vector<double> cuts = {z_from};
  const double lo = std::min(z_from, z_to), hi = std::max(z_from, z_to);
  const double a = std::clamp(z_jump - half_width, lo, hi), b = std::clamp(z_jump + half_width, lo, hi);
  const bool window = slowdown > 1.0 && b > a;
  if (window) {
    cuts.push_back(approach ? a : b);
    cuts.push_back(approach ? b : a);
  }
  cuts.push_back(z_to);
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
    Leg l;
    l.approach = approach;
    l.z_from = cuts[i];
    l.z_to = cuts[i + 1];
    l.speed = window && i == 1 ? p.speed / slowdown : p.speed;
    const double travel = std::fabs(l.z_to - l.z_from);
    if (!(travel > 0.0)) continue;
    l.steps = static_cast<std::size_t>(std::llround(travel / (l.speed * p.dt)));
    l.every = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(spacing / (l.speed * p.dt))));
    p.steps += l.steps;
    p.legs.push_back(l);
  }
}

Planned plan_stage(const ForceCurve& measured, const sim::SimulationParameters& sp_in,
                   const std::vector<sim::Effect>& effects, const DemCheckOptions& o) {
  o.validate();
  sim::SimulationParameters sp = sp_in;
  sp.noise_m = 0.0;
  Planned p;
  p.qs = sim::simulate(sp, effects);
  p.physical = physical_effects(effects);
  const double k = sp.effective_stiffness(), m = tip_mass(sp, o);
  const double omega = std::sqrt(k / m);
  const double dz = measured_spacing(measured);
  p.speed = o.settle_fraction * dz / settle_time(omega, o.damping_ratio);
  p.setup = map_effects(sp, effects, o, sp.speed_m_per_s / p.speed);
  const double tc = std::min(forces::contact_duration(m, p.setup.contact_k), forces::contact_duration(m, k));
  p.dt = 0.9 * tc / o.steps_per_contact;
  const Segment* app = p.qs.curve.find(SegmentKind::approach);
  const Segment* ret = p.qs.curve.find(SegmentKind::retract);
  p.z_max = app->z_m.back();
  p.z_min = ret->z_m.back();
  // Near a snap-in or snap-off the stable branch ends in a saddle-node where the dynamics
  // slow down: the DEM runs slower there so that its jump lags less. Not with drag (its
  // force is scaled to one speed).
  const bool drag = std::any_of(effects.begin(), effects.end(),
                                [](const sim::Effect& e) { return std::holds_alternative<sim::HydrodynamicDrag>(e); });
  const double slowdown = drag ? 1.0 : o.jump_slowdown;
  p.slowed = slowdown > 1.0;
  const double half_width = o.jump_window_samples * dz;
  const double spacing = (2.0 * p.z_max - p.z_min) / static_cast<double>(std::max<std::size_t>(sp.points, 200));
  add_legs(p, true, 0.0, p.z_max, jump_z(p.qs.curve, SegmentKind::approach), half_width, slowdown, spacing);
  add_legs(p, false, p.z_max, p.z_min, jump_z(p.qs.curve, SegmentKind::retract), half_width, slowdown, spacing);
  return p;
}

// Linear interpolation of a segment's deflection at z (z monotonic along the segment).
double interpolate(const Segment& s, double z) {
  const auto& zs = s.z_m;
  const bool ascending = zs.back() > zs.front();
  std::size_t j = ascending ? static_cast<std::size_t>(std::upper_bound(zs.begin(), zs.end(), z) - zs.begin())
                            : static_cast<std::size_t>(
                                  std::upper_bound(zs.begin(), zs.end(), z, std::greater<double>()) - zs.begin());
  j = std::clamp<std::size_t>(j, 1, zs.size() - 1);
  const double t = (z - zs[j - 1]) / (zs[j] - zs[j - 1]);
  return s.deflection[j - 1] + t * (s.deflection[j] - s.deflection[j - 1]);
}

DemStage run_stage(const ForceCurve& measured, const Options& options, const sim::SimulationParameters& sp,
                   const std::vector<sim::Effect>& effects, const Planned& p, const DemCheckOptions& o) {
  DemStage st;
  st.unmapped = p.setup.unmapped;
  const double R = sp.tip_radius_m, m = tip_mass(sp, o), k = sp.effective_stiffness();
  const double dt = p.dt;

  dem::Settings set;
  set.time_step_s = dt;
  set.steps_per_contact = o.steps_per_contact;
  set.time_step_check = dem::TimeStepCheck::error;
  set.skin_m = std::max(20e-9, 0.2 * (p.z_max - p.z_min));
  dem::System sys(set);
  sys.set_type_name(kTip, "tip");
  sys.set_type_name(kPiezo, "piezo");
  sys.set_type_name(kWall, "sample wall");
  sys.add_wall(dem::Wall{{0, 0, 0}, {0, 0, 1}, kWall});
  sys.set_pair_model(kTip, kWall, p.setup.tip_wall);

  // Start at rest in equilibrium at z = 0: k d0 = F_s(start_gap + d0) (the same force law).
  double d0 = 0.0;
  for (int it = 0; it < 50; ++it) d0 = sim::surface_force(sp, p.physical, sp.start_gap_m + d0) / k;
  const double L = 4.0 * R;  // bond rest length (any length clear of the wall)
  const double z_tip = R + sp.start_gap_m + d0;
  const std::size_t i_tip = sys.add_particle(dem::Particle{{0, 0, z_tip}, {}, {}, R, m, kTip, false, {}, {}});
  const std::size_t i_piezo =
      sys.add_particle(dem::Particle{{0, 0, z_tip + L - d0}, {}, {}, R, m, kPiezo, true, {}, {}});
  sys.add_bond(dem::Bond{i_tip, i_piezo, k, L, 2.0 * o.damping_ratio * std::sqrt(m * k)});
  sys.validate();  // the DEM's own contact-period check of dt (throws if violated)

  const double zp0 = std::as_const(sys).particles()[i_piezo].position_m.z;
  Segment app, ret;
  app.kind = SegmentKind::approach;
  app.label = "extend";
  ret.kind = SegmentKind::retract;
  ret.label = "retract";
  auto sample = [&](Segment& seg) {
    const auto& P = std::as_const(sys).particles();
    const double zp = P[i_piezo].position_m.z, zt = P[i_tip].position_m.z;
    seg.z_m.push_back(zp0 - zp);
    seg.deflection.push_back(L - (zp - zt));
  };
  const auto t0 = std::chrono::steady_clock::now();
  sample(app);
  bool retracting = false;
  for (const Leg& l : p.legs) {
    Segment& seg = l.approach ? app : ret;
    if (!l.approach && !retracting) {
      sample(ret);  // the retract starts where the approach ended
      retracting = true;
    }
    // z = zp0 - zp rises on the approach: the piezo moves down (-z in the DEM frame).
    sys.particles()[i_piezo].velocity_m_per_s = {0, 0, l.approach ? -l.speed : l.speed};
    for (std::size_t done = 0; done < l.steps;) {
      const std::size_t n = std::min(l.every, l.steps - done);
      sys.run(n);
      done += n;
      sample(seg);
    }
  }
  st.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  st.steps = p.steps;

  // Measurement artefacts (virtual deflection, deflection drift): the quasi-static
  // simulator's own artefact term, its curve with them minus the curve without them.
  const bool artefacts = std::any_of(effects.begin(), effects.end(), is_artefact);
  if (artefacts) {
    sim::SimulationParameters plain = sp;
    plain.noise_m = 0.0;
    const auto bare = sim::simulate(plain, p.physical);
    for (Segment* seg : {&app, &ret}) {
      const Segment* with = p.qs.curve.find(seg->kind);
      const Segment* without = bare.curve.find(seg->kind);
      for (std::size_t i = 0; i < seg->size(); ++i)
        seg->deflection[i] += interpolate(*with, seg->z_m[i]) - interpolate(*without, seg->z_m[i]);
    }
  }
  st.curve.meta = measured.meta;
  st.curve.meta.source_file = "DEM";
  st.curve.meta.instrument = "simulation";
  st.curve.meta.software = "libafm DEM (diagnose --model dem)";
  st.curve.meta.extra["dem.speed_m_per_s"] = fmt::format("{:.10g}", p.speed);
  st.curve.meta.extra["dem.time_step_s"] = fmt::format("{:.10g}", dt);
  st.curve.segments = {std::move(app), std::move(ret)};

  st.gap = detail::gap_of_model_curve(measured, options, st.curve);
  // The quasi-static gap of the same curve by the same code (for a batch: of this curve).
  st.gap_quasistatic_nN = detail::gap_of_model_curve(measured, options, p.qs.curve).rms_nN;
  st.pulloff_dem_m = sim::simple_pulloff(st.curve).pulloff_deflection_m;
  st.pulloff_quasistatic_m = sim::simple_pulloff(p.qs.curve).pulloff_deflection_m;
  st.pulloff_agreement_pct = st.pulloff_quasistatic_m > 0.0
                                 ? 100.0 * (st.pulloff_dem_m - st.pulloff_quasistatic_m) / st.pulloff_quasistatic_m
                                 : 0.0;
  st.snap_off_shift_m = jump_z(st.curve, SegmentKind::retract) - jump_z(p.qs.curve, SegmentKind::retract);
  st.time_step_s = dt;
  for (const auto& e : effects) st.effects.push_back(sim::effect_name(e));
  return st;
}

void check_stages(const Result& r) {
  if (r.stage_parameters.size() != r.steps.size() + 1 || r.stage_effects.size() != r.stage_parameters.size())
    throw InvalidArgument(fmt::format(
        "DEM check: the diagnosis result carries {} stage models for {} steps (expected steps + 1; pass the Result "
        "of diagnose())",
        r.stage_parameters.size(), r.steps.size()));
}

}  // namespace

void DemCheckOptions::validate() const {
  auto bad = [](const char* f, double v, const char* rule) {
    throw InvalidArgument(fmt::format("DemCheckOptions::{} = {}. Violated constraint: {}", f, v, rule));
  };
  if (max_steps < 1) bad("max_steps", static_cast<double>(max_steps), ">= 1");
  if (!(contact_stiffness_ratio >= 10.0)) bad("contact_stiffness_ratio", contact_stiffness_ratio, ">= 10");
  if (!(damping_ratio > 0.0 && damping_ratio <= 10.0)) bad("damping_ratio", damping_ratio, "0 < zeta <= 10");
  if (!(settle_fraction > 0.0 && settle_fraction <= 10.0)) bad("settle_fraction", settle_fraction, "0 < f <= 10");
  if (!(particle_density_kg_per_m3 > 0.0)) bad("particle_density_kg_per_m3", particle_density_kg_per_m3, "> 0");
  if (!(steps_per_contact >= 1.0)) bad("steps_per_contact", steps_per_contact, ">= 1");
  if (!(jump_slowdown >= 1.0 && jump_slowdown <= 1000.0)) bad("jump_slowdown", jump_slowdown, "1 <= s <= 1000");
  if (!(jump_window_samples >= 0.0)) bad("jump_window_samples", jump_window_samples, ">= 0");
}

DemPlan plan_dem_check(const ForceCurve& measured, const Result& result, const DemCheckOptions& options) {
  check_stages(result);
  const Planned p = plan_stage(measured, result.stage_parameters.front(), result.stage_effects.front(), options);
  DemPlan out;
  out.speed_m_per_s = p.speed;
  out.time_step_s = p.dt;
  out.contact_stiffness_N_per_m = p.setup.contact_k;
  out.travel_m = 2.0 * p.z_max - p.z_min;
  out.steps = p.steps;
  return out;
}

DemCheck dem_check(const ForceCurve& measured, const Options& options, const Result& result,
                   const DemCheckOptions& dem_options) {
  dem_options.validate();
  check_stages(result);
  const auto t0 = std::chrono::steady_clock::now();
  // Plan every stage first, so a run that would be too long is refused before any runs.
  std::vector<Planned> plans;
  for (std::size_t s = 0; s < result.stage_parameters.size(); ++s) {
    plans.push_back(plan_stage(measured, result.stage_parameters[s], result.stage_effects[s], dem_options));
    const Planned& p = plans.back();
    const std::size_t steps = p.steps;
    if (steps > dem_options.max_steps)
      throw InvalidArgument(fmt::format(
          "DEM check: stage {} needs {} steps (piezo travel {:.4g} m at the quasi-static DEM speed {:.3g} m/s, time "
          "step {:.3g} s from the contact period), more than the limit of {} (--dem-max-steps); raise the limit or "
          "use a curve with fewer samples",
          s, steps, 2.0 * p.z_max - p.z_min, p.speed, p.dt, dem_options.max_steps));
  }
  DemCheck out;
  out.measured_speed_m_per_s = result.stage_parameters.front().speed_m_per_s;
  out.speed_m_per_s = plans.front().speed;
  out.time_step_s = plans.front().dt;
  out.contact_stiffness_N_per_m = plans.front().setup.contact_k;
  for (std::size_t s = 0; s < plans.size(); ++s) {
    DemStage st = run_stage(measured, options, result.stage_parameters[s], result.stage_effects[s], plans[s],
                            dem_options);
    st.label = s == 0 ? "base" : "after " + result.steps[s - 1].effect;
    out.steps += st.steps;
    out.stages.push_back(std::move(st));
  }
  if (out.speed_m_per_s != out.measured_speed_m_per_s)
    out.notes.push_back(fmt::format(
        "the DEM ran at {:.3g} m/s (measured {:.3g} m/s): the speed at which the tip settles within {:g} of a sample "
        "spacing; speed-dependent forces (drag) are scaled to the measured speed",
        out.speed_m_per_s, out.measured_speed_m_per_s, dem_options.settle_fraction));
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace afm::diagnose
