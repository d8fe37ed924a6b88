#include "cli_common.hpp"
#include "option_ranges.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <map>
#include <sstream>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/units.hpp"
#include "afm/utf8.hpp"

namespace afm::cli {

const char* const kExitCodesHelp =
    "Exit codes: 0 ok; 1 usage error (bad option or value); 2 input error (no file could be "
    "used); 3 partial batch (some files failed, the results of the others were still written); 4 "
    "cannot write output (stdout or an output file: disk full, missing folder, ...).";

io::ReadOptions InputOptions::read_options() const {
  io::ReadOptions r;
  r.format = format;
  r.columns = columns;
  if (!z_channel.empty() && z_channel != "height-sensor" && z_channel != "ramp")
    throw InvalidArgument("--z-channel: expected height-sensor or ramp, found '" + z_channel + "'");
  r.z_channel = z_channel;
  if (!spring_constant.empty())
    r.overrides.spring_constant_N_per_m =
        option_quantity(spring_constant, units::dim::stiffness, "--spring-constant");
  if (!sensitivity.empty())
    r.overrides.deflection_sensitivity_m_per_V =
        option_quantity(sensitivity, units::dim::sensitivity, "--sensitivity");
  if (!tip_radius.empty())
    r.overrides.tip_radius_m = option_quantity(tip_radius, units::dim::length, "--tip-radius");
  auto positive = [](const std::optional<double>& v, const char* flag) {
    if (v && !(*v > 0.0)) throw InvalidArgument(std::string(flag) + " must be positive");
  };
  positive(r.overrides.spring_constant_N_per_m, "--spring-constant");
  positive(r.overrides.deflection_sensitivity_m_per_V, "--sensitivity");
  positive(r.overrides.tip_radius_m, "--tip-radius");
  if (!max_unpacked.empty()) r.max_unpacked_bytes = parse_byte_count(max_unpacked, "--max-unpacked");
  return r;
}

std::uint64_t parse_byte_count(const std::string& text, const char* flag) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  std::string unit = text.substr(used);
  while (!unit.empty() && unit.front() == ' ') unit.erase(0, 1);
  static const std::pair<const char*, double> kUnits[] = {
      {"", 1.0},      {"B", 1.0},       {"kB", 1e3},           {"MB", 1e6},
      {"GB", 1e9},    {"KiB", 1024.0},  {"MiB", 1048576.0},    {"GiB", 1073741824.0}};
  const auto* u = std::find_if(std::begin(kUnits), std::end(kUnits),
                               [&](const auto& k) { return unit == k.first; });
  const double bytes = u == std::end(kUnits) ? -1.0 : v * u->second;
  // 1 KiB .. 1 PiB: below that no file format fits, above it no computer's memory.
  if (used == 0 || !(bytes >= 1024.0 && bytes <= 1125899906842624.0)) {
    throw InvalidArgument(std::string(flag) + ": expected a byte count from 1KiB to 1024TiB with an optional "
                          "unit (B, kB, MB, GB, KiB, MiB, GiB), e.g. 1GiB; got '" + text + "'");
  }
  return static_cast<std::uint64_t>(bytes);
}

void add_input_options(CLI::App* app, InputOptions& o, bool files_required) {
  auto* f = app->add_option("files", o.files, "Curve files (any format libafm reads)");
  if (files_required) f->required();
  std::string names;
  for (const auto& fi : io::formats()) names += (names.empty() ? "" : ", ") + fi.name;
  app->add_option("--format", o.format, "Force the input format (" + names + ")");
  app->add_option("--columns", o.columns,
                  "Column mapping for generic delimited text, e.g. z:nm,deflection:V");
  app->add_option("--spring-constant", o.spring_constant,
                  "Cantilever spring constant with unit, e.g. 0.485N/m (overrides the file)");
  app->add_option("--sensitivity", o.sensitivity,
                  "Deflection sensitivity (InvOLS) with unit, e.g. 45nm/V (overrides the file)");
  app->add_option("--tip-radius", o.tip_radius,
                  "Tip radius with unit, e.g. 20nm (overrides the file)");
  app->add_option("--z-channel", o.z_channel,
                  "z of Nanoscope curves: height-sensor (the measured z, default when recorded) or "
                  "ramp (ramp size x Zsens); other formats have one z");
  app->add_option("--max-unpacked", o.max_unpacked,
                  "Most bytes one gzip file or zip entry may unpack to, e.g. 2GiB (default " +
                      io::describe_bytes(io::kDefaultMaxUnpackedBytes) + ")");
}

