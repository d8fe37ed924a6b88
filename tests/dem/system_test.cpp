// DEM solver (afm/dem.hpp): conservation laws, restitution, rolling, kinematics, the
// time-step check, slot validation and the cell list against brute force.
#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "afm/dem.hpp"
#include "afm/error.hpp"

using namespace afm;
using namespace afm::dem;

namespace {

PairModel linear(double kn, double e) {
  PairModel m;
  m.normal = LinearNormal{kn, e};
  return m;
}

Particle ball(Vec3 x, Vec3 v, double R, double m, int type = 0) {
  Particle p;
  p.position_m = x;
  p.velocity_m_per_s = v;
  p.radius_m = R;
  p.mass_kg = m;
  p.type = type;
  return p;
}

}  // namespace

TEST(DemSystem, ElasticCollisionConservesEnergy) {
  const double R = 1e-4, m = 1e-6, kn = 100.0;
  const double tc = forces::contact_duration(0.5 * m, kn);
  Settings s;
  s.time_step_s = tc / 200;
  System sys(s);
  sys.set_pair_model(0, 0, linear(kn, 1.0));
  sys.add_particle(ball({0, 0, 0}, {0.01, 0, 0}, R, m));
  sys.add_particle(ball({2 * R + 1e-6, 0, 0}, {-0.01, 0, 0}, R, m));
  const double e0 = sys.kinetic_energy();
  double worst = 0;
  for (int i = 0; i < 2000; ++i) {
    sys.step();
    worst = std::max(worst, std::abs(sys.kinetic_energy() + sys.elastic_energy() - e0) / e0);
  }
  // Velocity Verlet: the energy error during contact is O((omega dt)^2) ~ (pi/200)^2 = 2.5e-4.
  EXPECT_LT(worst, 5e-4);
  EXPECT_NEAR(sys.kinetic_energy() / e0, 1.0, 1e-6);  // after the contact
  EXPECT_NEAR(sys.particles()[0].velocity_m_per_s.x, -0.01, 1e-8);
}

// A small system lists every interacting pair (near or far) once and never rebuilds; a
// large one (cell list, rebuilt when a particle moved half the skin) gives the same
// collision. Two balls 100 R apart close at 2 cm/s with a skin of R/100: with a list of
// near pairs only, they would meet without a contact if nothing were rebuilt.
TEST(DemSystem, CompleteListOfASmallSystemMatchesTheRebuiltCellList) {
  const double R = 1e-4, m = 1e-6, kn = 100.0, v = 0.01;
  Settings s;
  s.time_step_s = forces::contact_duration(0.5 * m, kn) / 200;
  s.skin_m = R / 100;
  const double travel = 100 * R;  // gap to close, then as far again after the bounce
  const auto steps = static_cast<std::size_t>(2 * travel / (2 * v) / s.time_step_s);
  auto run = [&](int spectators) {
    System sys(s);
    sys.set_pair_model(0, 0, linear(kn, 1.0));
    sys.add_particle(ball({0, 0, 0}, {v, 0, 0}, R, m));
    sys.add_particle(ball({2 * R + travel, 0, 0}, {-v, 0, 0}, R, m));
    // Resting spectators far away (1 m): they only push the count past the brute-force size.
    for (int k = 0; k < spectators; ++k) sys.add_particle(ball({1.0 + 4 * R * k, 1.0, 1.0}, {}, R, m));
    sys.run(steps);
    return std::make_pair(sys.particles()[0].velocity_m_per_s.x, sys.rebuilds());
  };
  const auto [v_small, rebuilds_small] = run(0);
  const auto [v_large, rebuilds_large] = run(40);
  EXPECT_NEAR(v_small, -v, 1e-6 * v);  // elastic: the velocities are exchanged
  EXPECT_NEAR(v_large, v_small, 1e-9 * v);
  EXPECT_EQ(rebuilds_small, 1u);
  EXPECT_GT(rebuilds_large, 100u);  // 2 x 100 R of travel with a skin of R/100
}

TEST(DemSystem, RestitutionFromABounce) {
  for (double e : {0.3, 0.6, 0.9}) {
    const double R = 1e-4, m = 1e-6, kn = 100.0;
    Settings s;
    s.time_step_s = forces::contact_duration(m, kn) / 500;
    System sys(s);
    sys.add_wall(Wall{{0, 0, 0}, {0, 0, 1}, 1});
    sys.set_pair_model(0, 1, linear(kn, e));
    sys.add_particle(ball({0, 0, R + 1e-7}, {0, 0, -0.02}, R, m));
    sys.run(2000);
    EXPECT_NEAR(sys.particles()[0].velocity_m_per_s.z / 0.02, e, 0.003 * e) << "e = " << e;
  }
}

