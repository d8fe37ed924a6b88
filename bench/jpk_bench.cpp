// JPK force-map loading speed. For each file, three benchmarks in the same run:
//   Read        read the file's bytes (baseline 1),
//   Decompress  read the bytes and inflate every zip entry (baseline 2: the floor for any
//               reader of the format),
//   Load        afm::io::read_all: the whole reader (headers, conversion chain, curves).
// Each reports MB/s of the file and the CPU time per curve (s_per_curve); Load also reports its time as a
// multiple of the two baselines (x_read, x_decompress), measured in this process.
// Files come from shared/data/real (AFM_SHARED_DIR); a missing file skips its benchmarks.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "afm/io.hpp"
#include "io/zip.hpp"

namespace {

namespace fs = std::filesystem;

struct File {
  const char* name;
  std::size_t curves;
};

const File kFiles[] = {
    {"jpk/map-data-2021.11.05-17.37.44.432.jpk-force-map", 16},
    {"jpk/fmt-jpk-fd_map2x2_extracted.jpk-force-map", 4},
};

fs::path path_of(const File& f) {
  const char* env = std::getenv("AFM_SHARED_DIR");
  const fs::path shared = env != nullptr ? fs::path(env) : fs::path(AFM_SHARED_DIR);
  return shared / "data" / "real" / f.name;
}

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  in.seekg(0, std::ios::end);
  std::string s(static_cast<std::size_t>(in.tellg()), '\0');
  in.seekg(0);
  in.read(s.data(), static_cast<std::streamsize>(s.size()));
  return s;
}

std::size_t decompress_all(const fs::path& p) {
  const std::string bytes = read_bytes(p);
  afm::io::detail::ZipArchive zip(bytes, p.string());
  std::size_t total = 0;
  for (const auto& n : zip.names()) {
    if (!n.empty() && n.back() == '/') continue;
    total += zip.read(n).size();
  }
  return total;
}

template <class F>
double median_seconds(F&& f, int reps = 9) {
  std::vector<double> t;
  for (int i = 0; i < reps; ++i) {
    // Process CPU time, like the benchmarks' own figures (the machine may be busy).
    const std::clock_t a = std::clock();
    benchmark::DoNotOptimize(f());
    t.push_back(static_cast<double>(std::clock() - a) / CLOCKS_PER_SEC);
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

void set_counters(benchmark::State& state, const File& f, double bytes) {
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes) * state.iterations());
  state.counters["s_per_curve"] = benchmark::Counter(
      static_cast<double>(f.curves),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["curves"] = static_cast<double>(f.curves);
}

void BM_Read(benchmark::State& state, File f) {
  const auto p = path_of(f);
  if (!fs::exists(p)) return state.SkipWithError("shared data not found");
  for (auto _ : state) benchmark::DoNotOptimize(read_bytes(p));
  set_counters(state, f, static_cast<double>(fs::file_size(p)));
}

void BM_Decompress(benchmark::State& state, File f) {
  const auto p = path_of(f);
  if (!fs::exists(p)) return state.SkipWithError("shared data not found");
  for (auto _ : state) benchmark::DoNotOptimize(decompress_all(p));
  set_counters(state, f, static_cast<double>(fs::file_size(p)));
}

void BM_Load(benchmark::State& state, File f) {
  const auto p = path_of(f);
  if (!fs::exists(p)) return state.SkipWithError("shared data not found");
  const double t_read = median_seconds([&] { return read_bytes(p).size(); });
  const double t_inflate = median_seconds([&] { return decompress_all(p); });
  std::size_t n = 0;
  for (auto _ : state) {
    auto curves = afm::io::read_all(p);
    n = curves.size();
    benchmark::DoNotOptimize(curves.data());
  }
  if (n != f.curves) return state.SkipWithError("unexpected curve count");
  set_counters(state, f, static_cast<double>(fs::file_size(p)));
  const double t_load = median_seconds([&] { return afm::io::read_all(p).size(); });
  state.counters["x_read"] = t_load / t_read;
  state.counters["x_decompress"] = t_load / t_inflate;
}

const int kRegistered = [] {
  for (const File& f : kFiles) {
    const std::string tag = fs::path(f.name).filename().string();
    benchmark::RegisterBenchmark(("JpkRead/" + tag).c_str(), BM_Read, f)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("JpkDecompress/" + tag).c_str(), BM_Decompress, f)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("JpkLoad/" + tag).c_str(), BM_Load, f)->Unit(benchmark::kMillisecond);
  }
  return 0;
}();

}  // namespace

BENCHMARK_MAIN();
