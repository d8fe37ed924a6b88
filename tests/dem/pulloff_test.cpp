// The AFM pull-off scenario (afm/dem.hpp): thesis set-up, DEM vs quasi-static, the
// convergence study, the smooth DMT value, the curve and its metadata.
//
// Speed: the runs here use 40-60 um/s instead of the thesis' 1 um/s (40-60x fewer steps;
// the bench runs the full thesis case). The model is quasi-static there except for the
// viscous force of the chain's dashpots, which stretch at about v/2: it adds eta v/2 to the
// tension and makes the pull-off deflection 0.1 % (20 um/s), 0.35 % (40 um/s), 0.5 %
// (60 um/s) larger than the quasi-static value -- inside the 1 % tolerances.
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include <gtest/gtest.h>

#include "afm/dem.hpp"
#include "afm/error.hpp"
#include "afm/io.hpp"
#include "afm/simulate.hpp"
#include "test_support.hpp"

using namespace afm;
using namespace afm::dem;

namespace {

std::map<std::string, std::string> thesis_csv() {
  std::ifstream f(afm::test::shared_dir() / "data/thesis/dem_pulloff_setup.csv");
  std::map<std::string, std::string> m;
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("parameter,", 0) == 0) continue;
    std::stringstream ss(line);
    std::string key, value;
    std::getline(ss, key, ',');
    std::getline(ss, value, ',');
    m[key] = value;
  }
  return m;
}

double pulloff_qs(const PulloffScenario& s) {
  return sim::simple_pulloff(quasi_static_pulloff(s)).pulloff_deflection_m;
}

}  // namespace

TEST(DemPulloff, DefaultsAreTheThesisSetup) {
  const auto t = thesis_csv();
  ASSERT_FALSE(t.empty());
  const PulloffScenario s;
  EXPECT_DOUBLE_EQ(s.particle_diameter_m, std::stod(t.at("particle_diameter")));
  EXPECT_DOUBLE_EQ(s.particle_density_kg_per_m3, std::stod(t.at("particle_density")));
  EXPECT_DOUBLE_EQ(s.time_step_s, std::stod(t.at("time_step")));
  EXPECT_DOUBLE_EQ(s.speed_m_per_s, std::stod(t.at("piezo_speed")));
  EXPECT_DOUBLE_EQ(s.cantilever_stiffness_N_per_m, std::stod(t.at("cantilever_stiffness")));
  EXPECT_DOUBLE_EQ(s.hamaker_tip_sample_J, std::stod(t.at("hamaker_tip_sample")));
  EXPECT_DOUBLE_EQ(s.hamaker_model_J, std::stod(t.at("hamaker_between_model_particles")));
  EXPECT_DOUBLE_EQ(s.inner_cutoff_m, std::stod(t.at("inner_cutoff_D0")));
  EXPECT_DOUBLE_EQ(s.asperity_fraction, std::stod(t.at("asperity_contact_radius_fraction")));
  // The shipped TOML is the same set-up.
  const PulloffScenario f = read_pulloff_scenario((afm::test::source_dir() / "data/dem/thesis_pc_air.toml").string());
  EXPECT_DOUBLE_EQ(f.particle_diameter_m, s.particle_diameter_m);
  EXPECT_DOUBLE_EQ(f.hamaker_tip_sample_J, s.hamaker_tip_sample_J);
  EXPECT_DOUBLE_EQ(f.piezo_tip_stiffness_N_per_m, s.piezo_tip_stiffness_N_per_m);
  EXPECT_DOUBLE_EQ(f.time_step_s, s.time_step_s);
}

// The thesis set-up (piezo/tip stiffness at the converged 310 N/m), run once and shared.
const PulloffRun& thesis_run() {
  static const PulloffRun r = [] {
    PulloffScenario s;
    s.speed_m_per_s = 40e-6;
    return run_pulloff(s);
  }();
  return r;
}

