// afm pulloff end to end on the shipped data/thesis-campaign curves: the recovered group
// means against thesis Table 3.4, PC's two populations (appendix A), the JSON contract,
// coverage, flagged curves and partial batches.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "afm/adhesion.hpp"
#include "afm/io.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct Row {
  double delta_nm, u95_nm, k, R_nm;
};

// Table 3.4 (air rows) from the shared thesis tables, keyed "material" or "PC/A".
std::map<std::string, Row> table_3_4() {
  std::ifstream in(afm::test::shared_dir() / "data/thesis/table_3_4_3_5_measurement_inputs.csv");
  std::map<std::string, Row> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("material", 0) == 0) continue;
    std::vector<std::string> c;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) c.push_back(cell);
    if (c.size() < 9 || c[2] != "air") continue;
    const std::string key = c[1].empty() ? c[0] : c[0] + "/" + c[1];
    out[key] = {std::stod(c[3]), std::stod(c[4]), std::stod(c[5]), std::stod(c[7])};
  }
  return out;
}

std::string campaign_glob() { return "'" + (afm::test::source_dir() / "data/thesis-campaign").string() + "'/*"; }

json run_json(const std::string& args, int expected_exit = 0) {
  auto r = afm::test::run_afm("pulloff " + args + " --json --quiet");
  EXPECT_EQ(r.exit_code, expected_exit) << r.err;
  return json::parse(r.out);
}

// The default run, shared by the tests that only read it (the tool runs once).
const json& campaign_by_sample() {
  static const json j = run_json(campaign_glob() + " --group-by sample");
  return j;
}

const json& group(const json& j, const std::string& key) {
  for (const auto& g : j["groups"])
    if (g["key"] == key) return g;
  static const json none;
  ADD_FAILURE() << "no group " << key;
  return none;
}

}  // namespace

TEST(PulloffCli, CampaignReproducesTable34Means) {
  const auto table = table_3_4();
  ASSERT_EQ(table.size(), 6u);
  const json& j = campaign_by_sample();
  EXPECT_TRUE(j["errors"].empty());
  ASSERT_EQ(j["curves"].size(), 325u);
  for (const auto& c : j["curves"]) EXPECT_TRUE(c["ok"].get<bool>()) << c["file"];
  for (const char* m : {"mica", "silica", "calcite", "GGBFS"}) {
    const auto& t = table.at(m);
    const auto& g = group(j, m);
    const double mean_nm = g["mean_deflection_m"].get<double>() * 1e9;
    EXPECT_NEAR(mean_nm, t.delta_nm, 0.005 * t.delta_nm) << m;
    // F = k delta (thesis eq. 3.1) with the table's k.
    EXPECT_NEAR(g["mean_force_N"].get<double>(), t.k * g["mean_deflection_m"].get<double>(), 1e-15) << m;
    EXPECT_NEAR(g["spring_constant_N_per_m"].get<double>(), t.k, 1e-12) << m;
    EXPECT_NEAR(g["tip_radius_m"].get<double>() * 1e9, t.R_nm, 1e-9) << m;
    EXPECT_EQ(g["coverage"], "t");
    ASSERT_EQ(g["populations"].size(), 1u) << m << ": " << g["populations_reason"];
  }
  // n = 75 with Student t reproduces the Table 3.4 interval of mica, silica and GGBFS.
  for (const char* m : {"mica", "silica", "GGBFS"}) {
    const auto& g = group(j, m);
    EXPECT_EQ(g["n"], 75);
    EXPECT_NEAR(g["ci95_deflection_m"].get<double>() * 1e9, table.at(m).u95_nm, 0.05 * table.at(m).u95_nm) << m;
  }
}