TEST(DemSystem, NewtonsThirdLawAndAngularMomentum) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  Settings s;
  s.time_step_s = 1e-7;
  s.time_step_check = TimeStepCheck::off;
  System sys(s);
  PairModel m = linear(50.0, 0.7);
  m.tangential = TangentialSpring{20.0, 0.4, 1e-6};
  VdwCohesion c;
  c.hamaker_J = 1e-19;
  c.outer_cutoff_m = 50e-9;
  c.asperity_radius_m = 1e-7;
  m.cohesion = c;
  m.extras.push_back(DoubleLayerForce{20e-9, -0.03, -0.02, 78.5, false, 0});
  sys.set_pair_model(0, 0, m);
  for (int i = 0; i < 300; ++i) {
    Particle p = ball({u(rng) * 2e-5, u(rng) * 2e-5, u(rng) * 2e-5}, {u(rng) * 1e-3, u(rng) * 1e-3, u(rng) * 1e-3},
                      1e-6 * (1.0 + 0.3 * u(rng)), 1e-14);
    p.angular_velocity_rad_per_s = {u(rng) * 1e3, u(rng) * 1e3, u(rng) * 1e3};
    sys.add_particle(p);
  }
  sys.run(3);
  sys.compute_forces();
  Vec3 F, L;
  double scale = 0, tscale = 0;
  for (const auto& p : std::as_const(sys).particles()) {
    F += p.force_N;
    L += p.torque_N_m + cross(p.position_m, p.force_N);
    scale += norm(p.force_N);
    tscale += norm(p.torque_N_m) + norm(cross(p.position_m, p.force_N));
  }
  ASSERT_GT(scale, 0.0);
  ASSERT_GT(tscale, 0.0);
  EXPECT_LT(norm(F) / scale, 1e-12);
  EXPECT_LT(norm(L) / tscale, 1e-12);
}

TEST(DemSystem, SlidingSphereStartsRollingAtFiveSevenths) {
  // A sphere launched without spin on a rough plane ends rolling at v = 5/7 v0 (rigid-body
  // result), with omega_y R = v (omega along +y for motion along +x on a floor below).
  const double R = 1e-3, m = 1e-5, kn = 1e3, g = 9.81;
  Settings s;
  s.time_step_s = forces::contact_duration(m, kn) / 100;
  s.gravity_m_per_s2 = {0, 0, -g};
  System sys(s);
  sys.add_wall(Wall{{0, 0, 0}, {0, 0, 1}, 1});
  PairModel pm = linear(kn, 0.2);
  // Tangential damping near critical for the stick oscillation (2 sqrt(m k_t) / 2).
  pm.tangential = TangentialSpring{2.0 / 7.0 * kn, 0.5, std::sqrt(m * 2.0 / 7.0 * kn)};
  sys.set_pair_model(0, 1, pm);
  sys.add_particle(ball({0, 0, R - m * g / kn}, {0.01, 0, 0}, R, m));
  sys.run(4000);
  const auto& p = std::as_const(sys).particles()[0];
  EXPECT_NEAR(p.velocity_m_per_s.x / 0.01, 5.0 / 7.0, 0.01);
  EXPECT_NEAR(p.angular_velocity_rad_per_s.y * R / p.velocity_m_per_s.x, 1.0, 0.01);
}

TEST(DemSystem, KinematicParticleAndGravity) {
  Settings s;
  s.time_step_s = 1e-4;
  s.gravity_m_per_s2 = {0, 0, -9.81};
  System sys(s);
  Particle k = ball({0, 0, 0}, {0.5, 0, 0}, 1e-3, 1e-6);
  k.kinematic = true;
  sys.add_particle(k);
  sys.add_particle(ball({1, 1, 1}, {}, 1e-3, 1e-6));
  sys.run(1000);  // t = 0.1 s
  const auto& P = std::as_const(sys).particles();
  EXPECT_NEAR(P[0].position_m.x, 0.05, 1e-12);
  EXPECT_NEAR(P[0].position_m.z, 0.0, 1e-15);
  EXPECT_NEAR(P[1].position_m.z, 1 - 0.5 * 9.81 * 0.01, 1e-12);  // Verlet is exact for constant force
  EXPECT_NEAR(sys.time_s(), 0.1, 1e-12);
}

