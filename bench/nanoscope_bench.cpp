// Loading the 16x16 NanoScope force volume (256 curves of 1024 + 1024 int32 samples,
// 2.1 MB): time per curve and MB/s of afm::io::open + next() over every curve, against
// the baseline of reading the file's bytes alone, measured in the same run. Prints the
// ratio at the end. The file is ../shared/data/real/nanoscope/20200903_Egel2.0_00023.spm
// (AFM_SHARED_DIR overrides the shared folder).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <string>

#include "afm/io.hpp"

namespace {

std::size_t g_curves = 0;  // curves per load, for the summary

std::filesystem::path volume_file() {
  const char* env = std::getenv("AFM_SHARED_DIR");
  const std::filesystem::path shared = env && *env ? env : AFM_SHARED_DIR;
  return shared / "data" / "real" / "nanoscope" / "20200903_Egel2.0_00023.spm";
}

void BM_ReadBytesAlone(benchmark::State& state) {
  const auto path = volume_file();
  const auto size = std::filesystem::file_size(path);
  for (auto _ : state) {
    std::ifstream in(path, std::ios::binary);
    std::string bytes(size, '\0');
    in.read(bytes.data(), static_cast<std::streamsize>(size));
    benchmark::DoNotOptimize(bytes.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * size));
}
BENCHMARK(BM_ReadBytesAlone)->Unit(benchmark::kMillisecond);

void BM_LoadForceVolume(benchmark::State& state) {
  const auto path = volume_file();
  const auto size = std::filesystem::file_size(path);
  std::size_t curves = 0;
  for (auto _ : state) {
    auto reader = afm::io::open(path);
    curves = 0;
    while (auto c = reader->next()) {
      benchmark::DoNotOptimize(c->segments[0].deflection.data());
      ++curves;
    }
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * size));
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * curves));
  state.counters["curves"] = static_cast<double>(curves);
  g_curves = curves;
}
BENCHMARK(BM_LoadForceVolume)->Unit(benchmark::kMillisecond);

/// Console output plus a record of each benchmark's time per iteration.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs) {
      if (r.run_type == Run::RT_Iteration && r.iterations > 0) {
        time_s[r.benchmark_name()] = r.real_accumulated_time / static_cast<double>(r.iterations);
        cpu_s[r.benchmark_name()] = r.cpu_accumulated_time / static_cast<double>(r.iterations);
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }
  std::map<std::string, double> time_s, cpu_s;  // wall and CPU seconds per iteration
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  if (!std::filesystem::exists(volume_file())) {
    std::cerr << "bench_nanoscope: " << volume_file() << " not found (set AFM_SHARED_DIR)\n";
    return 1;
  }
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  auto load = reporter.time_s.find("BM_LoadForceVolume");
  auto base = reporter.time_s.find("BM_ReadBytesAlone");
  if (load != reporter.time_s.end() && base != reporter.time_s.end()) {
    const double mb = static_cast<double>(std::filesystem::file_size(volume_file())) / 1e6;
    const double n = static_cast<double>(g_curves ? g_curves : 1);
    std::cout << "\nNanoScope force volume (" << g_curves << " curves, " << mb << " MB):\n"
              << "  load: " << load->second * 1e6 / n << " us per curve, " << mb / load->second
              << " MB/s\n"
              << "  reading the bytes alone: " << mb / base->second << " MB/s\n"
              << "  ratio load / read-bytes, wall time: " << load->second / base->second << "\n";
    const double lc = reporter.cpu_s["BM_LoadForceVolume"], bc = reporter.cpu_s["BM_ReadBytesAlone"];
    std::cout << "  CPU time: load " << lc * 1e6 / n << " us per curve, " << mb / lc
              << " MB/s; read-bytes " << mb / bc << " MB/s; ratio " << lc / bc << "\n";
  }
  return 0;
}
