// Convergence of the three-particle cantilever model to the ideal spring as the piezo and
// tip particles stiffen (Lomboy 2012, thesis section 5.3.1, Fig. 5.6). Shared by
// `afm dem convergence` and `afm plot dem --convergence`.
#include <algorithm>

#include <fmt/format.h>

#include "afm/dem.hpp"
#include "afm/error.hpp"
#include "afm/forces.hpp"

namespace afm::dem {

ConvergenceStudy convergence_study(const PulloffScenario& base_in, const std::vector<double>& stiffness_N_per_m,
                                   const ProgressFn& progress) {
  if (stiffness_N_per_m.empty()) throw InvalidArgument("DEM convergence study: no piezo/tip stiffness given");
  for (double K : stiffness_N_per_m)
    if (!(K > 0)) throw InvalidArgument(fmt::format("DEM convergence study: stiffness {} N/m is not positive", K));
  PulloffScenario base = base_in;
  base.model = CantileverModel::three_particle;
  // The runs: the ideal spring (the reference), then the three-particle model per stiffness.
  std::vector<PulloffScenario> runs(1, base);
  runs[0].model = CantileverModel::ideal_spring;
  for (double K : stiffness_N_per_m) {
    PulloffScenario s = base;
    s.piezo_tip_stiffness_N_per_m = K;
    // Keep the tip-wall contact (k_n = 2K) resolved: dt <= t_c/50 (MFiX), with a 10 % margin.
    const double m = forces::sphere_mass(s.particle_density_kg_per_m3, 0.5 * s.particle_diameter_m);
    const double limit = forces::contact_duration(m, s.contact_stiffness()) / 50.0;
    s.time_step_s = std::min(s.time_step_s, 0.9 * limit);
    runs.push_back(s);
  }
  // Each run's share of the progress: its number of time steps (the same travel, so 1/dt).
  double all = 0;
  for (const auto& s : runs) all += 1.0 / s.time_step_s;
  double before = 0;
  std::vector<PulloffRun> results;
  for (const auto& s : runs) {
    const double share = (1.0 / s.time_step_s) / all;
    ProgressFn scaled;
    if (progress) scaled = [&](double f) { progress(before + share * f); };
    results.push_back(run_pulloff(s, scaled));
    before += share;
  }
  const PulloffRun& ref = results[0];
  ConvergenceStudy study;
  study.cantilever_stiffness_N_per_m = base.cantilever_stiffness_N_per_m;
  study.ideal_spring_pulloff_deflection_m = ref.pulloff_deflection_m;
  study.ideal_spring_steps = ref.steps;
  study.ideal_spring_wall_s = ref.wall_s;
  for (std::size_t i = 1; i < runs.size(); ++i) {
    const PulloffRun& r = results[i];
    ConvergencePoint p;
    p.piezo_tip_stiffness_N_per_m = runs[i].piezo_tip_stiffness_N_per_m;
    p.time_step_s = runs[i].time_step_s;
    p.pulloff_deflection_m = r.pulloff_deflection_m;
    p.ratio_to_ideal_spring = r.pulloff_deflection_m / ref.pulloff_deflection_m;
    p.steps = r.steps;
    p.wall_s = r.wall_s;
    study.points.push_back(p);
  }
  return study;
}

}  // namespace afm::dem
