// `afm diagnose --model dem`: the quasi-static diagnosis, then every stage re-simulated
// with the DEM. Curves from the quasi-static simulator with a hidden effect, on a short z
// range with a stiff lever and a 1 um sphere so the DEM runs take a fraction of a second.
#include <gtest/gtest.h>

#include <cmath>

#include <nlohmann/json.hpp>

#include "afm/diagnose.hpp"
#include "afm/error.hpp"
#include "afm/io.hpp"
#include "afm/simulate.hpp"
#include "diagnose/hidden_effects.hpp"
#include "test_support.hpp"

namespace d = afm::diagnose;
namespace sim = afm::sim;

namespace {

// A 1 um sphere on a 1 N/m lever in dry air: smooth pull-off A R/(6 D0^2) = 6.8 nN.
// The DEM cost is ~1.3e4 steps per measured sample: `points` keeps the test fast.
sim::SimulationParameters small_probe(std::uint64_t seed, std::size_t points) {
  sim::SimulationParameters p = d::eval::pc_probe_in_air(seed, 0.05e-9, 2e-9);
  p.spring_constant_N_per_m = 1.0;
  p.tip_radius_m = 1e-6;
  p.points = points;
  p.start_gap_m = 20e-9;
  p.press_travel_m = 15e-9;
  return p;
}

afm::ForceCurve measured(const sim::SimulationParameters& p, std::vector<sim::Effect> hidden) {
  return sim::simulate(p, hidden).curve;
}

}  // namespace

TEST(DiagnoseDem, HiddenAsperityShrinksTheDemGapAndTheSmoothPulloffsAgree) {
  sim::Asperity a;
  a.fraction = 0.332;
  const auto c = measured(small_probe(7, 300), {a});
  const auto r = d::diagnose(c);
  ASSERT_EQ(r.missing_effects, std::vector<std::string>{"asperity"});
  ASSERT_EQ(r.stage_parameters.size(), 2u);
  ASSERT_EQ(r.stage_effects.size(), 2u);
  EXPECT_TRUE(r.stage_effects[0].empty());
  ASSERT_EQ(r.stage_effects[1].size(), 1u);

  const auto check = d::dem_check(c, d::Options{}, r);
  ASSERT_EQ(check.stages.size(), 2u);
  const auto& base = check.stages[0];
  const auto& after = check.stages[1];
  EXPECT_EQ(base.label, "base");
  EXPECT_EQ(after.label, "after asperity");
  EXPECT_TRUE(base.unmapped.empty());
  EXPECT_TRUE(after.unmapped.empty());
  // The base (smooth sphere) model overshoots the measured pull-off (1/0.249 - 1 = +301 %
  // noise-free; +288 % against this noisy curve's analysed pull-off) in the DEM as in the
  // quasi-static model: the DEM gap is the quasi-static one within 5 %.
  EXPECT_NEAR(base.gap.rms_nN, r.initial.rms_nN, 0.05 * r.initial.rms_nN);
  EXPECT_NEAR(base.gap.pulloff_error_pct, r.initial.pulloff_error_pct, 1.0);
  EXPECT_GT(base.gap.pulloff_error_pct, 250.0);
  // Smooth-sphere pull-off: the DEM and the quasi-static simulator agree within 1.5 %
  // (#7: within 1 % on the thesis set-up); both near A R/(6 D0^2)/k = 6.79 nm.
  EXPECT_LT(std::fabs(base.pulloff_agreement_pct), 1.5);
  const double smooth = 0.111e-20 * 1e-6 / (6.0 * 0.165e-9 * 0.165e-9) / 1.0;
  EXPECT_NEAR(base.pulloff_dem_m, smooth, 0.02 * smooth);
  // With the asperity the DEM gap shrinks by >= 70 % too and the pull-offs still agree.
  EXPECT_LT(after.gap.rms_nN, 0.3 * base.gap.rms_nN);
  EXPECT_LT(std::fabs(after.pulloff_agreement_pct), 2.0);
  EXPECT_NEAR(after.gap_quasistatic_nN, r.steps[0].gap_after.rms_nN, 1e-12);
  // The DEM's time step comes from the contact period: dt = 0.9 pi sqrt(m / 1000 k) / 50.
  const double m = 3150.0 * 4.0 / 3.0 * M_PI * 1e-18;
  EXPECT_NEAR(check.time_step_s, 0.9 * M_PI * std::sqrt(m / 1000.0) / 50.0, 1e-6 * check.time_step_s);
  EXPECT_EQ(check.steps, base.steps + after.steps);
  EXPECT_EQ(d::plan_dem_check(c, r).steps, base.steps);
  // The quasi-static DEM speed: the critically damped tip settles (t_s = 9.23/omega) within
  // half a measured sample spacing dz: v = 0.5 dz omega / 9.23.
  const auto* app = c.find(afm::SegmentKind::approach);
  const double dz = (app->z_m.back() - app->z_m.front()) / static_cast<double>(app->size() - 1);
  EXPECT_NEAR(check.speed_m_per_s, 0.5 * dz * std::sqrt(1.0 / m) / 9.23, 1e-9 * check.speed_m_per_s);
  EXPECT_DOUBLE_EQ(check.measured_speed_m_per_s, 1e-6);
}

