// Bad input, one test per case: the exact message `afm inspect` prints and its exit code
// (0 ok, 2 input error, 3 partial batch). The inputs are written here, in the native format
// unless the case is about another reader.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <unistd.h>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using afm::test::run_afm;

namespace {

class BadInput : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = afm::test::temp_dir("bad-input"); }
  void TearDown() override {
    std::error_code ec;
    fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(dir_, ec);
  }
  std::string file(const std::string& name, const std::string& text) {
    const auto p = dir_ / name;
    afm::test::write_file(p, text);
    return p.string();
  }
  // Runs `afm inspect ARGS PATH` and checks the exit code and the whole of stderr.
  void expect_error(const std::string& path, const std::string& message, const std::string& args = "") {
    const auto r = run_afm("inspect " + args + (args.empty() ? "" : " ") + "'" + path + "'");
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(r.err, "afm: " + path + ": " + message + "\n");
  }
  fs::path dir_;
};

const std::string kHead = "# afm-curve: 1\n# spring_constant: 0.1 N/m\nsegment,z_nm,deflection_nm\n";

}  // namespace

TEST_F(BadInput, EmptyFile) { expect_error(file("empty.csv", ""), "empty file"); }

TEST_F(BadInput, HeaderOnly) {
  expect_error(file("header.csv", kHead), "line 3: no data rows after the header");
}

TEST_F(BadInput, TruncatedLastRow) {
  expect_error(file("trunc.csv", kHead + "approach,0,0\napproach,1,0\napproach,2,1\nretract,2"),
               "line 7: expected 3 cells, found 2 (truncated last row?)");
}

TEST_F(BadInput, NonNumericCellGivesLineAndColumn) {
  expect_error(file("text.csv", kHead + "approach,0,0\napproach,1,abc\napproach,2,1\n"),
               "line 5, column 3: column 'deflection_nm': expected a number, found 'abc'");
}

TEST_F(BadInput, NaNValue) {
  expect_error(file("nan.csv", kHead + "approach,0,0\napproach,nan,0.5\napproach,2,1\n"),
               "line 5, column 2: column 'z_nm': non-finite value 'nan' (NaN and infinity are not "
               "accepted)");
}

TEST_F(BadInput, InfinityValue) {
  expect_error(file("inf.csv", kHead + "approach,0,0\napproach,1,-inf\napproach,2,1\n"),
               "line 5, column 3: column 'deflection_nm': non-finite value '-inf' (NaN and "
               "infinity are not accepted)");
}

TEST_F(BadInput, SegmentWithFewerThanThreePoints) {
  expect_error(file("short.csv", kHead + "approach,0,0\napproach,1,0\napproach,2,1\nretract,2,1\nretract,1,0\n"),
               "line 7: segment 1 (retract) has 2 points; at least 3 are needed");
}

TEST_F(BadInput, UnknownUnit) {
  expect_error(file("unit.csv", "# afm-curve: 1\nsegment,z_furlong,deflection_nm\napproach,0,0\n"),
               "line 2, column 2: column 'z_furlong': unknown unit 'furlong' (unit symbol "
               "'furlong' not known; expected e.g. m, nm, N, nN, V, s, N/m, nm/V, J, Pa)");
}

TEST_F(BadInput, DuplicateColumn) {
  expect_error(file("dup.csv", "# afm-curve: 1\nsegment,z_nm,deflection_nm,z_nm\napproach,0,0,0\n"),
               "line 2, column 4: duplicate column 'z_nm'");
  expect_error(file("dup2.csv", "# afm-curve: 1\nsegment,z_nm,deflection_nm,z_um\napproach,0,0,0\n"),
               "line 2, column 4: duplicate column: 'z_um' and 'z_nm' give the same quantity");
}

TEST_F(BadInput, ZNotMonotonicIsAWarningNotAnError) {
  const auto p = file("zigzag.csv", kHead + "approach,0,0\napproach,2,0\napproach,1,0\napproach,3,1\n"
                                            "retract,3,1\nretract,2,0\nretract,1,0\n");
  const auto r = run_afm("inspect '" + p + "'");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_NE(r.out.find("    warning: segment 0 (approach): z is not monotonic (1 reversal from line 4)\n"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("segment 1 (retract): z is not monotonic"), std::string::npos);
  const auto j = run_afm("inspect --json '" + p + "'");
  EXPECT_EQ(j.exit_code, 0);
  EXPECT_NE(j.out.find("segment 0 (approach): z is not monotonic (1 reversal from line 4)"),
            std::string::npos);
}

TEST_F(BadInput, MissingSpringConstantWhenForceIsRequested) {
  const auto p = file("nok.csv", "# afm-curve: 1\nsegment,z_nm,deflection_nm\napproach,0,0\n"
                                 "approach,1,0\napproach,2,1\n");
  // The library: reading works, force needs k and says which flag gives it.
  auto curves = afm::io::read_all(p);
  ASSERT_EQ(curves.size(), 1u);
  EXPECT_DOUBLE_EQ(curves[0].deflection_m(0)[2], 1e-9);  // deflection needs no k
  try {
    (void)curves[0].force_N(0);
    ADD_FAILURE() << "force_N without a spring constant did not throw";
  } catch (const afm::MissingMetadata& e) {
    EXPECT_EQ(std::string(e.what()), p + ": missing metadata: spring constant (give it with --spring-constant)");
    EXPECT_EQ(e.quantity(), "spring constant");
  }
  // With the override, force is k * deflection.
  afm::io::ReadOptions ro;
  ro.overrides.spring_constant_N_per_m = 0.25;
  EXPECT_DOUBLE_EQ(afm::io::read_all(p, ro)[0].force_N(0)[2], 0.25e-9);
  // afm inspect reads the file (exit 0) and warns.
  const auto r = run_afm("inspect '" + p + "'");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("    warning: missing metadata: spring constant (force needs it; give --spring-constant)\n"),
            std::string::npos)
      << r.out;
}

