// Parse throughput of the text readers in MB/s (1 MB = 1e6 bytes), each with its ratio to
// a baseline over the same bytes in the same run: counting the newlines with memchr, i.e.
// reading every byte once without parsing. The inputs are generated here (no files):
//  - native: a ~20 MB afm-curve file (approach + retract, z, deflection, time columns);
//  - jpk-text: a ~20 MB JPK "TEXT EXPORT" with the 9 columns of a CellHesion export.
// The readers are called on the bytes in memory, so disk and gzip are not measured.
// Target (issue 2): at least 200 MB/s per core on the native format.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <string>

#include <fmt/format.h>

#include "afm/io.hpp"
#include "io/format.hpp"

namespace {

using afm::io::detail::FileData;

std::shared_ptr<FileData> make_native(std::size_t points_per_segment) {
  afm::ForceCurve c;
  c.meta.spring_constant_N_per_m = 0.485;
  c.meta.deflection_sensitivity_m_per_V = 45.1e-9;
  std::mt19937_64 rng(42);
  std::normal_distribution<double> noise(0.0, 0.05e-9);
  double t = 0.0;
  for (auto kind : {afm::SegmentKind::approach, afm::SegmentKind::retract}) {
    afm::Segment s;
    s.kind = kind;
    s.deflection_unit = afm::DeflectionUnit::metre;
    for (std::size_t i = 0; i < points_per_segment; ++i) {
      const double z = kind == afm::SegmentKind::approach
                           ? 1e-12 * static_cast<double>(i) * 1.7
                           : 1e-12 * static_cast<double>(points_per_segment - i) * 1.7;
      s.z_m.push_back(z);
      s.deflection.push_back(noise(rng) + (z > 2e-7 ? 0.3 * (z - 2e-7) : 0.0));
      s.time_s.push_back(t);
      t += 1e-6;
    }
    c.segments.push_back(std::move(s));
  }
  std::ostringstream out;
  afm::io::write_native(c, out);
  auto fd = std::make_shared<FileData>();
  fd->display = "generated.csv";
  fd->bytes = out.str();
  return fd;
}

std::shared_ptr<FileData> make_jpk(std::size_t points_per_segment) {
  std::string s = "# TEXT EXPORT\n# data-description.instrument: bench\n";
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 1e-10);
  const char* names[] = {"extend", "retract"};
  for (int seg = 0; seg < 2; ++seg) {
    s += fmt::format(
        "\n# index: 0\n#\n# segmentIndex: {}\n# segment: {}\n"
        "# columns: smoothedMeasuredHeight vDeflection height cellhesion-height "
        "smoothedCapacitiveSensorHeight capacitiveSensorHeight measuredHeight seriesTime time\n"
        "# sensitivity: 6.086E-8\n# springConstant: 0.061\n"
        "# calibrationSlots: nominal force nominal calibrated nominal nominal nominal elapsed "
        "elapsed\n# units: m N m m m m m s s\n#\n",
        seg, names[seg]);
    for (std::size_t i = 0; i < points_per_segment; ++i) {
      const double f = static_cast<double>(seg == 0 ? i : points_per_segment - i);
      const double h = 5.1662635E-5 - f * 1e-8;
      const double t = static_cast<double>(i) * 1e-3 + 5e-4;
      fmt::format_to(std::back_inserter(s), "{:.8g} {:.9g} {:.8g} {:.8g} {:.8g} {:.8g} {:.8g} {:.5g} {:.5g}\n",
                     h * 0.91, 1.12304654E-8 + noise(rng), h, h * 0.7, h * 0.91, h * 0.9101,
                     h * 0.9102, t + seg * 3.0, t);
    }
  }
  auto fd = std::make_shared<FileData>();
  fd->display = "generated.txt";
  fd->bytes = std::move(s);
  return fd;
}

const std::shared_ptr<FileData>& native_data() {
  static auto fd = make_native(270000);  // about 20 MB
  return fd;
}
const std::shared_ptr<FileData>& jpk_data() {
  static auto fd = make_jpk(115000);  // about 20 MB
  return fd;
}

