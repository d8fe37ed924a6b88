// End-to-end: afm hamaker, tabor, asperity, tip-radius, table, reproduce thesis; JSON
// contracts, printed values, exit codes, and clear errors on bad input.
#include <gtest/gtest.h>

#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "json_support.hpp"
#include "test_support.hpp"

using afm::test::json_of;
using afm::test::run_afm;

namespace {
const std::string kMica =
    "hamaker --deflection 104.54nm --deflection-u 1.40nm --spring-constant 0.485N/m --spring-constant-u 0.006N/m --tip-radius 76.98nm "
    "--tip-radius-u 10.39nm";

}  // namespace

TEST(CliHamaker, MicaJsonContract) {
  const auto r = run_afm(kMica + " --d0 0.165nm --d0-u-rel 0.10 --model dmt --json --mc-draws 100000");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json_of(r);
  EXPECT_EQ(j["model"], "dmt");
  EXPECT_NEAR(j["hamaker_J"].get<double>() / 1e-20, 10.76, 0.005);
  EXPECT_NEAR(j["u95_J"].get<double>() / 1e-20, 2.60, 0.005);
  EXPECT_EQ(j["coverage"].get<double>(), 0.95);
  EXPECT_EQ(j["inputs_stated_as"], "95% half-width");
  ASSERT_EQ(j["budget"].size(), 4u);
  EXPECT_EQ(j["budget"][0]["input"], "D0");
  EXPECT_NEAR(j["budget"][0]["share"].get<double>(), 0.683, 0.001);
  EXPECT_NEAR(j["monte_carlo"]["low95_J"].get<double>() / 1e-20, 8.41, 0.05);
  EXPECT_NEAR(j["monte_carlo"]["high95_J"].get<double>() / 1e-20, 13.67, 0.06);
  EXPECT_GT(j["monte_carlo"]["mean_J"].get<double>(), j["hamaker_J"].get<double>());
  EXPECT_TRUE(j.contains("tabor"));
  EXPECT_TRUE(j.contains("regime"));
  EXPECT_TRUE(j["tabor"].is_null());  // no elastic constants given
}

TEST(CliHamaker, ForceJkrAutoAndText) {
  auto r = run_afm("hamaker --force 50.7nN --force-u 0.68nN --tip-radius 76.98nm --tip-radius-u 10.39nm --model jkr --json --no-mc");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = json_of(r);
  EXPECT_NEAR(j["hamaker_J"].get<double>() / 1e-20, 12 * 0.165 * 0.165 * 50.7 / (1.5 * 76.98) * 100, 1e-6);
  r = run_afm(kMica + " --model auto --E1 280GPa --nu1 0.2 --E2 70.7GPa --nu2 0.25 --json --no-mc");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = json_of(r);
  EXPECT_EQ(j["model"], "dmt");
  EXPECT_EQ(j["regime"], "DMT");
  EXPECT_NEAR(j["tabor"].get<double>(), 0.236, 0.001);
  EXPECT_NE(j["model_reason"].get<std::string>().find("Tabor"), std::string::npos);
  EXPECT_TRUE(j["monte_carlo"].is_null());
  r = run_afm(kMica + " --model md --E1 280GPa --nu1 0.2 --E2 70.7GPa --nu2 0.25 --no-mc");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("Hamaker constant: 12.46 +- 2.93"), std::string::npos) << r.out;
  r = run_afm(kMica + " --no-mc");
  EXPECT_NE(r.out.find("10.76 +- 2.60 x 1e-20 J"), std::string::npos) << r.out;
}

TEST(CliHamaker, WaterCombiningRelation) {
  // PC(A) water (Table 3.5): A132 = 2.89 +- 1.25, A131 = 1.72 +- 1.49 (Table 3.7).
  const auto r = run_afm(
      "hamaker --deflection 28.9nm --deflection-u 10.29nm --spring-constant 0.221N/m --spring-constant-u 0.003N/m --tip-radius 36.12nm "
      "--tip-radius-u 5.17nm --medium-reference 4.85e-20J --json --no-mc");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json_of(r);
  EXPECT_NEAR(j["hamaker_J"].get<double>() / 1e-20, 2.89, 0.005);
  EXPECT_NEAR(j["A131"]["hamaker_J"].get<double>() / 1e-20, 1.72, 0.005);
  EXPECT_NEAR(j["A131"]["u95_J"].get<double>() / 1e-20, 1.49, 0.005);
}

