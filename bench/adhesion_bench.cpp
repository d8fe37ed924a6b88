// Throughput of the per-curve adhesion chain (baseline x2, contact point, snap-in,
// snap-off, adhesion work) on 2 x 2000-point curves, one thread, against the time to
// parse the same curves from native-format text held in memory. Prints curves/s and the
// ratio (chain time / parse time) measured in the same run. Target: >= 20,000 curves/s.
#include <benchmark/benchmark.h>

#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include <fmt/format.h>

#include "afm/adhesion.hpp"
#include "afm/io.hpp"
#include "io/format.hpp"

namespace ad = afm::adhesion;

namespace {

constexpr std::size_t kCurves = 16;  // cycled, so the cache does not hold one curve only

const std::vector<afm::ForceCurve>& curves() {
  static const std::vector<afm::ForceCurve> c = [] {
    std::vector<afm::ForceCurve> v;
    for (std::size_t i = 0; i < kCurves; ++i) {
      ad::SyntheticCurveSpec s;
      s.points_per_segment = 2000;
      s.pulloff_deflection_m = (20.0 + 5.0 * static_cast<double>(i)) * 1e-9;
      s.tilt = 0.01;
      s.noise_m = 0.1e-9;
      v.push_back(ad::synthetic_curve(s, 1000 + i));
    }
    return v;
  }();
  return c;
}

const std::vector<std::shared_ptr<afm::io::detail::FileData>>& texts() {
  static const auto t = [] {
    std::vector<std::shared_ptr<afm::io::detail::FileData>> v;
    for (const auto& c : curves()) {
      std::ostringstream os;
      afm::io::write_native(c, os);
      auto fd = std::make_shared<afm::io::detail::FileData>();
      fd->display = "memory.csv";
      fd->bytes = os.str();
      v.push_back(std::move(fd));
    }
    return v;
  }();
  return t;
}

void BM_PulloffChain(benchmark::State& state) {
  const auto& cs = curves();
  ad::PulloffOptions o;
  o.contact.method = ad::ContactMethod::piecewise;
  std::size_t i = 0;
  for (auto _ : state) {
    auto r = ad::analyze_pulloff(cs[i++ % kCurves], o);
    benchmark::DoNotOptimize(r.pulloff_deflection_m);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_PulloffChain);

void BM_PulloffChainRov(benchmark::State& state) {
  const auto& cs = curves();
  ad::PulloffOptions o;
  o.contact.method = ad::ContactMethod::ratio_of_variances;
  std::size_t i = 0;
  for (auto _ : state) {
    auto r = ad::analyze_pulloff(cs[i++ % kCurves], o);
    benchmark::DoNotOptimize(r.pulloff_deflection_m);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_PulloffChainRov);

void BM_ParseNative(benchmark::State& state) {
  const auto& ts = texts();
  std::size_t i = 0;
  for (auto _ : state) {
    auto reader = afm::io::detail::open_native(ts[i++ % kCurves], {});
    auto c = reader->next();
    benchmark::DoNotOptimize(c);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_ParseNative);

class Capture : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs)
      if (r.run_type == Run::RT_Iteration && r.iterations > 0)
        seconds[r.benchmark_name()] = r.cpu_accumulated_time / static_cast<double>(r.iterations);
    ConsoleReporter::ReportRuns(runs);
  }
  std::map<std::string, double> seconds;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  Capture rep;
  benchmark::RunSpecifiedBenchmarks(&rep);
  benchmark::Shutdown();
  auto get = [&](const char* n) { auto it = rep.seconds.find(n); return it == rep.seconds.end() ? 0.0 : it->second; };
  const double chain = get("BM_PulloffChain"), rov = get("BM_PulloffChainRov"), parse = get("BM_ParseNative");
  if (chain > 0 && parse > 0) {
    std::cout << fmt::format(
        "\nadhesion chain (piecewise contact), 2 x 2000 points, 1 thread: {:.0f} curves/s "
        "(target >= 20000)\n",
        1.0 / chain);
    if (rov > 0) std::cout << fmt::format("adhesion chain (ratio of variances, the default): {:.0f} curves/s (target >= 20000)\n", 1.0 / rov);
    std::cout << fmt::format("native parse of the same curves (text in memory): {:.0f} curves/s\n", 1.0 / parse);
    std::cout << fmt::format("ratio chain time / parse time: piecewise {:.3f}, rov {:.3f} "
                             "(the analysis costs {:.1f} % / {:.1f} % of the parse)\n",
                             chain / parse, rov / parse, 100.0 * chain / parse, 100.0 * rov / parse);
  }
  return 0;
}