TEST(DemSystem, TimeStepCheckNamesDtAndLimit) {
  Settings s;
  s.time_step_s = 1e-6;
  System sys(s);
  sys.set_type_name(0, "tip");
  sys.set_type_name(1, "sample");
  sys.add_wall(Wall{{0, 0, 0}, {0, 0, 1}, 1});
  sys.set_pair_model(0, 1, linear(620.0, 0.5));
  sys.add_particle(ball({0, 0, 2e-5}, {}, 1e-5, 1.3195e-11));
  // t_c = pi sqrt(1.3195e-11/620) = 4.583e-7 s; t_c/50 = 9.166e-9 s < 1e-6 s.
  try {
    sys.validate();
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("dt = 1e-06 s"), std::string::npos) << w;
    EXPECT_NE(w.find("t_c/50 = 9.166e-09 s"), std::string::npos) << w;
    EXPECT_NE(w.find("(tip, wall sample)"), std::string::npos) << w;
  }
  Settings s2 = s;
  s2.time_step_check = TimeStepCheck::warn;
  System sys2(s2);
  sys2.add_wall(Wall{{0, 0, 0}, {0, 0, 1}, 1});
  sys2.set_pair_model(0, 1, linear(620.0, 0.5));
  sys2.add_particle(ball({0, 0, 2e-5}, {}, 1e-5, 1.3195e-11));
  EXPECT_NO_THROW(sys2.validate());
  ASSERT_EQ(sys2.warnings().size(), 1u);
  s.time_step_s = 2.5e-9;  // the thesis time step passes
  System ok(s);
  ok.add_wall(Wall{{0, 0, 0}, {0, 0, 1}, 1});
  ok.set_pair_model(0, 1, linear(620.0, 0.5));
  ok.add_particle(ball({0, 0, 2e-5}, {}, 1e-5, 1.3195e-11));
  EXPECT_NO_THROW(ok.validate());
}

TEST(DemSystem, PairModelValidateNamesBothParts) {
  PairModel m = linear(1.0, 0.5);
  VdwCohesion c;
  c.inner_cutoff_m = 1e-9;
  c.outer_cutoff_m = 0.5e-9;
  m.cohesion = c;
  try {
    m.validate("PairModel(tip, wall)");
    FAIL();
  } catch (const InvalidArgument& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("PairModel(tip, wall): cohesion.outer_cutoff_m = 5e-10 and cohesion.inner_cutoff_m = 1e-09"),
              std::string::npos)
        << w;
  }
  PairModel t = linear(1.0, 0.5);
  t.tangential = TangentialSpring{100.0, 0.5, 0};
  try {
    t.validate();
    FAIL();
  } catch (const InvalidArgument& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("tangential.stiffness_N_per_m = 100 and normal.stiffness_N_per_m = 1"), std::string::npos) << w;
  }
  PairModel bad = linear(1.0, 1.5);
  EXPECT_THROW(bad.validate(), InvalidArgument);
}

TEST(DemSystem, CellListEqualsBruteForce) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Vec3> x;
  std::vector<double> r;
  for (int i = 0; i < 2500; ++i) {
    x.push_back({u(rng) * 3e-4, u(rng) * 3e-4, u(rng) * 2e-4});
    r.push_back(2e-6 + 6e-6 * u(rng));
  }
  for (double range : {0.0, 5e-6}) {
    auto a = neighbour_pairs_cell_list(x, r, range);
    auto b = neighbour_pairs_brute_force(x, r, range);
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    EXPECT_GT(b.size(), 100u);
    EXPECT_EQ(a, b) << "range " << range;
  }
  // Sparse outliers do not blow up the grid.
  x.push_back({1.0, 1.0, 1.0});
  r.push_back(1e-6);
  auto a = neighbour_pairs_cell_list(x, r, 1e-6);
  auto b = neighbour_pairs_brute_force(x, r, 1e-6);
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  EXPECT_EQ(a, b);
}

TEST(DemSystem, ManyParticlesSettleUnderGravity) {
  // 1500 particles in a heap run through the cell-list neighbour list; the
  // check is that momentum exchange with the floor brings them to rest above it.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  const double R = 1e-4, m = 1e-8, kn = 10.0;
  Settings s;
  s.time_step_s = forces::contact_duration(0.5 * m, kn) / 50;
  s.gravity_m_per_s2 = {0, 0, -9.81};
  System sys(s);
  sys.add_wall(Wall{{0, 0, 0}, {0, 0, 1}, 1});
  sys.set_pair_model(0, 1, linear(kn, 0.3));
  sys.set_pair_model(0, 0, linear(kn, 0.3));
  for (int i = 0; i < 1500; ++i)
    sys.add_particle(ball({u(rng) * 4e-3, u(rng) * 4e-3, R + 2.2 * R * double(i % 20) + 1e-6}, {}, R, m));
  sys.run(250);
  double zmin = 1;
  for (const auto& p : std::as_const(sys).particles()) zmin = std::min(zmin, p.position_m.z - p.radius_m);
  EXPECT_GT(zmin, -0.2 * R);  // nobody fell through the floor
  EXPECT_GT(sys.rebuilds(), 1u);
}