TEST(CliHamaker, FromPulloffResult) {
  // Hand-written `afm pulloff --json` result (issue 4 contract), k and R in the curves' metadata.
  const auto dir = afm::test::temp_dir("pulloff");
  afm::test::write_file(dir / "r.json", R"({
    "curves": [{"file": "a.jpk", "index": 0, "ok": true, "flags": [], "pulloff_deflection_m": 1.05e-7,
                "spring_constant_N_per_m": 0.485, "tip_radius_m": 7.698e-8},
               {"file": "b.jpk", "index": 0, "ok": true, "flags": [], "pulloff_deflection_m": 1.04e-7,
                "spring_constant_N_per_m": 0.485, "tip_radius_m": 7.698e-8}],
    "groups": [{"key": "mica", "n": 75, "mean_deflection_m": 1.0454e-7, "std_deflection_m": 6e-9,
                "ci95_deflection_m": 1.40e-9, "mean_force_N": 5.07e-8, "ci95_force_N": 6.8e-10,
                "coverage": "t", "populations": []}],
    "errors": []})");
  auto r = run_afm("hamaker --from-pulloff '" + (dir / "r.json").string() + "' --spring-constant-u 0.006N/m --tip-radius-u 10.39nm --json --no-mc");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = json_of(r);
  ASSERT_EQ(j["results"].size(), 1u);
  EXPECT_EQ(j["results"][0]["key"], "mica");
  EXPECT_NEAR(j["results"][0]["hamaker_J"].get<double>() / 1e-20, 10.76, 0.005);
  EXPECT_NEAR(j["results"][0]["u95_J"].get<double>() / 1e-20, 2.60, 0.005);
  // The flag overrides the metadata.
  r = run_afm("hamaker --from-pulloff '" + (dir / "r.json").string() + "' --tip-radius 38.49nm --json --no-mc");
  j = json_of(r);
  EXPECT_NEAR(j["results"][0]["hamaker_J"].get<double>() / 1e-20, 2 * 10.75884, 0.01);
  // No k anywhere: a clear error, exit 2.
  afm::test::write_file(dir / "nok.json", R"({"groups": [{"key": "x", "n": 3, "mean_deflection_m": 1e-8,
                                              "ci95_deflection_m": 1e-9}]})");
  r = run_afm("hamaker --from-pulloff '" + (dir / "nok.json").string() + "' --tip-radius 20nm --no-mc");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("spring constant"), std::string::npos) << r.err;
  afm::test::write_file(dir / "bad.json", R"({"groups": [{"key": "x"}]})");
  r = run_afm("hamaker --from-pulloff '" + (dir / "bad.json").string() + "' --spring-constant 0.1N/m --tip-radius 20nm --no-mc");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("mean_deflection_m"), std::string::npos) << r.err;
  std::filesystem::remove_all(dir);
}

