// Issue 21, a new user's path: docs/walkthrough.md's `afm` commands (set-up aside), run in
// order as the page gives them, from a folder laid out as the repository (data/, and
// ../shared beside it). Each must exit 0, and no line it writes may confuse a newcomer:
// internal words (a source file name, an issue number, "contract"), MISMATCH outside the
// verdict legend, a raw "(none)" group, a NaN or an infinity.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "test_support.hpp"

namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

// The `afm` lines of the page's bash blocks.
std::vector<std::string> walkthrough_commands() {
  std::istringstream in(slurp(afm::test::source_dir() / "docs/walkthrough.md"));
  std::vector<std::string> out;
  std::string line;
  bool block = false;
  while (std::getline(in, line)) {
    if (line.rfind("```", 0) == 0) {
      block = line == "```bash";
      continue;
    }
    if (block && line.rfind("afm ", 0) == 0) out.push_back(line.substr(4));
  }
  return out;
}

// What a newcomer could not act on, in one line of output ("" when the line is fine).
std::string confusing(const std::string& line) {
  static const std::regex internal(
      R"((\.cpp|\.hpp|\bissue \d|\bcontract\b|std::|\bassert|\bTODO\b|\binternal error\b|what\(\)))");
  static const std::regex not_a_number(R"((^|[^A-Za-z])(nan|NaN|-?inf)([^A-Za-z]|$))");
  if (std::regex_search(line, internal)) return "an internal word";
  if (line.find("MISMATCH") != std::string::npos && line.rfind("Verdict per cell:", 0) != 0)
    return "MISMATCH outside the verdict legend";
  if (line.find("(none)") != std::string::npos) return "a raw (none)";
  if (std::regex_search(line, not_a_number)) return "a NaN or infinity";
  return {};
}

}  // namespace

TEST(Walkthrough, EveryCommandRunsWithoutAConfusingLine) {
  const auto commands = walkthrough_commands();
  ASSERT_GE(commands.size(), 10u) << "docs/walkthrough.md lost its commands";
  // The folder a user works in: data/ of the repository, ../shared beside it.
  const fs::path root = afm::test::temp_dir("walkthrough");
  const fs::path repo = root / "repo";
  fs::create_directories(repo);
  fs::create_directory_symlink(afm::test::source_dir() / "data", repo / "data");
  fs::create_directory_symlink(afm::test::shared_dir(), root / "shared");
  const char* bin = std::getenv("AFM_BIN");
  const std::string exe = bin != nullptr ? bin : std::string(AFM_BINARY_DIR) + "/bin/afm";
  for (const auto& c : commands) {
    // "afm ... > FILE" keeps its redirect; the output read back is FILE's.
    std::string args = c;
    fs::path out = root / "out.txt";
    if (const auto gt = c.find(" > "); gt != std::string::npos) {
      args = c.substr(0, gt);
      out = repo / c.substr(gt + 3);
    }
    const fs::path err = root / "err.txt";
    const std::string cmd = "cd '" + repo.string() + "' && '" + exe + "' " + args + " >'" + out.string() + "' 2>'" +
                            err.string() + "' </dev/null";
    const int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "afm " << c << "\n" << slurp(err);
    for (const auto& [name, text] : {std::pair{"stderr", slurp(err)}, std::pair{"stdout", slurp(out)}}) {
      if (out.extension() == ".json" && std::string(name) == "stdout") continue;  // data, not prose
      std::istringstream lines(text);
      std::string line;
      while (std::getline(lines, line)) {
        const std::string why = confusing(line);
        EXPECT_EQ(why, "") << "afm " << c << " (" << name << "): " << line;
      }
    }
  }
  EXPECT_TRUE(fs::exists(repo / "map.png"));
  EXPECT_TRUE(fs::exists(repo / "pc.html"));
  fs::remove_all(root);
}
