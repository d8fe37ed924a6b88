// afm convert FILE -o OUT.csv writes the native format; reading OUT.csv back gives the
// same forces (within 1e-9 relative), with and without calibration overrides.
#include <gtest/gtest.h>

#include <cmath>

#include "afm/io.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using afm::test::real_file;
using afm::test::run_afm;

namespace {
void expect_same_forces(const afm::ForceCurve& a, const afm::ForceCurve& b, double scale = 1.0) {
  ASSERT_EQ(a.segments.size(), b.segments.size());
  for (std::size_t i = 0; i < a.segments.size(); ++i) {
    EXPECT_EQ(a.segments[i].kind, b.segments[i].kind);
    const auto fa = a.force_N(i), fb = b.force_N(i);
    ASSERT_EQ(fa.size(), fb.size());
    double worst = 0.0;
    for (std::size_t k = 0; k < fa.size(); ++k) {
      const double want = fa[k] * scale;
      if (want == 0.0) {
        EXPECT_EQ(fb[k], 0.0);
        continue;
      }
      worst = std::max(worst, std::abs(fb[k] - want) / std::abs(want));
    }
    EXPECT_LT(worst, 1e-9) << "segment " << i;
    EXPECT_NEAR(b.segments[i].z_m.front(), a.segments[i].z_m.front(), 1e-9 * std::abs(a.segments[i].z_m.front()) + 1e-18);
  }
}
}  // namespace

TEST(Convert, RoundTripsRealExportsThroughTheNativeFormat) {
  const auto dir = afm::test::temp_dir("convert");
  for (const char* rel : {"jpk-txt/force-save-JPK-2h.txt.gz", "jpk-txt/force-save-2021.06.30-12.04.16.071.txt",
                          "nanoscope-txt/veeco_file.txt.gz"}) {
    const auto out = dir / "out.csv";
    const auto r = run_afm("convert '" + real_file(rel).string() + "' -o '" + out.string() + "'");
    ASSERT_EQ(r.exit_code, 0) << rel << ": " << r.err;
    EXPECT_EQ(r.out, out.string() + "\n");
    const auto orig = afm::io::read_all(real_file(rel));
    const auto back = afm::io::read_all(out);
    ASSERT_EQ(back.size(), 1u);
    EXPECT_EQ(back[0].meta.format, "native");
    EXPECT_DOUBLE_EQ(*back[0].meta.spring_constant_N_per_m, *orig[0].meta.spring_constant_N_per_m);
    EXPECT_DOUBLE_EQ(*back[0].meta.deflection_sensitivity_m_per_V, *orig[0].meta.deflection_sensitivity_m_per_V);
    expect_same_forces(orig[0], back[0]);
  }
  fs::remove_all(dir);
}

TEST(Convert, OverridesRescaleTheWrittenForces) {
  const auto dir = afm::test::temp_dir("convert-ovr");
  const auto out = dir / "out.csv";
  const auto src = real_file("jpk-txt/force-save-JPK-2h.txt.gz");
  const auto r = run_afm("convert '" + src.string() + "' -o '" + out.string() +
                         "' --spring-constant 0.485N/m --sensitivity 45nm/V --tip-radius 20nm");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto back = afm::io::read_all(out);
  EXPECT_DOUBLE_EQ(*back[0].meta.spring_constant_N_per_m, 0.485);
  EXPECT_DOUBLE_EQ(*back[0].meta.deflection_sensitivity_m_per_V, 45e-9);
  EXPECT_DOUBLE_EQ(*back[0].meta.tip_radius_m, 20e-9);
  // The export stores force (volts x sensitivity x k): both new values rescale it.
  // First extend row: vDeflection -1.7059095E-8 N.
  const double scale = (45e-9 / 4.3512632404291356e-8) * (0.485 / 0.16003071228781848);
  EXPECT_NEAR(back[0].force_N(0)[0], -1.7059095e-8 * scale, 1e-9 * 1.7059095e-8 * scale);
  expect_same_forces(afm::io::read_all(src)[0], back[0], scale);
  fs::remove_all(dir);
}