TEST(CliHamaker, BadInputsGiveClearErrors) {
  struct Case {
    std::string args;
    int code;
    std::string message;
  };
  const std::vector<Case> cases{
      {"hamaker --deflection 104nm --spring-constant 0.485N/m --tip-radius -5nm --no-mc", 1, "--tip-radius: -5nm is outside the range > 100 pm .. 1 mm"},
      {"hamaker --deflection 104nm --spring-constant 0.485N/m --tip-radius 0nm --no-mc", 1, "--tip-radius: 0nm is outside the range"},
      {"hamaker --deflection 104nm --spring-constant 0N/m --tip-radius 20nm --no-mc", 1, "--spring-constant: 0N/m is outside the range > 10 uN/m"},
      {"hamaker --deflection -3nm --spring-constant 0.4N/m --tip-radius 20nm --no-mc", 1, "--deflection: -3nm is outside the range"},
      {"hamaker --deflection 104furlong --spring-constant 0.485N/m --tip-radius 20nm", 1, "unknown unit"},
      {"hamaker --deflection 104nm --spring-constant 0.485nm --tip-radius 20nm", 1, "stiffness"},
      {"hamaker --deflection 104nm --spring-constant 0.485N/m --tip-radius 20nm --model auto", 1, "elastic constants"},
      {"hamaker --deflection 104nm --spring-constant 0.485N/m --tip-radius 20nm --model hertz", 1, "expected dmt, jkr or md"},
      {"hamaker --spring-constant 0.485N/m --tip-radius 20nm", 1, "--deflection"},
      {"tabor --hamaker 12.8e-20J --tip-radius 35nm --E1 70.7GPa --nu1 0.5 --E2 280GPa --nu2 0.2", 1, "--nu1: 0.5 is outside the range > -1 .. < 0.5"},
      {"tabor --hamaker 12.8e-20J --tip-radius 35nm --E1 0GPa --nu1 0.25 --E2 280GPa --nu2 0.2", 1, "E1"},
      {"tabor --hamaker 12.8e-20J --tip-radius 35nm --E1 70.7GPa --nu1 0.25 --E2 -280GPa --nu2 0.2", 1, "E2"},
      {"tabor --hamaker -1e-20J --tip-radius 35nm --E1 70.7GPa --nu1 0.25 --E2 280GPa --nu2 0.2", 1, "--hamaker"},
      {"tabor --hamaker 12.8e-20J --tip-radius 35nm --E1 70.7GPa --nu1 0.25 --E2 280GPa --nu2 0.2 --convention x", 1,
       "convention"},
      {"asperity --radii 30nm,-2nm", 1, "--radii: -2nm is outside the range"},
  };
  for (const auto& c : cases) {
    const auto r = run_afm(c.args);
    EXPECT_EQ(r.exit_code, c.code) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\n" << r.err;
  }
  // Uncertainty larger than the value: a warning, still a result.
  const auto r = run_afm("hamaker --deflection 10nm --deflection-u 12nm --spring-constant 0.4N/m --spring-constant-u 0.01N/m --tip-radius 20nm --tip-radius-u 2nm --json --no-mc");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: pull-off deflection: the uncertainty"), std::string::npos) << r.err;
  EXPECT_EQ(json_of(r)["warnings"].size(), 1u);
}

