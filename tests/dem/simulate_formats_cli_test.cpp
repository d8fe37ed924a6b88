// "afm simulate produces curves that every analysis command reads": one noise-free curve
// simulated in each output format (native CSV, JPK text export), then every command that
// takes a curve run on it: inspect, pulloff, hamaker (from the pull-off), diagnose, plot
// curve, report. Exit codes and the key numbers are checked. (afm tabor and afm asperity
// take numbers or a topography scan, not a curve.)
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace {

using afm::test::run_afm;

// Smooth sphere-plane DMT: pull-off deflection A R/(6 D0^2 k) with A = 10e-20 J, R = 20 nm,
// D0 = 0.165 nm, k = 0.485 N/m.
constexpr double kA = 10e-20, kR = 20e-9, kD0 = 0.165e-9, kK = 0.485;
const double kPulloff_m = kA * kR / (6 * kD0 * kD0 * kK);

std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

nlohmann::json json_ok(const afm::test::CommandResult& r, const std::string& what) {
  EXPECT_EQ(r.exit_code, 0) << what << ": " << r.err;
  try {
    return nlohmann::json::parse(r.out);
  } catch (const std::exception& e) {
    ADD_FAILURE() << what << ": not JSON: " << r.out.substr(0, 300);
    return {};
  }
}

std::string fmt_deflection(const std::string& prefix, double d_m) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9gnm", d_m * 1e9);
  return prefix + buf;
}

struct Case {
  const char* format;
  const char* file;
  const char* detected;
  // Extra analysis flags. None: JPK's format has no tip-radius field, but the writer's
  // `# libafm.tip_radius` line is read back as the tip radius, as the native file's.
  const char* input_flags;
};

class SimulateFormats : public ::testing::TestWithParam<Case> {};