void for_each_curve(const InputOptions& in,
                    const std::function<void(const std::string&, std::size_t, ForceCurve&)>& on_curve,
                    std::vector<FileError>& errors) {
  io::for_each_curve(in.files, in.read_options(), on_curve, errors);
}

void warn_invalid_utf8_arguments(int argc, const char* const* argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg(argv[i]);
    const std::size_t bad = first_invalid_utf8(arg);
    if (bad == std::string_view::npos) continue;
    std::cerr << fmt::format("afm: warning: argument {} '{}' is not valid UTF-8 (byte 0x{:02X} at offset {}); JSON "
                             "output and messages show it with U+FFFD in place of the invalid bytes\n",
                             i, to_valid_utf8(arg), static_cast<unsigned char>(arg[bad]), bad);
  }
}

int batch_exit_code(std::size_t ok_count, const std::vector<FileError>& errors) {
  if (errors.empty()) return kOk;
  return ok_count > 0 ? kPartialBatch : kInputError;
}

void report_errors(const std::vector<FileError>& errors) {
  for (const auto& e : errors) {
    // Library messages already start with the file name (made valid UTF-8, as here); do
    // not repeat it.
    const std::string file = to_valid_utf8(e.file), message = to_valid_utf8(e.message);
    if (message.rfind(file, 0) == 0) std::cerr << "afm: " << message << "\n";
    else std::cerr << "afm: " << file << ": " << message << "\n";
  }
}

nlohmann::json errors_json(const std::vector<FileError>& errors) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& e : errors) a.push_back({{"file", to_valid_utf8(e.file)}, {"message", to_valid_utf8(e.message)}});
  return a;
}

nlohmann::json summary_json(const stats::Summary& s, const char* mean_key, const char* sd_key, const char* ci_key) {
  nlohmann::json j;
  j[mean_key] = s.n > 0 ? nlohmann::json(s.mean) : nlohmann::json(nullptr);
  j[sd_key] = s.n > 1 ? nlohmann::json(s.sd) : nlohmann::json(nullptr);
  j[ci_key] = s.n > 1 ? nlohmann::json(s.ci95) : nlohmann::json(nullptr);
  return j;
}

nlohmann::json opt(const std::optional<double>& v) {
  if (v && std::isfinite(*v)) return *v;
  return nullptr;
}

nlohmann::json metadata_json(const Metadata& m) {
  nlohmann::json j;
  j["spring_constant_N_per_m"] = opt(m.spring_constant_N_per_m);
  j["deflection_sensitivity_m_per_V"] = opt(m.deflection_sensitivity_m_per_V);
  j["tip_radius_m"] = opt(m.tip_radius_m);
  j["velocity_m_per_s"] = opt(m.velocity_m_per_s);
  if (m.retract_velocity_m_per_s) j["retract_velocity_m_per_s"] = *m.retract_velocity_m_per_s;
  if (m.hamaker_J) j["hamaker_J"] = *m.hamaker_J;
  if (m.cutoff_distance_m) j["cutoff_distance_m"] = *m.cutoff_distance_m;
  if (m.youngs_modulus_Pa) j["youngs_modulus_Pa"] = *m.youngs_modulus_Pa;
  if (m.poisson_ratio) j["poisson_ratio"] = *m.poisson_ratio;
  if (m.probe_youngs_modulus_Pa) j["probe_youngs_modulus_Pa"] = *m.probe_youngs_modulus_Pa;
  if (m.probe_poisson_ratio) j["probe_poisson_ratio"] = *m.probe_poisson_ratio;
  if (m.humidity) j["humidity"] = *m.humidity;
  if (m.ph) j["ph"] = *m.ph;
  if (m.ionic_strength_mol_per_m3) j["ionic_strength_mol_per_m3"] = *m.ionic_strength_mol_per_m3;
  for (auto [k, v] : {std::pair{"probe", &m.probe}, {"sample", &m.sample},
                      {"environment", &m.environment}, {"instrument", &m.instrument},
                      {"software", &m.software}, {"date", &m.date}, {"time", &m.time}}) {
    if (!v->empty()) j[k] = to_valid_utf8(*v);
  }
  if (m.grid) {
    nlohmann::json g;
    g["index"] = m.grid->index;
    if (m.grid->ix) g["ix"] = *m.grid->ix;
    if (m.grid->iy) g["iy"] = *m.grid->iy;
    if (m.grid->nx) g["nx"] = *m.grid->nx;
    if (m.grid->ny) g["ny"] = *m.grid->ny;
    g["x_m"] = opt(m.grid->x_m);
    g["y_m"] = opt(m.grid->y_m);
    j["grid"] = g;
  }
  return j;
}

