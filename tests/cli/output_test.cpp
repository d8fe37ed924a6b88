// Output errors and complete outputs (issue 16, items 5 and 6): every command whose stdout
// is /dev/full (ENOSPC on the final flush) or closed (EBADF) exits 4 "cannot write output"
// with the system's reason; output files are replaced only when complete; a missing
// folder is exit 4 naming it; a force map converts to numbered files whatever the count of
// good points.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "test_support.hpp"

namespace fs = std::filesystem;
using afm::test::run_afm;

namespace {

std::string afm_bin() {
  const char* bin = std::getenv("AFM_BIN");
  return bin != nullptr ? bin : std::string(AFM_BINARY_DIR) + "/bin/afm";
}

std::string q(const fs::path& p) {
  std::string s = "'";
  s += p.string();
  s += "'";
  return s;
}
std::string sample() { return q(afm::test::source_dir() / "data" / "samples" / "silica-sample.csv"); }
std::string friction_data(const char* f) { return q(afm::test::source_dir() / "data" / "friction" / f); }

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// Runs afm with `stdout_redirect` ("> /dev/full", ">&-") in place of the capture of stdout.
afm::test::CommandResult run_with_stdout(const std::string& args, const std::string& stdout_redirect,
                                         const std::string& prefix = "") {
  const auto dir = afm::test::temp_dir("out-run");
  const auto err = dir / "err.txt";
  const std::string cmd = prefix + "'" + afm_bin() + "' " + args + " " + stdout_redirect + " 2>" + q(err) + " </dev/null";
  const int status = std::system(("sh -c \"" + cmd + "\"").c_str());
  afm::test::CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = slurp(err);
  fs::remove_all(dir);
  return r;
}

// Files of `dir` whose name holds the temporary marker of output.cpp.
int temporary_files(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".afm-tmp-") != std::string::npos) ++n;
  return n;
}

}  // namespace

// One command of each kind of output: JSON, CSV, text, tables, help.
TEST(OutputErrors, EveryCommandKindExitsFourOnAFullStdout) {
  const auto dir = afm::test::temp_dir("devfull");
  const auto sim = dir / "sim.csv";
  const std::vector<std::string> commands = {
      "pulloff " + sample() + " --json",
      "pulloff " + sample() + " --csv",
      "pulloff " + sample(),
      "inspect " + sample(),
      "inspect " + sample() + " --json",
      "hamaker --deflection 10nm --spring-constant 0.4N/m --tip-radius 20nm --no-mc",
      "hamaker --deflection 10nm --spring-constant 0.4N/m --tip-radius 20nm --json --no-mc",
      "tabor --hamaker 12.8e-20J --tip-radius 35nm --E1 70.7GPa --nu1 0.17 --E2 280GPa --nu2 0.27",
      "asperity --radii 30nm,40nm --radii-u 3nm,4nm --json",
      "friction setpoint " + friction_data("pc_pc_dry_air.csv") + " --json",
      "friction setpoint " + friction_data("pc_pc_dry_air.csv"),
      "friction generate setpoint",
      "simulate -o " + q(sim) + " --json",
      "convert " + sample() + " -o " + q(dir / "c.csv"),
      "--help",
  };
  for (const auto& c : commands) {
    // The same command with a working stdout succeeds: the exit 4 below is the output's.
    const auto ok = run_afm(c);
    ASSERT_EQ(ok.exit_code, 0) << c << ": " << ok.err;
    ASSERT_FALSE(ok.out.empty()) << c;
    const auto r = run_with_stdout(c, ">/dev/full");
    EXPECT_EQ(r.exit_code, 4) << c << ": " << r.err;
    EXPECT_NE(r.err.find("afm: cannot write output (stdout): No space left on device"), std::string::npos)
        << c << ": " << r.err;
  }
  // A closed stdout: the reason is the bad descriptor.
  const auto closed = run_with_stdout("pulloff " + sample() + " --json", ">&-");
  EXPECT_EQ(closed.exit_code, 4) << closed.err;
  EXPECT_NE(closed.err.find("cannot write output (stdout): Bad file descriptor"), std::string::npos) << closed.err;
  fs::remove_all(dir);
}

