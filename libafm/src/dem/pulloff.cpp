// The AFM pull-off scenario on the DEM solver (thesis section 5.3.1), its quasi-static
// counterpart, and the LAMMPS export (afm/dem.hpp).
#include <chrono>
#include <algorithm>
#include <cmath>
#include <ctime>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "afm/dem.hpp"
#include "afm/error.hpp"
#include "afm/simulate.hpp"
#include "core/process.hpp"

namespace afm::dem {

namespace {

constexpr int kPiezo = 0, kSpring = 1, kTip = 2, kWall = 3;

[[noreturn]] void bad(const char* field, double v, const char* rule) {
  throw InvalidArgument(fmt::format("PulloffScenario::{} = {}. Violated constraint: {}", field, v, rule));
}

double radius(const PulloffScenario& s) { return 0.5 * s.particle_diameter_m; }
double mass(const PulloffScenario& s) { return forces::sphere_mass(s.particle_density_kg_per_m3, radius(s)); }
double series2(double a, double b) { return 1.0 / (1.0 / (2.0 * a) + 1.0 / (2.0 * b)); }

VdwCohesion tip_sample_cohesion(const PulloffScenario& s) {
  VdwCohesion c;
  c.hamaker_J = s.hamaker_tip_sample_J;
  c.inner_cutoff_m = s.inner_cutoff_m;
  c.outer_cutoff_m = s.outer_cutoff_m;
  if (s.asperity_fraction > 0) {
    if (s.radius_fraction_model)
      c.radius_fraction = s.asperity_fraction;
    else
      c.asperity_radius_m = s.asperity_fraction * radius(s);
  }
  return c;
}

double tip_wall_force(const PulloffScenario& s, double D) {
  const VdwCohesion c = tip_sample_cohesion(s);
  return forces::mfix_vdw_sphere_wall_force(c.hamaker_J, radius(s) * c.radius_fraction, D, c.inner_cutoff_m,
                                            c.outer_cutoff_m, c.asperity_radius_m);
}

double retract_beyond(const PulloffScenario& s) {
  if (s.retract_beyond_m > 0) return s.retract_beyond_m;
  return 1.3 * s.predicted_pulloff_force() / s.chain_stiffness() + 5e-9;
}

void fill_metadata(const PulloffScenario& s, Metadata& m, const char* software) {
  m.spring_constant_N_per_m = s.cantilever_stiffness_N_per_m;
  m.tip_radius_m = radius(s);
  m.velocity_m_per_s = s.speed_m_per_s;
  m.hamaker_J = s.hamaker_tip_sample_J;
  m.cutoff_distance_m = s.inner_cutoff_m;
  m.probe = s.probe;
  m.sample = s.sample;
  m.environment = s.environment;
  m.instrument = "simulation";
  m.software = software;
  m.format = "native";
  m.extra["dem.model"] = s.model == CantileverModel::three_particle ? "three_particle" : "ideal_spring";
  m.extra["dem.piezo_tip_stiffness_N_per_m"] = fmt::format("{:.10g}", s.piezo_tip_stiffness_N_per_m);
  m.extra["dem.chain_stiffness_N_per_m"] = fmt::format("{:.10g}", s.chain_stiffness());
  m.extra["dem.tip_wall_stiffness_N_per_m"] = fmt::format("{:.10g}", s.contact_stiffness());
  m.extra["dem.time_step_s"] = fmt::format("{:.10g}", s.time_step_s);
  m.extra["dem.asperity_fraction"] = fmt::format("{:.10g}", s.asperity_fraction);
  m.extra["dem.roughness_model"] =
      s.asperity_fraction <= 0 ? "smooth" : (s.radius_fraction_model ? "radius_fraction" : "asperity_bracket");
  m.extra["dem.outer_cutoff_nm"] = fmt::format("{:.10g}", s.outer_cutoff_m * 1e9);
  m.extra["dem.hamaker_model_J"] = fmt::format("{:.10g}", s.hamaker_model_J);
}

}  // namespace

void PulloffScenario::validate() const {
  auto pos = [](const char* f, double v) {
    if (!(v > 0) || !std::isfinite(v)) bad(f, v, "> 0 and finite");
  };
  pos("particle_diameter_m", particle_diameter_m);
  pos("particle_density_kg_per_m3", particle_density_kg_per_m3);
  pos("time_step_s", time_step_s);
  pos("speed_m_per_s", speed_m_per_s);
  pos("cantilever_stiffness_N_per_m", cantilever_stiffness_N_per_m);
  pos("piezo_tip_stiffness_N_per_m", piezo_tip_stiffness_N_per_m);
  pos("inner_cutoff_m", inner_cutoff_m);
  pos("output_spacing_m", output_spacing_m);
  if (!(hamaker_tip_sample_J >= 0)) bad("hamaker_tip_sample_J", hamaker_tip_sample_J, ">= 0");
  if (!(hamaker_model_J >= 0)) bad("hamaker_model_J", hamaker_model_J, ">= 0");
  if (!(outer_cutoff_m > inner_cutoff_m))
    throw InvalidArgument(fmt::format("PulloffScenario::outer_cutoff_m = {} and inner_cutoff_m = {}. Violated "
                                      "constraint: outer_cutoff_m > inner_cutoff_m",
                                      outer_cutoff_m, inner_cutoff_m));
  if (!(asperity_fraction >= 0 && asperity_fraction <= 1)) bad("asperity_fraction", asperity_fraction, "0 <= f <= 1");
  if (!(restitution_tip_wall > 0 && restitution_tip_wall <= 1)) bad("restitution_tip_wall", restitution_tip_wall, "0 < e <= 1");
  if (!(restitution_model > 0 && restitution_model <= 1)) bad("restitution_model", restitution_model, "0 < e <= 1");
  if (!(spring_damping_ratio >= 0)) bad("spring_damping_ratio", spring_damping_ratio, ">= 0");
  if (!(tip_wall_stiffness_N_per_m >= 0)) bad("tip_wall_stiffness_N_per_m", tip_wall_stiffness_N_per_m, ">= 0");
  if (!(start_gap_m >= 0)) bad("start_gap_m", start_gap_m, ">= 0");
  if (!(press_travel_m >= 0)) bad("press_travel_m", press_travel_m, ">= 0");
  if (!(retract_beyond_m >= 0)) bad("retract_beyond_m", retract_beyond_m, ">= 0");
  if (speed_m_per_s * time_step_s > output_spacing_m)
    throw InvalidArgument(fmt::format(
        "PulloffScenario::speed_m_per_s = {} and time_step_s = {}: the piezo moves {:.4g} m per step, more than "
        "output_spacing_m = {}. Violated constraint: speed x time_step <= output_spacing",
        speed_m_per_s, time_step_s, speed_m_per_s * time_step_s, output_spacing_m));
  if (start_gap_m + press_travel_m < 10.0 * output_spacing_m)
    throw InvalidArgument(fmt::format("PulloffScenario::start_gap_m + press_travel_m = {} m. Violated constraint: at "
                                      "least 10 x output_spacing_m = {} m",
                                      start_gap_m + press_travel_m, 10.0 * output_spacing_m));
  const double steps = (2.0 * (start_gap_m + press_travel_m) + retract_beyond(*this)) / (speed_m_per_s * time_step_s);
  if (steps > 2e10)
    throw InvalidArgument(fmt::format("PulloffScenario: {:.3g} steps (travel / (speed x time_step)); at most 2e10", steps));
  if (model == CantileverModel::three_particle) {
    // The glue between model particles must hold the largest tension the tip can pull.
    const double R = radius(*this);
    const double glue = -forces::mfix_vdw_sphere_sphere_force(hamaker_model_J, R, 0.0, inner_cutoff_m, outer_cutoff_m, 0.0);
    const double pull = predicted_pulloff_force();
    if (!(glue > 1.5 * pull))
      throw InvalidArgument(fmt::format(
          "PulloffScenario::hamaker_model_J = {} and hamaker_tip_sample_J = {}: the model particles' glue ({:.4g} N) "
          "must exceed 1.5 x the tip-sample pull-off ({:.4g} N) or the chain breaks first",
          hamaker_model_J, hamaker_tip_sample_J, glue, pull));
  }
}

double PulloffScenario::chain_stiffness() const {
  if (model == CantileverModel::ideal_spring) return cantilever_stiffness_N_per_m;
  const double K = piezo_tip_stiffness_N_per_m, k = cantilever_stiffness_N_per_m;
  return 1.0 / (1.0 / (2.0 * K) + 1.0 / k + 1.0 / (2.0 * K));
}

double PulloffScenario::contact_stiffness() const {
  return tip_wall_stiffness_N_per_m > 0 ? tip_wall_stiffness_N_per_m : 2.0 * piezo_tip_stiffness_N_per_m;
}

double PulloffScenario::predicted_pulloff_force() const { return -tip_wall_force(*this, inner_cutoff_m); }

namespace {

// The largest deflection the quasi-static chain can reach is the piezo travel into contact
// (start gap + press travel) or the cohesion law's pull-off stretch on the retract. Ten times
// that is no dynamics of a quasi-static measurement but a numerical blow-up, or a model chain
// pulled apart (three-particle glue broken).
double divergence_bound(const PulloffScenario& s) {
  return 10.0 * (s.start_gap_m + s.press_travel_m + s.predicted_pulloff_force() / s.chain_stiffness());
}

InvalidArgument diverged(const PulloffScenario& s, double t_s, double deflection_m, double bound_m) {
  return InvalidArgument(fmt::format(
      "DEM pull-off: the run diverged at t = {:.4g} s: the deflection reached {:.4g} nm, beyond 10 x the largest "
      "quasi-static deflection ({:.4g} nm). Lower the piezo speed (now {:.4g} um/s; the thesis runs 1 um/s) or the "
      "time step (now {:.4g} ns)",
      t_s, deflection_m / 1e-9, bound_m / 10.0 / 1e-9, s.speed_m_per_s / 1e-6, s.time_step_s / 1e-9));
}

}  // namespace

PulloffRun run_pulloff(const PulloffScenario& s, const ProgressFn& progress) {
  s.validate();
  const double R = radius(s), m = mass(s);
  const double v = s.speed_m_per_s, dt = s.time_step_s;
  Settings set;
  set.time_step_s = dt;
  if (s.gravity) set.gravity_m_per_s2 = {0, 0, -9.81};
  set.skin_m = std::max(20e-9, 0.2 * (s.start_gap_m + s.press_travel_m + retract_beyond(s)));
  System sys(set);
  sys.set_type_name(kPiezo, "piezo");
  sys.set_type_name(kSpring, "spring");
  sys.set_type_name(kTip, "tip");
  sys.set_type_name(kWall, "sample wall");
  sys.add_wall(Wall{{0, 0, 0}, {0, 0, 1}, kWall});

  const double k_chain = s.chain_stiffness();
  // Start in equilibrium with the (small) attraction at the start gap.
  double F0 = 0;
  for (int it = 0; it < 20; ++it) F0 = tip_wall_force(s, s.start_gap_m + F0 / k_chain);
  const double z_tip = R + s.start_gap_m + F0 / k_chain;

  PairModel tw;
  tw.normal = LinearNormal{s.contact_stiffness(), s.restitution_tip_wall};
  tw.cohesion = tip_sample_cohesion(s);
  sys.set_pair_model(kTip, kWall, tw);

  double L_free = 0;  // undeformed piezo-tip centre distance
  std::size_t i_piezo = 0, i_tip = 0;
  if (s.model == CantileverModel::three_particle) {
    const double K = s.piezo_tip_stiffness_N_per_m, k = s.cantilever_stiffness_N_per_m;
    const double k_ps = series2(K, k), k_st = series2(k, K);
    VdwCohesion glue;
    glue.hamaker_J = s.hamaker_model_J;
    glue.inner_cutoff_m = s.inner_cutoff_m;
    glue.outer_cutoff_m = s.outer_cutoff_m;
    PairModel ps, st;
    ps.normal = LinearNormal{k_ps, s.restitution_model};
    ps.cohesion = glue;
    st.normal = LinearNormal{k_st, s.restitution_model};
    st.cohesion = glue;
    sys.set_pair_model(kPiezo, kSpring, ps);
    sys.set_pair_model(kSpring, kTip, st);
    const double F_glue = -forces::mfix_vdw_sphere_sphere_force(s.hamaker_model_J, R, 0.0, s.inner_cutoff_m,
                                                                 s.outer_cutoff_m, 0.0);
    // Overlaps at rest: k_n overlap = glue (+ the tip's pull F0 < 0 stretches both).
    const double ov_st = (F_glue + F0) / k_st, ov_ps = (F_glue + F0) / k_ps;
    L_free = 4.0 * R - F_glue / k_st - F_glue / k_ps;
    i_tip = sys.add_particle(Particle{{0, 0, z_tip}, {}, {}, R, m, kTip, false, {}, {}});
    const double z_spring = z_tip + 2.0 * R - ov_st;
    sys.add_particle(Particle{{0, 0, z_spring}, {}, {}, R, m, kSpring, false, {}, {}});
    i_piezo = sys.add_particle(Particle{{0, 0, z_spring + 2.0 * R - ov_ps}, {0, 0, -v}, {}, R, m, kPiezo, true, {}, {}});
  } else {
    L_free = 4.0 * R;
    i_tip = sys.add_particle(Particle{{0, 0, z_tip}, {}, {}, R, m, kTip, false, {}, {}});
    i_piezo = sys.add_particle(Particle{{0, 0, z_tip + L_free - F0 / s.cantilever_stiffness_N_per_m}, {0, 0, -v}, {}, R,
                                        m, kPiezo, true, {}, {}});
    const double c = 2.0 * s.spring_damping_ratio * std::sqrt(m * s.cantilever_stiffness_N_per_m);
    sys.add_bond(Bond{i_tip, i_piezo, s.cantilever_stiffness_N_per_m, L_free, c});
  }
  sys.validate();

  PulloffRun run;
  run.warnings = sys.warnings();
  const double z_piezo0 = sys.particles()[i_piezo].position_m.z;
  const double z_max = s.start_gap_m + s.press_travel_m;
  const double z_min = -retract_beyond(s);
  const std::size_t n_app = static_cast<std::size_t>(std::llround(z_max / (v * dt)));
  const std::size_t n_ret = static_cast<std::size_t>(std::llround((z_max - z_min) / (v * dt)));
  const std::size_t every = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(s.output_spacing_m / (v * dt))));

  Segment app, ret;
  app.kind = SegmentKind::approach;
  app.label = "extend";
  ret.kind = SegmentKind::retract;
  ret.label = "retract";
  app.deflection_unit = ret.deflection_unit = DeflectionUnit::metre;
  const std::vector<Particle>& P = std::as_const(sys).particles();
  const double bound = divergence_bound(s);
  auto sample = [&](Segment& seg) {
    const double zp = P[i_piezo].position_m.z, zt = P[i_tip].position_m.z;
    const double d = L_free - (zp - zt);
    if (!(std::abs(d) <= bound)) throw diverged(s, sys.time_s(), d, bound);
    seg.z_m.push_back(z_piezo0 - zp);
    seg.deflection.push_back(d);
    seg.time_s.push_back(sys.time_s());
  };
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  // The solver runs `every` steps at a time between samples (its lean inner loop), plus a
  // last sample at the end of each segment.
  const double all_steps = double(n_app + n_ret);
  const std::size_t report_every = std::max<std::size_t>(1, (n_app + n_ret) / 500);
  std::size_t steps_before = 0, next_report = report_every;
  auto segment = [&](Segment& seg, std::size_t n_steps) {
    sample(seg);
    for (std::size_t done = 0; done < n_steps;) {
      const std::size_t k = std::min(every, n_steps - done);
      sys.run(k);
      done += k;
      sample(seg);
      if (progress && steps_before + done >= next_report) {
        progress(double(steps_before + done) / all_steps);
        next_report = steps_before + done + report_every;
      }
    }
    steps_before += n_steps;
  };
  segment(app, n_app);
  sys.particles()[i_piezo].velocity_m_per_s = {0, 0, v};
  segment(ret, n_ret);
  if (progress) progress(1.0);
  const std::clock_t c1 = std::clock();
  const auto t1 = std::chrono::steady_clock::now();
  app.duration_s = double(n_app) * dt;
  ret.duration_s = double(n_ret) * dt;
  run.steps = n_app + n_ret;
  run.wall_s = std::chrono::duration<double>(t1 - t0).count();
  run.ns_per_step = run.wall_s * 1e9 / double(run.steps);
  run.cpu_s = double(c1 - c0) / double(CLOCKS_PER_SEC);
  run.cpu_ns_per_step = run.cpu_s * 1e9 / double(run.steps);
  run.curve.segments.push_back(std::move(app));
  run.curve.segments.push_back(std::move(ret));
  fill_metadata(s, run.curve.meta, "libafm DEM");
  const auto po = sim::simple_pulloff(run.curve);
  run.pulloff_deflection_m = po.pulloff_deflection_m;
  run.pulloff_force_N = po.pulloff_deflection_m * s.cantilever_stiffness_N_per_m;
  run.snap_in_force_N = po.snap_in_deflection_m * s.cantilever_stiffness_N_per_m;
  return run;
}

