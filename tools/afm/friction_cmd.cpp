// afm friction setpoint|loop|wedge|load|macro|compare|table|generate: friction from
// Ruan-Bhushan set-point series, lateral loops, load dependence and direct shear, and the
// thesis-style tables (docs/friction.md). One file per subcommand (friction_<name>_cmd.cpp);
// the flags and helpers they share are in friction_cli.hpp.
#include "cli_common.hpp"
#include "commands.hpp"
#include "friction_cli.hpp"

namespace afm::cli {

void setup_friction(CLI::App& app) {
  auto* fr_app = app.add_subcommand("friction", "Friction: set-point method, loops, load fits, direct shear, tables");
  fr_app->require_subcommand(1);
  fr_app->footer(kExitCodesHelp);
  friction_cli::add_setpoint_cmd(fr_app);
  friction_cli::add_loop_cmd(fr_app);
  friction_cli::add_wedge_cmd(fr_app);
  friction_cli::add_load_cmd(fr_app);
  friction_cli::add_macro_cmd(fr_app);
  friction_cli::add_compare_cmd(fr_app);
  friction_cli::add_table_cmd(fr_app);
  friction_cli::add_generate_cmd(fr_app);
}

}  // namespace afm::cli
