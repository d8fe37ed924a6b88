// afm inspect --json on the real JPK and Nanoscope text exports: the keys and their values
// against the files' oracles (SOURCES.md), and the calibration overrides.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "test_support.hpp"

using afm::test::real_file;
using afm::test::run_afm;
using nlohmann::json;

namespace {
json inspect_json(const std::string& args) {
  const auto r = run_afm("inspect --json " + args);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  return json::parse(r.out);
}
// The path in single quotes, for the shell.
std::string q(const std::string& rel) {
  std::string out(1, '\'');
  out += real_file(rel).string();
  out += '\'';
  return out;
}
}  // namespace

TEST(InspectJson, Jpk2hKeysAndValues) {
  const json j = inspect_json(q("jpk-txt/force-save-JPK-2h.txt.gz"));
  ASSERT_EQ(j["files"].size(), 1u);
  EXPECT_TRUE(j["errors"].empty());
  const json& f = j["files"][0];
  EXPECT_EQ(f["format"], "jpk-text");
  EXPECT_EQ(f["instrument"], "A0076");
  ASSERT_EQ(f["curves"].size(), 1u);
  const json& c = f["curves"][0];
  EXPECT_EQ(c["spring_constant_N_per_m"].get<double>(), 0.16003071228781848);
  EXPECT_EQ(c["deflection_sensitivity_m_per_V"].get<double>(), 4.3512632404291356e-8);
  EXPECT_TRUE(c["tip_radius_m"].is_null());
  EXPECT_DOUBLE_EQ(c["velocity_m_per_s"].get<double>(), 1.2e-7 / 0.2998046875);
  ASSERT_EQ(c["segments"].size(), 2u);
  const json& e = c["segments"][0];
  const json& r = c["segments"][1];
  EXPECT_EQ(e["kind"], "approach");
  EXPECT_EQ(r["kind"], "retract");
  EXPECT_EQ(e["points"], 614);
  EXPECT_EQ(r["points"], 614);
  // z = -height: extend heights 7.557678E-6 .. 7.677612E-6, retract 7.557907E-6 .. 7.677612E-6.
  EXPECT_DOUBLE_EQ(e["z_min_m"].get<double>(), -7.677612e-6);
  EXPECT_DOUBLE_EQ(e["z_max_m"].get<double>(), -7.557678e-6);
  EXPECT_DOUBLE_EQ(r["z_min_m"].get<double>(), -7.677612e-6);
  EXPECT_DOUBLE_EQ(r["z_max_m"].get<double>(), -7.557907e-6);
  EXPECT_DOUBLE_EQ(e["duration_s"].get<double>(), 0.2998046875);
  EXPECT_DOUBLE_EQ(r["duration_s"].get<double>(), 0.2998046875);
  EXPECT_EQ(e["deflection_unit"], "N");
  // Only the tip radius is missing.
  ASSERT_EQ(c["warnings"].size(), 1u);
  EXPECT_EQ(c["warnings"][0], "missing metadata: tip radius (contact mechanics needs it; give --tip-radius)");
}

TEST(InspectJson, BrainThreeSegments) {
  const json j = inspect_json(q("jpk-txt/force-save-2021.06.30-12.04.16.071.txt"));
  const json& c = j["files"][0]["curves"][0];
  EXPECT_EQ(c["spring_constant_N_per_m"].get<double>(), 0.061000000000000006);
  EXPECT_EQ(c["deflection_sensitivity_m_per_V"].get<double>(), 6.086e-8);
  EXPECT_DOUBLE_EQ(c["velocity_m_per_s"].get<double>(), 1e-5);
  ASSERT_EQ(c["segments"].size(), 3u);
  const char* kinds[] = {"approach", "dwell", "retract"};
  // z ranges: -height, extend 2.6072556E-5 .. 5.1662635E-5, pause 2.5664214E-5 .. 2.609491E-5,
  // retract 2.5664183E-5 .. 6.0369763E-5.
  const double zmin[] = {-5.1662635e-5, -2.609491e-5, -6.0369763e-5};
  const double zmax[] = {-2.6072556e-5, -2.5664214e-5, -2.5664183e-5};
  for (std::size_t i = 0; i < 3; ++i) {
    const json& s = c["segments"][i];
    EXPECT_EQ(s["kind"], kinds[i]);
    EXPECT_EQ(s["points"], 3000);
    EXPECT_DOUBLE_EQ(s["duration_s"].get<double>(), 3.0);
    EXPECT_DOUBLE_EQ(s["z_min_m"].get<double>(), zmin[i]) << i;
    EXPECT_DOUBLE_EQ(s["z_max_m"].get<double>(), zmax[i]) << i;
  }
  EXPECT_EQ(c["date"], "2021-06-30");
}

TEST(InspectJson, OverridesTakeEffect) {
  const json j = inspect_json(q("jpk-txt/force-save-JPK-2h.txt.gz") +
                              " --spring-constant 0.485N/m --sensitivity 45nm/V --tip-radius 20nm");
  const json& c = j["files"][0]["curves"][0];
  EXPECT_DOUBLE_EQ(c["spring_constant_N_per_m"].get<double>(), 0.485);
  EXPECT_DOUBLE_EQ(c["deflection_sensitivity_m_per_V"].get<double>(), 45e-9);
  EXPECT_DOUBLE_EQ(c["tip_radius_m"].get<double>(), 20e-9);
  EXPECT_TRUE(c["warnings"].empty());
  // Text output shows them in human units.
  const auto r = run_afm("inspect " + q("jpk-txt/force-save-JPK-2h.txt.gz") +
                         " --spring-constant 0.485N/m --sensitivity 45nm/V --tip-radius 20nm");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("calibration: spring constant 0.485 N/m, sensitivity 45 nm/V, tip radius 20 nm, "
                       "speed 0.4003 um/s"),
            std::string::npos)
      << r.out;
  // A bad override unit is a usage error.
  const auto bad = run_afm("inspect " + q("jpk-txt/force-save-JPK-2h.txt.gz") + " --tip-radius 20N");
  EXPECT_EQ(bad.exit_code, 1) << bad.err;
}

TEST(InspectJson, NanoscopeExport) {
  const json j = inspect_json(q("nanoscope-txt/veeco_file.txt.gz"));
  const json& f = j["files"][0];
  EXPECT_EQ(f["format"], "nanoscope-text");
  const json& c = f["curves"][0];
  EXPECT_EQ(c["spring_constant_N_per_m"].get<double>(), 0.07444);
  EXPECT_DOUBLE_EQ(c["deflection_sensitivity_m_per_V"].get<double>(), 36.35e-9);
  EXPECT_NEAR(c["velocity_m_per_s"].get<double>(), 70.1722 * 6.68e-9, 1e-18);  // Forward vel. x Zsens
  ASSERT_EQ(c["segments"].size(), 2u);
  EXPECT_EQ(c["segments"][0]["points"], 6656);
  EXPECT_DOUBLE_EQ(c["segments"][0]["z_min_m"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(c["segments"][1]["z_max_m"].get<double>(), 539.9999e-9);
}
