// The Nanoscope ASCII reader on small exports written here.
#include <gtest/gtest.h>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "test_support.hpp"

namespace {
const std::string kHeader =
    "\"\\?Force file list\"\n\"\\Version: 0x09200000\"\n\"\\*Ciao scan list\"\n"
    "\"\\@Sens. Zsens: V 10.00000 nm/V\"\n\"\\@Sens. DeflSens: V 50.00000 nm/V\"\n"
    "\"\\*Ciao force list\"\n\"\\Forward vel.: 20\"\n\"\\Reverse vel.: 40\"\n"
    "\"\\Samps/line: 3 3\"\n\"\\*Ciao force image list\"\n\"\\Spring Constant: 0.5\"\n"
    "\"\\*Force file list end\"\n";

std::filesystem::path write(const std::string& name, const std::string& text) {
  static const auto dir = afm::test::temp_dir("nanoscope-text");
  afm::test::write_file(dir / name, text);
  return dir / name;
}
}  // namespace

TEST(NanoscopeText, MapsRampAndDeflectionAndChecksForce) {
  const auto p = write("ok.txt", kHeader +
                                     "Calc_Ramp_Ex_nm\tCalc_Ramp_Rt_nm\tDefl_nm_Ex\tDefl_nm_Rt\tDefl_pN_Ex\tDefl_pN_Rt\t\n"
                                     "0\t20\t-1\t3\t-500\t1500\t\n10\t10\t0\t0\t0\t0\t\n20\t0\t3\t-2\t1500\t-1000\t\n");
  EXPECT_EQ(afm::io::detect_format(p), "nanoscope-text");
  auto c = afm::io::read_all(p)[0];
  ASSERT_EQ(c.segments.size(), 2u);
  EXPECT_DOUBLE_EQ(c.segments[0].z_m[2], 20e-9);
  EXPECT_DOUBLE_EQ(c.segments[1].z_m[0], 20e-9);
  EXPECT_DOUBLE_EQ(c.segments[1].deflection[2], -2e-9);
  EXPECT_DOUBLE_EQ(c.force_N(1)[2], -1e-9);
  EXPECT_DOUBLE_EQ(*c.meta.spring_constant_N_per_m, 0.5);
  EXPECT_DOUBLE_EQ(*c.meta.deflection_sensitivity_m_per_V, 50e-9);
  EXPECT_DOUBLE_EQ(*c.meta.velocity_m_per_s, 20 * 10e-9);
  EXPECT_DOUBLE_EQ(*c.meta.retract_velocity_m_per_s, 40 * 10e-9);
  EXPECT_TRUE(c.warnings.empty());
}

TEST(NanoscopeText, WarnsWhenTheForceColumnDisagreesWithK) {
  const auto p = write("badk.txt", kHeader +
                                       "Calc_Ramp_Ex_nm\tCalc_Ramp_Rt_nm\tDefl_nm_Ex\tDefl_nm_Rt\tDefl_pN_Ex\tDefl_pN_Rt\t\n"
                                       "0\t20\t-1\t3\t-400\t1500\t\n10\t10\t0\t0\t0\t0\t\n20\t0\t3\t-2\t1500\t-1000\t\n");
  auto c = afm::io::read_all(p)[0];
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_EQ(c.warnings[0],
            "segment 0 (extend): the force column disagrees with deflection x spring constant "
            "(0.5 N/m) in 1 of 3 rows");
}

TEST(NanoscopeText, BackwardsSegmentIsPutInTimeOrder) {
  const auto p = write("rev.txt", kHeader +
                                      "Time_s_Ex\tTime_s_Rt\tCalc_Ramp_Ex_nm\tCalc_Ramp_Rt_nm\tDefl_nm_Ex\tDefl_nm_Rt\n"
                                      "0.2\t0.3\t20\t20\t3\t3\n0.1\t0.4\t10\t10\t0\t0\n0\t0.5\t0\t0\t-1\t-1\n");
  auto c = afm::io::read_all(p)[0];
  EXPECT_DOUBLE_EQ(c.segments[0].time_s[0], 0.0);
  EXPECT_DOUBLE_EQ(c.segments[0].z_m[0], 0.0);
  EXPECT_DOUBLE_EQ(c.segments[0].deflection[2], 3e-9);
  EXPECT_DOUBLE_EQ(c.segments[1].z_m[0], 20e-9);
}

TEST(NanoscopeText, ShorterRetractEndsInEmptyCells) {
  const auto p = write("short.txt", kHeader +
                                        "Calc_Ramp_Ex_nm\tCalc_Ramp_Rt_nm\tDefl_nm_Ex\tDefl_nm_Rt\t\n"
                                        "0\t30\t0\t3\t\n10\t20\t0\t1\t\n20\t10\t1\t0\t\n30\t\t2\t\t\n");
  auto c = afm::io::read_all(p)[0];
  EXPECT_EQ(c.segments[0].size(), 4u);
  EXPECT_EQ(c.segments[1].size(), 3u);
}

TEST(NanoscopeText, Errors) {
  try {
    afm::io::read_all(write("noend.txt", "\"\\?Force file list\"\n\"\\Spring Constant: 0.5\"\n"));
    ADD_FAILURE();
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(e.message(), "Nanoscope text reader: no '\\*Force file list end' line (header truncated?)");
  }
  try {
    afm::io::read_all(write("nodefl.txt", kHeader + "Calc_Ramp_Ex_nm\tCalc_Ramp_Rt_nm\n0\t1\n"));
    ADD_FAILURE();
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(e.message(), "Nanoscope text reader: no deflection (Defl) column for the extend segment "
                           "(expected e.g. Calc_Ramp_Ex_nm and Defl_nm_Ex)");
  }
  try {
    afm::io::read_all(write("cell.txt", kHeader + "Calc_Ramp_Ex_nm\tCalc_Ramp_Rt_nm\tDefl_nm_Ex\tDefl_nm_Rt\n"
                                                  "0\t1\t2\t3\n1\t0\tx\t3\n"));
    ADD_FAILURE();
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(e.message(), "column 'Defl_nm_Ex': expected a number, found 'x'");
    EXPECT_EQ(*e.where().line, 15u);
    EXPECT_EQ(*e.where().column, 3u);
  }
}

TEST(NanoscopeText, UnquotedBinaryHeaderIsNotClaimed) {
  std::string bin = "\\*Force file list\r\n\\Version: 0x09200000\r\n\\*File list end\r\n";
  bin += std::string("\x1a\x00\x00\x05", 4) + std::string(64, '\x7f');
  const auto p = write("bin.spm", bin);
  // The text reader must leave binary NanoScope files to the binary reader (which may
  // claim it, or nothing does).
  std::string format;
  try {
    format = afm::io::detect_format(p);
  } catch (const afm::UnsupportedFormat&) {
    format = "none";
  }
  EXPECT_NE(format, "nanoscope-text");
}