TEST_F(BadInput, MissingSensitivityForVolts) {
  const auto p = file("volts.csv", "# afm-curve: 1\n# spring_constant: 0.1 N/m\nsegment,z_nm,deflection_V\n"
                                   "approach,0,0\napproach,1,0\napproach,2,1\n");
  auto c = afm::io::read_all(p)[0];
  try {
    (void)c.force_N(0);
    ADD_FAILURE() << "force_N from volts without a sensitivity did not throw";
  } catch (const afm::MissingMetadata& e) {
    EXPECT_EQ(std::string(e.what()), p + ": missing metadata: sensitivity (give it with --sensitivity)");
  }
  const auto r = run_afm("inspect '" + p + "'");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("warning: missing metadata: sensitivity (deflection is in volts; give --sensitivity)"),
            std::string::npos);
}

TEST_F(BadInput, BinaryGarbageToATextReader) {
  std::mt19937 rng(12345);
  std::string bytes(4096, '\0');
  for (auto& b : bytes) b = static_cast<char>(rng() & 0xff);
  bytes[0] = 'x';  // not a gzip magic
  const std::size_t nul = bytes.find('\0');
  ASSERT_NE(nul, std::string::npos);
  const auto p = file("garbage.bin", bytes);
  expect_error(p, "byte " + std::to_string(nul) + ": native reader: binary data (NUL byte); expected a text file",
               "--format native");
  expect_error(p, "byte " + std::to_string(nul) + ": JPK text reader: binary data (NUL byte); expected a text file",
               "--format jpk-text");
  // Detected, it matches no reader.
  const auto r = run_afm("inspect '" + p + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "afm: " + p + ": format not recognised (no reader matched its content; use --format "
                   "to force one, or --columns for a generic table)\n");
}

TEST_F(BadInput, Directory) {
  const auto d = (dir_ / "folder").string();
  fs::create_directories(d);
  expect_error(d, "is a directory, not a curve file (give the files in it)");
  expect_error(d, "is a directory, not a curve file", "--format native");
}

TEST_F(BadInput, NonexistentPath) {
  expect_error((dir_ / "no-such-file.csv").string(), "cannot open: no such file");
}

TEST_F(BadInput, UnreadablePath) {
  const auto p = file("locked.csv", kHead + "approach,0,0\napproach,1,0\napproach,2,1\n");
  fs::permissions(p, fs::perms::none);
  if (geteuid() == 0) {
    GTEST_SKIP() << "running as root, which reads a chmod 000 file anyway: the unreadable-file "
                    "case cannot be produced here (the nonexistent-path case is tested)";
  }
  expect_error(p, "cannot open: Permission denied");
}

