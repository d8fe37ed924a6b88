// The JPK text reader on small files written here: units and calibration slots honoured,
// per-segment column sets, several curves, and its errors.
#include <gtest/gtest.h>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;

namespace {
std::vector<afm::ForceCurve> read_text(const std::string& name, const std::string& text) {
  const auto dir = afm::test::temp_dir("jpk-text");
  afm::test::write_file(dir / name, text);
  try {
    auto curves = afm::io::read_all(dir / name);
    fs::remove_all(dir);
    return curves;
  } catch (...) {
    fs::remove_all(dir);
    throw;
  }
}
std::string block(int index, int seg, const char* name, const char* cols, const char* units,
                  const char* slots) {
  return "# index: " + std::to_string(index) + "\n#\n# segmentIndex: " + std::to_string(seg) +
         "\n# segment: " + name + "\n# columns: " + cols + "\n# springConstant: 0.5\n" +
         "# sensitivity: 5.0E-8\n" + (slots ? std::string("# calibrationSlots: ") + slots + "\n" : "") +
         (units ? std::string("# units: ") + units + "\n" : "") + "#\n";
}
}  // namespace

TEST(JpkText, UnitsLineScalesAndFlipsHeights) {
  const std::string t = "# TEXT EXPORT\n" +
                        block(0, 0, "extend", "height vDeflection seriesTime", "um nm ms", nullptr) +
                        "3 1 0\n2 1.5 1\n1 4 2\n\n" +
                        block(0, 1, "retract", "height vDeflection seriesTime", "um nm ms", nullptr) +
                        "1 4 3\n2 -2 4\n3 1 5\n";
  auto c = read_text("units.txt", t);
  ASSERT_EQ(c.size(), 1u);
  ASSERT_EQ(c[0].segments.size(), 2u);
  const auto& e = c[0].segments[0];
  EXPECT_EQ(e.deflection_unit, afm::DeflectionUnit::metre);  // nm: a distance
  EXPECT_DOUBLE_EQ(e.z_m[0], -3e-6);
  EXPECT_DOUBLE_EQ(e.z_m[2], -1e-6);
  EXPECT_DOUBLE_EQ(e.deflection[2], 4e-9);
  EXPECT_DOUBLE_EQ(e.time_s[1], 1e-3);
  EXPECT_DOUBLE_EQ(c[0].force_N(1)[1], -2e-9 * 0.5);
  EXPECT_DOUBLE_EQ(*c[0].meta.deflection_sensitivity_m_per_V, 5e-8);
}

TEST(JpkText, CalibrationSlotsGiveTheUnitWhenNoUnitsLine) {
  const std::string t = "# TEXT EXPORT\n" +
                        block(0, 0, "extend", "vDeflection strainGaugeHeight height", nullptr,
                              "volts nominal nominal") +
                        "0.1 1e-6 2e-6\n0.2 0.9e-6 1.9e-6\n0.3 0.8e-6 1.8e-6\n";
  auto c = read_text("slots.txt", t);
  const auto& s = c[0].segments[0];
  EXPECT_EQ(s.deflection_unit, afm::DeflectionUnit::volt);
  EXPECT_DOUBLE_EQ(s.z_m[1], -1.9e-6);
  EXPECT_DOUBLE_EQ(s.height_measured_m[1], -0.9e-6);
  // volts -> metres with the sensitivity -> newtons with k
  EXPECT_DOUBLE_EQ(c[0].force_N(0)[2], 0.3 * 5e-8 * 0.5);
}

TEST(JpkText, PerSegmentColumnSetsAndSeveralCurves) {
  const char* full = "height vDeflection hDeflection time";
  const std::string t =
      "# TEXT EXPORT\n" + block(0, 0, "extend", full, "m N V s", nullptr) +
      "3 1 0.5 0\n2 1 0.5 1\n1 2 0.5 2\n" +
      block(0, 1, "pause", "vDeflection height", "N m", nullptr) + "2 1\n2 1\n2 1\n" +
      block(0, 2, "retract", full, "m N V s", nullptr) + "1 2 0.1 0\n2 1 0.2 1\n3 1 0.3 2\n" +
      block(1, 0, "extend", full, "m N V s", nullptr) + "3 1 0 0\n2 1 0 1\n1 2 0 2\n" +
      block(1, 1, "retract", full, "m N V s", nullptr) + "1 2 0 0\n2 1 0 1\n3 1 0 2\n";
  auto c = read_text("multi.txt", t);
  ASSERT_EQ(c.size(), 2u);
  ASSERT_EQ(c[0].segments.size(), 3u);
  EXPECT_EQ(c[0].segments[1].kind, afm::SegmentKind::dwell);
  EXPECT_TRUE(c[0].segments[1].lateral.empty());
  EXPECT_DOUBLE_EQ(c[0].segments[1].z_m[0], -1.0);
  EXPECT_DOUBLE_EQ(c[0].segments[1].deflection[0], 2.0);
  EXPECT_DOUBLE_EQ(c[0].segments[2].lateral[2], 0.3);
  EXPECT_EQ(c[1].segments.size(), 2u);
  EXPECT_EQ(c[1].meta.grid->index, 1u);
}