TEST_P(SimulateFormats, EveryAnalysisCommandReadsIt) {
  const Case c = GetParam();
  const auto dir = afm::test::temp_dir(std::string("simfmt_") + c.format);
  const std::string f = (dir / c.file).string();
  const std::string q = " '" + f + "'";
  // simulate (noise-free), format by --format
  const auto sj = json_ok(run_afm(std::string("simulate -o") + q + " --format " + c.format +
                                  " --tip-radius 20nm --hamaker 10e-20J --spring-constant 0.485N/m"
                                  " --start-gap 30nm --press-travel 20nm --sample mica --probe Si3N4 --json"),
                          "simulate");
  ASSERT_FALSE(sj.is_null());
  EXPECT_EQ(sj["format"], c.format);
  const double simulated = sj["pulloff_deflection_m"].get<double>();
  EXPECT_NEAR(simulated / kPulloff_m, 1.0, 1e-3);

  // inspect: detected format, k, points
  const auto ij = json_ok(run_afm("inspect --json" + q), "inspect");
  ASSERT_FALSE(ij.is_null());
  const auto& curve = ij["files"][0]["curves"][0];
  EXPECT_EQ(ij["files"][0]["format"], c.detected) << ij.dump();
  EXPECT_NEAR(curve["spring_constant_N_per_m"].get<double>(), kK, 1e-12);

  // pulloff: the measured pull-off equals the simulated one (noise-free curve)
  auto r = run_afm("pulloff" + q + " " + c.input_flags + " --group-by sample --json");
  const auto pj = json_ok(r, "pulloff");
  ASSERT_FALSE(pj.is_null());
  ASSERT_EQ(pj["groups"].size(), 1u);
  const double measured = pj["groups"][0]["mean_deflection_m"].get<double>();
  EXPECT_NEAR(measured / simulated, 1.0, 2e-3) << measured << " vs " << simulated;

  // hamaker from that pull-off (DMT, k and R of the simulation): A within 0.5 %. (`afm
  // hamaker --from-pulloff` on this one-curve result: tests/io/jpk_text_cli_test.cpp.)
  auto hj = json_ok(run_afm(fmt_deflection("hamaker --deflection ", measured) + " --k 0.485N/m --radius 20nm --model dmt --json"),
                    "hamaker");
  if (!hj.contains("hamaker_J") && hj.contains("results")) hj = hj["results"][0];
  ASSERT_TRUE(hj.contains("hamaker_J")) << hj.dump();
  EXPECT_NEAR(hj["hamaker_J"].get<double>() / kA, 1.0, 0.005);

  // diagnose: the base model (smooth vdW, the simulator's own) matches the curve, so no
  // effect is missing. The approach is short (30 nm start gap: no far-field baseline), the
  // case where the alignment must take its offset from the retract far field.
  auto dj = json_ok(run_afm("diagnose" + q + " " + c.input_flags + " --hamaker 10e-20J --json"), "diagnose");
  if (dj.contains("results")) dj = dj["results"][0];
  if (dj.is_array()) dj = dj[0];
  ASSERT_TRUE(dj.contains("pulloff_error_initial_pct")) << dj.dump();
  EXPECT_LT(std::abs(dj["pulloff_error_initial_pct"].get<double>()), 1.0) << dj.dump();
  // The gap to the base model is rounding-level (the file's 10 digits): under 0.01 nN RMS
  // against a 73 nN pull-off force.
  EXPECT_LT(dj["gap_initial_nN"].get<double>(), 0.01) << dj.dump();
  ASSERT_TRUE(dj.contains("missing_effects")) << dj.dump();
  EXPECT_TRUE(dj["missing_effects"].empty()) << dj.dump();

  // plot curve: an SVG
  const auto svg = dir / "curve.svg";
  r = run_afm("plot curve" + q + " -o '" + svg.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(slurp(svg).find("<svg"), std::string::npos);

  // report: an HTML page naming the file
  const auto html = dir / "report.html";
  r = run_afm("report" + q + " " + c.input_flags + " -o '" + html.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string page = slurp(html);
  EXPECT_NE(page.find("<html"), std::string::npos);
  EXPECT_NE(page.find(c.file), std::string::npos);
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Formats, SimulateFormats,
                         ::testing::Values(Case{"native", "sim.csv", "native", ""},
                                           Case{"jpk-text", "sim.txt", "jpk-text", ""}),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           return std::string(i.param.format) == "native" ? "native" : "jpk_text";
                         });

TEST(SimulateFormats, FormatFromExtensionAndBadFormat) {
  const auto dir = afm::test::temp_dir("simfmt_ext");
  const auto txt = (dir / "a.txt").string();
  const auto sj = json_ok(run_afm("simulate -o '" + txt + "' --json"), "simulate .txt");
  EXPECT_EQ(sj["format"], "jpk-text");
  EXPECT_EQ(slurp(txt).rfind("# TEXT EXPORT\n", 0), 0u);
  const auto csv = (dir / "a.csv").string();
  const auto sc = json_ok(run_afm("simulate -o '" + csv + "' --json"), "simulate .csv");
  EXPECT_EQ(sc["format"], "native");
  EXPECT_EQ(slurp(csv).rfind("# afm-curve: 1\n", 0), 0u);
  const auto bad = run_afm("simulate -o '" + csv + "' --format hdf5");
  EXPECT_EQ(bad.exit_code, 1);
  // The command's defaults make a curve the analyses accept as it is: afm pulloff finds
  // its approach baseline (a 10 nm approach was rejected as baseline_too_short) and the
  // simulated pull-off, in both formats.
  for (const auto& f : {txt, csv}) {
    const auto pj = json_ok(run_afm("pulloff '" + f + "' --json"), "pulloff of a default simulated curve");
    ASSERT_EQ(pj["curves"].size(), 1u);
    EXPECT_EQ(pj["curves"][0]["ok"], true) << pj["curves"][0]["flags"].dump();
    EXPECT_NEAR(pj["curves"][0]["pulloff_deflection_m"].get<double>(), sc["pulloff_deflection_m"].get<double>(),
                0.002 * sc["pulloff_deflection_m"].get<double>());
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