TEST_F(BadInput, BatchWithOneGoodAndOneBadFileIsAPartialBatch) {
  const auto good = file("good.csv", kHead + "approach,0,0\napproach,1,0\napproach,2,1\n"
                                             "retract,2,1\nretract,1,0\nretract,0,0\n");
  const auto bad = file("bad.csv", kHead + "approach,0,0\napproach,1,x\n");
  const auto r = run_afm("inspect '" + good + "' '" + bad + "'");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(r.err, "afm: " + bad + ": line 5, column 3: column 'deflection_nm': expected a number, found 'x'\n");
  EXPECT_NE(r.out.find(good + "\n  format: native\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("    segment 0 approach (approach): 3 points, z 0 .. 0.002 um"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("    segment 1 retract (retract): 3 points"), std::string::npos) << r.out;
  // The JSON output still has the good file's curve and lists the bad one in errors.
  const auto j = run_afm("inspect --json '" + good + "' '" + bad + "'");
  EXPECT_EQ(j.exit_code, 3);
  EXPECT_NE(j.out.find("\"points\": 3"), std::string::npos);
  EXPECT_NE(j.out.find("\"file\": \"" + bad + "\""), std::string::npos);
  // Only bad files: exit 2.
  EXPECT_EQ(run_afm("inspect '" + bad + "'").exit_code, 2);
}

TEST_F(BadInput, UnknownTableWithoutColumnsAsksForColumns) {
  const auto p = file("table.csv", "z,d\n0,1\n1,2\n2,3\n1,2\n0,1\n");
  expect_error(p, "not a known instrument format; it looks like a delimited table: map its columns "
                  "with --columns (e.g. --columns z:nm,deflection:V, or name:quantity:unit to map by "
                  "header name)");
}

TEST_F(BadInput, JpkTextUnknownUnitAndCountMismatch) {
  const std::string head = "# TEXT EXPORT\n#\n# segmentIndex: 0\n# segment: extend\n# columns: height vDeflection\n";
  expect_error(file("u.txt", head + "# units: furlong N\n#\n1 2\n2 3\n3 4\n"),
               "line 6, column 1: JPK text reader: column 'height': unknown unit 'furlong' (unit "
               "symbol 'furlong' not known; expected e.g. m, nm, N, nN, V, s, N/m, nm/V, J, Pa)");
  expect_error(file("c.txt", head + "# units: m N s\n#\n1 2\n2 3\n3 4\n"),
               "line 6: JPK text reader: '# units:' lists 3 entries for 2 columns");
  expect_error(file("n.txt", head + "# units: m N\n#\n1 2\n2 x\n3 4\n"),
               "line 9, column 2: column 'vDeflection': expected a number, found 'x'");
  expect_error(file("t.txt", head + "# units: m N\n#\n1 2\n2 3\n3"),
               "line 10: JPK text reader: expected 2 cells, found 1 (truncated last row?)");
}

TEST(Help, ExitCodesAreDocumented) {
  for (const char* args : {"--help", "inspect --help", "convert --help"}) {
    const auto r = run_afm(args);
    EXPECT_EQ(r.exit_code, 0) << args;
    EXPECT_NE(r.out.find("Exit codes: 0 ok; 1 usage error (bad option or value); 2 input error (no "
                         "file could be used); 3 partial batch"),
              std::string::npos)
        << args << ": " << r.out;
  }
}

// ---------------------------------------------------------------------------------------
// Other commands with broken inputs (second round of checks).

// An empty line-scan file said "need at least 3 points, found 0"; a short last row had
// no hint that the file was cut. Both now say what they are.
TEST_F(BadInput, FrictionLoopEmptyAndTruncatedLineScans) {
  auto expect_loop_error = [&](const std::string& name, const std::string& text, const std::string& message) {
    const auto p = file(name, text);
    const auto r = run_afm("friction loop '" + p + "'");
    EXPECT_EQ(r.exit_code, 2) << name;
    EXPECT_EQ(r.err, "afm: " + p + ": " + message + "\n");
  };
  const std::string empty = "friction line-scan reader: empty file (expected [position,] trace, retrace columns)";
  expect_loop_error("loop_empty.csv", "", empty);
  expect_loop_error("loop_blank.csv", "\n  \n", empty);
  expect_loop_error("loop_trunc.csv", "trace_V,retrace_V\n0.1,-0.1\n0.1,-0.1\n0.1\n",
                    "line 4: friction line-scan reader: expected 2 cells, found 1 (truncated last row?)");
  expect_loop_error("loop_nan.csv", "trace_V,retrace_V\n0.1,-0.1\nnan,-0.1\n0.2,-0.1\n",
                    "line 3, column 1: column 'trace_V': non-finite value 'nan' (NaN and infinity are not accepted)");
}

// A folder of mixed good and bad files given to afm pulloff (shell glob): the good curves
// give their result, every bad one is named with its reason, exit 3; the folder itself is
// refused with a hint.
TEST_F(BadInput, PulloffOverAFolderOfMixedFiles) {
  // A shipped campaign curve (data/thesis-campaign) is the good one.
  const std::string good = (afm::test::source_dir() / "data" / "thesis-campaign" / "GGBFS_001.csv.gz").string();
  const auto empty = file("mixed/empty.csv", "");
  const auto nan = file("mixed/nan.csv", kHead + "approach,0,0\napproach,1,nan\napproach,2,1\n");
  const auto unit = file("mixed/unit.csv", "# afm-curve: 1\nsegment,z_furlong,deflection_nm\napproach,0,0\n");
  const auto gz = file("mixed/cut.csv.gz", std::string("\x1f\x8b\x08\x00\x00\x00\x00\x00\x00\x03", 10) + "abc");
  fs::create_directories(dir_ / "mixed" / "sub");
  const auto r = run_afm("pulloff '" + good + "' '" + empty + "' '" + nan + "' '" + unit + "' '" + gz + "' '" +
                         (dir_ / "mixed" / "sub").string() + "'");
  EXPECT_EQ(r.exit_code, 3) << r.out << r.err;
  EXPECT_NE(r.err.find(empty + ": empty file\n"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(nan + ": line 5, column 3: column 'deflection_nm': non-finite value 'nan'"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find(unit + ": line 2, column 2: column 'z_furlong': unknown unit 'furlong'"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find(gz + ": byte "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("gzip: compressed data truncated or corrupt"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("sub: is a directory, not a curve file (give the files in it)"), std::string::npos) << r.err;
  // No NaN anywhere in the printed result.
  EXPECT_EQ(r.out.find("nan"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("GGBFS: n = 1"), std::string::npos) << r.out;
  EXPECT_EQ(run_afm("pulloff '" + empty + "' '" + nan + "'").exit_code, 2);
}
