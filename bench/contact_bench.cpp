// Contact-mechanics benchmarks: Monte Carlo draws per second for the Hamaker constant
// (target: 1e6 draws in under 0.5 s on one core) with the ratio to generating the same
// number of normal variates alone (the same GSL MT19937 + ziggurat generator), and the
// GUM evaluation time per result (autodiff sensitivities, budget).
#include <ctime>

#include <benchmark/benchmark.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "afm/hamaker.hpp"

namespace {

// CPU time of this thread: the one-core figure, unaffected by other load on the machine.
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

afm::contact::HamakerRequest mica(bool mc, std::size_t draws, afm::contact::ModelChoice model) {
  afm::contact::HamakerRequest q;
  q.deflection_m = 104.54e-9;
  q.deflection_u_m = 1.40e-9;
  q.spring_constant_N_per_m = 0.485;
  q.spring_constant_u_N_per_m = 0.006;
  q.radius_m = 76.98e-9;
  q.radius_u_m = 10.39e-9;
  q.model = model;
  q.elastic = afm::contact::ElasticPair{280e9, 0.2, 70.7e9, 0.25};
  q.monte_carlo = mc;
  q.mc.draws = draws;
  return q;
}

// CPU seconds to draw n x 4 standard normals (the Monte Carlo's inputs), measured in this run.
double normals_seconds(std::size_t draws) {
  gsl_rng* r = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(r, 1);
  double sink = 0.0;
  const double t0 = thread_cpu_s();
  for (std::size_t i = 0; i < 4 * draws; ++i) sink += gsl_ran_gaussian_ziggurat(r, 1.0);
  const double t1 = thread_cpu_s();
  benchmark::DoNotOptimize(sink);
  gsl_rng_free(r);
  return t1 - t0;
}

void run_mc(benchmark::State& state, afm::contact::ModelChoice model) {
  const auto draws = static_cast<std::size_t>(state.range(0));
  const auto q = mica(true, draws, model);
  double seconds = 0.0;
  std::size_t runs = 0;
  for (auto _ : state) {
    const double t0 = thread_cpu_s();
    auto r = afm::contact::estimate_hamaker(q);
    seconds += thread_cpu_s() - t0;
    ++runs;
    benchmark::DoNotOptimize(r.hamaker.mc->low);
  }
  const double per_run = seconds / static_cast<double>(runs);
  const double baseline = normals_seconds(draws);
  state.SetItemsProcessed(static_cast<int64_t>(runs * draws));
  state.counters["draws_per_s"] = static_cast<double>(draws) / per_run;
  state.counters["s_per_1e6_draws"] = per_run * 1e6 / static_cast<double>(draws);
  state.counters["baseline_normals_s"] = baseline;
  state.counters["ratio_to_normals"] = per_run / baseline;
}

void BM_MonteCarloHamakerDmt(benchmark::State& state) { run_mc(state, afm::contact::ModelChoice::dmt); }
BENCHMARK(BM_MonteCarloHamakerDmt)->Arg(1000000)->Unit(benchmark::kMillisecond);

void BM_MonteCarloHamakerMaugisDugdale(benchmark::State& state) {
  run_mc(state, afm::contact::ModelChoice::maugis_dugdale);
}
BENCHMARK(BM_MonteCarloHamakerMaugisDugdale)->Arg(200000)->Unit(benchmark::kMillisecond);

// Baseline alone, for the table: 4 normals per draw.
void BM_NormalVariatesBaseline(benchmark::State& state) {
  const auto draws = static_cast<std::size_t>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(normals_seconds(draws));
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * state.range(0));
}
BENCHMARK(BM_NormalVariatesBaseline)->Arg(1000000)->Unit(benchmark::kMillisecond);

// GUM per result (DMT, 4 inputs; and MD with its fixed point), no Monte Carlo.
void BM_GumHamakerDmt(benchmark::State& state) {
  const auto q = mica(false, 0, afm::contact::ModelChoice::dmt);
  for (auto _ : state) benchmark::DoNotOptimize(afm::contact::estimate_hamaker(q).hamaker.gum.expanded_uncertainty);
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_GumHamakerDmt)->Unit(benchmark::kMicrosecond);

void BM_GumHamakerMaugisDugdale(benchmark::State& state) {
  const auto q = mica(false, 0, afm::contact::ModelChoice::maugis_dugdale);
  for (auto _ : state) benchmark::DoNotOptimize(afm::contact::estimate_hamaker(q).hamaker.gum.expanded_uncertainty);
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
}
BENCHMARK(BM_GumHamakerMaugisDugdale)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
