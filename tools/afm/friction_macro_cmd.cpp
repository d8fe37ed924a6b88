// afm friction macro: macro-scale mu from direct shear (docs/friction.md). Registered by setup_friction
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

struct MacroCmd {
  std::vector<std::string> files;
  bool json = false;
};

int run_macro(const MacroCmd& o) {
  std::vector<FileError> errors;
  nlohmann::json results = nlohmann::json::array();
  std::size_t ok = 0;
  for (const auto& file : o.files) {
    try {
      const auto r = fr::analyze_direct_shear(fr::read_direct_shear(file));
      if (o.json) {
        results.push_back({{"file", to_valid_utf8(file)}, {"mu", r.mu}, {"u95", r.u95}, {"cohesion_Pa", r.cohesion_Pa},
                           {"cohesion_u95_Pa", r.cohesion_u95_Pa}, {"points", r.n}, {"loads", r.loads},
                           {"r_squared", r.r_squared}});
      } else {
        fmt::print("{}\n  mu = {:.4f} ± {:.4f} (95 %), cohesion {:.4g} ± {:.2g} kPa, {} points at {} normal stresses, R^2 {:.4f}\n",
                   file, r.mu, r.u95, r.cohesion_Pa / 1e3, r.cohesion_u95_Pa / 1e3, r.n, r.loads, r.r_squared);
      }
      ++ok;
    } catch (const Error& e) {
      errors.push_back({file, e.what()});
    }
  }
  if (o.json) std::cout << (o.files.size() == 1 && ok == 1 ? results[0] : nlohmann::json{{"results", results}, {"errors", errors_json(errors)}}).dump(2) << "\n";
  report_errors(errors);
  return batch_exit_code(ok, errors);
}

}  // namespace

void add_macro_cmd(CLI::App* fr_app) {
  auto o = std::make_shared<MacroCmd>();
  auto* sub = fr_app->add_subcommand("macro", "Macro-scale mu from direct shear (thesis eq. 4.6)");
  sub->add_option("files", o->files, "Tables with normal_stress_<unit>, shear_stress_<unit> columns")->required();
  sub->add_flag("--json", o->json, "JSON output");
  set_action(sub, [o] { return run_macro(*o); });
}

}  // namespace afm::cli::friction_cli
