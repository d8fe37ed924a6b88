// Issue 21: every `afm ... --help` ends with worked examples on the shipped data, and
// every one of them runs. The test walks the command tree as a user sees it (the
// "Subcommands:" section of each --help), reads each command's "Examples" lines, and runs
// them in order in a fresh folder that has the repository's data/ beside it: exit 0, no
// internal error, and every file an example writes with -o exists and is not empty.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>

#include "test_support.hpp"

namespace fs = std::filesystem;

namespace {

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

/// Names listed under "Subcommands:" in a --help text.
std::vector<std::string> subcommands(const std::string& help) {
  std::vector<std::string> names;
  bool in = false;
  for (const auto& l : lines_of(help)) {
    if (l == "Subcommands:") { in = true; continue; }
    if (!in) continue;
    if (l.rfind("  ", 0) != 0 || l.size() < 3 || l[2] == ' ') break;
    names.push_back(l.substr(2, l.find(' ', 2) - 2));
  }
  return names;
}

/// The "  afm ..." lines after the "Examples" heading, without the leading "afm ".
std::vector<std::string> examples(const std::string& help) {
  std::vector<std::string> out;
  bool in = false;
  for (const auto& l : lines_of(help)) {
    if (l.rfind("Examples", 0) == 0) { in = true; continue; }
    if (in && l.rfind("  afm ", 0) == 0) out.push_back(l.substr(6));
    else if (in && !l.empty()) break;
  }
  return out;
}

/// The path after " -o " or " --output " in an example, or empty.
std::string output_of(const std::string& example) {
  for (const std::string flag : {" -o ", " --output "}) {
    const auto at = example.find(flag);
    if (at == std::string::npos) continue;
    const auto start = at + flag.size();
    return example.substr(start, example.find(' ', start) - start);
  }
  return {};
}

struct Run {
  int exit_code = -1;
  std::string err;
};

Run run_in(const fs::path& dir, const std::string& args) {
  const char* bin = std::getenv("AFM_BIN");
  const std::string exe = bin != nullptr ? bin : std::string(AFM_BINARY_DIR) + "/bin/afm";
  const std::string cmd = "cd '" + dir.string() + "' && ( '" + exe + "' " + args +
                          " ) >/dev/null 2>'" + (dir / "stderr.txt").string() + "' </dev/null";
  const int status = std::system(cmd.c_str());
  Run r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream f(dir / "stderr.txt");
  r.err.assign(std::istreambuf_iterator<char>(f), {});
  return r;
}

void walk(const std::string& path, std::vector<std::string>& paths) {
  paths.push_back(path);
  const auto help = afm::test::run_afm(path + " --help");
  ASSERT_EQ(help.exit_code, 0) << "afm " << path << " --help";
  for (const auto& sub : subcommands(help.out)) walk(path.empty() ? sub : path + " " + sub, paths);
}

}  // namespace

TEST(HelpExamples, EveryCommandEndsItsHelpWithExamplesThatRun) {
  std::vector<std::string> paths;
  walk("", paths);
  ASSERT_GE(paths.size(), 30u);  // afm, 16 commands and their subcommands
  std::size_t ran = 0;
  for (const auto& path : paths) {
    const auto help = afm::test::run_afm(path + " --help");
    const auto ex = examples(help.out);
    EXPECT_GE(ex.size(), 1u) << "afm " << path << " --help has no example";
    EXPECT_LE(ex.size(), 3u) << "afm " << path;
    // The examples are the last thing of the help text.
    const auto last = lines_of(help.out);
    ASSERT_FALSE(last.empty());
    if (!ex.empty()) {
      EXPECT_EQ(last.back(), "  afm " + ex.back()) << "afm " << path;
    }
    const auto dir = afm::test::temp_dir("help-examples");
    fs::create_directory_symlink(afm::test::source_dir() / "data", dir / "data");
    for (const auto& e : ex) {
      const auto r = run_in(dir, e);
      ++ran;
      EXPECT_EQ(r.exit_code, 0) << "afm " << e << "\n" << r.err;
      EXPECT_EQ(r.err.find("internal error"), std::string::npos) << "afm " << e << "\n" << r.err;
      const auto out = output_of(e);
      if (!out.empty()) {
        EXPECT_TRUE(fs::exists(dir / out) && fs::file_size(dir / out) > 0) << "afm " << e << ": no " << out;
      }
    }
    fs::remove_all(dir);
  }
  EXPECT_GE(ran, paths.size());
}
