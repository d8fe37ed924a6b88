// Cross-check with LAMMPS (pair style granular, DMT cohesion with the same surface
// energy): the pull-off of the smooth DMT case (data/dem/smooth_dmt_lammps.toml) must
// agree with ours within 2 %. Where LAMMPS is not installed the executable exits 77 and
// CTest reports it skipped (never passed).
#include <cstdlib>
#include <iostream>

#include <gtest/gtest.h>

#include "afm/dem.hpp"
#include "afm/simulate.hpp"
#include "test_support.hpp"

using namespace afm;
using namespace afm::dem;

namespace {

class RequireLammps : public ::testing::Environment {
 public:
  void SetUp() override {
    if (!find_lammps_executable()) {
      std::cout << "SKIPPED: LAMMPS (lmp, lmp_serial or lmp_mpi) not found on PATH\n";
      std::exit(77);
    }
  }
};
const auto* const kEnv = ::testing::AddGlobalTestEnvironment(new RequireLammps);

PulloffScenario smooth_case() {
  return read_pulloff_scenario((afm::test::source_dir() / "data/dem/smooth_dmt_lammps.toml").string());
}

}  // namespace

TEST(DemLammps, SmoothDmtPulloffAgreesWithin2Percent) {
  const PulloffScenario s = smooth_case();
  const auto dir = afm::test::temp_dir("dem_lammps");
  const LammpsRun l = run_lammps(s, dir.string());
  const PulloffRun ours = run_pulloff(s);
  // Both must also sit on the DMT value 4 pi gamma R / k = A R / (6 D0^2 k) = 21.920 nm.
  const double dmt = s.hamaker_tip_sample_J * 10e-6 / (6 * 0.165e-9 * 0.165e-9) / 3.1;
  EXPECT_NEAR(dmt, 21.920e-9, 0.001e-9);
  EXPECT_NEAR(l.pulloff_deflection_m / ours.pulloff_deflection_m, 1.0, 0.02);
  EXPECT_NEAR(ours.pulloff_deflection_m / dmt, 1.0, 0.005);
  EXPECT_NEAR(l.pulloff_deflection_m / dmt, 1.0, 0.02);
  EXPECT_EQ(l.steps, ours.steps);
  std::cout << "LAMMPS " << l.pulloff_deflection_m * 1e9 << " nm in " << l.wall_s << " s; afm "
            << ours.pulloff_deflection_m * 1e9 << " nm in " << ours.wall_s << " s (" << ours.steps << " steps)\n";
}

TEST(DemLammps, ExportedInputCarriesTheSameSurfaceEnergy) {
  const PulloffScenario s = smooth_case();
  const LammpsExport ex = export_lammps(s, "out.txt");
  // gamma = A/(24 pi D0^2) = 1.11e-21 / (24 pi 2.7225e-20) = 5.40747e-4 J/m^2
  EXPECT_NE(ex.input.find("0.0005407468223 damping tsuji"), std::string::npos) << ex.input;
  EXPECT_NE(ex.input.find("pair_style granular"), std::string::npos);
  EXPECT_NE(ex.input.find("wall/gran granular dmt"), std::string::npos);
  EXPECT_NE(ex.input.find("spring couple piezo 3.1"), std::string::npos);
}
