// AFM Workshop CSV and mapping zip: oracle values from shared/data/real/SOURCES.md
// (afmformats' own tests on the same bytes), plus corrupt copies in temp folders.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include <zip.h>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "io_test_util.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using afm::test::slurp;
using afm::test::parse_error_of;
using afm::test::real_file;

namespace {

const char* kSingle2018 = "afm-workshop-csv/fmt-afm-workshop-fd_single_2018-08-01_13.06.09.csv";
const char* kSingle2020 = "afm-workshop-csv/fmt-afm-workshop-fd_single_2020-02-14_13.41.25.csv";
const char* kSingle2021 = "afm-workshop-csv/fmt-afm-workshop-fd_single_2021-01-15.csv";
const char* kSingle2021b = "afm-workshop-csv/fmt-afm-workshop-fd_single_2021-10-22_14.16.csv";
const char* kMap = "afm-workshop-csv/fmt-afm-workshop-fd_mapping_16_2018-08-01_13.07.zip";

afm::io::ReadOptions with_k20_sens1e8() {
  afm::io::ReadOptions o;
  o.overrides.spring_constant_N_per_m = 20.0;
  o.overrides.deflection_sensitivity_m_per_V = 1e-8;
  return o;
}

std::string replace_once(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << "test setup: '" << from << "' not in the file";
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

/// Writes a zip with the given (name, content) entries.
void write_zip(const fs::path& path, const std::vector<std::pair<std::string, std::string>>& entries) {
  int err = 0;
  zip_t* za = zip_open(path.string().c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err);
  ASSERT_NE(za, nullptr);
  for (const auto& [name, data] : entries) {
    zip_source_t* src = zip_source_buffer(za, data.data(), data.size(), 0);
    ASSERT_NE(src, nullptr);
    ASSERT_GE(zip_file_add(za, name.c_str(), src, ZIP_FL_OVERWRITE), 0);
  }
  ASSERT_EQ(zip_close(za), 0);
}

}  // namespace

TEST(AfmWorkshop, Single2018VoltsNeedBothOverrides) {
  const auto p = real_file(kSingle2018);
  EXPECT_EQ(afm::io::detect_format(p), "afm-workshop");
  auto curves = afm::io::read_all(p);
  ASSERT_EQ(curves.size(), 1u);
  const auto& c = curves[0];
  ASSERT_EQ(c.segments.size(), 2u);
  EXPECT_EQ(c.segments[0].kind, afm::SegmentKind::approach);
  EXPECT_EQ(c.segments[1].kind, afm::SegmentKind::retract);
  EXPECT_EQ(c.segments[0].size(), 570u);
  EXPECT_EQ(c.segments[1].size(), 570u);
  EXPECT_EQ(c.segments[0].deflection_unit, afm::DeflectionUnit::volt);
  EXPECT_THROW((void)c.force_N(0), afm::MissingMetadata);
  // Time order, z toward the sample: the extend starts far (13843.58 nm) and ends at the
  // turnaround (14355.68 nm); the retract starts at the turnaround.
  EXPECT_DOUBLE_EQ(c.segments[0].z_m.front(), 13843.58e-9);
  EXPECT_DOUBLE_EQ(c.segments[0].z_m.back(), 14355.68e-9);
  EXPECT_DOUBLE_EQ(c.segments[1].z_m.front(), 14355.68e-9);
  EXPECT_DOUBLE_EQ(c.segments[1].deflection.front(), 1.2196);
  EXPECT_DOUBLE_EQ(c.segments[0].height_measured_m.front(), 13843.58e-9);
  EXPECT_EQ(c.meta.date, "2018-08-01");
  EXPECT_EQ(c.meta.time, "13:06:09");
  ASSERT_TRUE(c.meta.grid.has_value());
  EXPECT_DOUBLE_EQ(*c.meta.grid->x_m, 25e-6);

  auto k = afm::io::read_all(p, with_k20_sens1e8());
  EXPECT_NEAR(k[0].force_N(0)[0], 0.6861 * 1e-8 * 20.0, 1e-12 * 0.6861 * 1e-8 * 20.0);
  // Only one of the two is not enough.
  afm::io::ReadOptions only_k;
  only_k.overrides.spring_constant_N_per_m = 20.0;
  auto c2 = afm::io::read_all(p, only_k);
  try {
    (void)c2[0].force_N(0);
    ADD_FAILURE() << "force without a sensitivity";
  } catch (const afm::MissingMetadata& e) {
    EXPECT_EQ(e.quantity(), "sensitivity");
  }
}

TEST(AfmWorkshop, Single2020ForceInNanonewtons) {
  auto curves = afm::io::read_all(real_file(kSingle2020));
  ASSERT_EQ(curves.size(), 1u);
  const auto& c = curves[0];
  EXPECT_EQ(c.total_points(), 2030u);
  EXPECT_EQ(c.segments[0].deflection_unit, afm::DeflectionUnit::newton);
  EXPECT_NEAR(c.force_N(0)[0], 1276.4373e-9, 1e-12 * 1276.4373e-9);
  EXPECT_NEAR(c.force_N(1)[0], 3809.6950e-9, 1e-12 * 3809.6950e-9);
  EXPECT_EQ(c.meta.date, "2020-02-14");
  EXPECT_EQ(c.meta.time, "13:41:26");  // the header says 1:41:26 PM
  EXPECT_FALSE(c.meta.spring_constant_N_per_m.has_value());
}

TEST(AfmWorkshop, Single2021PlaceholderCalibrationIsIgnored) {
  auto curves = afm::io::read_all(real_file(kSingle2021));
  const auto& c = curves[0];
  EXPECT_FALSE(c.meta.spring_constant_N_per_m.has_value());
  EXPECT_FALSE(c.meta.deflection_sensitivity_m_per_V.has_value());
  std::size_t placeholder_warnings = 0;
  for (const auto& w : c.warnings) placeholder_warnings += w.find("placeholder") != std::string::npos;
  EXPECT_EQ(placeholder_warnings, 2u);
  EXPECT_THROW((void)c.force_N(0), afm::MissingMetadata);
  EXPECT_EQ(c.meta.date, "2021-01-15");
  EXPECT_EQ(c.meta.time, "13:11:45");
  EXPECT_EQ(c.meta.software, "AFM Workshop 4.0.0.62");
  EXPECT_DOUBLE_EQ(*c.meta.velocity_m_per_s, 500e-9);  // Z Rate 500 nm/s

  auto k = afm::io::read_all(real_file(kSingle2021), with_k20_sens1e8());
  EXPECT_NEAR(k[0].force_N(0)[0], 1.6524e-07, 1e-12 * 1.6524e-07);
}

TEST(AfmWorkshop, Single2021RealCalibrationIsRead) {
  std::string text = slurp(real_file(kSingle2021));
  text = replace_once(text, "Light Lever Gain, mV/nm:\t1.000000", "Light Lever Gain, mV/nm:\t100.000000");
  text = replace_once(text, "Force Constant, nN/nm:\t1.000000", "Force Constant, nN/nm:\t20.000000");
  const auto dir = afm::test::temp_dir("aw-edit");
  afm::test::write_file(dir / "edited.csv", text);
  auto curves = afm::io::read_all(dir / "edited.csv");
  const auto& c = curves[0];
  ASSERT_TRUE(c.meta.spring_constant_N_per_m.has_value());
  ASSERT_TRUE(c.meta.deflection_sensitivity_m_per_V.has_value());
  EXPECT_NEAR(*c.meta.spring_constant_N_per_m, 20.0, 1e-12 * 20.0);
  EXPECT_NEAR(*c.meta.deflection_sensitivity_m_per_V, 1e-8, 1e-12 * 1e-8);
  EXPECT_NEAR(c.force_N(0)[0], 1.6524e-07, 1e-12 * 1.6524e-07);
  fs::remove_all(dir);
}

TEST(AfmWorkshop, Single2021OctoberLoadsForceWithoutSpringConstant) {
  auto curves = afm::io::read_all(real_file(kSingle2021b));
  const auto& c = curves[0];
  EXPECT_NEAR(c.force_N(0)[0], 0.0531e-9, 1e-12 * 0.0531e-9);
  EXPECT_THROW((void)c.spring_constant(), afm::MissingMetadata);
  EXPECT_THROW((void)c.deflection_m(0), afm::MissingMetadata);  // tip position needs k
  EXPECT_EQ(c.meta.date, "2020-10-22");  // the header's date (the file name says 2021)
  EXPECT_EQ(c.meta.time, "14:16:20");
}

TEST(AfmWorkshop, MappingZipGridAndValues) {
  const auto p = real_file(kMap);
  EXPECT_EQ(afm::io::detect_format(p), "afm-workshop-map");
  auto reader = afm::io::open(p, with_k20_sens1e8());
  ASSERT_EQ(reader->size_hint().value_or(0), 16u);
  std::vector<afm::ForceCurve> curves;
  while (auto c = reader->next()) curves.push_back(std::move(*c));
  ASSERT_EQ(curves.size(), 16u);
  const auto& g1 = *curves[1].meta.grid;
  EXPECT_EQ(*g1.ix, 1u);
  EXPECT_EQ(*g1.iy, 0u);
  EXPECT_EQ(*g1.nx, 4u);
  EXPECT_EQ(*g1.ny, 4u);
  EXPECT_EQ(g1.index, 1u);
  EXPECT_DOUBLE_EQ(*g1.x_m, 7.333333333333332e-06);
  EXPECT_DOUBLE_EQ(*g1.y_m, 2e-06);
  EXPECT_EQ(*curves[15].meta.grid->ix, 3u);
  EXPECT_EQ(*curves[15].meta.grid->iy, 3u);
  EXPECT_NEAR(curves[0].force_N(0)[0], 0.6875 * 1e-8 * 20.0, 1e-12 * 0.6875 * 1e-8 * 20.0);
  for (std::size_t ii = 0; ii < curves.size(); ++ii) {
    // afmformats gives -(13761.9288 + ii) nm: its height grows away from the sample, ours
    // toward it, so we read +(13761.9288 + ii) nm.
    EXPECT_NEAR(curves[ii].segments[0].height_measured_m[0], (13761.9288 + static_cast<double>(ii)) * 1e-9,
                1e-18)
        << "curve " << ii;
  }
}

TEST(AfmWorkshop, BadInputGivesParseErrorsWithLocation) {
  const std::string text = slurp(real_file(kSingle2018));
  const auto dir = afm::test::temp_dir("aw-bad");
  // Truncated in the middle of a data row (line 100 is a data row).
  {
    const auto cut = text.find("\r\n", text.find("13933.5800")) + 9;
    afm::test::write_file(dir / "trunc.csv", text.substr(0, cut));
    const std::string e = parse_error_of(dir / "trunc.csv");
    EXPECT_NE(e.find("trunc.csv"), std::string::npos) << e;
    EXPECT_NE(e.find("expected 4 comma-separated cells, found"), std::string::npos) << e;
    EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  }
  // Non-numeric cell: row 1 of the table is line 12; the 2nd column.
  {
    afm::test::write_file(dir / "nan.csv", replace_once(text, "13843.5800,0.6861,", "13843.5800,0.68x1,"));
    const std::string e = parse_error_of(dir / "nan.csv");
    EXPECT_NE(e.find("line 12, column 2"), std::string::npos) << e;
    EXPECT_NE(e.find("0.68x1"), std::string::npos) << e;
  }
  // A missing column.
  {
    afm::test::write_file(dir / "cols.csv",
                          replace_once(text, "Extend Z-Sense(nm),Extend T-B(V),Retract Z-Sense(nm),Retract T-B(V)",
                                       "Extend Z-Sense(nm),Extend T-B(V),Retract Z-Sense(nm)"));
    const std::string e = parse_error_of(dir / "cols.csv");
    EXPECT_NE(e.find("line 11"), std::string::npos) << e;
    EXPECT_NE(e.find("Retract T-B(V)"), std::string::npos) << e;
  }
  // Header only.
  {
    afm::test::write_file(dir / "head.csv", text.substr(0, text.find("Mode:")));
    const std::string e = parse_error_of(dir / "head.csv");
    EXPECT_NE(e.find("before the table header"), std::string::npos) << e;
  }
  fs::remove_all(dir);
}

TEST(AfmWorkshop, MappingZipWithOneBadEntryKeepsTheOthers) {
  const std::string good = slurp(real_file(kSingle2018));
  std::string bad = replace_once(good, "13844.4800,0.6865", "13844.4800,oops");
  const auto dir = afm::test::temp_dir("aw-map");
  write_zip(dir / "map.zip", {{"a.csv", good}, {"b.csv", bad}, {"c.csv", good}});
  auto reader = afm::io::open(dir / "map.zip");
  EXPECT_EQ(reader->format(), "afm-workshop-map");
  ASSERT_TRUE(reader->next().has_value());
  try {
    (void)reader->next();
    ADD_FAILURE() << "the bad entry loaded";
  } catch (const afm::ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("entry b.csv, line 13, column 2"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(reader->can_continue());
  EXPECT_TRUE(reader->next().has_value());
  EXPECT_FALSE(reader->next().has_value());

  // A truncated zip: a clear error about the zip, not "format not recognised".
  const std::string zip = slurp(real_file(kMap));
  afm::test::write_file(dir / "trunc.zip", zip.substr(0, zip.size() / 2));
  const std::string e = parse_error_of(dir / "trunc.zip");
  EXPECT_NE(e.find("trunc.zip"), std::string::npos) << e;
  EXPECT_NE(e.find("zip"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(AfmWorkshop, InspectPrintsTheCurves) {
  const auto r = afm::test::run_afm("inspect --json --spring-constant 20N/m --sensitivity 10nm/V '" +
                                    real_file(kMap).string() + "'");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"format\": \"afm-workshop-map\""), std::string::npos);
  EXPECT_NE(r.out.find("\"spring_constant_N_per_m\": 20.0"), std::string::npos) << r.out.substr(0, 2000);
}

TEST(AfmWorkshop, ColumnsByNameUnitsAndClockNormalisation) {
  const auto dir = afm::test::temp_dir("aw-synth");
  afm::test::write_file(dir / "s.csv",
                        "Force-Distance Curve\nDate: Monday, March 2, 2020\nTime:\t12:05:07 AM\n\n"
                        "Retract Force(nN),Retract Z-Sense(um),Extend Z-Sense(um),Extend Force(pN)\n"
                        "1.0,2.0,1.0,500\n0.5,1.5,1.5,100\n\n");
  auto c = afm::io::read_all(dir / "s.csv")[0];
  EXPECT_EQ(c.meta.date, "2020-03-02");
  EXPECT_EQ(c.meta.time, "00:05:07");
  EXPECT_DOUBLE_EQ(c.segments[0].z_m[1], 1.5e-6);
  EXPECT_DOUBLE_EQ(c.segments[0].deflection[0], 500e-12);
  EXPECT_DOUBLE_EQ(c.segments[1].z_m[0], 2e-6);
  EXPECT_DOUBLE_EQ(c.segments[1].deflection[1], 0.5e-9);
  afm::test::write_file(dir / "pm.csv",
                        "Force-Distance Curve\nTime:\t12:30:00 PM\n\n"
                        "Extend Z-Sense(nm),Extend T-B(V),Retract Z-Sense(nm),Retract T-B(V)\n1,2,3,4\n");
  EXPECT_EQ(afm::io::read_all(dir / "pm.csv")[0].meta.time, "12:30:00");
  afm::test::write_file(dir / "junk.csv", "Force-Distance Curve\nthis is not a header\n\n");
  afm::io::ReadOptions forced;
  forced.format = "afm-workshop";
  const std::string e = parse_error_of(dir / "junk.csv", forced);
  EXPECT_NE(e.find("line 2"), std::string::npos) << e;
  EXPECT_NE(e.find("expected 'key:<TAB>value'"), std::string::npos) << e;
  fs::remove_all(dir);
}