ForceCurve quasi_static_pulloff(const PulloffScenario& s, std::size_t points) {
  s.validate();
  sim::SimulationParameters p;
  p.spring_constant_N_per_m = s.cantilever_stiffness_N_per_m;
  if (s.model == CantileverModel::three_particle) p.series_stiffness_N_per_m = s.piezo_tip_stiffness_N_per_m;
  p.tip_radius_m = radius(s);
  p.hamaker_J = s.hamaker_tip_sample_J;
  p.cutoff_distance_m = s.inner_cutoff_m;
  p.outer_cutoff_m = s.outer_cutoff_m;
  p.contact_stiffness_N_per_m = s.contact_stiffness();
  p.speed_m_per_s = s.speed_m_per_s;
  p.start_gap_m = s.start_gap_m;
  p.press_travel_m = s.press_travel_m;
  p.retract_beyond_m = retract_beyond(s);
  p.points = points;
  p.probe = s.probe;
  p.sample = s.sample;
  p.environment = s.environment;
  std::vector<sim::Effect> effects;
  if (s.asperity_fraction > 0) {
    sim::Asperity a;
    a.fraction = s.asperity_fraction;
    a.model = s.radius_fraction_model ? sim::RoughnessModel::radius_fraction : sim::RoughnessModel::asperity_bracket;
    effects.push_back(a);
  }
  return sim::simulate(p, effects).curve;
}

