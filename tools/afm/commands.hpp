// Every subcommand's set-up function. Each lives in its own <name>_cmd.cpp; main.cpp
// calls them all. Add a command: declare it here, call it in main.cpp, list the file in
// commands.cmake.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace afm::cli {

void setup_inspect(CLI::App& app);
void setup_convert(CLI::App& app);
void setup_plot(CLI::App& app);
void setup_report(CLI::App& app);
void setup_pulloff(CLI::App& app);
void setup_dem(CLI::App& app);
void setup_simulate(CLI::App& app);
void setup_hamaker(CLI::App& app);
void setup_tabor(CLI::App& app);
void setup_asperity(CLI::App& app);
void setup_tip_radius(CLI::App& app);
void setup_table(CLI::App& app);
void setup_reproduce(CLI::App& app);
void setup_friction(CLI::App& app);
/// `afm table friction` and `afm friction table`: the Table A.2-style friction table.
int run_friction_table(const std::vector<std::string>& inputs, const std::string& format, int digits);
void setup_diagnose(CLI::App& app);

}  // namespace afm::cli