TEST(CliTabor, BothConventions) {
  const std::string base = "tabor --hamaker 12.8e-20J --tip-radius 35nm --E1 70.7GPa --nu1 0.25 --E2 280GPa --nu2 0.2";
  auto r = run_afm(base + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = json_of(r);
  EXPECT_NEAR(j["tabor"].get<double>(), 0.20, 0.005);  // Table 3.3 mica
  EXPECT_EQ(j["convention"], "thesis");
  EXPECT_EQ(j["regime"], "DMT");
  EXPECT_NEAR(j["maugis_lambda"].get<double>(), 1.157 * 0.323169, 1e-4);
  r = run_afm(base + " --convention work-of-adhesion --json");
  j = json_of(r);
  EXPECT_NEAR(j["tabor"].get<double>(), 0.32, 0.005);
  EXPECT_EQ(j["convention"], "work-of-adhesion");
  EXPECT_EQ(j["regime_johnson_greenwood"], "MD");
}

TEST(CliAsperityAndTip, RadiiListAndProfiles) {
  auto r = run_afm("asperity --radii 30nm,40nm --radii-u 3nm,4nm --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = json_of(r);
  EXPECT_NEAR(j["equivalent_radius_m"].get<double>(), 50e-9, 1e-18);
  EXPECT_NEAR(j["equivalent_radius_u_m"].get<double>(), std::sqrt(13.48) * 1e-9, 1e-15);
  const auto dir = afm::test::temp_dir("tipcli");
  std::string text;
  for (int i = -8; i <= 8; ++i) text += fmt::format("{} {}\n", i, 20.0 - i * i / 50.0);
  afm::test::write_file(dir / "p.txt", text);
  r = run_afm("tip-radius '" + (dir / "p.txt").string() + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = json_of(r);
  EXPECT_NEAR(j["mean_radius_m"].get<double>(), 25e-9, 1e-15);
  r = run_afm("tip-radius '" + (dir / "missing.txt").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  // A scan with one paraboloid cap of R = 10 nm on 2 nm pixels (heights in nm).
  std::string scan = "# pixel_size: 2nm\n";
  for (int iy = 0; iy < 21; ++iy) {
    for (int ix = 0; ix < 21; ++ix) {
      const double r2 = 4.0 * ((ix - 10) * (ix - 10) + (iy - 10) * (iy - 10));
      scan += fmt::format("{}{:.12g}", ix ? "," : "", std::max(0.0, 8.0 - r2 / 20.0));
    }
    scan += "\n";
  }
  afm::test::write_file(dir / "scan.txt", scan);
  r = run_afm("asperity --scan '" + (dir / "scan.txt").string() + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = json_of(r);
  ASSERT_EQ(j["asperities"].size(), 1u);
  EXPECT_NEAR(j["asperities"][0]["radius_m"].get<double>(), 10e-9, 1e-15);
  EXPECT_NEAR(j["equivalent_radius_m"].get<double>(), 10e-9, 1e-15);
  afm::test::write_file(dir / "flat.txt", "0 0 0\n0 0 0\n0 0 0\n");
  r = run_afm("asperity --scan '" + (dir / "flat.txt").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("pixel size"), std::string::npos) << r.err;
  std::filesystem::remove_all(dir);
}

TEST(CliTable, HamakerMarkdownAndCsv) {
  const auto dir = afm::test::temp_dir("table");
  auto r1 = run_afm(kMica + " --no-mc --json --material mica --environment air");
  ASSERT_EQ(r1.exit_code, 0);
  afm::test::write_file(dir / "mica.json", r1.out);
  auto r2 = run_afm(
      "hamaker --deflection 3.57nm --deflection-u 0.395nm --spring-constant 0.693N/m --spring-constant-u 0.008N/m --tip-radius 20.60nm "
      "--tip-radius-u 3.86nm --no-mc --json --material silica --environment water");
  afm::test::write_file(dir / "silica.json", r2.out);
  auto r = run_afm("table hamaker --input '" + (dir / "mica.json").string() + "' '" + (dir / "silica.json").string() +
                   "' --format markdown");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("| mica | 10.76 ± 2.60 | - |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| silica | - | 1.96 ± 0.58 |"), std::string::npos) << r.out;
  r = run_afm("table hamaker --input '" + (dir / "mica.json").string() + "' --format csv");
  EXPECT_NE(r.out.find("mica,10.76,2.60"), std::string::npos) << r.out;
  r = run_afm("table hamaker --input '" + (dir / "mica.json").string() + "' --format latex");
  EXPECT_NE(r.out.find("$10.76 \\pm 2.60$"), std::string::npos) << r.out;
  afm::test::write_file(dir / "p.json", R"({"groups": [{"key": "PC", "n": 60, "mean_deflection_m": 7.7e-8,
      "ci95_deflection_m": 1e-8, "mean_force_N": 3.7e-8, "ci95_force_N": 5e-9,
      "populations": [{"n": 30, "mean_deflection_m": 3.693e-8, "ci95_deflection_m": 1.38e-9},
                      {"n": 30, "mean_deflection_m": 1.1633e-7, "ci95_deflection_m": 6.06e-9}]}]})");
  r = run_afm("table pulloff --input '" + (dir / "p.json").string() + "@air' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json_of(r);
  ASSERT_EQ(j["rows"].size(), 3u);
  EXPECT_EQ(j["rows"][1]["row"], "PC(A)");
  EXPECT_NEAR(j["rows"][1]["cells"]["air delta (nm)"]["mean"].get<double>(), 116.33, 1e-9);
  r = run_afm("table hamaker --input '" + (dir / "nope.json").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  // `table friction` is the friction code's table: a missing input is an input error.
  r = run_afm("table friction --input '" + (dir / "x.json").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("x.json"), std::string::npos) << r.err;
  r = run_afm("table unicorns --input x.json");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("expected hamaker, pulloff or friction"), std::string::npos) << r.err;
  std::filesystem::remove_all(dir);
}

TEST(CliReproduce, ThesisExitsZeroAndNamesTheInconsistencies) {
  const auto data = (afm::test::source_dir() / "data" / "thesis").string();
  auto r = run_afm("reproduce thesis --data '" + data + "' --json --mc-draws 2000");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json_of(r);
  EXPECT_TRUE(j["ok"].get<bool>());
  EXPECT_EQ(j["summary"]["mismatches"], 0);
  EXPECT_EQ(j["summary"]["named_inconsistencies"], 5);
  EXPECT_EQ(j["summary"]["cells"], 68);
  r = run_afm("reproduce thesis --data '" + data + "' --no-mc");
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("mica air A12           dmt              10.76 ± 2.60     10.76 ± 2.60  equal"),
            std::string::npos) << r.out;
  EXPECT_NE(r.out.find("named inconsistency"), std::string::npos);
  // A tampered published table: exit 2.
  const auto dir = afm::test::temp_dir("repro");
  for (const auto& e : std::filesystem::directory_iterator(data))
    std::filesystem::copy_file(e.path(), dir / e.path().filename());
  afm::test::write_file(dir / "table_3_3_reference_materials.csv",
                        "material,E_GPa,poisson,A12_air_1e-20J,A12_water_1e-20J,tabor_air,tabor_water\n"
                        "mica,70.7,0.25,12.80,2.45,0.21,0.07\nsilica,72.4,0.17,10.38,1.90,0.18,0.06\n"
                        "calcite,75.0,0.30,12.90,2.53,0.20,0.07\nSi3N4,280.0,0.20,,,,\n");
  r = run_afm("reproduce thesis --data '" + dir.string() + "' --no-mc");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("MISMATCH"), std::string::npos);
  r = run_afm("reproduce thesis --data /nonexistent");
  EXPECT_EQ(r.exit_code, 1);
  std::filesystem::remove_all(dir);
}