std::string human(const std::optional<double>& v, double unit, const char* suffix, int digits) {
  if (!v) return "-";
  return fmt::format("{:.{}g} {}", *v / unit, digits, suffix);
}

namespace {
std::map<const CLI::App*, Action>& actions() {
  static std::map<const CLI::App*, Action> a;
  return a;
}
}  // namespace

void set_action(CLI::App* sub, Action action) { actions()[sub] = std::move(action); }

int run_selected(CLI::App& app) {
  // Deepest selected subcommand with an action.
  const CLI::App* cur = &app;
  Action chosen;
  while (true) {
    if (auto it = actions().find(cur); it != actions().end()) chosen = it->second;
    auto subs = cur->get_subcommands();
    if (subs.empty()) break;
    cur = subs.front();
  }
  if (!chosen) {
    std::cout << app.help();
    return kUsage;
  }
  return chosen();
}

std::vector<std::string> split_group_fields(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string f;
  while (std::getline(ss, f, ',')) {
    if (f.empty()) throw InvalidArgument("--group-by: empty field in '" + s + "'");
    out.push_back(f);
  }
  if (out.empty()) throw InvalidArgument("--group-by: give sample, probe, environment, file or a key");
  return out;
}

namespace fs = std::filesystem;

namespace {
bool has_thesis_inputs(const fs::path& d) {
  std::error_code ec;
  return fs::is_regular_file(d / "table_3_4_3_5_measurement_inputs.csv", ec);
}

}  // namespace

// --data, $AFM_DATA_DIR/thesis, ./data/thesis, the source tree's data/thesis, and
// <prefix>/share/afm/thesis next to the executable.
std::filesystem::path find_thesis_data_dir(const std::string& flag, std::vector<std::string>& tried) {
  if (!flag.empty()) return flag;
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("AFM_DATA_DIR"); env && *env) candidates.push_back(fs::path(env) / "thesis");
  candidates.push_back(fs::path("data") / "thesis");
#ifdef AFM_SOURCE_DATA_DIR
  candidates.push_back(fs::path(AFM_SOURCE_DATA_DIR) / "thesis");
#endif
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) candidates.push_back(exe.parent_path().parent_path() / "share" / "afm" / "thesis");
  for (const auto& c : candidates) {
    tried.push_back(c.string());
    if (has_thesis_inputs(c)) return c;
  }
  return {};
}

void add_hidden_aliases(CLI::App* sub, const std::vector<Alias>& aliases) {
  struct Pair {
    CLI::Option* old;
    CLI::Option* now;
    std::string old_name, name;
  };
  std::vector<Pair> pairs;
  for (const auto& a : aliases) {
    auto* old = sub->add_option(a.old_name, *a.target, "Alias of " + a.name)->group("");
    pairs.push_back({old, sub->get_option(a.name), a.old_name, a.name});
  }
  // Not CLI11's excludes(): it would print the hidden name in the new option's help.
  sub->parse_complete_callback([pairs] {
    for (const auto& p : pairs)
      if (p.old->count() > 0 && p.now->count() > 0)
        throw CLI::ValidationError(p.old_name, "is an alias of " + p.name + ": give one of them");
  });
}

}  // namespace afm::cli
