#include <gtest/gtest.h>

#include <cmath>

#include "afm/error.hpp"
#include "afm/friction.hpp"
#include "test_support.hpp"

namespace fr = afm::friction;

namespace {
std::filesystem::path data(const char* f) { return afm::test::source_dir() / "data" / "friction" / f; }
}  // namespace

TEST(DirectShear, HandComputedSlope) {
  // tau = 10 kPa + 0.6 sigma, +-1 kPa alternating at each load (mean zero per load).
  std::vector<fr::ShearPoint> d;
  for (double s : {50e3, 100e3, 200e3}) {
    d.push_back({s, 10e3 + 0.6 * s + 1e3});
    d.push_back({s, 10e3 + 0.6 * s - 1e3});
  }
  const auto r = fr::analyze_direct_shear(d);
  EXPECT_NEAR(r.mu, 0.6, 1e-12);
  EXPECT_NEAR(r.cohesion_Pa, 10e3, 1e-6);
  // s^2 = 6 (1e3)^2 / 4, Sxx = 2 [(50-116.67)^2 + (100-116.67)^2 + (200-116.67)^2] 1e6.
  const double sxx = 2.0 * (std::pow(50e3 - 350e3 / 3, 2) + std::pow(100e3 - 350e3 / 3, 2) + std::pow(200e3 - 350e3 / 3, 2));
  const double se = std::sqrt(6e6 / 4.0 / sxx);
  EXPECT_NEAR(r.u95, 2.7764451051977987 * se, 1e-9);  // t(0.975, 4)
  EXPECT_EQ(r.loads, 3u);
  EXPECT_THROW(fr::analyze_direct_shear({{1e3, 1e3}, {1e3, 2e3}, {1e3, 3e3}}), afm::InvalidArgument);
}

TEST(DirectShear, ShippedSeriesRecoversMu) {
  const auto r = fr::analyze_direct_shear(fr::read_direct_shear(data("shear_pc100.csv")));
  EXPECT_LE(std::fabs(r.mu - 0.75), r.u95);
  EXPECT_EQ(r.n, 9u);
}

// The thesis' Table A.2 read and rendered back: every value in place.
TEST(FrictionTable, ReproducesThesisTableA2) {
  const auto recs = fr::read_friction_table_csv(data("table_a2_friction_particle_pairs.csv"));
  EXPECT_EQ(recs.size(), 48u);  // 8 pairs x 6 environments
  const std::string md = fr::render_friction_table(recs, fr::TableFormat::markdown);
  EXPECT_NE(md.find("| pair | dry_air | pH7 | pH8 | pH9 | pH11 | pH13 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| PC/PC | 0.028 | 0.206 | 0.182 | 0.189 | 0.201 | 0.172 |"), std::string::npos);
  EXPECT_NE(md.find("| FFA3/FFA3 | 0.082 | 0.043 | 0.040 | 0.041 | 0.029 | 0.031 |"), std::string::npos);
  const std::string csv = fr::render_friction_table(recs, fr::TableFormat::csv);
  EXPECT_NE(csv.find("CFA/GGBFS,0.059,,0.059,,0.081,,0.082,,0.063,,0.074,\n"), std::string::npos) << csv;
  const std::string tex = fr::render_friction_table(recs, fr::TableFormat::latex);
  EXPECT_NE(tex.find("CFA/CFA & 0.050 & 0.074 & 0.074 & 0.067 & 0.066 & 0.080 \\\\"), std::string::npos) << tex;
  auto dup = recs;
  dup.push_back(recs[0]);
  EXPECT_THROW(fr::render_friction_table(dup, fr::TableFormat::markdown), afm::InvalidArgument);
}

// Thesis: micro-scale 0.020-0.059 (dry air, pairs of PC, GGBFS, CFA) is an order of
// magnitude below macro-scale 0.56-0.75 (PC with fly ash).
TEST(FrictionCompare, MicroIsAnOrderOfMagnitudeBelowMacro) {
  auto micro = fr::read_friction_table_csv(data("table_a2_friction_particle_pairs.csv"));
  std::erase_if(micro, [](const fr::FrictionRecord& r) {
    auto in = [](const std::string& m) { return m == "PC" || m == "GGBFS" || m == "CFA"; };
    return !(in(r.probe) && in(r.sample));
  });
  auto macro = fr::read_macro_table_csv(data("table_b7_macro_friction.csv"));
  EXPECT_EQ(macro.size(), 18u);
  std::erase_if(macro, [](const fr::MacroRecord& m) { return m.with != "FA"; });
  const auto c = fr::compare_micro_macro(micro, macro, "dry_air", {{"FA", "CFA"}});
  EXPECT_DOUBLE_EQ(c.micro_min, 0.020);
  EXPECT_DOUBLE_EQ(c.micro_max, 0.059);
  EXPECT_DOUBLE_EQ(c.macro_min, 0.56);
  EXPECT_DOUBLE_EQ(c.macro_max, 0.75);
  ASSERT_EQ(c.materials.size(), 2u);
  EXPECT_EQ(c.materials[0].material, "PC");
  EXPECT_DOUBLE_EQ(*c.materials[0].micro_self, 0.028);
  EXPECT_NEAR(*c.materials[0].ratio, 0.75 / 0.028, 1e-12);
  EXPECT_DOUBLE_EQ(*c.materials[1].micro_self, 0.050);  // CFA/CFA for FA
  EXPECT_DOUBLE_EQ(*c.materials[1].macro, 0.56);
  // medians: micro 0.046 (of 0.028 0.020 0.046 0.059 0.050), macro 0.655.
  EXPECT_NEAR(c.orders_of_magnitude, std::log10(0.655 / 0.046), 1e-12);
  EXPECT_GT(c.orders_of_magnitude, 1.0);
}

TEST(FrictionResults, JsonRoundTrip) {
  auto dir = afm::test::temp_dir("friction-json");
  afm::test::write_file(dir / "r.json",
                        R"({"results":[{"probe":"PC","sample":"PC","environment":"dry_air","mu":0.0284,"u95":0.0015},
                                       {"probe":"CFA","sample":"CFA","environment":"dry_air","mu":0.0509}]})");
  const auto r = fr::read_friction_results_json(dir / "r.json");
  ASSERT_EQ(r.size(), 2u);
  EXPECT_DOUBLE_EQ(*r[0].u95, 0.0015);
  EXPECT_FALSE(r[1].u95.has_value());
  EXPECT_EQ(fr::render_friction_table(r, fr::TableFormat::markdown, 4),
            "| pair | dry_air |\n|---|---|\n| PC/PC | 0.0284 ± 0.0015 |\n| CFA/CFA | 0.0509 |\n");
  afm::test::write_file(dir / "bad.json", R"({"probe":"PC","sample":"PC","mu":0.1})");
  EXPECT_THROW(fr::read_friction_results_json(dir / "bad.json"), afm::ParseError);
  std::filesystem::remove_all(dir);
}
