// File names that are not valid UTF-8 (issue 16 item 2): a good curve copied to a name
// with a Latin-1 byte (0xB5, the micro sign) is still read and analysed; the name reaches
// JSON, messages and the HTML report with U+FFFD in place of the byte, and a warning on
// stderr says so. nlohmann::json::parse rejects invalid UTF-8, so each parse below is
// itself the check that the output is valid.
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "afm/utf8.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using afm::test::run_afm;

namespace {

const std::string kFffd = "\xEF\xBF\xBD";  // U+FFFD REPLACEMENT CHARACTER in UTF-8

struct Names {
  fs::path dir;
  fs::path good;  ///< silica-sample.csv as "sample<B5>.csv"
  fs::path bad;   ///< not a curve file, "bad<B5>.csv"
  std::string good_shown() const { return (dir / ("sample" + kFffd + ".csv")).string(); }
  std::string bad_shown() const { return (dir / ("bad" + kFffd + ".csv")).string(); }
};

Names make_files() {
  Names n;
  n.dir = afm::test::temp_dir("utf8-names");
  n.good = n.dir / "sample\xB5.csv";
  n.bad = n.dir / "bad\xB5.csv";
  fs::copy_file(afm::test::source_dir() / "data" / "samples" / "silica-sample.csv", n.good);
  afm::test::write_file(n.bad, "this is not a force curve\n");
  return n;
}

std::string q(const fs::path& p) {
  std::string s = "'";  // built in steps: GCC 12's -Wrestrict misfires on "'" + string + "'"
  s += p.string();
  s += "'";
  return s;
}

// stderr carries no raw 0xB5 byte (U+FFFD is EF BF BD) and the warning naming the byte.
void expect_clean_stderr(const std::string& err, const std::string& shown) {
  EXPECT_EQ(err.find('\xB5'), std::string::npos) << err;
  EXPECT_NE(err.find("'" + shown + "' is not valid UTF-8 (byte 0xB5 at offset"), std::string::npos) << err;
}

}  // namespace

TEST(Utf8FileNames, InspectJsonShowsTheNameWithReplacementCharacter) {
  const Names n = make_files();
  const auto r = run_afm("inspect --json " + q(n.good));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["files"].size(), 1u);
  EXPECT_EQ(j["files"][0]["file"], n.good_shown());
  EXPECT_EQ(j["files"][0]["format"], "native");
  EXPECT_EQ(j["files"][0]["curves"].size(), 1u);
  EXPECT_TRUE(j["errors"].empty());
  expect_clean_stderr(r.err, n.good_shown());
  fs::remove_all(n.dir);
}

TEST(Utf8FileNames, PulloffJsonAnalysesTheCurveAndGroupsByTheShownName) {
  const Names n = make_files();
  const auto r = run_afm("pulloff --json --group-by file " + q(n.good));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["curves"].size(), 1u);
  EXPECT_EQ(j["curves"][0]["file"], n.good_shown());
  EXPECT_TRUE(j["curves"][0]["pulloff_force_N"].is_number());
  ASSERT_EQ(j["groups"].size(), 1u);
  EXPECT_EQ(j["groups"][0]["key"], n.good_shown());
  expect_clean_stderr(r.err, n.good_shown());
  fs::remove_all(n.dir);
}

TEST(Utf8FileNames, BadFileInABatchIsNamedAndTheGoodOneKept) {
  const Names n = make_files();
  const auto r = run_afm("pulloff --json " + q(n.good) + " " + q(n.bad));
  ASSERT_EQ(r.exit_code, 3) << r.err;  // partial batch
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["curves"].size(), 1u);
  EXPECT_EQ(j["curves"][0]["file"], n.good_shown());
  ASSERT_EQ(j["errors"].size(), 1u);
  EXPECT_EQ(j["errors"][0]["file"], n.bad_shown());
  const std::string message = j["errors"][0]["message"];
  EXPECT_EQ(message.rfind(n.bad_shown() + ": format not recognised", 0), 0u) << message;
  // The error line on stderr names the file once, with U+FFFD.
  EXPECT_NE(r.err.find("afm: " + n.bad_shown() + ": format not recognised"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find(n.bad_shown() + ": " + n.bad_shown()), std::string::npos) << r.err;
  expect_clean_stderr(r.err, n.bad_shown());
  fs::remove_all(n.dir);
}

TEST(Utf8FileNames, InspectOfOnlyABadFileIsAnInputErrorWithValidJson) {
  const Names n = make_files();
  const auto r = run_afm("inspect --json " + q(n.bad));
  ASSERT_EQ(r.exit_code, 2) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["errors"].size(), 1u);
  EXPECT_EQ(j["errors"][0]["file"], n.bad_shown());
  expect_clean_stderr(r.err, n.bad_shown());
  fs::remove_all(n.dir);
}

TEST(Utf8FileNames, ReportNamesTheInputWithReplacementCharacter) {
  const Names n = make_files();
  const fs::path html = n.dir / "r.html";
  const auto r = run_afm("report " + q(n.good) + " -o " + q(html));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream f(html, std::ios::binary);
  const std::string page((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_NE(page.find("sample" + kFffd + ".csv"), std::string::npos);
  // No raw Latin-1 byte in the UTF-8 page (a µ in a column header is the valid C2 B5).
  EXPECT_TRUE(afm::is_valid_utf8(page)) << "first invalid byte at " << afm::first_invalid_utf8(page);
  fs::remove_all(n.dir);
}