TEST(JpkText, DegeneratePauseIsDroppedWithAWarning) {
  const std::string t = "# TEXT EXPORT\n" + block(0, 0, "extend", "height vDeflection", "m N", nullptr) +
                        "3 1\n2 1\n1 2\n" + block(0, 1, "pause", "height vDeflection", "m N", nullptr) +
                        "1 2\n" + block(0, 2, "retract", "height vDeflection", "m N", nullptr) +
                        "1 2\n2 1\n3 1\n";
  auto c = read_text("pause1.txt", t);
  ASSERT_EQ(c[0].segments.size(), 2u);
  ASSERT_EQ(c[0].warnings.size(), 1u);
  EXPECT_EQ(c[0].warnings[0], "segment 1 (pause) has only 1 point; dropped");
}

TEST(JpkText, ErrorsNameTheLine) {
  const std::string head = "# TEXT EXPORT\n";
  try {
    read_text("nodefl.txt", head + block(0, 0, "extend", "height time", "m s", nullptr) + "1 2\n2 3\n3 4\n");
    ADD_FAILURE() << "no throw";
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(e.message(), "JPK text reader: segment 0 (extend) has no vDeflection column (columns: height time)");
    EXPECT_EQ(*e.where().line, 6u);
  }
  try {
    read_text("dupcol.txt", head + block(0, 0, "extend", "height vDeflection height", "m N m", nullptr) + "1 2 3\n");
    ADD_FAILURE() << "no throw";
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(e.message(), "JPK text reader: duplicate column 'height' in '# columns:'");
  }
  try {
    read_text("badunit.txt", head + block(0, 0, "extend", "height vDeflection", "s N", nullptr) + "1 2\n");
    ADD_FAILURE() << "no throw";
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(e.message(), "JPK text reader: column 'height' has unit 's', a time unit; expected a length unit");
  }
  try {
    read_text("short.txt", head + block(0, 0, "extend", "height vDeflection", "m N", nullptr) + "1 2\n2 3\n");
    ADD_FAILURE() << "no throw";
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(e.message(), "segment 0 (extend) has 2 points; at least 3 are needed");
  }
  try {
    read_text("nan.txt", head + block(0, 0, "extend", "height vDeflection", "m N", nullptr) + "1 2\n2 NaN\n3 4\n");
    ADD_FAILURE() << "no throw";
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(e.message(), "column 'vDeflection': non-finite value 'NaN' (NaN and infinity are not accepted)");
    EXPECT_EQ(*e.where().line, 12u);
    EXPECT_EQ(*e.where().column, 2u);
  }
  // A row with the wrong cell count: the "truncated" hint only on the file's last row.
  try {
    read_text("midrow.txt", head + block(0, 0, "extend", "height vDeflection", "m N", nullptr) + "1 2\n2\n3 4\n");
    ADD_FAILURE() << "no throw";
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(e.message(), "JPK text reader: expected 2 cells, found 1");
    EXPECT_EQ(*e.where().line, 12u);
  }
  try {
    read_text("lastrow.txt", head + block(0, 0, "extend", "height vDeflection", "m N", nullptr) + "1 2\n2 3\n3 4 5\n");
    ADD_FAILURE() << "no throw";
  } catch (const afm::ParseError& e) {
    EXPECT_EQ(e.message(), "JPK text reader: expected 2 cells, found 3");  // long: no hint
  }
}

TEST(JpkText, RecordedNumPointsMismatchIsAWarning) {
  std::string b = block(0, 0, "extend", "height vDeflection", "m N", nullptr);
  b.insert(b.find("# segment:"), "# recorded-num-points: 4\n");
  auto c = read_text("count.txt", "# TEXT EXPORT\n" + b + "3 1\n2 1\n1 2\n");
  ASSERT_EQ(c[0].warnings.size(), 1u);
  EXPECT_EQ(c[0].warnings[0], "segment 0 (extend): 3 rows, the header says recorded-num-points 4");
}
