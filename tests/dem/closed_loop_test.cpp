// Closed loop through the commands a user runs: curves simulated with a known Hamaker
// constant (afm simulate), analysed (afm pulloff), inverted (afm hamaker --from-pulloff,
// DMT): A comes back within 0.5 %.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include <nlohmann/json.hpp>

#include "test_support.hpp"

TEST(ClosedLoop, SimulatePulloffHamakerRecoversA) {
  const auto dir = afm::test::temp_dir("closedloop");
  const double A = 10e-20;  // mica-like, against a sharp tip: DMT regime (Tabor << 1)
  std::string files;
  for (int seed = 1; seed <= 5; ++seed) {
    // (Built with += : GCC 12 warns falsely on "literal" + std::to_string(...).)
    std::string name = "c";
    name += std::to_string(seed);
    name += ".csv";
    const auto f = dir / name;
    std::string args = "simulate -o '";
    args += f.string();
    args += "' --tip-radius 20nm --hamaker 10e-20J --spring-constant 0.485N/m";
    args += " --noise 0.1nm --start-gap 30nm --press-travel 20nm --sample mica --seed ";
    args += std::to_string(seed);
    auto r = afm::test::run_afm(args);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    files += " '" + f.string() + "'";
  }
  auto r = afm::test::run_afm("pulloff" + files + " --group-by sample --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  afm::test::write_file(dir / "p.json", r.out);
  const auto pj = nlohmann::json::parse(r.out);
  ASSERT_EQ(pj["groups"].size(), 1u);
  EXPECT_EQ(pj["groups"][0]["n"], 5);
  // DMT pull-off deflection A R / (6 D0^2 k) = 1e-19 * 20e-9 / (6 * (0.165e-9)^2 * 0.485).
  const double delta = A * 20e-9 / (6 * 0.165e-9 * 0.165e-9 * 0.485);
  EXPECT_NEAR(pj["groups"][0]["mean_deflection_m"].get<double>(), delta, 0.005 * delta);
  r = afm::test::run_afm("hamaker --from-pulloff '" + (dir / "p.json").string() + "' --model dmt --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto hj = nlohmann::json::parse(r.out);
  if (!hj.contains("hamaker_J") && hj.contains("results")) hj = hj["results"][0];
  ASSERT_TRUE(hj.contains("hamaker_J")) << r.out;
  EXPECT_NEAR(hj["hamaker_J"].get<double>(), A, 0.005 * A);
  std::filesystem::remove_all(dir);
}