TEST(PulloffCli, FindsThePortlandCementPopulations) {
  const auto table = table_3_4();
  const json& j = campaign_by_sample();
  const auto& pc = group(j, "PC");
  EXPECT_EQ(pc["n"], 60);
  ASSERT_EQ(pc["populations"].size(), 2u) << pc["populations_reason"];
  const auto& a = pc["populations"][0];
  const auto& b = pc["populations"][1];
  EXPECT_EQ(a["n"], 30);  // appendix A: n = 30 per group
  EXPECT_EQ(b["n"], 30);
  EXPECT_NEAR(a["mean_deflection_m"].get<double>() * 1e9, table.at("PC/A").delta_nm, 0.005 * 116.33);
  EXPECT_NEAR(b["mean_deflection_m"].get<double>() * 1e9, table.at("PC/B").delta_nm, 0.005 * 36.93);
  // Appendix A: SD 16.24 / 3.69 nm and +-6.06 / +-1.38 nm (Student t, n = 30).
  EXPECT_NEAR(a["std_deflection_m"].get<double>() * 1e9, 16.24, 0.02 * 16.24);
  EXPECT_NEAR(b["std_deflection_m"].get<double>() * 1e9, 3.69, 0.02 * 3.69);
  EXPECT_NEAR(a["ci95_deflection_m"].get<double>() * 1e9, 6.06, 0.02 * 6.06);
  EXPECT_NEAR(b["ci95_deflection_m"].get<double>() * 1e9, 1.38, 0.02 * 1.38);
  // Table 3.2 forces: 56.42 and 17.91 nN.
  EXPECT_NEAR(a["mean_force_N"].get<double>() * 1e9, 56.42, 0.005 * 56.42);
  EXPECT_NEAR(b["mean_force_N"].get<double>() * 1e9, 17.91, 0.005 * 17.91);
  // Membership agrees with the group the generator wrote into each file ("# group: A").
  std::size_t agree = 0;
  for (const auto& c : j["curves"]) {
    if (c["group"] != "PC") continue;
    auto curve = afm::io::read_all(c["file"].get<std::string>()).at(0);
    agree += curve.meta.extra.at("group") == c["population"].get<std::string>() ? 1 : 0;
  }
  EXPECT_EQ(agree, 60u);
}

TEST(PulloffCli, JsonContractKeys) {
  const json& j = campaign_by_sample();
  for (const char* k : {"curves", "groups", "errors"}) ASSERT_TRUE(j.contains(k)) << k;
  for (const char* k : {"file", "index", "ok", "flags", "pulloff_deflection_m", "pulloff_force_N",
                        "snap_in_force_N", "adhesion_work_J", "contact_slope"})
    EXPECT_TRUE(j["curves"][0].contains(k)) << k;
  EXPECT_TRUE(j["curves"][0]["flags"].is_array());
  for (const auto& g : j["groups"]) {
    for (const char* k : {"key", "n", "mean_deflection_m", "std_deflection_m", "ci95_deflection_m",
                          "mean_force_N", "ci95_force_N", "coverage", "populations",
                          "spring_constant_N_per_m", "tip_radius_m"})
      EXPECT_TRUE(g.contains(k)) << k;
    for (const auto& p : g["populations"])
      for (const char* k : {"n", "mean_deflection_m", "std_deflection_m", "ci95_deflection_m"})
        EXPECT_TRUE(p.contains(k)) << k;
  }
  // Physical sanity of the per-curve figures: rigid contact, snap-in, positive work.
  const auto& c = j["curves"][0];
  EXPECT_NEAR(c["contact_slope"].get<double>(), 0.98, 0.03);
  EXPECT_GT(c["snap_in_force_N"].get<double>(), 0.0);
  EXPECT_GT(c["adhesion_work_J"].get<double>(), 0.0);
}

TEST(PulloffCli, CoverageZAndGroupByMetadataKey) {
  // One run for both (the tool reads 325 files each time).
  const json j = run_json(campaign_glob() + " --group-by sample,group --coverage z");
  // Appendix A: calcite SD 3.68 nm, n = 40, z = 1.96 -> +-1.14 nm.
  const auto& g = group(j, "calcite/(none)");
  EXPECT_EQ(g["coverage"], "z");
  EXPECT_EQ(g["n"], 40);
  EXPECT_NEAR(g["coverage_factor"].get<double>(), 1.96, 1e-12);
  EXPECT_NEAR(g["ci95_deflection_m"].get<double>() * 1e9, 1.14, 0.02 * 1.14);
  const double sd = g["std_deflection_m"].get<double>();
  EXPECT_NEAR(g["ci95_deflection_m"].get<double>(), 1.96 * sd / std::sqrt(40.0), 1e-18);
  // The files' own "# group: A|B" key makes PC/A and PC/B groups.
  EXPECT_EQ(group(j, "PC/A")["n"], 30);
  EXPECT_NEAR(group(j, "PC/A")["mean_deflection_m"].get<double>() * 1e9, 116.33, 0.005 * 116.33);
  EXPECT_EQ(group(j, "PC/A")["populations"].size(), 1u);
  EXPECT_EQ(group(j, "mica/(none)")["n"], 75);
}