std::size_t count_newlines(const std::string& s) {
  std::size_t n = 0;
  const char* p = s.data();
  const char* end = p + s.size();
  while ((p = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)))) != nullptr) {
    ++n;
    ++p;
  }
  return n;
}

void set_rate(benchmark::State& state, std::size_t bytes) {
  state.counters["MB_per_s"] = benchmark::Counter(static_cast<double>(bytes) * 1e-6,
                                                  benchmark::Counter::kIsIterationInvariantRate);
  state.counters["input_MB"] = static_cast<double>(bytes) * 1e-6;
}

void BM_baseline_native_newlines(benchmark::State& state) {
  const auto& fd = native_data();
  for (auto _ : state) benchmark::DoNotOptimize(count_newlines(fd->bytes));
  set_rate(state, fd->bytes.size());
}
BENCHMARK(BM_baseline_native_newlines)->Unit(benchmark::kMillisecond);

void BM_native_parse(benchmark::State& state) {
  const auto& fd = native_data();
  std::size_t points = 0;
  for (auto _ : state) {
    auto reader = afm::io::detail::open_native(fd, {});
    auto c = reader->next();
    points = c->total_points();
    benchmark::DoNotOptimize(points);
  }
  set_rate(state, fd->bytes.size());
  state.counters["points"] = static_cast<double>(points);
}
BENCHMARK(BM_native_parse)->Unit(benchmark::kMillisecond);

void BM_baseline_jpk_newlines(benchmark::State& state) {
  const auto& fd = jpk_data();
  for (auto _ : state) benchmark::DoNotOptimize(count_newlines(fd->bytes));
  set_rate(state, fd->bytes.size());
}
BENCHMARK(BM_baseline_jpk_newlines)->Unit(benchmark::kMillisecond);

void BM_jpk_text_parse(benchmark::State& state) {
  const auto& fd = jpk_data();
  std::size_t points = 0;
  for (auto _ : state) {
    auto reader = afm::io::detail::open_jpk_text(fd, {});
    auto c = reader->next();
    points = c->total_points();
    benchmark::DoNotOptimize(points);
  }
  set_rate(state, fd->bytes.size());
  state.counters["points"] = static_cast<double>(points);
}
BENCHMARK(BM_jpk_text_parse)->Unit(benchmark::kMillisecond);

/// Console output plus, at the end, each parser's MB/s and its ratio to its baseline.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const auto& r : runs) {
      if (r.run_type != Run::RT_Iteration || r.iterations == 0) continue;
      auto it = r.counters.find("MB_per_s");
      auto mb = r.counters.find("input_MB");
      if (it == r.counters.end() || mb == r.counters.end()) continue;
      rate_[r.benchmark_name()] = it->second.value;
      wall_[r.benchmark_name()] =
          mb->second.value / (r.real_accumulated_time / static_cast<double>(r.iterations));
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    // MB/s per core is measured on CPU time (what the parsing thread used); on a shared
    // machine the wall-clock figure is lower and is printed beside it.
    auto show = [this](const char* name, const char* parse, const char* base) {
      auto p = rate_.find(parse), b = rate_.find(base);
      if (p == rate_.end() || b == rate_.end()) return;
      std::printf("%-9s parse %8.1f MB/s (wall %7.1f); newline-count baseline %8.1f MB/s (wall %7.1f); "
                  "ratio parse/baseline %.3f\n",
                  name, p->second, wall_[parse], b->second, wall_[base], p->second / b->second);
    };
    show("native", "BM_native_parse", "BM_baseline_native_newlines");
    show("jpk-text", "BM_jpk_text_parse", "BM_baseline_jpk_newlines");
    auto p = rate_.find("BM_native_parse");
    if (p != rate_.end())
      std::printf("native target >= 200 MB/s per core: %s\n", p->second >= 200.0 ? "met" : "NOT met");
  }

 private:
  std::map<std::string, double> rate_, wall_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
