// The adhesion chain on real instrument files from ../shared/data/real (SOURCES.md):
// contact points against the oracle indices, and the same curve through two formats.
//
// NOT registered in tests/adhesion/tests.cmake yet: it needs the binary readers (jpk,
// ibw, nanoscope, jpk-text). Cases are instantiated only for formats io::formats() lists;
// for an instantiated case, io::open throwing UnsupportedFormat is a FAILURE (a reader
// that is registered must read its files). Register with:
//   afm_add_test(NAME test_adhesion_real SOURCES adhesion/real_test.cpp SHARED_DATA)
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <optional>

#include "afm/adhesion.hpp"
#include "afm/error.hpp"
#include "afm/io.hpp"
#include "test_support.hpp"

namespace ad = afm::adhesion;

namespace {

struct RealCase {
  const char* name;    ///< test name
  const char* file;    ///< relative to shared/data/real
  const char* format;  ///< the reader's registered name
  std::optional<std::size_t> oracle_index;  ///< contact index on the approach
  std::size_t tolerance = 0;                ///< samples
  const char* oracle;                       ///< where the oracle comes from
  /// The piecewise method's own oracle when the curve's contact is curved: a constant + line
  /// least-squares split differs from a curved-onset method by the model, not by error.
  std::optional<std::size_t> piecewise_index = std::nullopt;
  std::size_t piecewise_tolerance = 0;
};

const std::vector<RealCase>& all_cases() {
  static const std::vector<RealCase> cases = {
      // nanite: contact index after compute_tip_position + correct_force_offset, by method:
      // 1895 .. 1919 (gradient_zero_crossing 1895, fit_constant_line 1919,
      // fit_line_polynomial 1899, deviation_from_baseline 1908); centre 1907, +-20.
      {"Spot3", "jpk/fmt-jpk-fd_spot3-0192.jpk-force", "jpk", 1907, 20, "nanite tests (SOURCES.md)"},
      // nanite: POC with fit_line_polynomial = 15602 (16644-point approach, drifting baseline,
      // curved cell contact); rov 15679, tolerance 200 samples (1.2 % of the segment).
      // piecewise (a constant + a free line) has its own oracle: the contact is curved (the
      // rise above a line baseline grows as (i - 15602)^1.65 by a log-log fit of 20-sample
      // means), and a constant + line least-squares split lands late on such an onset by the
      // model (on a noise-free (i - 15602)^1.5 onset of the same lengths: at 15770). An
      // independent Python split (exhaustive, line against z, on the raw vDeflection x
      // sensitivity, baseline line over samples 8000-15000, 0-15000, 12000-15400, 4000-15500,
      // 10000-15300) gives 15810, 15801, 15812, 15807, 15811: oracle 15807, tolerance 12 (the
      // range over those baseline choices). The 250 samples used before allowed any split
      // within 1 um of nanite's; block means of 50 samples resolve the onset to about 50
      // samples here (0.21 nm sigma, rho -0.18: a 50-sample mean has sigma 0.03 nm, and the
      // rise is 0.2 nm at 15600-15650 and 2.5 nm at 15800), so 15807 is not within the
      // curve's resolution of 15602; it is the constant + line model's answer.
      {"MitoticTiltedDrift", "jpk/fmt-jpk-fd_single_tilted-baseline-drift-mitotic_2021-01-29.jpk-force",
       "jpk", 15602, 200, "nanite tests (SOURCES.md)", 15807, 12},
      // No oracle index: the chain must find contact with a positive slope.
      {"AdypTiltedShift", "jpk/fmt-jpk-fd_single_tilted-baseline-shift-adyp_2023-06-26.jpk-force", "jpk",
       std::nullopt, 0, "contact found"},
      {"IbwSiN", "ibw/fmt-igor-fd_SiN_FD_plot.ibw", "ibw", std::nullopt, 0, "contact found"},
      {"IbwU3", "ibw/fmt-igor-fd_U3_3_p10004.ibw", "ibw", std::nullopt, 0, "contact found"},
      {"NanoscopeEgel", "nanoscope/20200904_Egel4-Z1.0_00025.spm", "nanoscope", std::nullopt, 0,
       "contact found"},
  };
  return cases;
}

bool registered(const std::string& format) {
  for (const auto& f : afm::io::formats())
    if (f.name == format) return true;
  return false;
}

std::vector<RealCase> registered_cases() {
  std::vector<RealCase> out;
  for (const auto& c : all_cases())
    if (registered(c.format)) out.push_back(c);
  return out;
}

}  // namespace

