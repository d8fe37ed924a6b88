// End to end: a curve from `afm simulate --format jpk-text` carries its tip radius (and
// Hamaker constant, D0, sample) in `# libafm.*` lines, so `afm pulloff` and `afm hamaker
// --from-pulloff` need no --tip-radius and give the same A as the native file. The
// single-curve pull-off result gives A = 6 D0^2 F / R (DMT, thesis eq. 3.5 with c = 2).
#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace {

using afm::test::run_afm;

nlohmann::json json_ok(const afm::test::CommandResult& r, const std::string& what) {
  EXPECT_EQ(r.exit_code, 0) << what << ": " << r.err;
  try {
    return nlohmann::json::parse(r.out);
  } catch (const std::exception&) {
    ADD_FAILURE() << what << ": not JSON: " << r.out.substr(0, 300) << r.err;
    return {};
  }
}

// '<path>' for the command line (built by appending: GCC 12 warns, wrongly, on "'" + s + "'").
std::string quoted(const std::filesystem::path& p) {
  std::string s(1, '\'');
  s.append(p.string());
  s.push_back('\'');
  return s;
}

struct Analysed {
  double pulloff_m = 0, tip_radius_m = 0, k = 0, hamaker_J = 0;
};

Analysed simulate_and_analyse(const std::filesystem::path& dir, const std::string& file, const char* format) {
  const std::string f = quoted(dir / file);
  json_ok(run_afm("simulate -o " + f + " --format " + format +
                  " --tip-radius 20nm --hamaker 10e-20J --spring-constant 0.485N/m --start-gap 30nm"
                  " --press-travel 20nm --sample mica --json"),
          "simulate");
  const std::string pj = quoted(dir / (file + ".pulloff.json"));
  // No --tip-radius: it comes from the file.
  auto r = run_afm("pulloff " + f + " --json");
  const auto p = json_ok(r, std::string("pulloff ") + format);
  Analysed a;
  if (p.is_null()) return a;
  afm::test::write_file(dir / (file + ".pulloff.json"), r.out);
  const auto& g = p["groups"][0];
  EXPECT_EQ(g["key"], "mica") << format;  // libafm.sample
  EXPECT_EQ(g["n"], 1);
  EXPECT_TRUE(g["ci95_deflection_m"].is_null());
  a.pulloff_m = g["mean_deflection_m"].get<double>();
  a.tip_radius_m = g["tip_radius_m"].get<double>();
  a.k = g["spring_constant_N_per_m"].get<double>();
  const auto h = json_ok(run_afm("hamaker --from-pulloff " + pj + " --model dmt --json --no-mc"),
                         std::string("hamaker ") + format);
  if (h.is_null()) return a;
  const auto& res = h["results"][0];
  EXPECT_EQ(res["single_curve"], true);
  EXPECT_TRUE(res["deflection_spread"].is_null());
  EXPECT_NE(res["single_curve_note"].get<std::string>().find("no spread from one curve"), std::string::npos);
  a.hamaker_J = res["hamaker_J"].get<double>();
  return a;
}

}  // namespace

TEST(JpkTextCli, SimulatedJpkTextNeedsNoTipRadiusAndGivesTheNativeA) {
  const auto dir = afm::test::temp_dir("jpk_text_cli");
  const auto native = simulate_and_analyse(dir, "sim.csv", "native");
  const auto jpk = simulate_and_analyse(dir, "sim.txt", "jpk-text");
  EXPECT_EQ(jpk.tip_radius_m, 20e-9);
  EXPECT_EQ(native.tip_radius_m, 20e-9);
  EXPECT_EQ(jpk.k, 0.485);
  // The same curve (10 digits in both files): the same pull-off and A.
  EXPECT_NEAR(jpk.pulloff_m / native.pulloff_m, 1.0, 1e-8);
  EXPECT_NEAR(jpk.hamaker_J / native.hamaker_J, 1.0, 1e-8);
  // A = 12 D0^2 F / (c R), c = 2 (DMT): 6 D0^2 k delta / R with D0 = 0.165 nm.
  const double d0 = 0.165e-9;
  EXPECT_NEAR(jpk.hamaker_J / (6 * d0 * d0 * jpk.k * jpk.pulloff_m / jpk.tip_radius_m), 1.0, 1e-12);
  // ... and the simulated A = 10e-20 J is recovered (noise-free curve).
  EXPECT_NEAR(jpk.hamaker_J / 10e-20, 1.0, 5e-3);
  std::filesystem::remove_all(dir);
}

TEST(JpkTextCli, MalformedLibafmValueIsAnInputError) {
  const auto dir = afm::test::temp_dir("jpk_text_cli_bad");
  const auto f = dir / "bad.txt";
  afm::test::write_file(f,
                        "# TEXT EXPORT\n# libafm.tip_radius: -2e-08\n#\n# segmentIndex: 0\n# segment: extend\n"
                        "# springConstant: 0.5\n# columns: height vDeflection\n# units: m m\n#\n"
                        "3e-9 0\n2e-9 0\n1e-9 1e-9\n");
  const auto r = run_afm("pulloff " + quoted(f));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("line 2"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("libafm.tip_radius: expected a positive value, found '-2e-08'"), std::string::npos) << r.err;
  std::filesystem::remove_all(dir);
}