TEST(CliReproduce, CampaignChainJudgedAgainstItsSamplingError) {
  // The README's main job: the chain from the shipped campaign curves. Its statistics differ
  // from the printed tables by 0.01 here and there (sampling error of 40-75 curves), which
  // is not a mismatch; a real disagreement still is (thesis_test: silica shifted by 1 nN).
  const auto dir = afm::test::temp_dir("repro_campaign");
  const auto campaign = (afm::test::source_dir() / "data" / "thesis-campaign").string();
  const auto json = (dir / "campaign.json").string();
  auto r = run_afm("pulloff '" + campaign + "'/* --group-by sample --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  afm::test::write_file(json, r.out);
  const auto data = (afm::test::source_dir() / "data" / "thesis").string();
  r = run_afm("reproduce thesis --data '" + data + "' --campaign-pulloff '" + json + "' --json --no-mc");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = json_of(r);
  EXPECT_TRUE(j["ok"].get<bool>());
  EXPECT_EQ(j["campaign"]["summary"]["mismatches"], 0);
  EXPECT_GE(j["campaign"]["summary"]["within_sampling_error"].get<int>(), 10);
  EXPECT_EQ(j["summary"]["within_sampling_error"], 0);  // the thesis' own inputs: none
  r = run_afm("reproduce thesis --data '" + data + "' --campaign-pulloff '" + json + "' --no-mc");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // "MISMATCH" only in the legend line, never as a verdict.
  std::size_t alarms = 0;
  for (auto p = r.out.find("MISMATCH"); p != std::string::npos; p = r.out.find("MISMATCH", p + 1)) ++alarms;
  EXPECT_EQ(alarms, 1u) << r.out;
  EXPECT_NE(r.out.find("within sampling error"), std::string::npos) << r.out;
  std::filesystem::remove_all(dir);
}

TEST(CliHamaker, FromPulloffOneRowPerPopulation) {
  // A group with two populations (the thesis' PC(A) and PC(B)) gives one Hamaker row per
  // population, A = 12 D0^2 k delta / (2 R) (DMT, eq. 3.5) with each population's delta and
  // interval; a group without populations keeps its one row.
  const auto dir = afm::test::temp_dir("hamaker_pops");
  afm::test::write_file(dir / "r.json", R"({"groups": [
      {"key": "PC", "n": 60, "mean_deflection_m": 8.0e-8, "ci95_deflection_m": 1.0e-8,
       "spring_constant_N_per_m": 0.485, "tip_radius_m": 3.83e-8,
       "populations": [{"n": 30, "mean_deflection_m": 3.7e-8, "ci95_deflection_m": 1.4e-9, "label": "B"},
                       {"n": 30, "mean_deflection_m": 1.16e-7, "ci95_deflection_m": 6.0e-9, "label": "A"}]},
      {"key": "mica", "n": 75, "mean_deflection_m": 1.0454e-7, "ci95_deflection_m": 1.4e-9,
       "spring_constant_N_per_m": 0.485, "tip_radius_m": 7.698e-8,
       "populations": [{"n": 75, "mean_deflection_m": 1.0454e-7, "ci95_deflection_m": 1.4e-9, "label": "A"}]}],
      "errors": []})");
  auto r = run_afm("hamaker --from-pulloff '" + (dir / "r.json").string() + "' --json --no-mc");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto res = json_of(r)["results"];
  ASSERT_EQ(res.size(), 3u);
  const double D0 = 0.165e-9, k = 0.485;
  auto A = [&](double delta, double R) { return 6.0 * D0 * D0 * k * delta / R; };
  EXPECT_EQ(res[0]["key"], "PC (B)");
  EXPECT_EQ(res[0]["material"], "PC");
  EXPECT_EQ(res[0]["group"], "B");
  EXPECT_EQ(res[0]["n"], 30);
  EXPECT_NEAR(res[0]["hamaker_J"].get<double>() / A(3.7e-8, 3.83e-8), 1.0, 1e-12);
  EXPECT_EQ(res[1]["key"], "PC (A)");
  EXPECT_NEAR(res[1]["hamaker_J"].get<double>() / A(1.16e-7, 3.83e-8), 1.0, 1e-12);
  EXPECT_EQ(res[2]["key"], "mica");
  EXPECT_EQ(res[2]["group"], "");
  EXPECT_EQ(res[2]["n"], 75);
  EXPECT_NEAR(res[2]["hamaker_J"].get<double>() / A(1.0454e-7, 7.698e-8), 1.0, 1e-12);
  r = run_afm("hamaker --from-pulloff '" + (dir / "r.json").string() + "' --no-mc");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("group PC, population A (n = 30)"), std::string::npos) << r.out;
  std::filesystem::remove_all(dir);
}

