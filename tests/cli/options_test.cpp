// Option values a person would reject (issue 16, item 7): every option has a physical
// range; a value outside it, an empty value or a non-finite one is a usage error (exit 1)
// whose message names the option and the range, never an internal field, never blamed on
// the data, never a non-finite number printed as a result.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "test_support.hpp"

namespace fs = std::filesystem;
using afm::test::run_afm;

namespace {

std::string q(const fs::path& p) {
  std::string s = "'";
  s += p.string();
  s += "'";
  return s;
}
std::string sample() { return q(afm::test::source_dir() / "data" / "samples" / "silica-sample.csv"); }
std::string setpoint() { return q(afm::test::source_dir() / "data" / "friction" / "pc_pc_dry_air.csv"); }

const std::string kHamaker = "hamaker --deflection 10nm --spring-constant 0.4N/m --tip-radius 20nm --no-mc";
const std::string kTabor = "tabor --hamaker 12.8e-20J --tip-radius 35nm --E1 70.7GPa --nu1 0.17 --E2 280GPa --nu2 0.27";

// Exit 1, the option named, the word "range" (or "empty"), no internal struct::field name.
void expect_usage_error(const std::string& args, const std::string& flag, const std::string& word = "outside the range") {
  const auto r = run_afm(args);
  EXPECT_EQ(r.exit_code, 1) << args << "\n" << r.err;
  EXPECT_NE(r.err.find(flag), std::string::npos) << args << "\n" << r.err;
  EXPECT_NE(r.err.find(word), std::string::npos) << args << "\n" << r.err;
  EXPECT_EQ(r.err.find("::"), std::string::npos) << args << "\n" << r.err;
  EXPECT_EQ(r.out.find("validated"), std::string::npos) << args << "\n" << r.out;
}

}  // namespace

// The baselines of the sweep run: the rejections below are the option's, not the command's.
TEST(OptionRanges, TheBaseCommandsRun) {
  for (const auto& c : {kHamaker, kTabor, "friction setpoint " + setpoint(), "pulloff " + sample(),
                        std::string("asperity --radii 30nm,40nm")}) {
    const auto r = run_afm(c);
    EXPECT_EQ(r.exit_code, 0) << c << "\n" << r.err;
  }
}

TEST(OptionRanges, TheIssueExamplesAreUsageErrorsNamingTheOption) {
  // Was: c = inf, "0.00 +- 0.00" and "GUM validated".
  expect_usage_error("hamaker --deflection 10nm --spring-constant 0.4N/m --tip-radius 1e308nm", "--tip-radius: 1e308nm is outside the range > 100 pm .. 1 mm (a tip radius)");
  // Was: a 1 m deflection taken as given.
  expect_usage_error("hamaker --deflection 1e9nm --spring-constant 0.4N/m --tip-radius 20nm --no-mc",
                     "--deflection: 1e9nm is outside the range > 0 m .. 100 um (a pull-off deflection)");
  expect_usage_error("friction setpoint " + setpoint() + " --cantilever-length 1e308um", "--cantilever-length");
  // Was: silently ignored.
  expect_usage_error("pulloff " + sample() + " --spring-constant ''", "--spring-constant: empty value", "empty");
  // Was: "HamakerRequest::deflection_m" / "ElasticPair::nu1".
  expect_usage_error("hamaker --deflection -5nm --spring-constant 0.4N/m --tip-radius 20nm --no-mc", "--deflection");
  expect_usage_error(kTabor + " --nu1 0.7", "--nu1: 0.7 is outside the range > -1 .. < 0.5 (a Poisson ratio)");
  expect_usage_error("tabor --hamaker 12.8e-20J --tip-radius 35nm --E1 70.7GPa --nu1 0.17 --E2 280GPa --nu2 -3",
                     "--nu2");
  // Was: exit 2, blamed on the data file.
  expect_usage_error("friction setpoint " + setpoint() + " --z-sensitivity -5nm/V",
                     "--z-sensitivity: -5nm/V is outside the range > 1 pm/V .. 1 mm/V");
}

