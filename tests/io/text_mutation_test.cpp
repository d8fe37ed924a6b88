// Robustness of the text readers: valid files with random damage (byte changes, cuts,
// inserted separators, digits and line ends), seeded. Each damaged file must either read
// into a consistent curve (every segment >= 3 points, equal-length finite channels) or
// fail with an afm::Error; anything else (a crash, another exception, a NaN) fails the
// test. Run under the sanitizer build, this is a small deterministic fuzzer.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "io/format.hpp"

namespace {

using afm::io::detail::FileData;

std::string native_file() {
  std::string s = "# afm-curve: 1\n# spring_constant: 0.1 N/m\n# tip_radius: 10 nm\n"
                  "segment,z_nm,deflection_nm,time_s\n";
  for (int i = 0; i < 8; ++i) s += "approach," + std::to_string(i) + "," + std::to_string(i * 0.5) + "," + std::to_string(i) + "\n";
  for (int i = 0; i < 8; ++i) s += "retract," + std::to_string(8 - i) + ",-0." + std::to_string(i) + "," + std::to_string(8 + i) + "\n";
  return s;
}

std::string jpk_file() {
  std::string s = "# TEXT EXPORT\n# force-settings.relative-z-start: 1.0E-6\n# force-settings.extend-scan-time: 1.0\n";
  for (int seg = 0; seg < 2; ++seg) {
    s += "\n# index: 0\n#\n# segmentIndex: " + std::to_string(seg) + "\n# segment: " +
         (seg == 0 ? "extend" : "retract") +
         "\n# columns: height vDeflection measuredHeight hDeflection seriesTime time\n"
         "# springConstant: 0.1\n# sensitivity: 5.0E-8\n"
         "# calibrationSlots: nominal force nominal volts elapsed elapsed\n# units: m N m V s s\n#\n";
    for (int i = 0; i < 6; ++i)
      s += std::to_string(5 - (seg == 0 ? i : 5 - i)) + "E-6 1.5E-9 4.0E-6 0.1 " + std::to_string(i) + " " + std::to_string(i) + "\n";
  }
  return s;
}

std::string nanoscope_file() {
  std::string s = "\"\\?Force file list\"\n\"\\@Sens. DeflSens: V 50 nm/V\"\n\"\\@Sens. Zsens: V 10 nm/V\"\n"
                  "\"\\*Ciao force list\"\n\"\\Forward vel.: 20\"\n\"\\Samps/line: 5 5\"\n"
                  "\"\\Spring Constant: 0.5\"\n\"\\*Force file list end\"\n"
                  "Time_s_Ex\tTime_s_Rt\tCalc_Ramp_Ex_nm\tCalc_Ramp_Rt_nm\tDefl_nm_Ex\tDefl_nm_Rt\tDefl_pN_Ex\tDefl_pN_Rt\t\n";
  for (int i = 0; i < 5; ++i)
    s += std::to_string(i) + "\t" + std::to_string(5 + i) + "\t" + std::to_string(i * 10) + "\t" +
         std::to_string(40 - i * 10) + "\t1\t2\t500\t1000\t\n";
  return s;
}

std::string table_file() {
  std::string s = "Height;Defl;seg\n";
  for (int i = 0; i < 5; ++i) s += std::to_string(i) + ";0," + std::to_string(i) + ";ext\n";
  for (int i = 0; i < 5; ++i) s += std::to_string(4 - i) + ";0," + std::to_string(i) + ";ret\n";
  return s;
}

void check_curve(const afm::ForceCurve& c, const std::string& what) {
  for (const auto& s : c.segments) {
    ASSERT_GE(s.size(), 3u) << what;
    ASSERT_EQ(s.deflection.size(), s.size()) << what;
    for (const auto* v : {&s.time_s, &s.height_measured_m, &s.lateral})
      ASSERT_TRUE(v->empty() || v->size() == s.size()) << what;
    for (const auto* v : {&s.z_m, &s.deflection, &s.time_s, &s.height_measured_m, &s.lateral})
      for (double x : *v) ASSERT_TRUE(std::isfinite(x)) << what;
  }
  for (std::size_t i = 0; i < c.segments.size(); ++i) {
    try {
      for (double f : c.force_N(i)) ASSERT_TRUE(std::isfinite(f)) << what;
    } catch (const afm::MissingMetadata&) {
    }
  }
}

void mutate_and_read(const std::string& format, const std::string& valid, const std::string& columns,
                     unsigned seed, int rounds) {
  std::mt19937 rng(seed);
  const std::string inserts[] = {",", "\t", " ", ";", "\n", "\r", "#", "-", "e", "9", ".", "nan", "\"", ":", "\\"};
  afm::io::ReadOptions ro;
  ro.columns = columns;
  const auto& reg = afm::io::detail::registry();
  const afm::io::detail::Format* f = nullptr;
  for (const auto& r : reg)
    if (r.name == format) f = &r;
  ASSERT_NE(f, nullptr);
  int read_ok = 0;
  for (int round = 0; round < rounds; ++round) {
    std::string s = valid;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits && !s.empty(); ++e) {
      const std::size_t at = rng() % s.size();
      switch (rng() % 4) {
        case 0: s[at] = static_cast<char>(rng() & 0xff); break;
        case 1: s.resize(at); break;
        case 2: s.insert(at, inserts[rng() % std::size(inserts)]); break;
        default: s.erase(at, 1 + rng() % 8); break;
      }
    }
    auto fd = std::make_shared<FileData>();
    fd->display = format + "-mutant-" + std::to_string(round);
    fd->bytes = s;
    try {
      auto reader = f->open(fd, ro);
      while (auto c = reader->next()) check_curve(*c, fd->display);
      ++read_ok;
    } catch (const afm::Error&) {
      // a clean refusal
    }
    if (::testing::Test::HasFatalFailure()) return;
  }
  // Some damage is harmless (a changed digit), so some mutants must still read.
  EXPECT_GT(read_ok, 0) << format;
}

}  // namespace

TEST(TextMutation, ValidInputsRead) {
  for (const auto& [format, text, cols] :
       {std::tuple<std::string, std::string, std::string>{"native", native_file(), ""},
        {"jpk-text", jpk_file(), ""},
        {"nanoscope-text", nanoscope_file(), ""},
        {"delimited", table_file(), "Height:z:nm,Defl:deflection:V,seg:segment"}}) {
    auto fd = std::make_shared<FileData>();
    fd->display = format;
    fd->bytes = text;
    afm::io::ReadOptions ro;
    ro.columns = cols;
    for (const auto& r : afm::io::detail::registry()) {
      if (r.name != format) continue;
      auto c = r.open(fd, ro)->next();
      ASSERT_TRUE(c.has_value()) << format;
      EXPECT_EQ(c->segments.size(), 2u) << format;
      check_curve(*c, format);
      EXPECT_EQ(r.probe(*fd) > 0, true) << format;
    }
  }
}

TEST(TextMutation, Native) { mutate_and_read("native", native_file(), "", 1, 1500); }
TEST(TextMutation, JpkText) { mutate_and_read("jpk-text", jpk_file(), "", 2, 1500); }
TEST(TextMutation, NanoscopeText) { mutate_and_read("nanoscope-text", nanoscope_file(), "", 3, 1500); }
TEST(TextMutation, Delimited) {
  mutate_and_read("delimited", table_file(), "Height:z:nm,Defl:deflection:V,seg:segment", 4, 1500);
  mutate_and_read("delimited", table_file(), "z:nm,deflection:V", 5, 1500);
}