TEST(CliHamaker, SaysWhenDmtIsOnlyTheDefault) {
  const std::string mica = "hamaker --deflection 104.54nm --deflection-u 1.40nm --spring-constant 0.485N/m --spring-constant-u 0.006N/m "
                           "--tip-radius 76.98nm --tip-radius-u 10.39nm --json --no-mc";
  auto r = run_afm(mica);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json_of(r)["model_reason"], "DMT, the default; --model auto chooses DMT, JKR or Maugis-Dugdale by the "
                                        "Tabor parameter");
  EXPECT_NEAR(json_of(r)["hamaker_J"].get<double>(), 10.76e-20, 0.005e-20);  // Table 3.6, mica air DMT
  r = run_afm(mica + " --model dmt");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json_of(r)["model_reason"], "DMT as requested");
}

TEST(CliHamaker, FromPulloffSingleCurve) {
  // `afm pulloff ONE_CURVE --json`: n = 1, the 95 % interval of the mean is null. A is the
  // formula's, A = 12 D0^2 F / (c R) = 6 D0^2 k delta / R (DMT, eq. 3.5); its interval holds
  // what can be propagated (D0 at 10 %, the curve's baseline noise), marked as such.
  const auto dir = afm::test::temp_dir("hamaker_single");
  const double delta = 2.5e-8, k = 0.485, R = 20e-9, D0 = 0.165e-9, noise = 1e-9;
  const std::string groups = R"("groups": [{"key": "mica", "n": 1, "mean_deflection_m": 2.5e-8,
      "ci95_deflection_m": null, "std_deflection_m": null, "spring_constant_N_per_m": 0.485,
      "tip_radius_m": 2e-8, "populations": [{"n": 1, "mean_deflection_m": 2.5e-8,
      "ci95_deflection_m": null, "label": "A"}]}], "errors": [])";
  afm::test::write_file(dir / "one.json", R"({"curves": [{"file": "a.csv", "index": 0, "ok": true, "group": "mica",
      "pulloff_deflection_m": 2.5e-8, "baseline_noise_m": 1e-9}], )" + groups + "}");
  afm::test::write_file(dir / "bare.json", "{" + groups + "}");
  const double A = 6 * D0 * D0 * k * delta / R;
  // With the curve's noise: u95(A)/A = sqrt((2 x 0.10)^2 + (1.96 noise / delta)^2).
  auto r = run_afm("hamaker --from-pulloff '" + (dir / "one.json").string() + "' --json --no-mc");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = json_of(r)["results"][0];
  EXPECT_NEAR(j["hamaker_J"].get<double>() / A, 1.0, 1e-12);
  EXPECT_EQ(j["n"], 1);
  EXPECT_EQ(j["single_curve"], true);
  EXPECT_TRUE(j["deflection_spread"].is_null());
  EXPECT_DOUBLE_EQ(j["curve_noise_m"].get<double>(), noise);
  const double rel_noise = 1.959963984540054 * noise / delta;
  EXPECT_NEAR(j["u95_J"].get<double>() / (A * std::sqrt(0.2 * 0.2 + rel_noise * rel_noise)), 1.0, 1e-9);
  EXPECT_NE(j["single_curve_note"].get<std::string>().find("baseline noise"), std::string::npos);
  // Without per-curve noise: D0 alone, u95 = 0.20 A; the text output says so.
  r = run_afm("hamaker --from-pulloff '" + (dir / "bare.json").string() + "' --json --no-mc");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = json_of(r)["results"][0];
  EXPECT_NEAR(j["hamaker_J"].get<double>() / A, 1.0, 1e-12);
  EXPECT_NEAR(j["u95_J"].get<double>() / (0.2 * A), 1.0, 1e-9);
  EXPECT_TRUE(j["curve_noise_m"].is_null());
  r = run_afm("hamaker --from-pulloff '" + (dir / "bare.json").string() + "' --no-mc");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(fmt::format("Hamaker constant: {:.2f} +- {:.2f} x 1e-20 J", A / 1e-20, 0.2 * A / 1e-20)),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("n = 1: no spread from one curve"), std::string::npos) << r.out;
  // A null interval with n > 1 is still an error (exit 2), naming the key.
  afm::test::write_file(dir / "three.json", R"({"groups": [{"key": "x", "n": 3, "mean_deflection_m": 1e-8,
      "ci95_deflection_m": null}]})");
  r = run_afm("hamaker --from-pulloff '" + (dir / "three.json").string() + "' --spring-constant 0.1N/m --tip-radius 20nm --no-mc");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("ci95_deflection_m"), std::string::npos) << r.err;
  std::filesystem::remove_all(dir);
}