// --- LAMMPS ----------------------------------------------------------------------------

namespace {

/// A file name as one word of a LAMMPS input line: as it is when it has no blank, quote,
/// '#' (comment) or '$' (variable); otherwise in double quotes, inside which LAMMPS
/// neither splits, strips comments nor substitutes variables (LAMMPS manual, "Parsing
/// rules"). A name with a double quote or a line break cannot be written that way and is
/// refused.
std::string lammps_word(const std::string& file) {
  if (file.find_first_of("\"\r\n") != std::string::npos)
    throw InvalidArgument("export-lammps: the output file name " + file +
                          " contains a double quote or a line break, which a LAMMPS input line cannot hold");
  if (file.find_first_of(" \t'#$") == std::string::npos) return file;
  return '"' + file + '"';
}

}  // namespace

LammpsExport export_lammps(const PulloffScenario& s, const std::string& dump_file) {
  s.validate();
  if (s.model != CantileverModel::ideal_spring)
    throw InvalidArgument("export-lammps: only the ideal-spring model is exported (PulloffScenario::model = ideal_spring)");
  if (s.asperity_fraction > 0)
    throw InvalidArgument(fmt::format("export-lammps: LAMMPS' DMT model is smooth; PulloffScenario::asperity_fraction = {} "
                                      "must be 0",
                                      s.asperity_fraction));
  const double R = radius(s), m = mass(s), k = s.cantilever_stiffness_N_per_m;
  const double v = s.speed_m_per_s, dt = s.time_step_s;
  const double gamma = forces::surface_energy(s.hamaker_tip_sample_J, s.inner_cutoff_m);
  // Hertz part of DMT: choose E so that the contact stiffness at the pull-off load's
  // Hertz overlap is of the order of our linear tip-wall stiffness (only the contact slope
  // depends on it, not the pull-off).
  const double kc = s.contact_stiffness();
  const double F = s.predicted_pulloff_force();
  // 2 E* sqrt(R d) = kc and (4/3) E* sqrt(R) d^1.5 = F  =>  d = 1.5 F / kc
  const double d = 1.5 * F / kc;
  const double e_star = kc / (2.0 * std::sqrt(R * d));
  const double nu = 0.3;
  // LAMMPS' wall contact: E_eff = E / (2 (1 - nu^2)) for identical wall and particle
  // material (its mixing rule); so E = 2 (1 - nu^2) E*.
  const double E = 2.0 * (1.0 - nu * nu) * e_star;
  const double c = 2.0 * s.spring_damping_ratio * std::sqrt(m * k);
  const double z_tip = R + s.start_gap_m;
  const double L = 4.0 * R;
  const double z_max = s.start_gap_m + s.press_travel_m;
  const double z_min = -retract_beyond(s);
  const std::size_t n_app = static_cast<std::size_t>(std::llround(z_max / (v * dt)));
  const std::size_t n_ret = static_cast<std::size_t>(std::llround((z_max - z_min) / (v * dt)));
  const std::size_t every = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(s.output_spacing_m / (v * dt))));
  std::ostringstream o;
  o << "# libafm export-lammps: AFM pull-off, ideal cantilever spring, smooth DMT cohesion\n"
    << "# surface energy gamma = A/(24 pi D0^2) = " << fmt::format("{:.10g}", gamma)
    << " J/m^2 (A = " << fmt::format("{:.10g}", s.hamaker_tip_sample_J) << " J, D0 = "
    << fmt::format("{:.10g}", s.inner_cutoff_m) << " m); DMT pull-off 4 pi gamma R = "
    << fmt::format("{:.10g}", 4 * forces::kPi * gamma * R) << " N\n"
    << "units si\natom_style sphere\ndimension 3\nboundary f f f\natom_modify map array\n"
    << fmt::format("region box block {0:.10g} {1:.10g} {0:.10g} {1:.10g} {2:.10g} {3:.10g} units box\n", -4 * R, 4 * R,
                   -R, z_tip + L + 4 * R)
    << "create_box 2 box\n"
    << fmt::format("create_atoms 1 single 0 0 {:.15g} units box\n", z_tip)
    << fmt::format("create_atoms 2 single 0 0 {:.15g} units box\n", z_tip + L)
    << fmt::format("set type * diameter {:.10g}\n", 2 * R)
    << fmt::format("set type * density {:.10g}\n", s.particle_density_kg_per_m3)
    << "group tip type 1\ngroup piezo type 2\n"
    << fmt::format("pair_style granular\npair_coeff * * dmt {0:.10g} {1:.10g} {2:.10g} {3:.10g} damping tsuji "
                   "tangential linear_nohistory 0.0 0.0\n",
                   E, s.restitution_tip_wall, nu, gamma)
    << fmt::format("neighbor {:.10g} bin\nneigh_modify every 1 delay 0 check yes\ncomm_modify vel yes\n", 0.01 * R)
    << fmt::format("timestep {:.10g}\n", dt)
    << fmt::format("fix wall tip wall/gran granular dmt {0:.10g} {1:.10g} {2:.10g} {3:.10g} damping tsuji "
                   "tangential linear_nohistory 0.0 0.0 zplane 0.0 NULL\n",
                   E, s.restitution_tip_wall, nu, gamma)
    << "fix integrate tip nve/sphere\n"
    << fmt::format("fix cantilever tip spring couple piezo {:.10g} NULL NULL {:.15g} 0.0\n", k, L)
    << fmt::format("fix damping tip viscous {:.10g}\n", c)
    << "variable ztip equal z[1]\nvariable zpiezo equal z[2]\n"
    << fmt::format("fix out all print {} \"$(step) $(v_ztip:%.15e) $(v_zpiezo:%.15e)\" file {} screen no\n", every,
                   lammps_word(dump_file))
    << "thermo 100000\n"
    << fmt::format("fix move piezo move linear 0 0 {:.10g}\nrun {}\nunfix move\n", -v, n_app)
    << fmt::format("fix move piezo move linear 0 0 {:.10g}\nrun {}\n", v, n_ret);
  LammpsExport out;
  out.input = o.str();
  out.steps = n_app + n_ret;
  out.output_every = every;
  return out;
}