TEST(PulloffCli, FlaggedCurvesAreListedNotCountedAndBadFilesCostNothingElse) {
  namespace ad = afm::adhesion;
  auto dir = afm::test::temp_dir("pulloff-cli");
  ad::SyntheticCurveSpec s;
  s.pulloff_deflection_m = 25e-9;
  for (int i = 0; i < 3; ++i) {
    auto c = ad::synthetic_curve(s, 50 + i);
    c.meta.sample = "test";
    afm::io::write_native(c, dir / ("good" + std::to_string(i) + ".csv"));
  }
  s.pulloff_deflection_m = 0.0;  // no adhesion
  auto bad = ad::synthetic_curve(s, 60);
  bad.meta.sample = "test";
  afm::io::write_native(bad, dir / "flat.csv");
  afm::test::write_file(dir / "garbage.txt", "not a curve\n");
  const std::string files = "'" + (dir / "good0.csv").string() + "' '" + (dir / "good1.csv").string() +
                            "' '" + (dir / "flat.csv").string() + "' '" + (dir / "garbage.txt").string() +
                            "' '" + (dir / "missing.csv").string() + "' '" + (dir / "good2.csv").string() + "'";
  const json j = run_json(files, 3);
  ASSERT_EQ(j["curves"].size(), 4u);  // in input order
  EXPECT_EQ(j["curves"][2]["ok"], false);
  EXPECT_EQ(j["curves"][2]["flags"], json::array({"no_adhesion"}));
  EXPECT_NE(j["curves"][3]["file"].get<std::string>().find("good2"), std::string::npos);
  ASSERT_EQ(j["errors"].size(), 2u);
  EXPECT_NE(j["errors"][0]["file"].get<std::string>().find("garbage"), std::string::npos);
  const auto& g = group(j, "test");
  EXPECT_EQ(g["n"], 3);
  EXPECT_EQ(g["rejected"], 1);
  EXPECT_NEAR(g["mean_deflection_m"].get<double>(), 25e-9, 0.3e-9);
  // Text output lists the rejected curve with its reason and names the coverage.
  auto text = afm::test::run_afm("pulloff " + files + " --quiet");
  EXPECT_EQ(text.exit_code, 3);
  EXPECT_NE(text.out.find("Student t"), std::string::npos);
  EXPECT_NE(text.out.find("flat.csv (curve 0): no_adhesion"), std::string::npos) << text.out;
  // Every input failing is exit 2; a bad option is exit 1.
  EXPECT_EQ(afm::test::run_afm("pulloff '" + (dir / "garbage.txt").string() + "' --quiet").exit_code, 2);
  EXPECT_EQ(afm::test::run_afm("pulloff '" + (dir / "good0.csv").string() + "' --coverage q").exit_code, 1);
  EXPECT_EQ(afm::test::run_afm("pulloff '" + (dir / "good0.csv").string() + "' --populations 9").exit_code, 1);
  fs::remove_all(dir);
}

