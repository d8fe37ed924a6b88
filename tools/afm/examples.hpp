// Worked examples that end every `afm ... --help` (issue 21): one or two command lines per
// command, run from the repository folder on the data shipped in data/. The test
// test_cli_help_examples runs every one of them.
#pragma once

#include <CLI/CLI.hpp>

namespace afm::cli {

/// Appends the examples of every command of the tree (the app itself, its subcommands and
/// theirs) to its help footer. Throws std::logic_error naming a command without examples,
/// so a new command cannot ship without one.
void add_help_examples(CLI::App& app);

}  // namespace afm::cli