TEST(DemPulloff, DemAgreesWithQuasiStaticOnThesisSetup) {
  PulloffScenario s;
  s.speed_m_per_s = 40e-6;
  const PulloffRun& r = thesis_run();
  const double qs = pulloff_qs(s);
  EXPECT_NEAR(r.pulloff_deflection_m / qs, 1.0, 0.01);
  // Both equal the asperity-bracket pull-off over the chain stiffness:
  // 0.249 x 67.95 nN / k_chain = 54.69 nm (k_chain = 1/(1/310 + 1/0.31) N/m).
  EXPECT_NEAR(qs * s.chain_stiffness() / s.predicted_pulloff_force(), 1.0, 0.002);
  EXPECT_NEAR(s.predicted_pulloff_force(), 0.332 / 1.332 * 6.79522e-8, 1e-11);
  EXPECT_TRUE(r.warnings.empty());
}

TEST(DemPulloff, ConvergesToIdealSpringWithStifferModelParticles) {
  // Thesis Fig. 5.6. The chain piezo -> spring -> tip has 1/k_chain = 1/K + 1/k, so the
  // spring deformation at pull-off is F (1/K + 1/k): ratio to the ideal spring F/k is
  // 1 + k/K = 2, 1.1, 1.01, 1.001 for K = 0.31, 3.1, 31, 310 N/m; each DEM run is also
  // compared with the quasi-static curve of the same chain.
  PulloffScenario ideal;
  ideal.model = CantileverModel::ideal_spring;
  const double ref = ideal.predicted_pulloff_force() / ideal.cantilever_stiffness_N_per_m;  // 54.635 nm
  EXPECT_NEAR(ref, 54.635e-9, 0.001e-9);
  double previous = 1e9;
  for (double K : {0.31, 3.1, 31.0, 310.0}) {
    PulloffScenario s;
    s.speed_m_per_s = 60e-6;
    s.piezo_tip_stiffness_N_per_m = K;
    const double d = K == 310.0 ? thesis_run().pulloff_deflection_m : run_pulloff(s).pulloff_deflection_m;
    const double ratio = d / ref;
    EXPECT_NEAR(ratio / (1 + 0.31 / K), 1.0, 0.01) << "K = " << K;
    EXPECT_NEAR(d / pulloff_qs(s), 1.0, 0.01) << "K = " << K;
    EXPECT_LT(ratio, previous);
    previous = ratio;
  }
  EXPECT_NEAR(previous, 1.0, 0.005);  // K = 310 N/m
}

TEST(DemPulloff, SmoothSphereWallIsDmt) {
  PulloffScenario s;
  s.model = CantileverModel::ideal_spring;
  s.asperity_fraction = 0;
  s.cantilever_stiffness_N_per_m = 3.1;  // pull-off deflection 21.9 nm: a short retract
  s.speed_m_per_s = 40e-6;
  const PulloffRun r = run_pulloff(s);
  const double F = s.hamaker_tip_sample_J * 10e-6 / (6 * 0.165e-9 * 0.165e-9);  // 67.952 nN
  EXPECT_NEAR(r.pulloff_force_N / F, 1.0, 0.005);
  EXPECT_GT(r.snap_in_force_N, 0.0);
  EXPECT_LT(r.snap_in_force_N, r.pulloff_force_N);
  // The run starts in equilibrium: the spring's deflection d0 (negative: toward the
  // sample) balances the vdW attraction at the gap it leaves, k d0 = F(start gap + d0).
  const double d0 = r.curve.segments[0].deflection.front();
  const double F0 = forces::mfix_vdw_sphere_wall_force(s.hamaker_tip_sample_J, 10e-6, s.start_gap_m + d0,
                                                       s.inner_cutoff_m, s.outer_cutoff_m, 0.0);
  EXPECT_LT(d0, 0.0);
  EXPECT_NEAR(d0, F0 / s.cantilever_stiffness_N_per_m, 1e-6 * std::abs(d0));
}

