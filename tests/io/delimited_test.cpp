// The generic delimited reader (--columns): mapping by position and by header name,
// separators, segment columns, the turning-point split, and its errors.
#include <gtest/gtest.h>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "test_support.hpp"

namespace {
std::vector<afm::ForceCurve> read(const std::string& name, const std::string& text,
                                  const std::string& columns) {
  const auto dir = afm::test::temp_dir("delimited");
  afm::test::write_file(dir / name, text);
  afm::io::ReadOptions ro;
  ro.columns = columns;
  try {
    auto curves = afm::io::read_all(dir / name, ro);
    std::filesystem::remove_all(dir);
    return curves;
  } catch (...) {
    std::filesystem::remove_all(dir);
    throw;
  }
}
}  // namespace

TEST(Delimited, ByPositionSplitAtTheTurningPointOfZ) {
  auto c = read("pos.csv", "Height (nm),Defl (V)\n0,0.1\n1,0.2\n2,0.5\n3,0.9\n2,0.4\n1,0.1\n0,0.0\n",
                "z:nm,deflection:V");
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].meta.format, "delimited");
  ASSERT_EQ(c[0].segments.size(), 2u);
  EXPECT_EQ(c[0].segments[0].kind, afm::SegmentKind::approach);
  EXPECT_EQ(c[0].segments[0].size(), 4u);  // up to and with the turning point (z = 3 nm)
  EXPECT_EQ(c[0].segments[1].size(), 3u);
  EXPECT_DOUBLE_EQ(c[0].segments[0].z_m[3], 3e-9);
  EXPECT_DOUBLE_EQ(c[0].segments[1].deflection[0], 0.4);
  EXPECT_EQ(c[0].segments[1].deflection_unit, afm::DeflectionUnit::volt);
  EXPECT_TRUE(c[0].warnings.empty());
}

TEST(Delimited, ByNameWithSegmentColumnAndSemicolons) {
  auto c = read("name.csv",
                "# exported by hand\nt;seg;F;piezo\n0;ext;1;0\n1;ext;2;5\n2;ext;3;10\n"
                "3;ret;3;10\n4;ret;2;5\n5;ret;1;0\n",
                "piezo:z:nm,F:force:nN,seg:segment,t:time:ms");
  ASSERT_EQ(c[0].segments.size(), 2u);
  EXPECT_EQ(c[0].segments[1].kind, afm::SegmentKind::retract);
  EXPECT_DOUBLE_EQ(c[0].segments[1].z_m[0], 10e-9);
  EXPECT_DOUBLE_EQ(c[0].force_N(1)[1], 2e-9);
  EXPECT_DOUBLE_EQ(c[0].segments[1].time_s[2], 5e-3);
}

TEST(Delimited, NumericSegmentLabelsTabsAndDecimalCommas) {
  auto c = read("tab.txt", "0\t0,5\t0\n1\t1,5\t0\n2\t2,5\t0\n2\t2\t1\n2\t2\t1\n2\t2\t1\n2\t1\t2\n1\t0\t2\n0\t0\t2\n",
                "z:um,deflection:nm,segment");
  ASSERT_EQ(c[0].segments.size(), 3u);
  EXPECT_EQ(c[0].segments[0].kind, afm::SegmentKind::approach);
  EXPECT_EQ(c[0].segments[1].kind, afm::SegmentKind::dwell);
  EXPECT_EQ(c[0].segments[2].kind, afm::SegmentKind::retract);
  EXPECT_DOUBLE_EQ(c[0].segments[0].deflection[1], 1.5e-9);
  EXPECT_DOUBLE_EQ(c[0].segments[2].z_m[0], 2e-6);
}

TEST(Delimited, BooleanSegmentLabels) {
  auto c = read("bool.tab", "# force\theight\tsegment\n1e-10\t3e-6\tFalse\n2e-10\t2e-6\tFalse\n"
                            "3e-10\t1e-6\tFalse\n3e-10\t1e-6\tTrue\n2e-10\t2e-6\tTrue\n1e-10\t3e-6\tTrue\n",
                "force:force:N,height:-z:m,segment:segment");
  ASSERT_EQ(c[0].segments.size(), 2u);
  EXPECT_EQ(c[0].segments[0].kind, afm::SegmentKind::approach);
  EXPECT_EQ(c[0].segments[1].kind, afm::SegmentKind::retract);
  EXPECT_DOUBLE_EQ(c[0].segments[0].z_m[0], -3e-6);  // header from the '#' line, z flipped
  EXPECT_DOUBLE_EQ(c[0].force_N(1)[2], 1e-10);
}