// Issue 21: an unstated k or R uncertainty is not silently 0; --assume-typical-u gives the
// documented 10 % (standard) and the interval follows by hand: u_rel(A)^2 = (2 u_rel(D0))^2
// + u_rel(delta)^2 + u_rel(k)^2 + u_rel(R)^2 for A = 12 D0^2 k delta / (2 R).
TEST(CliHamaker, UnstatedUncertaintiesWarnOrTakeTypicalValues) {
  const std::string bare = "hamaker --deflection 104.54nm --deflection-u 1.40nm --spring-constant 0.485N/m --tip-radius 76.98nm --no-mc";
  auto r = run_afm(bare + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = json_of(r);
  std::string warnings = j["warnings"].dump();
  EXPECT_NE(warnings.find("spring constant: no uncertainty stated"), std::string::npos) << warnings;
  EXPECT_NE(warnings.find("radius: no uncertainty stated"), std::string::npos) << warnings;
  EXPECT_EQ(warnings.find("deflection"), std::string::npos) << warnings;  // it was stated
  EXPECT_NE(r.err.find("--assume-typical-u"), std::string::npos) << r.err;
  EXPECT_TRUE(j["assumed_uncertainties"].empty());

  r = run_afm(bare + " --assume-typical-u --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = json_of(r);
  EXPECT_EQ(j["assumed_uncertainties"].size(), 2u);
  EXPECT_EQ(j["warnings"].dump().find("no uncertainty stated"), std::string::npos) << j["warnings"].dump();
  const double k95 = 1.959963984540054;
  const double a = 12 * 0.165e-9 * 0.165e-9 * 0.485 * 104.54e-9 / (2 * 76.98e-9);
  const double rel = std::sqrt(std::pow(2 * 0.10 / k95, 2) + std::pow(1.40 / 104.54 / k95, 2) + 0.01 + 0.01);
  EXPECT_NEAR(j["hamaker_J"].get<double>(), a, 1e-6 * a);
  EXPECT_NEAR(j["u95_J"].get<double>(), k95 * rel * a, 1e-6 * a);

  // A stated value wins over the typical one.
  r = run_afm(bare + " --assume-typical-u --spring-constant-u 0.006N/m --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = json_of(r);
  ASSERT_EQ(j["assumed_uncertainties"].size(), 1u);
  EXPECT_NE(j["assumed_uncertainties"][0].get<std::string>().find("--tip-radius-u"), std::string::npos);
}

// Issue 21: --model auto takes the probe and sample moduli that the pull-off result's
// curves state (from their files' metadata) when no --E1 .. --nu2 is given; the Tabor
// parameter then follows by hand: mu = [R gamma^2 / (E*^2 D0^3)]^(1/3), gamma = A/(24 pi D0^2).
TEST(CliHamaker, FromPulloffTakesTheModuliTheCurvesState) {
  const auto dir = afm::test::temp_dir("hamaker_moduli");
  const std::string curve = R"({"group": "mica", "ok": true, "probe_youngs_modulus_Pa": 2.8e11, "probe_poisson_ratio": 0.2,
                               "youngs_modulus_Pa": 7.07e10, "poisson_ratio": 0.25})";
  afm::test::write_file(dir / "r.json", R"({"groups": [
      {"key": "mica", "n": 75, "mean_deflection_m": 1.0454e-7, "ci95_deflection_m": 1.4e-9,
       "spring_constant_N_per_m": 0.485, "tip_radius_m": 7.698e-8}],
      "curves": [)" + curve + "," + curve + R"(], "errors": []})");
  auto r = run_afm("hamaker --from-pulloff '" + (dir / "r.json").string() + "' --model auto --json --no-mc");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto res = json_of(r)["results"];
  ASSERT_EQ(res.size(), 1u);
  EXPECT_EQ(res[0]["elastic_from"], "metadata");
  const double pi = 3.14159265358979323846, D0 = 0.165e-9, R = 7.698e-8;
  const double A = 6.0 * D0 * D0 * 0.485 * 1.0454e-7 / R;
  const double Es = 1.0 / ((1 - 0.2 * 0.2) / 2.8e11 + (1 - 0.25 * 0.25) / 7.07e10);
  const double gamma = A / (24 * pi * D0 * D0);
  EXPECT_NEAR(res[0]["tabor"].get<double>(), std::cbrt(R * gamma * gamma / (Es * Es * D0 * D0 * D0)), 1e-9);
  EXPECT_EQ(res[0]["model"], "dmt");
  // Options win over the files.
  r = run_afm("hamaker --from-pulloff '" + (dir / "r.json").string() +
              "' --model auto --E1 150GPa --nu1 0.27 --E2 70.7GPa --nu2 0.25 --json --no-mc");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json_of(r)["results"][0]["elastic_from"], "options");
  std::filesystem::remove_all(dir);
}

