// afm friction compare: micro- vs macro-scale friction per material (docs/friction.md). Registered by setup_friction
// (friction_cmd.cpp); shared flags and helpers in friction_cli.hpp.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "afm/error.hpp"
#include "afm/friction.hpp"
#include "afm/units.hpp"
#include "afm/utf8.hpp"
#include "cli_common.hpp"
#include "commands.hpp"
#include "friction_cli.hpp"
#include "option_ranges.hpp"
#include "output.hpp"

namespace afm::cli::friction_cli {

namespace {

namespace fr = afm::friction;
namespace ud = afm::units::dim;

struct CompareCmd {
  std::vector<std::string> micro;
  std::string macro, environment = "dry_air", materials;
  std::vector<std::string> aliases;
  bool json = false;
};

// One name inside the other, ignoring case ("FA" in "CFA").
bool names_overlap(const std::string& a, const std::string& b) {
  auto eq = [](char x, char y) { return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y)); };
  const auto& [shortn, longn] = a.size() <= b.size() ? std::tie(a, b) : std::tie(b, a);
  return !std::ranges::search(longn, shortn, eq).empty();
}

// For each macro material with no micro record, the --alias that would match it: a micro
// material of the environment that no macro row names and that contains the macro name or
// is contained in it; else the list of such micro materials.
std::vector<std::string> alias_suggestions(const fr::Comparison& c, const std::vector<fr::FrictionRecord>& micro) {
  std::vector<std::string> loose;  // micro materials without a macro row
  for (const auto& r : micro) {
    if (r.environment != c.environment) continue;
    for (const auto* name : {&r.probe, &r.sample}) {
      const bool has_macro = std::ranges::any_of(c.materials, [&](const auto& m) { return m.material == *name; });
      if (!has_macro && std::ranges::find(loose, *name) == loose.end()) loose.push_back(*name);
    }
  }
  std::vector<std::string> notes;
  for (const auto& m : c.materials) {
    if (!m.macro || m.micro_pairs > 0) continue;
    std::vector<std::string> hits;
    std::ranges::copy_if(loose, std::back_inserter(hits), [&](const auto& n) { return names_overlap(n, m.material); });
    if (!hits.empty()) {
      std::string note = fmt::format("'{}' has no micro record; --alias {}={} would match the micro material '{}'",
                                     m.material, m.material, hits.front(), hits.front());
      if (hits.size() > 1)
        note += fmt::format(" (also named like it: {})", fmt::join(hits.begin() + 1, hits.end(), ", "));
      notes.push_back(note);
    } else if (!loose.empty()) {
      notes.push_back(fmt::format("'{}' has no micro record; micro materials without a macro row: {} "
                                  "(--alias MACRO=MICRO pairs them)", m.material, fmt::join(loose, ", ")));
    }
  }
  return notes;
}

int run_compare(const CompareCmd& o) {
  std::vector<fr::FrictionRecord> micro;
  for (const auto& f : o.micro) {
    auto r = read_records(f);
    micro.insert(micro.end(), r.begin(), r.end());
  }
  if (!o.materials.empty()) {
    const auto keep = split_list(o.materials);
    auto in = [&](const std::string& m) { return std::find(keep.begin(), keep.end(), m) != keep.end(); };
    std::erase_if(micro, [&](const fr::FrictionRecord& r) { return !(in(r.probe) && in(r.sample)); });
  }
  std::vector<std::pair<std::string, std::string>> al;
  for (const auto& a : o.aliases) {
    const auto eq = a.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == a.size())
      throw InvalidArgument("--alias: expected MACRO=MICRO (e.g. FA=CFA), found '" + a + "'");
    al.emplace_back(a.substr(0, eq), a.substr(eq + 1));
  }
  const auto macro = fr::read_macro_table_csv(o.macro);
  const auto c = fr::compare_micro_macro(micro, macro, o.environment, al);
  const auto notes = alias_suggestions(c, micro);
  if (o.json) {
    nlohmann::json j;
    j["environment"] = c.environment;
    j["micro_range"] = {c.micro_min, c.micro_max};
    j["macro_range"] = {c.macro_min, c.macro_max};
    j["orders_of_magnitude"] = c.orders_of_magnitude;
    j["materials"] = nlohmann::json::array();
    for (const auto& m : c.materials) {
      j["materials"].push_back({{"material", m.material}, {"micro_self", opt(m.micro_self)},
                                {"micro_min", opt(m.micro_min)}, {"micro_max", opt(m.micro_max)},
                                {"micro_pairs", m.micro_pairs}, {"macro", opt(m.macro)}, {"ratio", opt(m.ratio)}});
    }
    j["notes"] = notes;
    std::cout << j.dump(2) << "\n";
    return kOk;
  }
  for (const auto& n : notes) std::cerr << "afm: note: " << n << "\n";
  auto f3 = [](const std::optional<double>& v) { return v ? fmt::format("{:.3f}", *v) : std::string("-"); };
  fmt::print("micro (AFM, {}) vs macro (direct shear, pure material)\n", c.environment);
  fmt::print("| material | micro self-pair | micro pairs (n) | macro | macro/micro |\n|---|---|---|---|---|\n");
  for (const auto& m : c.materials) {
    const std::string range = m.micro_pairs ? fmt::format("{} .. {} ({})", f3(m.micro_min), f3(m.micro_max), m.micro_pairs) : "-";
    fmt::print("| {} | {} | {} | {} | {} |\n", m.material, f3(m.micro_self), range, f3(m.macro),
               m.ratio ? fmt::format("{:.1f}", *m.ratio) : std::string("-"));
  }
  fmt::print("micro range {:.3f} .. {:.3f}, macro range {:.2f} .. {:.2f}: macro is {:.2f} orders of magnitude above micro (medians)\n",
             c.micro_min, c.micro_max, c.macro_min, c.macro_max, c.orders_of_magnitude);
  return kOk;
}

}  // namespace

void add_compare_cmd(CLI::App* fr_app) {
  auto o = std::make_shared<CompareCmd>();
  auto* sub = fr_app->add_subcommand("compare", "Micro- vs macro-scale friction per material (thesis Fig. 4.18)");
  sub->add_option("--micro", o->micro, "Micro-scale values: Table A.2-style CSV, result JSON or series")->required();
  sub->add_option("--macro", o->macro, "Macro-scale values: Table B.7-style CSV")->required();
  sub->add_option("--environment", o->environment, "Micro-scale environment column (default dry_air)");
  sub->add_option("--alias", o->aliases, "Macro name = micro name, e.g. FA=CFA (repeatable)");
  sub->add_option("--materials", o->materials, "Keep only micro pairs of these materials, e.g. PC,GGBFS,CFA");
  sub->add_flag("--json", o->json, "JSON output");
  set_action(sub, [o] { return run_compare(*o); });
}

}  // namespace afm::cli::friction_cli
