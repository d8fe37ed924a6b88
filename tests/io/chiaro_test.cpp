// Optics11 Chiaro text (zipped): oracle values from shared/data/real/SOURCES.md
// (afmformats' tests: 13827 points, force[2000] = 9.4e-11 N, maximum force at the end of
// segment 0), plus corrupt copies in temp folders.
#include <gtest/gtest.h>

#include <algorithm>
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

const char* kZip = "chiaro-txt/fmt-chiaro-txt_AEBP1_Indentation_002.zip";

/// The txt inside the real zip, read with libzip directly (independent of the reader).
std::string inner_text() {
  int err = 0;
  zip_t* za = zip_open(real_file(kZip).string().c_str(), ZIP_RDONLY, &err);
  if (za == nullptr) return {};
  zip_stat_t st;
  zip_stat_index(za, 0, 0, &st);
  std::string out(st.size, '\0');
  zip_file_t* f = zip_fopen_index(za, 0, 0);
  const auto n = zip_fread(f, out.data(), out.size());
  zip_fclose(f);
  zip_close(za);
  out.resize(n < 0 ? 0 : static_cast<std::size_t>(n));
  return out;
}

std::vector<double> all_forces(const afm::ForceCurve& c) {
  std::vector<double> out;
  for (std::size_t i = 0; i < c.segments.size(); ++i) {
    const auto f = c.force_N(i);
    out.insert(out.end(), f.begin(), f.end());
  }
  return out;
}

}  // namespace

TEST(Chiaro, ZipOracles) {
  const auto p = real_file(kZip);
  EXPECT_EQ(afm::io::detect_format(p), "chiaro");
  auto curves = afm::io::read_all(p);
  ASSERT_EQ(curves.size(), 1u);
  const auto& c = curves[0];
  EXPECT_EQ(c.total_points(), 13827u);
  const auto f = all_forces(c);
  EXPECT_NEAR(f[2000], 9.399999999999999e-11, 1e-12 * 9.4e-11);
  ASSERT_EQ(c.segments.size(), 2u);
  const auto argmax = static_cast<std::size_t>(std::max_element(f.begin(), f.end()) - f.begin());
  EXPECT_EQ(argmax + 1, c.segments[0].size());
  EXPECT_NEAR(f[argmax], 0.04924e-6, 1e-12 * 0.04924e-6);  // the header's P[max] 0.049 uN
  // Metadata from the Latin-1 header.
  EXPECT_DOUBLE_EQ(*c.meta.spring_constant_N_per_m, 0.019);
  EXPECT_NEAR(*c.meta.tip_radius_m, 27.5e-6, 1e-18);
  EXPECT_NEAR(*c.meta.velocity_m_per_s, 7e-6, 1e-18);
  EXPECT_EQ(c.meta.instrument, "Optics11 Chiaro");
  EXPECT_EQ(c.meta.software, "V3.5.0");
  EXPECT_EQ(c.meta.date, "12/05/2025");
  EXPECT_EQ(c.meta.time, "11:20:38");
  EXPECT_EQ(c.meta.extra.at("instrument_fit.Model"), "Hertz");
  EXPECT_EQ(c.meta.extra.at("instrument_fit.E[eff] (Pa)"), "156.009");
  EXPECT_EQ(c.meta.extra.at("instrument_fit.E[v=0.500] (Pa)"), "117.007");
  EXPECT_EQ(c.meta.extra.at("Max load (\xC2\xB5N)"), "0.050");  // 0xB5 became UTF-8
  // Time, z (Piezo grows toward the sample) and the split.
  EXPECT_DOUBLE_EQ(c.segments[0].time_s[2000], 2.0);
  EXPECT_NEAR(c.segments[0].z_m[2000], 13732.532295e-9, 1e-18);
  EXPECT_GT(c.segments[0].z_m.back(), c.segments[0].z_m.front());
  EXPECT_LT(c.segments[1].z_m.back(), c.segments[1].z_m.front());
  EXPECT_EQ(c.segments[0].deflection_unit, afm::DeflectionUnit::newton);
  EXPECT_NEAR(c.deflection_m(0)[2000], 9.4e-11 / 0.019, 1e-12 * 9.4e-11 / 0.019);
}

TEST(Chiaro, PlainTextAndCorruptCopies) {
  const std::string text = inner_text();
  ASSERT_GT(text.size(), 800000u);
  const auto dir = afm::test::temp_dir("chiaro");
  afm::test::write_file(dir / "plain.txt", text);
  EXPECT_EQ(afm::io::detect_format(dir / "plain.txt"), "chiaro");
  EXPECT_EQ(afm::io::read_all(dir / "plain.txt")[0].total_points(), 13827u);

  const auto table = text.find("Time (s)\tLoad");
  const auto line_of = [&](std::size_t pos) {
    // Line numbers as LineCursor counts them: \r\n, \n and \r each end a line.
    std::size_t line = 1;
    for (std::size_t i = 0; i < pos; ++i) {
      if (text[i] == '\n') ++line;
      else if (text[i] == '\r' && (i + 1 >= text.size() || text[i + 1] != '\n')) ++line;
    }
    return line;
  };
  {  // truncated inside a row
    const auto cut = text.find("2.000000\t", table);
    afm::test::write_file(dir / "trunc.txt", text.substr(0, cut + 12));
    const std::string e = parse_error_of(dir / "trunc.txt");
    EXPECT_NE(e.find("line " + std::to_string(line_of(cut))), std::string::npos) << e;
    EXPECT_NE(e.find("truncated last row"), std::string::npos) << e;
  }
  {  // a non-numeric Load cell
    std::string bad = text;
    const auto at = bad.find("0.001000\t-0.000350", table);
    bad.replace(at + 9, 9, "-0.00O350");
    afm::test::write_file(dir / "cell.txt", bad);
    const std::string e = parse_error_of(dir / "cell.txt");
    EXPECT_NE(e.find("line " + std::to_string(line_of(at)) + ", column 2"), std::string::npos) << e;
    EXPECT_NE(e.find("-0.00O350"), std::string::npos) << e;
  }
  {  // no Piezo column
    std::string bad = text;
    bad.replace(bad.find("Piezo (nm)", table), 10, "Other (nm)");
    afm::test::write_file(dir / "cols.txt", bad);
    const std::string e = parse_error_of(dir / "cols.txt");
    EXPECT_NE(e.find("line " + std::to_string(line_of(table))), std::string::npos) << e;
    EXPECT_NE(e.find("no 'piezo ('"), std::string::npos) << e;
  }
  {  // a truncated zip
    const std::string zip = slurp(real_file(kZip));
    afm::test::write_file(dir / "trunc.zip", zip.substr(0, zip.size() / 3));
    const std::string e = parse_error_of(dir / "trunc.zip");
    EXPECT_NE(e.find("trunc.zip: zip"), std::string::npos) << e;
  }
  {  // header only
    afm::test::write_file(dir / "head.txt", text.substr(0, table));
    const std::string e = parse_error_of(dir / "head.txt");
    EXPECT_NE(e.find("before the table header"), std::string::npos) << e;
  }
  fs::remove_all(dir);
}

TEST(Chiaro, InspectJson) {
  const auto r = afm::test::run_afm("inspect --json '" + real_file(kZip).string() + "'");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"format\": \"chiaro\""), std::string::npos);
  EXPECT_NE(r.out.find("\"points\": 12664"), std::string::npos) << r.out.substr(0, 1500);
  EXPECT_NE(r.out.find("\"spring_constant_N_per_m\": 0.019"), std::string::npos);
}