// Issue 21, one option language: hamaker and tabor name the probe as every other command
// does (--spring-constant, --tip-radius); the old spellings (--k, --k-u, --radius,
// --radius-u) still work, give the same result, stay out of --help, and giving both
// spellings of one option is a usage error.
TEST(CliHamaker, OldOptionSpellingsAreHiddenAliases) {
  const std::string old_names =
      "hamaker --deflection 104.54nm --deflection-u 1.40nm --k 0.485N/m --k-u 0.006N/m --radius 76.98nm "
      "--radius-u 10.39nm";
  const auto now = run_afm(kMica + " --no-mc --json");
  const auto old = run_afm(old_names + " --no-mc --json");
  ASSERT_EQ(now.exit_code, 0) << now.err;
  ASSERT_EQ(old.exit_code, 0) << old.err;
  EXPECT_EQ(json_of(old)["hamaker_J"], json_of(now)["hamaker_J"]);
  EXPECT_EQ(json_of(old)["u95_J"], json_of(now)["u95_J"]);
  const auto both = run_afm(kMica + " --k 0.485N/m --no-mc");
  EXPECT_EQ(both.exit_code, 1);
  EXPECT_NE(both.err.find("--k: is an alias of --spring-constant"), std::string::npos) << both.err;
  for (const std::string cmd : {"hamaker", "tabor"}) {
    const auto help = run_afm(cmd + " --help");
    EXPECT_NE(help.out.find("--tip-radius"), std::string::npos) << help.out;
    EXPECT_EQ(help.out.find("--radius"), std::string::npos) << help.out;
    EXPECT_EQ(help.out.find("--k "), std::string::npos) << help.out;
  }
  const auto tabor = run_afm("tabor --hamaker 12.8e-20J --radius 35nm --E1 70.7GPa --nu1 0.25 --E2 280GPa --nu2 0.2 --json");
  ASSERT_EQ(tabor.exit_code, 0) << tabor.err;
  EXPECT_NEAR(json_of(tabor)["tabor"].get<double>(), 0.20, 0.005);  // Table 3.3 mica, as BothConventions
}