TEST(DiagnoseDem, RefusesARunLongerThanTheStepLimit) {
  const auto c = measured(small_probe(3, 120), {});
  const auto r = d::diagnose(c);
  d::DemCheckOptions o;
  o.max_steps = 1000;
  const auto plan = d::plan_dem_check(c, r, o);
  EXPECT_GT(plan.steps, 1000u);
  try {
    (void)d::dem_check(c, d::Options{}, r, o);
    FAIL() << "expected InvalidArgument";
  } catch (const afm::InvalidArgument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(std::to_string(plan.steps) + " steps"), std::string::npos) << msg;
    EXPECT_NE(msg.find("--dem-max-steps"), std::string::npos) << msg;
  }
  d::Result no_stages;
  EXPECT_THROW((void)d::dem_check(c, d::Options{}, no_stages), afm::InvalidArgument);
}

TEST(DiagnoseDem, CliJsonKeysAndExitCode) {
  auto dir = afm::test::temp_dir("diagdem");
  sim::Asperity a;
  a.fraction = 0.332;
  afm::io::write_native(measured(small_probe(7, 120), {a}), dir / "m.csv");
  afm::io::write_native(measured(small_probe(3, 120), {}), dir / "none.csv");
  const std::string file = "'" + (dir / "m.csv").string() + "'";
  auto q = afm::test::run_afm("diagnose --json " + file);
  ASSERT_EQ(q.exit_code, 0) << q.err;
  auto r = afm::test::run_afm("diagnose --model dem --json " + file);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto jq = nlohmann::json::parse(q.out);
  const auto j = nlohmann::json::parse(r.out);
  // Every quasi-static key is kept, with the same values; the DEM keys are added.
  for (const auto& [key, value] : jq.items())
    if (key != "wall_s") {
      EXPECT_TRUE(j.contains(key)) << key;
    }
  EXPECT_FALSE(jq.contains("model"));
  EXPECT_EQ(j["model"], "dem");
  EXPECT_EQ(j["missing_effects"], jq["missing_effects"]);
  EXPECT_EQ(j["missing_effects"], nlohmann::json::array({"asperity"}));
  EXPECT_EQ(j["gap_initial_nN"], jq["gap_initial_nN"]);
  ASSERT_EQ(j["steps"].size(), 1u);
  const double dem0 = j["gap_initial_dem_nN"].get<double>();
  const double dem1 = j["steps"][0]["gap_after_dem_nN"].get<double>();
  EXPECT_LT(dem1, 0.3 * dem0);
  EXPECT_EQ(j["gap_final_dem_nN"].get<double>(), dem1);
  EXPECT_GT(j["dem_steps"].get<double>(), 1e5);
  EXPECT_GT(j["dem_wall_s"].get<double>(), 0.0);
  ASSERT_EQ(j["dem"]["stages"].size(), 2u);
  EXPECT_LT(std::fabs(j["dem"]["stages"][0]["pulloff_dem_vs_quasistatic_pct"].get<double>()), 1.5);

  // A step limit below the run: exit code 2 (input error) naming the limit.
  // (--candidates asperity: one candidate keeps these two runs short.)
  auto refused = afm::test::run_afm("diagnose --model dem --candidates asperity --dem-max-steps 1000 " + file);
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.err.find("--dem-max-steps"), std::string::npos) << refused.err;
  // Text output: one line per stage (a curve with no hidden effect: the base stage only).
  auto t = afm::test::run_afm("diagnose --model dem --candidates asperity '" + (dir / "none.csv").string() + "'");
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_NE(t.out.find("missing effects: none"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("DEM check (ideal spring"), std::string::npos) << t.out;
  std::size_t lines = 0;
  for (std::size_t at = t.out.find("DEM gap"); at != std::string::npos; at = t.out.find("DEM gap", at + 1)) ++lines;
  EXPECT_EQ(lines, 1u) << t.out;
  EXPECT_NE(t.out.find("    base "), std::string::npos) << t.out;
  auto bad = afm::test::run_afm("diagnose --model lammps " + file);
  EXPECT_NE(bad.exit_code, 0);
  std::filesystem::remove_all(dir);
}
