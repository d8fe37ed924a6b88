// Helpers shared by the libafm tests: where the shared data and the built tool are, and
// a way to run the tool and capture what it prints.
#pragma once

#include <filesystem>
#include <string>

namespace afm::test {

/// The shared/ folder (thesis tables, real instrument files); AFM_SHARED_DIR overrides.
std::filesystem::path shared_dir();
/// shared/data/real/<relative>.
std::filesystem::path real_file(const std::string& relative);
/// The project's source folder (for data/ shipped with the project).
std::filesystem::path source_dir();
/// Full path of an executable found on PATH, or empty.
std::filesystem::path find_program(const std::string& name);
/// A fresh temporary folder for one test.
std::filesystem::path temp_dir(const std::string& name);

struct CommandResult {
  int exit_code = -1;
  std::string out;  ///< standard output
  std::string err;  ///< standard error
};
/// Runs the built `afm` tool with the given argument string (shell-quoted by the caller).
CommandResult run_afm(const std::string& args);
/// Writes text to a file, creating folders.
void write_file(const std::filesystem::path& path, const std::string& text);

}  // namespace afm::test
