// NT-MDT Nova text export: oracle values from shared/data/real/SOURCES.md (afmformats'
// tests: 1644 points after cropping, maximum force at the last approach point).
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <iterator>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "afm/units.hpp"
#include "io_test_util.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using afm::test::slurp;
using afm::test::parse_error_of;
using afm::test::real_file;

namespace {

const char* kFile = "ntmdt-txt/fmt-ntmdt-txt-fd_2015_01_17_gel4-0,1_mQ_adh_6B_Curve_DFL_Height_51.txt";

/// The detected format, or "" when none matches (other readers may claim plain tables).
std::string detected(const fs::path& p) {
  try {
    return afm::io::detect_format(p);
  } catch (const afm::UnsupportedFormat&) {
    return "";
  }
}

afm::io::ReadOptions afmformats_calibration() {
  // afmformats' test: k = 0.055 N/m, "sensitivity" 61 nm/nA, given to us as 61 nm/V.
  afm::io::ReadOptions o;
  o.overrides.spring_constant_N_per_m = 0.055;
  o.overrides.deflection_sensitivity_m_per_V =
      afm::units::parse_quantity("61nm/V", afm::units::dim::sensitivity, "--sensitivity");
  return o;
}

}  // namespace

TEST(NtmdtText, CropsPaddingAndSplitsSegments) {
  const auto p = real_file(kFile);
  EXPECT_EQ(afm::io::detect_format(p), "ntmdt-text");
  auto curves = afm::io::read_all(p, afmformats_calibration());
  ASSERT_EQ(curves.size(), 1u);
  const auto& c = curves[0];
  ASSERT_EQ(c.segments.size(), 2u);
  EXPECT_EQ(c.total_points(), 1644u);
  EXPECT_EQ(c.segments[0].size(), 822u);
  EXPECT_EQ(c.segments[1].size(), 822u);
  // The maximum force over the whole curve is the last approach point.
  std::vector<double> all = c.force_N(0);
  const auto r = c.force_N(1);
  all.insert(all.end(), r.begin(), r.end());
  const auto argmax = static_cast<std::size_t>(std::max_element(all.begin(), all.end()) - all.begin());
  EXPECT_EQ(argmax + 1, c.segments[0].size());
  // Force = DFL [nA] x 61 nm/nA x 0.055 N/m; the turnaround row holds DFL 1,4726 nA.
  EXPECT_NEAR(all[argmax], 1.4726 * 61e-9 * 0.055, 1e-12 * 1.4726 * 61e-9 * 0.055);
  // The far end of the approach is the file's last row: height -0,0006 nm, DFL -1,1033.
  EXPECT_NEAR(c.segments[0].z_m.front(), 0.0006e-9, 1e-21);
  EXPECT_NEAR(c.force_N(0).front(), -1.1033 * 61e-9 * 0.055, 1e-12 * 1.1033 * 61e-9 * 0.055);
  // z grows toward the sample during the approach (height -6574,5322 nm at the turnaround).
  EXPECT_NEAR(c.segments[0].z_m.back(), 6574.5322e-9, 1e-18);
  EXPECT_NEAR(c.segments[1].z_m.front(), 6574.5322e-9, 1e-18);
  EXPECT_GT(c.segments[0].z_m.back(), c.segments[0].z_m.front());
}

TEST(NtmdtText, NoCalibrationWithoutOverrides) {
  auto curves = afm::io::read_all(real_file(kFile));
  const auto& c = curves[0];
  EXPECT_EQ(c.segments[0].deflection_unit, afm::DeflectionUnit::volt);
  EXPECT_FALSE(c.meta.spring_constant_N_per_m.has_value());
  EXPECT_THROW((void)c.force_N(0), afm::MissingMetadata);
  EXPECT_THROW((void)c.deflection_m(0), afm::MissingMetadata);
}