TEST(Delimited, SignFlipAndSkippedColumnsAndBlanks) {
  auto c = read("space.dat",
                "  10  99  0.0\n  9  99  0.1\n  8  99 \t 0.3\n  7  99  0.5\n  8  99  0.1\n  9  99  0.0\n"
                "  10  99  0.0\n",
                "-z:nm,-,deflection:nm");
  ASSERT_EQ(c[0].segments.size(), 2u);
  EXPECT_DOUBLE_EQ(c[0].segments[0].z_m[0], -10e-9);
  EXPECT_DOUBLE_EQ(c[0].segments[0].z_m[3], -7e-9);
  EXPECT_DOUBLE_EQ(c[0].segments[0].deflection[3], 0.5e-9);
  EXPECT_TRUE(c[0].warnings.empty());
}

TEST(Delimited, FallingZIsNegatedWithAWarning) {
  auto c = read("fall.csv", "10,0\n9,0\n8,1\n7,2\n8,1\n9,0\n10,0\n", "z:nm,deflection:nm");
  ASSERT_EQ(c[0].segments.size(), 2u);
  EXPECT_DOUBLE_EQ(c[0].segments[0].z_m[3], -7e-9);
  ASSERT_EQ(c[0].warnings.size(), 1u);
  EXPECT_EQ(c[0].warnings[0],
            "z falls to its turning point: taken as growing away from the sample and negated (map "
            "it as -z:<unit> to say so)");
}

TEST(Delimited, OptionErrorsAreInvalidArguments) {
  const std::string t = "0,1\n1,2\n2,3\n1,2\n0,1\n";
  for (const char* cols : {"z:nm", "z:nm,deflection:furlong", "z:nm,deflection:s", "z:nm,z:nm,force:N",
                           "zed:nm,deflection:V", "a:z:nm,deflection:V"}) {
    EXPECT_THROW(read("opt.csv", t, cols), afm::InvalidArgument) << cols;
  }
  try {
    read("opt.csv", t, "z:nm,deflection:furlong");
  } catch (const afm::InvalidArgument& e) {
    EXPECT_EQ(std::string(e.what()).substr(0, 66),
              "--columns: 'deflection:furlong': unknown unit 'furlong' (unit symb");
  }
}

TEST(Delimited, InputErrors) {
  try {
    read("noname.csv", "0,1\n1,2\n2,3\n", "a:z:nm,b:deflection:V");
    ADD_FAILURE();
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(e.message(), "delimited reader: --columns maps by name, but the table has no header row");
  }
  try {
    read("missing.csv", "a,b\n0,1\n1,2\n2,3\n", "a:z:nm,c:deflection:V");
    ADD_FAILURE();
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(e.message(), "delimited reader: column 'c' (from --columns) is not in the header (a, b)");
  }
  try {
    read("dup.csv", "a,a\n0,1\n1,2\n2,3\n", "z:nm,deflection:V");
    ADD_FAILURE();
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(e.message(), "delimited reader: duplicate column 'a' in the header");
  }
  try {
    read("cell.csv", "z,d\n0,1\n1,2\n2,oops\n1,2\n", "z:nm,deflection:V");
    ADD_FAILURE();
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(e.message(), "column 'd': expected a number, found 'oops'");
    EXPECT_EQ(*e.where().line, 4u);
    EXPECT_EQ(*e.where().column, 2u);
  }
  try {
    read("headonly.csv", "z,d\n", "z:nm,deflection:V");
    ADD_FAILURE();
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(e.message(), "delimited reader: no numeric data rows (header only?)");
  }
}

TEST(Delimited, WithoutColumnsItIsUnsupported) {
  try {
    read("nocols.csv", "0,1\n1,2\n2,3\n", "");
    ADD_FAILURE();
  } catch (const afm::UnsupportedFormat& e) {
    EXPECT_NE(std::string(e.what()).find("map its columns with --columns"), std::string::npos);
  }
}

TEST(Delimited, AKnownFormatStillWinsOverTheTable) {
  auto c = read("native.csv", "# afm-curve: 1\nsegment,z_nm,deflection_nm\napproach,0,0\napproach,1,0\napproach,2,1\n",
                "z:nm,deflection:V");
  EXPECT_EQ(c[0].meta.format, "native");
}
