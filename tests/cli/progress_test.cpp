// Issue 21: long work shows progress with an ETA on stderr when it is a terminal, and not
// with -q or when stderr is a file. The terminal is a real pseudo-terminal from script(1);
// the DEM run (about 2x the shipped thesis scenario's steps) lasts longer than the 1 s
// after which the line appears.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include <sys/wait.h>

#include "test_support.hpp"

namespace {

std::string afm_exe() {
  const char* bin = std::getenv("AFM_BIN");
  return bin != nullptr ? bin : std::string(AFM_BINARY_DIR) + "/bin/afm";
}

std::string dem_args() {
  return "dem pulloff --config '" + (afm::test::source_dir() / "data/dem/thesis_pc_air.toml").string() +
         "' --time-step 1.25ns";
}

/// What the terminal shows when `args` runs with stdout to /dev/null and stderr on a pty.
std::string on_a_terminal(const std::string& args) {
  const auto dir = afm::test::temp_dir("progress");
  const auto shown = dir / "terminal.txt";
  std::string inner = "'";  // (not "'" + std::string: GCC 12 -Wrestrict false positive)
  inner.append(afm_exe()).append("' ").append(args).append(" >/dev/null");
  std::string quoted;  // inner command as one single-quoted argument of script -c
  for (char c : inner) {
    if (c == '\'')
      quoted.append("'\\''");
    else
      quoted.push_back(c);
  }
  const std::string cmd = "script -qfec '" + quoted + "' /dev/null > '" + shown.string() + "' </dev/null";
  const int status = std::system(cmd.c_str());
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << cmd;
  std::ifstream f(shown, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

}  // namespace

TEST(Progress, ADemRunShowsARisingBarWithAnEtaOnATerminalAndClearsIt) {
  const std::string text = on_a_terminal(dem_args());
  const std::regex line(R"(\rafm dem pulloff \[[# ]{24}\] +(\d+) %, ETA (\d+ s|\d+ min \d\d s))");
  std::vector<int> percent;
  for (std::sregex_iterator it(text.begin(), text.end(), line), end; it != end; ++it)
    percent.push_back(std::stoi((*it)[1].str()));
  ASSERT_GE(percent.size(), 3u) << text;
  for (std::size_t i = 1; i < percent.size(); ++i) EXPECT_GE(percent[i], percent[i - 1]) << text;
  EXPECT_LE(percent.back(), 100);
  // The line is cleared at the end, so the result that follows starts on a clean line.
  EXPECT_EQ(text.rfind("\r\033[K"), text.size() - 4) << text;
}

TEST(Progress, QuietOrNotATerminalShowsNone) {
  EXPECT_EQ(on_a_terminal(dem_args() + " -q").find("ETA"), std::string::npos);
  const auto r = afm::test::run_afm(dem_args());  // stderr to a file
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("ETA"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << r.err;
}

namespace {
// A simulated sharp tip in water with a double layer (afm simulate): its diagnosis fits
// ~20 candidate forms per step, 2-5 s, so the line (shown after 1 s) appears.
std::string diagnose_curve() {
  const auto file = afm::test::temp_dir("progress_diagnose") / "dl.csv";
  const auto r = afm::test::run_afm(
      "simulate -o '" + file.string() +
      "' --tip-radius 30 --hamaker 2 --spring-constant 0.1 --noise 0.05 --environment water --ionic-strength 0.001 "
      "--double-layer --tip-potential -40 --sample-potential -40 --start-gap 60 --press-travel 30");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return file.string();
}
}  // namespace

TEST(Progress, ADiagnosisShowsItsStageOnATerminalAndNothingWithQuiet) {
  const std::string curve = diagnose_curve();
  // On a quiet machine the diagnosis takes about a second: show the line from the start.
  setenv("AFM_PROGRESS_DELAY_S", "0", 1);
  const std::string text = on_a_terminal("diagnose '" + curve + "' --hamaker 2e-20J");
  unsetenv("AFM_PROGRESS_DELAY_S");
  const std::regex line(R"(\rafm diagnose \[[# ]{24}\] +(\d+) %, ETA [^,]+, [^:]+: step (\d+): ([a-z_]+) \(([a-z_]+)\))");
  std::vector<int> percent;
  for (std::sregex_iterator it(text.begin(), text.end(), line), end; it != end; ++it)
    percent.push_back(std::stoi((*it)[1].str()));
  // Redrawn at most ten times a second, at each stage: a one-second diagnosis draws it a
  // few times.
  ASSERT_GE(percent.size(), 2u) << text;
  for (std::size_t i = 0; i < percent.size(); ++i) {
    EXPECT_LE(percent[i], 100) << text;
    if (i > 0) {
      EXPECT_GE(percent[i], percent[i - 1]) << text;
    }
  }
  EXPECT_EQ(text.rfind("\r\033[K"), text.size() - 4) << text;
  EXPECT_EQ(on_a_terminal("diagnose '" + curve + "' --hamaker 2e-20J -q").find("ETA"), std::string::npos);
  const auto r = afm::test::run_afm("diagnose '" + curve + "' --hamaker 2e-20J");  // stderr to a file
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("ETA"), std::string::npos) << r.err;
}
