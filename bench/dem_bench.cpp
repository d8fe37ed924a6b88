// DEM and quasi-static simulator speed (issue 7 targets: the thesis pull-off run under
// 2 s on one core; a 2000-point quasi-static curve under 20 ms). Each figure is printed
// with its ratio to a baseline measured in the same run: one evaluation of the tip-sample
// force law (MFiX vdW + linear spring-dashpot), the cheapest unit of work both codes do.
#include <chrono>
#include <cmath>
#include <ctime>
#include <vector>

#include <benchmark/benchmark.h>

#include "afm/dem.hpp"
#include "afm/forces.hpp"
#include "afm/simulate.hpp"

namespace {

/// ns per force-law evaluation, measured now (so the ratio shares the machine's state):
/// wall clock and process CPU time (std::clock; on a machine shared with other jobs the
/// CPU figures are the comparable ones).
struct Baseline {
  double wall_ns = 0, cpu_ns = 0;
};
Baseline baseline_ns_per_eval() {
  const std::size_t n = 20'000'000;
  volatile double sink = 0;
  double D = 0.1e-9;
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  for (std::size_t i = 0; i < n; ++i) {
    D += 1e-18;
    const double F = afm::forces::mfix_vdw_sphere_wall_force(0.111e-20, 10e-6, D, 0.165e-9, 100e-9, 3.32e-6) +
                     afm::forces::linear_spring_dashpot_force(620.0, 1e-6, -D, 1e-6);
    sink = sink + F;
  }
  const std::clock_t c1 = std::clock();
  const auto t1 = std::chrono::steady_clock::now();
  (void)sink;
  return {std::chrono::duration<double, std::nano>(t1 - t0).count() / double(n),
          double(c1 - c0) / double(CLOCKS_PER_SEC) * 1e9 / double(n)};
}

void BM_ForceLawBaseline(benchmark::State& state) {
  double D = 0.1e-9;
  for (auto _ : state) {
    D += 1e-18;
    const double F = afm::forces::mfix_vdw_sphere_wall_force(0.111e-20, 10e-6, D, 0.165e-9, 100e-9, 3.32e-6) +
                     afm::forces::linear_spring_dashpot_force(620.0, 1e-6, -D, 1e-6);
    benchmark::DoNotOptimize(F);
  }
}
BENCHMARK(BM_ForceLawBaseline);

// The thesis run: three-particle model, dt = 2.5 ns, 1 um/s, approach 30 nm and retract
// past the snap-off (about 5.4e7 steps).
void BM_ThesisPulloffDem(benchmark::State& state) {
  const Baseline base = baseline_ns_per_eval();
  afm::dem::PulloffScenario s;
  if (state.range(0) == 1) s.model = afm::dem::CantileverModel::ideal_spring;
  afm::dem::PulloffRun r;
  for (auto _ : state) {
    r = afm::dem::run_pulloff(s);
    const double po = r.pulloff_deflection_m;
    benchmark::DoNotOptimize(po);
  }
  state.counters["steps"] = double(r.steps);
  state.counters["wall_s"] = r.wall_s;
  state.counters["ns_per_step"] = r.ns_per_step;
  state.counters["cpu_s"] = r.cpu_s;
  state.counters["cpu_ns_per_step"] = r.cpu_ns_per_step;
  state.counters["baseline_ns_per_eval"] = base.wall_ns;
  state.counters["baseline_cpu_ns_per_eval"] = base.cpu_ns;
  state.counters["step_over_baseline"] = r.ns_per_step / base.wall_ns;
  state.counters["cpu_step_over_baseline"] = r.cpu_ns_per_step / base.cpu_ns;
  state.counters["pulloff_nm"] = r.pulloff_deflection_m * 1e9;
  state.SetLabel(s.model == afm::dem::CantileverModel::three_particle ? "three_particle" : "ideal_spring");
}
BENCHMARK(BM_ThesisPulloffDem)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kSecond);

void BM_QuasiStatic2000(benchmark::State& state) {
  const Baseline base = baseline_ns_per_eval();
  afm::sim::SimulationParameters p;
  p.points = 2000;
  std::vector<afm::sim::Effect> e{afm::sim::Asperity{}};
  if (state.range(0) == 1) {
    afm::sim::DoubleLayer dl;
    dl.debye_length_m = 5e-9;
    e.push_back(dl);
    e.push_back(afm::sim::HydrodynamicDrag{});
    e.push_back(afm::sim::ThermalDrift{1e-9, 0});
    p.noise_m = 0.1e-9;
  }
  std::size_t evals = 0;
  double total_ns = 0;
  std::size_t curves = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = afm::sim::simulate(p, e);
    total_ns += std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
    ++curves;
    evals = r.force_evaluations;
    const double po = r.pulloff_deflection_m;
    benchmark::DoNotOptimize(po);
  }
  const double ns_per_curve = total_ns / double(curves);
  state.counters["force_evals"] = double(evals);
  state.counters["ms_per_curve"] = ns_per_curve * 1e-6;
  state.counters["baseline_ns_per_eval"] = base.wall_ns;
  state.counters["curve_over_baseline"] = ns_per_curve / base.wall_ns;  // in force-law evaluations
  state.SetLabel(state.range(0) == 1 ? "asperity+double_layer+drag+drift+noise" : "asperity");
}
BENCHMARK(BM_QuasiStatic2000)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