ForceCurve read_lammps_output(const PulloffScenario& s, const std::string& dump_file) {
  std::ifstream f(dump_file);
  if (!f) throw Error("LAMMPS output: cannot open " + dump_file);
  const double R = radius(s), v = s.speed_m_per_s, dt = s.time_step_s;
  const double L = 4.0 * R;
  const double z_max = s.start_gap_m + s.press_travel_m;
  const std::size_t n_app = static_cast<std::size_t>(std::llround(z_max / (v * dt)));
  Segment app, ret;
  app.kind = SegmentKind::approach;
  app.label = "extend";
  ret.kind = SegmentKind::retract;
  ret.label = "retract";
  app.deflection_unit = ret.deflection_unit = DeflectionUnit::metre;
  std::string line;
  std::size_t lineno = 0;
  double zp0 = 0;
  bool first = true;
  long long last_step = -1;
  while (std::getline(f, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream is(line);
    long long step = 0;
    double zt = 0, zp = 0;
    if (!(is >> step >> zt >> zp))
      throw ParseError(dump_file, FileLocation{lineno, 1, std::nullopt, ""},
                       "LAMMPS output: expected \"step z_tip z_piezo\", found \"" + line.substr(0, 80) + "\"");
    if (step == last_step) continue;  // the second run repeats its first step
    last_step = step;
    if (first) {
      zp0 = zp;
      first = false;
    }
    Segment& seg = std::size_t(step) <= n_app ? app : ret;
    seg.z_m.push_back(zp0 - zp);
    seg.deflection.push_back(L - (zp - zt));
    seg.time_s.push_back(double(step) * dt);
  }
  if (app.size() < 5 || ret.size() < 5)
    throw ParseError(dump_file, FileLocation{lineno, std::nullopt, std::nullopt, ""},
                     fmt::format("LAMMPS output: {} approach and {} retract samples; expected at least 5 each (did "
                                 "LAMMPS finish?)",
                                 app.size(), ret.size()));
  ForceCurve c;
  c.segments.push_back(std::move(app));
  c.segments.push_back(std::move(ret));
  fill_metadata(s, c.meta, "LAMMPS (exported by libafm)");
  return c;
}

std::optional<std::string> find_lammps_executable() {
  if (const char* env = std::getenv("AFM_LAMMPS"); env != nullptr && *env != '\0') {
    if (std::filesystem::exists(env)) return std::string(env);
    return std::nullopt;
  }
  const char* path = std::getenv("PATH");
  if (path == nullptr) return std::nullopt;
  std::string p(path);
  for (const char* name : {"lmp", "lmp_serial", "lmp_mpi"}) {
    std::size_t start = 0;
    while (start <= p.size()) {
      const std::size_t end = std::min(p.find(':', start), p.size());
      const std::filesystem::path dir = p.substr(start, end - start);
      std::error_code ec;
      const auto candidate = dir / name;
      if (!dir.empty() && std::filesystem::is_regular_file(candidate, ec)) return candidate.string();
      start = end + 1;
    }
  }
  return std::nullopt;
}

LammpsRun run_lammps(const PulloffScenario& s, const std::string& work_dir) {
  const auto exe = find_lammps_executable();
  if (!exe) throw Error("LAMMPS: no lmp, lmp_serial or lmp_mpi on PATH (set AFM_LAMMPS to its path)");
  return run_lammps(s, work_dir, *exe);
}

LammpsRun run_lammps(const PulloffScenario& s, const std::string& work_dir, const std::string& executable) {
  if (executable.empty()) throw InvalidArgument("LAMMPS: empty executable name");
  const std::filesystem::path dir(work_dir);
  std::filesystem::create_directories(dir);
  const auto dump = (dir / "afm_lammps_out.txt").string();
  const auto input = dir / "in.afm_pulloff";
  const auto log = dir / "log.lammps";
  std::filesystem::remove(dump);
  const LammpsExport ex = export_lammps(s, dump);
  {
    std::ofstream f(input);
    f << ex.input;
    if (!f) throw Error("LAMMPS: cannot write " + input.string());
  }
  const auto t0 = std::chrono::steady_clock::now();
  const ProcessResult p =
      run_process({executable, "-in", input.string(), "-log", log.string(), "-screen", "none", "-nocite"}, "LAMMPS");
  const auto t1 = std::chrono::steady_clock::now();
  if (p.exit_status != 0)
    throw Error(fmt::format("LAMMPS: {} exited with status {} (see {})", executable, p.exit_status, log.string()));
  LammpsRun r;
  r.executable = executable;
  r.steps = ex.steps;
  r.wall_s = std::chrono::duration<double>(t1 - t0).count();
  r.cpu_s = p.cpu_s;
  r.curve = read_lammps_output(s, dump);
  r.pulloff_deflection_m = sim::simple_pulloff(r.curve).pulloff_deflection_m;
  return r;
}

}  // namespace afm::dem