TEST(NtmdtText, DetectionIsConservative) {
  const auto dir = afm::test::temp_dir("ntmdt-detect");
  // Decimal points, not commas: not NT-MDT.
  afm::test::write_file(dir / "points.txt", "1.5\t2.5\t3.5\n1.6\t2.6\t3.6\n1.7\t2.7\t3.7\n");
  EXPECT_NE(detected(dir / "points.txt"), "ntmdt-text");
  // Four columns: not NT-MDT.
  afm::test::write_file(dir / "four.txt", "1,5\t2,5\t3,5\t4,5\n1,6\t2,6\t3,6\t4,6\n1,7\t2,7\t3,7\t4,7\n");
  EXPECT_NE(detected(dir / "four.txt"), "ntmdt-text");
  // A header line: not NT-MDT.
  afm::test::write_file(dir / "header.txt", "h\td\tr\n1,5\t2,5\t3,5\n1,6\t2,6\t3,6\n1,7\t2,7\t3,7\n");
  EXPECT_NE(detected(dir / "header.txt"), "ntmdt-text");
  afm::test::write_file(dir / "ok.txt", "-2,0\t1,0\t1,0\n-1,0\t0,5\t0,4\n0,0\t0,1\t0,2\n");
  EXPECT_EQ(afm::io::detect_format(dir / "ok.txt"), "ntmdt-text");
  fs::remove_all(dir);
}

TEST(NtmdtText, BadInputGivesParseErrorsWithLocation) {
  const std::string text = slurp(real_file(kFile));
  const auto dir = afm::test::temp_dir("ntmdt-bad");
  afm::io::ReadOptions forced;
  forced.format = "ntmdt-text";
  {
    // Truncated inside row 500 (after its first cell).
    const auto row500 = [&] {
      std::size_t pos = 0;
      for (int i = 0; i < 499; ++i) pos = text.find("\r\n", pos) + 2;
      return pos;
    }();
    afm::test::write_file(dir / "trunc.txt", text.substr(0, text.find('\t', row500)));
    const std::string e = parse_error_of(dir / "trunc.txt");
    EXPECT_NE(e.find("line 500"), std::string::npos) << e;
    EXPECT_NE(e.find("found 1 (truncated last row?)"), std::string::npos) << e;
  }
  {
    std::string bad = text;
    const auto at = bad.find("-7991,9403\t1,4726");  // line 2
    bad.replace(at + 11, 6, "1.4726");
    afm::test::write_file(dir / "cell.txt", bad);
    const std::string e = parse_error_of(dir / "cell.txt", forced);
    EXPECT_NE(e.find("line 2, column 2"), std::string::npos) << e;
    EXPECT_NE(e.find("'1.4726'"), std::string::npos) << e;
  }
  {
    afm::test::write_file(dir / "two.txt", "1,0\t2,0\n3,0\t4,0\n");
    const std::string e = parse_error_of(dir / "two.txt", forced);
    EXPECT_NE(e.find("line 1"), std::string::npos) << e;
    EXPECT_NE(e.find("expected 3 tab-separated cells"), std::string::npos) << e;
  }
  {
    afm::test::write_file(dir / "flat.txt", "1,0\t2,0\t2,0\n3,0\t2,0\t2,0\n4,0\t2,0\t2,0\n");
    const std::string e = parse_error_of(dir / "flat.txt", forced);
    EXPECT_NE(e.find("only padding"), std::string::npos) << e;
  }
  fs::remove_all(dir);
}

TEST(NtmdtText, InspectWithOverrides) {
  const auto r = afm::test::run_afm("inspect --json --spring-constant 0.055N/m --sensitivity 61nm/V '" +
                                    real_file(kFile).string() + "'");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"format\": \"ntmdt-text\""), std::string::npos);
  EXPECT_NE(r.out.find("\"points\": 822"), std::string::npos);
  EXPECT_NE(r.out.find("\"deflection_sensitivity_m_per_V\": 6.1e-08"), std::string::npos) << r.out.substr(0, 1500);
}