TEST(PulloffCli, CsvAndSingleFilePipeline) {
  // --populations 1 disables the split: PC has its "all" row and no population rows.
  auto r = afm::test::run_afm("pulloff " + campaign_glob() + " --csv --quiet --populations 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("key,population,n,", 0), 0u);
  EXPECT_NE(r.out.find("\"PC\",all,60,0,"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("\"PC\",A,"), std::string::npos) << r.out;
  // One file goes through the reader-thread pipeline; same numbers as the batch path.
  const std::string f = "'" + (afm::test::source_dir() / "data/thesis-campaign/mica_001.csv.gz").string() + "'";
  const json one = run_json(f);
  const json one_t1 = run_json(f + " --threads 1");
  EXPECT_EQ(one["curves"][0]["pulloff_deflection_m"], one_t1["curves"][0]["pulloff_deflection_m"]);
}

TEST(PulloffCli, OneCurveHasNoSpreadInsteadOfAZeroInterval) {
  // n = 1: the mean is the curve's pull-off; SD and interval are undefined (null in the
  // JSON), and the text says so instead of printing "SD 0.00, +- 0.00".
  const std::string f = "'" + (afm::test::source_dir() / "data/thesis-campaign/mica_001.csv.gz").string() + "'";
  const json one = run_json(f);
  const auto& g = one["groups"][0];
  ASSERT_EQ(g["n"], 1);
  EXPECT_EQ(g["mean_deflection_m"], one["curves"][0]["pulloff_deflection_m"]);
  EXPECT_TRUE(g["ci95_deflection_m"].is_null());
  auto text = afm::test::run_afm("pulloff " + f + " --quiet");
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find(fmt::format("pull-off deflection: mean {:.2f} nm, no SD or interval from one curve",
                                      g["mean_deflection_m"].get<double>() * 1e9)),
            std::string::npos)
      << text.out;
  EXPECT_EQ(text.out.find("+- 0.00"), std::string::npos) << text.out;
}

// Issue 21, exports: the per-curve CSV carries a map curve's grid index and stage position
// and the contact point, in units named in the column, so that a spreadsheet can rebuild
// the map. Expected values from data/README.md (8 x 8 map at 0.5 um pitch, pull-off
// deflection 40 nm on the central cells, k = 0.485 N/m) and from the JSON of the same run.
TEST(PulloffCli, PerCurveCsvCarriesTheMapPositionAndUnitsInTheColumnNames) {
  const auto map = afm::test::source_dir() / "data/samples/force-map-8x8";
  const std::string files = "'" + (map / "map_3_4.csv.gz").string() + "' '" +
                            (afm::test::source_dir() / "data/samples/silica-sample.csv").string() + "'";
  const auto r = afm::test::run_afm("pulloff " + files + " --csv --per-curve --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream in(r.out);
  auto cells = [](const std::string& line) {
    std::vector<std::string> c;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) c.push_back(cell);
    if (!line.empty() && line.back() == ',') c.emplace_back();
    return c;
  };
  std::string line;
  std::getline(in, line);
  const auto head = cells(line);
  EXPECT_EQ(line, "file,index,group,grid_ix,grid_iy,position_x_um,position_y_um,ok,flags,population,contact_z_nm,"
                  "pulloff_deflection_nm,pulloff_nN,snap_in_nN,adhesion_work_fJ,contact_slope_nm_per_nm");
  auto col = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(head.begin(), head.end(), name) - head.begin());
  };
  std::getline(in, line);
  const auto cell = cells(line);
  ASSERT_EQ(cell.size(), head.size()) << line;
  EXPECT_EQ(cell[col("grid_ix")], "3");
  EXPECT_EQ(cell[col("grid_iy")], "4");
  EXPECT_DOUBLE_EQ(std::stod(cell[col("position_x_um")]), 1.5);
  EXPECT_DOUBLE_EQ(std::stod(cell[col("position_y_um")]), 2.0);
  const double d_nm = std::stod(cell[col("pulloff_deflection_nm")]);
  EXPECT_NEAR(d_nm, 40.0, 1.0);
  EXPECT_NEAR(std::stod(cell[col("pulloff_nN")]), 0.485 * d_nm, 1e-6 * d_nm);
  const json j = run_json("'" + (map / "map_3_4.csv.gz").string() + "'");
  const auto& c = j["curves"][0];
  EXPECT_NEAR(std::stod(cell[col("contact_z_nm")]), c["contact_z_m"].get<double>() / 1e-9, 1e-6);
  EXPECT_NEAR(std::stod(cell[col("adhesion_work_fJ")]), c["adhesion_work_J"].get<double>() / 1e-15, 1e-6);
  EXPECT_EQ(c["grid_ix"], 3);
  EXPECT_EQ(c["grid_iy"], 4);
  EXPECT_DOUBLE_EQ(c["position_x_m"].get<double>(), 1.5e-6);
  EXPECT_DOUBLE_EQ(c["position_y_m"].get<double>(), 2.0e-6);
  // A single curve has no grid: empty cells, null in JSON.
  std::getline(in, line);
  const auto single = cells(line);
  ASSERT_EQ(single.size(), head.size()) << line;
  EXPECT_EQ(single[col("grid_ix")], "");
  EXPECT_EQ(single[col("position_x_um")], "");
  EXPECT_NE(single[col("contact_z_nm")], "");
}
