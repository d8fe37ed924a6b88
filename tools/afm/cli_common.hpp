// Shared pieces of the afm subcommands: input options (format, calibration overrides with
// unit suffixes), exit codes, JSON helpers and a batch loop in which one bad file never
// costs the results of the good ones.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "afm/curve.hpp"
#include "afm/batch.hpp"
#include "afm/campaign.hpp"
#include "afm/io.hpp"
#include "afm/stats.hpp"

namespace afm::cli {

/// Exit codes, documented in `afm --help` and the README.
enum ExitCode : int {
  kOk = 0,
  kUsage = 1,        ///< bad command line (unknown flag, bad unit in a flag)
  kInputError = 2,   ///< every input failed, or the input was unusable
  kPartialBatch = 3, ///< some files failed; the results of the others were still written
  kOutputError = 4,  ///< an output (stdout or a file) could not be written (output.hpp)
};

extern const char* const kExitCodesHelp;

/// Options every curve-reading command takes.
struct InputOptions {
  std::vector<std::string> files;
  std::string format;
  std::string columns;
  std::string spring_constant;  ///< "0.485N/m"
  std::string sensitivity;      ///< "45nm/V"
  std::string tip_radius;       ///< "20nm"
  std::string z_channel;        ///< "", "height-sensor" or "ramp" (Nanoscope)
  std::string max_unpacked;     ///< "1GiB", "512MB", "300000000" (empty: the default)
  io::ReadOptions read_options() const;  ///< parses the overrides (InvalidArgument on error)
};

/// A byte count with an optional unit (B, kB, MB, GB, KiB, MiB, GiB), e.g. "1.5GiB";
/// InvalidArgument naming `flag` when it is not one or is not positive.
std::uint64_t parse_byte_count(const std::string& text, const char* flag);

/// Adds FILE... plus --format, --columns, --spring-constant, --sensitivity, --tip-radius,
/// --z-channel, --max-unpacked.
void add_input_options(CLI::App* app, InputOptions& opts, bool files_required = true);

/// One file's failure in a batch (the library's, afm/batch.hpp).
using FileError = io::FileError;
using io::read_all_curves;

/// Reads every curve of every file of `in` (io::for_each_curve with its read options).
void for_each_curve(const InputOptions& in,
                    const std::function<void(const std::string&, std::size_t, ForceCurve&)>& on_curve,
                    std::vector<FileError>& errors);

/// Warns on stderr about each command-line argument (a file name, a label) that is not
/// valid UTF-8: wherever it is echoed (JSON, messages) it is passed through
/// to_valid_utf8, so it shows with U+FFFD; the file itself is still opened by its bytes.
void warn_invalid_utf8_arguments(int argc, const char* const* argv);

/// Exit code for a batch: 0 when nothing failed, 3 when some failed, 2 when all failed.
int batch_exit_code(std::size_t ok_count, const std::vector<FileError>& errors);

/// Prints errors to stderr, one line each: "afm: FILE: message".
void report_errors(const std::vector<FileError>& errors);

nlohmann::json errors_json(const std::vector<FileError>& errors);

/// JSON number, or null when absent.
nlohmann::json opt(const std::optional<double>& v);

/// A group summary as JSON: the mean (null when n = 0), SD and 95 % half-width of the mean
/// (null when n < 2) under the given keys (afm pulloff and afm fit groups).
nlohmann::json summary_json(const stats::Summary& s, const char* mean_key, const char* sd_key, const char* ci_key);

/// Metadata as JSON, SI with unit suffixes (spring_constant_N_per_m, ...).
nlohmann::json metadata_json(const Metadata& m);

/// Formats a value for humans: "0.485 N/m", "45.1 nm/V", or "-" when absent.
std::string human(const std::optional<double>& v, double unit, const char* suffix, int digits = 4);

/// The --group-by key of a curve (afm pulloff, afm plot pulloff, afm report, afm fit).
using adhesion::group_key;
/// Splits a --group-by value ("sample,environment"); InvalidArgument on an empty field.
std::vector<std::string> split_group_fields(const std::string& s);

/// The thesis tables folder (afm reproduce thesis, afm plot hamaker, afm report --thesis):
/// `flag` when given, else $AFM_DATA_DIR/thesis, ./data/thesis, the source tree's
/// data/thesis, <prefix>/share/afm/thesis next to the executable. Empty when none holds
/// the inputs; `tried` lists the candidates.
std::filesystem::path find_thesis_data_dir(const std::string& flag, std::vector<std::string>& tried);

/// Registers a subcommand's action; main() runs the one that was selected.
using Action = std::function<int()>;
void set_action(CLI::App* sub, Action action);
int run_selected(CLI::App& app);

/// An option's old spelling (issue 21: one option language). It keeps working, stays out
/// of --help, and giving both spellings is a usage error.
struct Alias {
  std::string old_name;  ///< "--k"
  std::string name;      ///< "--spring-constant" (already added to the command)
  std::string* target;   ///< the variable both fill
};
/// Adds the aliases with one check for all (a command has one parse-complete callback).
void add_hidden_aliases(CLI::App* sub, const std::vector<Alias>& aliases);

}  // namespace afm::cli
