// Equivalent asperity radius, parabola and paraboloid fits on constructed profiles and
// scans with known radii, and the readers' error reports.
#include <gtest/gtest.h>

#include <cmath>

#include <fmt/format.h>

#include "afm/asperity.hpp"
#include "afm/error.hpp"
#include "test_support.hpp"

namespace a = afm::asperity;

TEST(Asperity, EquivalentRadiusEq310) {
  const std::vector<double> r{30e-9, 40e-9};
  const std::vector<double> uu{3e-9, 4e-9};
  const auto eq = a::equivalent_radius(r, uu);
  EXPECT_NEAR(eq.radius_m, 50e-9, 1e-20);
  // u^2 = (30/50 * 3)^2 + (40/50 * 4)^2 = 3.24 + 10.24 -> 3.6716 nm
  EXPECT_NEAR(eq.uncertainty_m, std::sqrt(13.48) * 1e-9, 1e-18);
  EXPECT_THROW(a::equivalent_radius(std::vector<double>{30e-9, -1e-9}), afm::InvalidArgument);
  EXPECT_THROW(a::equivalent_radius(std::vector<double>{0.0}), afm::InvalidArgument);
  EXPECT_THROW(a::equivalent_radius(std::vector<double>{}), afm::InvalidArgument);
  EXPECT_THROW(a::equivalent_radius(r, std::vector<double>{1e-9}), afm::InvalidArgument);
}

TEST(Asperity, ParabolaRadiusOnAConstructedProfile) {
  // y = -(x - 5 nm)^2 / (2 R) + 100 nm with R = 40 nm: a = -1/(2R).
  std::vector<double> x, y;
  for (int i = -20; i <= 20; ++i) {
    const double xi = 5e-9 + i * 1e-9;
    x.push_back(xi);
    y.push_back(-std::pow(xi - 5e-9, 2) / (2 * 40e-9) + 100e-9);
  }
  const auto f = a::fit_parabola(x, y);
  EXPECT_NEAR(f.radius_m / 40e-9, 1.0, 1e-9);
  EXPECT_NEAR(f.apex_x_m, 5e-9, 1e-17);
  EXPECT_TRUE(f.peak);
  EXPECT_LT(f.rms_residual_m, 1e-18);
  EXPECT_THROW(a::fit_parabola(std::vector<double>{1, 2}, std::vector<double>{1, 2}), afm::InvalidArgument);
  EXPECT_THROW(a::fit_parabola(std::vector<double>{1, 1, 1}, std::vector<double>{1, 2, 3}), afm::InvalidArgument);
  EXPECT_THROW(a::fit_parabola(std::vector<double>{1, 2, 3}, std::vector<double>{1, 2, 3}), afm::InvalidArgument);
}

TEST(Asperity, TipRadiusFromProfilesFile) {
  // Two sections: R = 30 nm and 34 nm; mean 32, SD 2.828, spread 4/32 = 12.5 %.
  std::string text = "# unit: nm\n# profile x-section\n";
  for (int i = -10; i <= 10; ++i) text += fmt::format("{} {}\n", i, 50.0 - i * i / 60.0);
  text += "\n# profile y-section\n";
  for (int i = -10; i <= 10; ++i) text += fmt::format("{},{}\n", i, 50.0 - i * i / 68.0);
  const auto dir = afm::test::temp_dir("tip");
  afm::test::write_file(dir / "p.txt", text);
  const auto prof = a::read_profiles((dir / "p.txt").string());
  ASSERT_EQ(prof.size(), 2u);
  EXPECT_EQ(prof[0].name, "x-section");
  const auto r = a::tip_radius(prof);
  EXPECT_NEAR(r.fits[0].radius_m, 30e-9, 1e-15);
  EXPECT_NEAR(r.fits[1].radius_m, 34e-9, 1e-15);
  EXPECT_NEAR(r.mean_radius_m, 32e-9, 1e-15);
  EXPECT_NEAR(r.std_radius_m, std::sqrt(8.0) * 1e-9, 1e-15);
  EXPECT_NEAR(r.spread_rel, 0.125, 1e-9);
  // Apex cap only (within 0.5 nm of the top): same radius on an exact parabola.
  a::TipRadiusOptions o;
  o.apex_height_m = 0.5e-9;
  EXPECT_NEAR(a::tip_radius(prof, o).fits[0].radius_m, 30e-9, 1e-14);
  afm::test::write_file(dir / "bad.txt", "1 2\n3 x\n");
  try {
    a::read_profiles((dir / "bad.txt").string());
    FAIL() << "no throw";
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(e.where().line.value_or(0), 2u);
  }
  std::filesystem::remove_all(dir);
}

TEST(Asperity, PeaksAndParaboloidRadiiOnAConstructedScan) {
  // 60 x 60 pixels of 1 nm; two paraboloid caps z = h - r^2/(2R): R = 8 nm at (15, 20),
  // R = 12 nm at (42, 38); the floor at 0. The fit disc (r = 3 px) lies inside each cap.
  const std::size_t n = 60;
  std::string text = "# pixel_size: 1nm\n# height_unit: nm\n";
  for (std::size_t iy = 0; iy < n; ++iy) {
    for (std::size_t ix = 0; ix < n; ++ix) {
      auto cap = [&](double cx, double cy, double R, double h) {
        const double r2 = std::pow(ix - cx, 2) + std::pow(iy - cy, 2);
        return std::max(0.0, h - r2 / (2 * R));
      };
      const double z = std::max(cap(15, 20, 8, 6), cap(42, 38, 12, 5));
      text += fmt::format("{}{:.12g}", ix ? " " : "", z);
    }
    text += "\n";
  }
  const auto dir = afm::test::temp_dir("scan");
  afm::test::write_file(dir / "scan.txt", text);
  const auto map = a::read_height_matrix((dir / "scan.txt").string());
  EXPECT_EQ(map.nx, n);
  EXPECT_EQ(map.ny, n);
  EXPECT_DOUBLE_EQ(map.pixel_x_m, 1e-9);
  const auto res = a::find_asperities(map);
  ASSERT_EQ(res.asperities.size(), 2u);
  EXPECT_NEAR(res.asperities[0].radius_m, 8e-9, 1e-15);
  EXPECT_NEAR(res.asperities[0].x_m, 15e-9, 1e-15);
  EXPECT_NEAR(res.asperities[0].y_m, 20e-9, 1e-15);
  EXPECT_NEAR(res.asperities[0].height_m, 6e-9, 1e-15);
  EXPECT_NEAR(res.asperities[1].radius_m, 12e-9, 1e-15);
  EXPECT_NEAR(res.equivalent.radius_m, std::sqrt(64.0 + 144.0) * 1e-9, 1e-14);

  afm::test::write_file(dir / "ragged.txt", "# pixel_size: 1nm\n1 2 3\n1 2\n1 2 3\n");
  try {
    a::read_height_matrix((dir / "ragged.txt").string());
    FAIL() << "no throw";
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(e.where().line.value_or(0), 3u);
  }
  afm::test::write_file(dir / "nopix.txt", "1 2 3\n1 2 3\n1 2 3\n");
  EXPECT_THROW(a::read_height_matrix((dir / "nopix.txt").string()), afm::MissingMetadata);
  a::HeightMapReadOptions ro;
  ro.pixel_size_m = 2e-9;
  EXPECT_DOUBLE_EQ(a::read_height_matrix((dir / "nopix.txt").string(), ro).pixel_y_m, 2e-9);
  std::filesystem::remove_all(dir);
}
