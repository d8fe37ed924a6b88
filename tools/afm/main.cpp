// afm: the libafm command-line tool. Only wiring here; each subcommand is in its own file.
#include <iostream>

#include <CLI/CLI.hpp>

#include "afm/error.hpp"
#include "cli_common.hpp"
#include "commands.hpp"
#include "examples.hpp"
#include "option_ranges.hpp"
#include "output.hpp"

int main(int argc, char** argv) {
  using namespace afm::cli;
  CLI::App app{"afm: AFM force spectroscopy (adhesion, contact mechanics, friction, DEM)"};
  app.footer(kExitCodesHelp);
  app.set_version_flag("--version", std::string("afm ") + AFM_VERSION);
  app.require_subcommand(1);

  setup_inspect(app);
  setup_convert(app);
  setup_plot(app);
  setup_report(app);
  setup_pulloff(app);
  setup_fit(app);
  setup_dem(app);
  setup_simulate(app);
  setup_hamaker(app);
  setup_tabor(app);
  setup_asperity(app);
  setup_tip_radius(app);
  setup_table(app);
  setup_reproduce(app);
  setup_friction(app);
  setup_diagnose(app);
  add_option_checks(app);  // every value option: not empty, dimensionless ones in range
  add_help_examples(app);  // every --help ends with worked examples on the shipped data

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return finish_stdout(rc == 0 ? kOk : kUsage);
  }
  warn_invalid_utf8_arguments(argc, argv);
  // Every command's result goes through finish_stdout(): a failed write to stdout (a full
  // disk, a closed pipe end) is exit 4, whatever the command returned.
  int rc = kOk;
  try {
    rc = run_selected(app);
  } catch (const OutputError& e) {
    std::cerr << "afm: " << e.what() << "\n";
    rc = kOutputError;
  } catch (const afm::InvalidArgument& e) {
    std::cerr << "afm: " << e.what() << "\n";
    rc = kUsage;
  } catch (const afm::Error& e) {
    std::cerr << "afm: " << e.what() << "\n";
    rc = kInputError;
  } catch (const std::exception& e) {
    std::cerr << "afm: internal error: " << e.what() << "\n";
    rc = kInputError;
  }
  return finish_stdout(rc);
}
