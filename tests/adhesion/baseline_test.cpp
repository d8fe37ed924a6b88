// Robust baseline line fit.
#include <gtest/gtest.h>

#include <vector>

#include "afm/baseline.hpp"
#include "afm/error.hpp"

namespace bl = afm::baseline;

TEST(Baseline, ExactLineAndWindow) {
  std::vector<double> z, d;
  for (int i = 0; i < 200; ++i) {
    z.push_back(1e-5 + i * 1e-9);  // an absolute piezo offset of 10 um
    d.push_back(2e-9 + 0.03 * z.back() + (i >= 150 ? 5e-9 : 0.0));  // contact after 150
  }
  auto f = bl::fit(z, d, z[0], z[149], true, 4.0, 2);
  ASSERT_TRUE(f.valid);
  EXPECT_EQ(f.points, 150u);
  EXPECT_NEAR(f.slope, 0.03, 1e-9);
  EXPECT_NEAR(f.at(z[10]), d[10], 1e-16);
  EXPECT_NEAR(f.noise_rms, 0.0, 1e-15);
  std::vector<double> r = d;
  bl::subtract(f, z, r);
  EXPECT_NEAR(r[100], 0.0, 1e-16);
  EXPECT_NEAR(r[180], 5e-9, 1e-16);
}

TEST(Baseline, SigmaClippingRemovesOutliers) {
  std::vector<double> z, d;
  for (int i = 0; i < 100; ++i) {
    z.push_back(i * 1e-9);
    const double noise = (i % 2 ? 0.1e-9 : -0.1e-9);
    d.push_back(1e-9 - 0.01 * z.back() + noise + (i == 20 || i == 70 ? 30e-9 : 0.0));
  }
  auto plain = bl::fit(z, d, 0, 1, true, 4.0, 0);
  auto robust = bl::fit(z, d, 0, 1, true, 4.0, 3);
  EXPECT_GT(std::abs(plain.offset - 1e-9), 0.2e-9);  // two spikes shift a plain fit
  EXPECT_NEAR(robust.offset, 1e-9, 0.02e-9);
  EXPECT_NEAR(robust.slope, -0.01, 1e-4);
  EXPECT_EQ(robust.kept, 98u);
  EXPECT_NEAR(robust.noise_rms, 0.1e-9, 0.005e-9);
}

TEST(Baseline, OffsetOnlyAndDegenerate) {
  std::vector<double> z{0, 1, 2, 3}, d{1, 3, 1, 3};
  auto f = bl::fit(z, d, 0, 3, false, 4.0, 0);
  EXPECT_DOUBLE_EQ(f.slope, 0.0);
  EXPECT_DOUBLE_EQ(f.offset, 2.0);
  auto none = bl::fit(z, d, 10, 20, true, 4.0, 0);
  EXPECT_FALSE(none.valid);
  EXPECT_EQ(none.points, 0u);
}

TEST(Baseline, OptionsValidate) {
  bl::Options o;
  o.z_from_m = 1.0;
  EXPECT_THROW(o.validate(), afm::InvalidArgument);
  o.z_to_m = 0.5;
  EXPECT_THROW(o.validate(), afm::InvalidArgument);
  o.z_to_m = 2.0;
  EXPECT_NO_THROW(o.validate());
  EXPECT_EQ(bl::parse_region("fixed"), bl::Region::fixed);
  EXPECT_THROW(bl::parse_region("x"), afm::InvalidArgument);
}