TEST(DemPulloff, CurveConventionsAndMetadata) {
  PulloffScenario s;
  s.speed_m_per_s = 40e-6;
  const PulloffRun& r = thesis_run();
  ASSERT_EQ(r.curve.segments.size(), 2u);
  const Segment& a = r.curve.segments[0];
  const Segment& b = r.curve.segments[1];
  EXPECT_EQ(a.kind, SegmentKind::approach);
  EXPECT_EQ(b.kind, SegmentKind::retract);
  EXPECT_GT(a.z_m.back(), a.z_m.front());           // toward the sample
  EXPECT_NEAR(a.z_m.back(), 30e-9, 1e-12);           // start gap + press travel
  EXPECT_GT(a.deflection.back(), 10e-9);             // pressed: repulsion positive
  EXPECT_LT(*std::min_element(b.deflection.begin(), b.deflection.end()), -50e-9);  // adhesion negative
  // Approach 30 nm, retract 30 nm + 1.3 x the predicted pull-off deflection + 5 nm.
  const double beyond = 1.3 * s.predicted_pulloff_force() / s.chain_stiffness() + 5e-9;
  EXPECT_NEAR(beyond, 76.1e-9, 0.1e-9);
  EXPECT_EQ(r.steps, std::size_t(std::llround(30e-9 / (40e-6 * 2.5e-9))) +
                         std::size_t(std::llround((30e-9 + beyond) / (40e-6 * 2.5e-9))));
  std::stringstream ss;
  io::write_native(r.curve, ss);
  const auto dir = afm::test::temp_dir("dem_native");
  const auto file = dir / "dem.csv";
  { std::ofstream(file) << ss.str(); }
  const auto back = io::read_all(file);
  ASSERT_EQ(back.size(), 1u);
  const Metadata& m = back[0].meta;
  EXPECT_NEAR(m.spring_constant_N_per_m.value_or(0), 0.31, 1e-12);
  EXPECT_NEAR(m.tip_radius_m.value_or(0), 10e-6, 1e-15);
  EXPECT_NEAR(m.velocity_m_per_s.value_or(0), 40e-6, 1e-15);
  EXPECT_NEAR(m.hamaker_J.value_or(0), 0.111e-20, 1e-30);
  EXPECT_NEAR(m.cutoff_distance_m.value_or(0), 0.165e-9, 1e-20);
  EXPECT_EQ(m.sample, "PC");
  EXPECT_EQ(m.environment, "air");
  EXPECT_NEAR(sim::simple_pulloff(back[0]).pulloff_deflection_m / r.pulloff_deflection_m, 1.0, 1e-6);
  // And the scenario a measured curve implies: k, R, A, D0, speed, z range.
  const PulloffScenario f = scenario_from_curve(back[0]);
  EXPECT_NEAR(f.cantilever_stiffness_N_per_m, 0.31, 1e-12);
  EXPECT_NEAR(f.particle_diameter_m, 20e-6, 1e-15);
  EXPECT_NEAR(f.speed_m_per_s, 40e-6, 1e-15);
  EXPECT_NEAR(f.start_gap_m + f.press_travel_m, 30e-9, 1e-12);
}

TEST(DemPulloff, ValidationAndConfigErrors) {
  PulloffScenario s;
  s.hamaker_model_J = 0.05e-20;  // glue 15.3 nN < 1.5 x the 16.9 nN tip pull
  try {
    run_pulloff(s);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("hamaker_model_J = 5e-22 and hamaker_tip_sample_J = 1.11e-21"),
              std::string::npos)
        << e.what();
  }
  const auto dir = afm::test::temp_dir("dem_toml");
  afm::test::write_file(dir / "bad.toml", "speed = \"1um/s\"\nbogus_key = 3\n");
  try {
    read_pulloff_scenario((dir / "bad.toml").string());
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_EQ(e.where().line.value_or(0), 2u);
    EXPECT_NE(std::string(e.what()).find("unknown key \"bogus_key\""), std::string::npos) << e.what();
  }
  afm::test::write_file(dir / "unit.toml", "speed = \"1 N/m\"\n");
  EXPECT_THROW(read_pulloff_scenario((dir / "unit.toml").string()), ParseError);
  afm::test::write_file(dir / "ok.toml", "[pulloff]\nspeed = 2e-6\npiezo_tip_stiffness = \"31N/m\"\n");
  const auto ok = read_pulloff_scenario((dir / "ok.toml").string());
  EXPECT_DOUBLE_EQ(ok.speed_m_per_s, 2e-6);
  EXPECT_DOUBLE_EQ(ok.piezo_tip_stiffness_N_per_m, 31.0);
}