TEST(OptionRanges, ABoundaryValueIsAcceptedAndJustPastItIsNot) {
  // --deflection: (0, 100 um]. 100 um is accepted (the result may be odd, the value is legal).
  EXPECT_EQ(run_afm("hamaker --deflection 100um --spring-constant 0.4N/m --tip-radius 20nm --no-mc").exit_code, 0);
  expect_usage_error("hamaker --deflection 100.1um --spring-constant 0.4N/m --tip-radius 20nm --no-mc", "--deflection");
  // --humidity [0, 1], a plain number checked while the command line is parsed.
  EXPECT_EQ(run_afm("simulate -o " + q(afm::test::temp_dir("hum") / "s.csv") + " --humidity 1").exit_code, 0);
}

// One out-of-range value per option family, over the commands that take them.
TEST(OptionRanges, ASweepOverTheCommands) {
  const auto dir = afm::test::temp_dir("ranges");
  const std::string out = q(dir / "x.csv");
  struct Case {
    std::string args, flag;
  };
  const std::vector<Case> cases = {
      {"pulloff " + sample() + " --spring-constant 1e9N/m", "--spring-constant"},
      {"pulloff " + sample() + " --spring-constant -1N/m", "--spring-constant"},
      {"pulloff " + sample() + " --sensitivity 1m/V", "--sensitivity"},
      {"pulloff " + sample() + " --tip-radius 0nm", "--tip-radius"},
      {"inspect " + sample() + " --tip-radius 2m", "--tip-radius"},
      {"convert " + sample() + " -o " + out + " --sensitivity 0nm/V", "--sensitivity"},
      {kHamaker + " --deflection-u 1m", "--deflection-u"},
      {"hamaker --force 1N --tip-radius 20nm --no-mc", "--force"},
      {kHamaker + " --spring-constant-u 1e9N/m", "--spring-constant-u"},
      {kHamaker + " --d0 1um", "--d0"},
      {kHamaker + " --mc-draws 5", "--mc-draws"},
      {"tabor --hamaker 12.8e-20J --tip-radius 35nm --E1 -70GPa --nu1 0.17 --E2 280GPa --nu2 0.27", "--E1"},
      {"tabor --hamaker 1e-10J --tip-radius 35nm --E1 70.7GPa --nu1 0.17 --E2 280GPa --nu2 0.27", "--hamaker"},
      {"asperity --radii 30nm,1km", "--radii"},
      {"friction setpoint " + setpoint() + " --spring-constant 0N/m", "--spring-constant"},
      {"friction setpoint " + setpoint() + " --tip-height 1m", "--tip-height"},
      {"friction setpoint " + setpoint() + " --cantilever-angle 100deg", "--cantilever-angle"},
      {"simulate -o " + out + " --humidity 2", "--humidity"},
      {"simulate -o " + out + " --ph 15", "--ph"},
      {"friction generate setpoint --mu -1", "--mu"},
      {"friction generate load --noise 1N", "--noise"},
      {"simulate -o " + out + " --speed 1e12", "--speed"},
      {"simulate -o " + out + " --tip-radius 1e20", "--tip-radius"},
      {"simulate -o " + out + " --noise 1m", "--noise"},
      {"simulate -o " + out + " --points 3", "--points"},
      {"dem pulloff --speed 0", "--speed"},
      {"dem pulloff --time-step 1s", "--time-step"},
      {"dem convergence --speed 200 --stiffness 0.31,-5", "--stiffness"},
      {"plot curve " + sample() + " -o " + q(dir / "c.svg") + " --width 1", "--width"},
      {"table hamaker --input x.json --digits 99", "--digits"},
  };
  for (const auto& c : cases) expect_usage_error(c.args, c.flag);
  fs::remove_all(dir);
}

TEST(OptionRanges, EmptyValuesAreUsageErrors) {
  for (const std::string& c : {kHamaker + " --tip-radius ''", "pulloff " + sample() + " --format ''",
                               "pulloff " + sample() + " --group-by ''", kTabor + " --E2 ''",
                               "friction setpoint " + setpoint() + " --z-sensitivity ''"}) {
    const auto r = run_afm(c);
    EXPECT_EQ(r.exit_code, 1) << c << "\n" << r.err;
    EXPECT_NE(r.err.find("empty value"), std::string::npos) << c << "\n" << r.err;
  }
}
