// Issue 21, one option language: the README's table of quantity options (quantity, option,
// unit of its range, what a bare number means, commands) is the CLI's own. The test walks
// every `afm ... --help`, takes each visible option that tools/afm/option_ranges.cpp gives
// a physical dimension, reads the bare-number unit from the help text ("bare: nm"), builds
// the table and compares it with the README's, between the options-table markers. A new
// option, a renamed one or a changed bare unit fails the test until the README says so
// (the expected table is written to options_table.md beside the test, ready to paste).
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "test_support.hpp"

namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

struct Range {
  std::string what, unit;
};

// The quantity options of option_ranges.cpp: {"--flag", d::DIM or kDIM, low, high, "unit", SI, "what", ...}.
std::multimap<std::string, Range> quantity_ranges() {
  const std::string src = slurp(afm::test::source_dir() / "tools/afm/option_ranges.cpp");
  const std::regex row(R"re(\{"(--[A-Za-z0-9-]+)", (d::[a-z]+|k[A-Za-z]+), [^"]*"([^"]*)", [^,]+, "([^"]*)")re");
  std::multimap<std::string, Range> out;
  for (auto it = std::sregex_iterator(src.begin(), src.end(), row); it != std::sregex_iterator(); ++it) {
    if ((*it)[2] == "d::none") continue;
    std::string what = (*it)[4];
    for (const char* article : {"a ", "an "})
      if (what.rfind(article, 0) == 0) what = what.substr(std::string(article).size());
    out.emplace((*it)[1], Range{what, (*it)[3]});
  }
  return out;
}

struct HelpOption {
  std::string flag, type, description;  ///< type: CLI11's TEXT, FLOAT, ... (empty for a flag)
};

// Options and subcommands of one --help text (CLI11's layout: two-space indent, the
// description after the column gap or on the next, deeper indented line).
void parse_help(const std::string& help, std::vector<HelpOption>& options, std::vector<std::string>& subs) {
  std::istringstream in(help);
  std::string line, section;
  HelpOption* last = nullptr;
  const std::regex opt(R"(^  (?:-[A-Za-z],)?(--[A-Za-z0-9-]+)(?:,[^ ]+)?((?: [^ ]+)*?)(?:  +(.*))?$)");
  const std::regex sub(R"(^  ([a-z][a-z-]*)  +.*$)");
  while (std::getline(in, line)) {
    if (line == "Options:" || line == "Subcommands:" || (!line.empty() && line[0] != ' ')) {
      section = line;
      last = nullptr;
      continue;
    }
    std::smatch m;
    if (section == "Options:" && std::regex_match(line, m, opt)) {
      options.push_back({m[1], m[2], m[3]});
      last = &options.back();
    } else if (section == "Options:" && last != nullptr && line.rfind("       ", 0) == 0) {
      last->description += (last->description.empty() ? "" : " ") + line.substr(line.find_first_not_of(' '));
    } else if (section == "Subcommands:" && std::regex_match(line, m, sub)) {
      subs.push_back(m[1]);
    }
  }
}

std::string bare_unit(const std::string& description) {
  std::smatch m;
  if (std::regex_search(description, m, std::regex(R"(bare: ([^;)]+))"))) return m[1];
  return "";
}

struct Row {
  std::string what, unit;
  std::map<std::string, std::set<std::string>> commands_by_bare;  // bare unit -> commands
};

std::string generated_table() {
  const auto ranges = quantity_ranges();
  std::map<std::string, Row> rows;
  std::vector<std::string> todo = {""};
  while (!todo.empty()) {
    const std::string cmd = todo.back();
    todo.pop_back();
    const auto r = afm::test::run_afm(cmd + (cmd.empty() ? "" : " ") + "--help");
    EXPECT_EQ(r.exit_code, 0) << cmd;
    std::vector<HelpOption> options;
    std::vector<std::string> subs;
    parse_help(r.out, options, subs);
    for (const auto& s : subs) todo.push_back(cmd.empty() ? s : cmd + " " + s);
    for (const auto& o : options) {
      // A quantity: an option with a value that is not a file (a flag such as `plot curve
      // --force`, or a file such as `plot friction --load`, shares the name only).
      if (o.type.empty() || std::regex_search(o.description, std::regex(R"(\b(file|table)\b)"))) continue;
      const auto [lo, hi] = ranges.equal_range(o.flag);
      if (lo == hi) continue;
      const std::string bare = bare_unit(o.description);
      auto it = lo;  // of several entries (one name, two quantities), the one of the bare unit
      for (auto j = lo; j != hi; ++j)
        if (!bare.empty() && bare.rfind(j->second.unit, 0) == 0) it = j;
      const std::string key = it->second.what + "\t" + o.flag;
      Row& row = rows[key];
      row.what = it->second.what;
      row.unit = it->second.unit;
      row.commands_by_bare[bare].insert("`" + cmd + "`");
    }
  }
  std::string t = "| quantity | option | unit of its range | a bare number | commands |\n|---|---|---|---|---|\n";
  // Sorted by quantity, then option: the same quantity's spellings sit together.
  for (const auto& [key, row] : rows) {
    const std::string flag = key.substr(key.find('\t') + 1);
    for (const auto& [bare, cmds] : row.commands_by_bare) {
      std::string list;
      for (const auto& c : cmds) list += (list.empty() ? "" : ", ") + c;
      t += "| " + row.what + " | `" + flag + "` | " + (row.unit.empty() ? "-" : row.unit) + " | " +
           (bare.empty() ? "refused (give a unit)" : bare) + " | " + list + " |\n";
    }
  }
  return t;
}

}  // namespace

TEST(OptionsTable, TheReadmeTableIsTheCliOwn) {
  const std::string table = generated_table();
  std::ofstream(fs::current_path() / "options_table.md") << table;
  const std::string readme = slurp(afm::test::source_dir() / "README.md");
  const std::string begin = "<!-- options-table: generated by tests/cli/options_table_test.cpp -->\n";
  const std::string end = "<!-- /options-table -->";
  const auto b = readme.find(begin), e = readme.find(end);
  ASSERT_NE(b, std::string::npos) << "README.md has no options table (markers)";
  ASSERT_NE(e, std::string::npos);
  EXPECT_EQ(readme.substr(b + begin.size(), e - b - begin.size()), table)
      << "README.md's options table differs from the CLI; the CLI's is in " << (fs::current_path() / "options_table.md");
  // Spot checks against the CLI itself (that the parser above reads what it should).
  EXPECT_NE(table.find("| cantilever spring constant | `--spring-constant` | N/m | N/m | `simulate` |"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find("| cantilever spring constant | `--spring-constant` | N/m | refused (give a unit) | "),
            std::string::npos);
  EXPECT_EQ(table.find("`--k`"), std::string::npos) << "hidden aliases are not listed";
}

// The README still starts with the two commands (set-up + main job, tests).
TEST(OptionsTable, ReadmeStartsWithTheTwoCommands) {
  const std::string readme = slurp(afm::test::source_dir() / "README.md");
  const auto first = readme.find("```bash\n");
  ASSERT_NE(first, std::string::npos);
  EXPECT_EQ(readme.substr(first, 31), "```bash\nbash scripts/setup.sh &");
  const auto second = readme.find("```bash\n", first + 8);
  ASSERT_NE(second, std::string::npos);
  EXPECT_EQ(readme.substr(second, 39), "```bash\nbash scripts/setup.sh --test &&");
  EXPECT_LT(second, readme.find("## The `afm` tool"));
}