// A usage error stays exit 1 with a working stdout, and the output error wins over a
// partial batch (the good file's result was lost too).
TEST(OutputErrors, OutputErrorWinsOverAPartialBatch) {
  const auto dir = afm::test::temp_dir("devfull-batch");
  afm::test::write_file(dir / "bad.csv", "# afm-curve: 1\nsegment,z_nm,deflection_nm\napproach,1,x\n");
  const std::string c = "pulloff " + sample() + " " + q(dir / "bad.csv") + " --json";
  EXPECT_EQ(run_afm(c).exit_code, 3);
  EXPECT_EQ(run_with_stdout(c, ">/dev/full").exit_code, 4);
  fs::remove_all(dir);
}

// A file write that fails midway (the file-size limit: EFBIG) is exit 4 with the reason;
// neither the output nor a temporary file is left, and an existing output is untouched.
TEST(OutputFiles, AFailedWriteLeavesTheOldOutput) {
  const auto dir = afm::test::temp_dir("efbig");
  const auto out = dir / "big.csv";
  afm::test::write_file(out, "old content\n");
  // ulimit -f counts 512-byte blocks in dash; a 2 kB limit is far below the converted curve.
  const auto r = run_with_stdout("convert " + sample() + " -o " + q(out), ">/dev/null", "trap '' XFSZ; ulimit -f 4; ");
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_NE(r.err.find("cannot write output " + out.string() + ": File too large"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(out), "old content\n");
  EXPECT_EQ(temporary_files(dir), 0);
  fs::remove_all(dir);
}

TEST(OutputFiles, ReportOfBadInputLeavesAnExistingReportUntouched) {
  const auto dir = afm::test::temp_dir("report-bad");
  afm::test::write_file(dir / "bad.csv", "not a curve\n");
  const auto html = dir / "r.html";
  afm::test::write_file(html, "<p>the previous report</p>\n");
  const auto r = run_afm("report " + q(dir / "bad.csv") + " -o " + q(html));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("bad.csv"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(html), "<p>the previous report</p>\n");
  EXPECT_EQ(temporary_files(dir), 0);
  fs::remove_all(dir);
}

TEST(OutputFiles, AMissingFolderIsAnOutputErrorNamingIt) {
  const auto dir = afm::test::temp_dir("nofolder");
  const auto missing = dir / "no" / "such";
  struct Case {
    std::string args;
    fs::path out;
  };
  const std::vector<Case> cases = {
      {"report " + sample() + " -o " + q(missing / "r.html"), missing / "r.html"},
      {"plot curve " + sample() + " -o " + q(missing / "c.svg"), missing / "c.svg"},
      {"convert " + sample() + " -o " + q(missing / "c.csv"), missing / "c.csv"},
      {"simulate -o " + q(missing / "s.csv"), missing / "s.csv"},
      {"friction generate setpoint --out " + q(missing / "f.csv"), missing / "f.csv"},
  };
  for (const auto& c : cases) {
    const auto r = run_afm(c.args);
    EXPECT_EQ(r.exit_code, 4) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find("cannot write output " + c.out.string() + ": folder '" + missing.string() + "' does not exist"),
              std::string::npos)
        << c.args << ": " << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "no")) << "afm created a folder";
  fs::remove_all(dir);
}

TEST(OutputFiles, ASuccessfulWriteReplacesTheFileAndLeavesNoTemporary) {
  const auto dir = afm::test::temp_dir("replace");
  const auto out = dir / "c.csv";
  afm::test::write_file(out, "old\n");
  const auto r = run_afm("convert " + sample() + " -o " + q(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(slurp(out).rfind("# afm-curve: 1\n", 0), 0u);
  EXPECT_EQ(temporary_files(dir), 0);
  fs::remove_all(dir);
}
