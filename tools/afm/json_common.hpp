// JSON pieces shared by the commands and the Python package (no CLI11 here): numbers or
// null, group summaries, metadata in SI with unit-suffixed keys, batch errors.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "afm/batch.hpp"
#include "afm/curve.hpp"
#include "afm/stats.hpp"

namespace afm::cli {

/// JSON number, or null when absent or not finite.
nlohmann::json opt(const std::optional<double>& v);

/// A group summary as JSON: the mean (null when n = 0), SD and 95 % half-width of the mean
/// (null when n < 2) under the given keys (afm pulloff and afm fit groups).
nlohmann::json summary_json(const stats::Summary& s, const char* mean_key, const char* sd_key, const char* ci_key);

/// Metadata as JSON, SI with unit suffixes (spring_constant_N_per_m, ...).
nlohmann::json metadata_json(const Metadata& m);

/// [{"file": ..., "message": ...}], valid UTF-8.
nlohmann::json errors_json(const std::vector<io::FileError>& errors);

/// A JSON file parsed: ParseError naming `path` when it cannot be opened ("cannot open
/// <what>") or is not JSON ("<prefix>not valid JSON (...)", with the byte offset).
nlohmann::json read_json_file(const std::string& path, const std::string& what, const std::string& prefix);

}  // namespace afm::cli