/// For the lead: analyse the first curve of a real file; fails (never skips) when the
/// file's format is not readable. Returns the result for further checks.
ad::PulloffResult analyze_real_file(const std::string& relative, const ad::PulloffOptions& o = {}) {
  const auto path = afm::test::real_file(relative);
  std::unique_ptr<afm::io::CurveReader> reader;
  try {
    reader = afm::io::open(path);
  } catch (const afm::UnsupportedFormat& e) {
    ADD_FAILURE() << relative << ": no reader for this file: " << e.what();
    return {};
  }
  auto c = reader->next();
  if (!c) {
    ADD_FAILURE() << relative << ": no curve in the file";
    return {};
  }
  return ad::analyze_pulloff(*c, o);
}

class RealContact : public ::testing::TestWithParam<RealCase> {};

TEST_P(RealContact, ContactPointAgainstOracle) {
  const RealCase& rc = GetParam();
  for (auto method : {ad::ContactMethod::piecewise, ad::ContactMethod::ratio_of_variances}) {
    ad::PulloffOptions o;
    o.contact.method = method;
    const auto r = analyze_real_file(rc.file, o);
    ASSERT_TRUE(r.contact.found) << rc.file << " (" << ad::to_string(method) << ")";
    EXPECT_GT(r.contact.slope, 0.0);
    const bool own = method == ad::ContactMethod::piecewise && rc.piecewise_index;
    const std::optional<std::size_t> oracle = own ? rc.piecewise_index : rc.oracle_index;
    const std::size_t tolerance = own ? rc.piecewise_tolerance : rc.tolerance;
    if (oracle) {
      const double diff = std::abs(static_cast<double>(r.contact.index) - static_cast<double>(*oracle));
      EXPECT_LE(diff, static_cast<double>(tolerance))
          << rc.file << " (" << ad::to_string(method) << "): contact index " << r.contact.index
          << ", oracle " << *oracle << " (" << (own ? "independent constant + line split" : rc.oracle) << ")";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Real, RealContact, ::testing::ValuesIn(registered_cases()),
                         [](const ::testing::TestParamInfo<RealCase>& i) { return std::string(i.param.name); });
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(RealContact);

TEST(RealFiles, ListsCasesWithoutARegisteredReader) {
  // Information only: these cases are not tests (not counted) until their reader exists.
  for (const auto& c : all_cases())
    if (!registered(c.format)) std::cout << "not instantiated (no '" << c.format << "' reader): " << c.file << "\n";
  EXPECT_EQ(all_cases().size(), 6u);
}

TEST(RealFiles, BinaryAndTextExportOfTheSameCurveAgree) {
  // jpk-txt/force-save-2021.06.30-12.04.16.071.txt is the JPK DP text export of
  // jpk/fmt-jpk-cc_pr14-brain-2021.06.30.jpk-force (SOURCES.md): the same contact index
  // and pull-off from both readers.
  if (!registered("jpk") || !registered("jpk-text")) {
    GTEST_FAIL() << "needs the jpk and jpk-text readers (register this test only when both exist)";
  }
  const auto bin = analyze_real_file("jpk/fmt-jpk-cc_pr14-brain-2021.06.30.jpk-force");
  const auto txt = analyze_real_file("jpk-txt/force-save-2021.06.30-12.04.16.071.txt");
  ASSERT_TRUE(bin.contact.found);
  ASSERT_TRUE(txt.contact.found);
  EXPECT_LE(std::abs(static_cast<double>(bin.contact.index) - static_cast<double>(txt.contact.index)), 2.0);
  ASSERT_EQ(bin.pulloff_deflection_m.has_value(), txt.pulloff_deflection_m.has_value());
  if (bin.pulloff_deflection_m) {
    EXPECT_NEAR(*bin.pulloff_deflection_m, *txt.pulloff_deflection_m, 0.01 * *bin.pulloff_deflection_m);
  }
}
