// Internal to the CLI: what the `afm friction` subcommands (friction_<name>_cmd.cpp) share:
// the flags that `afm friction setpoint|load` and `afm plot friction` use, added to a
// subcommand and turned into library options in one place, and the subcommands' entry points.
#pragma once

#include <cmath>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "afm/error.hpp"
#include "afm/friction.hpp"
#include "afm/units.hpp"
#include "option_ranges.hpp"

namespace afm::cli::friction_cli {

inline std::optional<double> quantity_opt(const std::string& text, const units::Dimension& d, const char* flag,
                                          std::string_view def = {}) {
  if (text.empty()) return std::nullopt;
  return option_quantity(text, d, flag, def);
}

/// "a,b, c" -> {"a", "b", "c"} (blanks dropped, empty items skipped).
inline std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == ',') {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else if (c != ' ') {
      cur += c;
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

inline std::pair<double, double> parse_range(const std::string& text, const char* flag) {
  const auto comma = text.find(',');
  if (comma == std::string::npos) {
    throw InvalidArgument(std::string(flag) + ": expected lo,hi (e.g. 0.1,1.0), found '" + text + "'");
  }
  return {units::parse_number(text.substr(0, comma), flag), units::parse_number(text.substr(comma + 1), flag)};
}

/// The set-point method's flags: the fit (--linear-range, --alpha) and the overrides of
/// the series file (--columns, calibration and geometry with their 95 % uncertainties).
struct SetpointFlags {
  std::string linear_range, columns;
  double alpha = 0.01;
  std::string k, k_u, zs, zs_u, Lc, Lc_u, ht, ht_u, th, th_u;

  friction::SetpointOptions fit_options() const {
    friction::SetpointOptions so;
    if (!linear_range.empty()) so.linear_range = parse_range(linear_range, "--linear-range");
    so.lack_of_fit_alpha = alpha;
    so.validate();
    return so;
  }

  friction::SetpointReadOptions read_options() const {
    namespace ud = units::dim;
    friction::SetpointReadOptions r;
    r.columns = columns;
    r.spring_constant_N_per_m = quantity_opt(k, ud::stiffness, "--spring-constant");
    r.spring_constant_u95_N_per_m = quantity_opt(k_u, ud::stiffness, "--spring-constant-u95");
    r.z_sensitivity_m_per_V = quantity_opt(zs, ud::sensitivity, "--z-sensitivity");
    r.z_sensitivity_u95_m_per_V = quantity_opt(zs_u, ud::sensitivity, "--z-sensitivity-u95");
    r.cantilever_length_m = quantity_opt(Lc, ud::length, "--cantilever-length");
    r.cantilever_length_u95_m = quantity_opt(Lc_u, ud::length, "--cantilever-length-u95");
    r.tip_height_m = quantity_opt(ht, ud::length, "--tip-height");
    r.tip_height_u95_m = quantity_opt(ht_u, ud::length, "--tip-height-u95");
    r.cantilever_angle_rad = quantity_opt(th, ud::angle, "--cantilever-angle", "deg");
    r.cantilever_angle_u95_rad = quantity_opt(th_u, ud::angle, "--cantilever-angle-u95", "deg");
    return r;
  }
};

inline void add_setpoint_flags(CLI::App* sub, SetpointFlags& o) {
  sub->add_option("--linear-range", o.linear_range,
                  "Use the set-points in lo,hi (set-point unit) instead of the automatic search");
  sub->add_option("--alpha", o.alpha, "Significance level of the end-point linearity test (default 0.01)");
  sub->add_option("--columns", o.columns, "Column mapping for other layouts: name:quantity:unit,... "
                                          "(quantities setpoint, H0, dH1, dH2, dH_sum)");
  sub->add_option("--spring-constant", o.k, "Spring constant with unit (overrides the file), e.g. 0.31N/m");
  sub->add_option("--spring-constant-u95", o.k_u, "Its 95 % uncertainty");
  sub->add_option("--z-sensitivity", o.zs, "z sensitivity for volt columns, e.g. 18.5nm/V");
  sub->add_option("--z-sensitivity-u95", o.zs_u, "Its 95 % uncertainty");
  sub->add_option("--cantilever-length", o.Lc, "Tip-to-root length Lc, e.g. 200um");
  sub->add_option("--cantilever-length-u95", o.Lc_u, "Its 95 % uncertainty");
  sub->add_option("--tip-height", o.ht, "Tip height h_t, e.g. 12um");
  sub->add_option("--tip-height-u95", o.ht_u, "Its 95 % uncertainty");
  sub->add_option("--cantilever-angle", o.th, "Cantilever angle theta (deg when no unit), e.g. 12deg");
  sub->add_option("--cantilever-angle-u95", o.th_u, "Its 95 % uncertainty");
}

/// The load fit's flags (--models, --pulloff, --pulloff-u95).
struct LoadFlags {
  std::string models, pulloff, pulloff_u95;

  /// The fit options from these flags (validate() is the caller's, after adding its own).
  friction::LoadFitOptions fit_options() const {
    friction::LoadFitOptions fo;
    if (!models.empty()) {
      fo.models.clear();
      for (const auto& m : split_list(models)) fo.models.push_back(friction::parse_load_model(m));
    }
    fo.pulloff_N = quantity_opt(pulloff, units::dim::force, "--pulloff");
    if (fo.pulloff_N) *fo.pulloff_N = std::fabs(*fo.pulloff_N);
    fo.pulloff_u95_N = quantity_opt(pulloff_u95, units::dim::force, "--pulloff-u95").value_or(0.0);
    return fo;
  }
};

inline void add_load_flags(CLI::App* sub, LoadFlags& o) {
  sub->add_option("--models,--model", o.models, "Models to fit (default amontons,dmt,jkr,cos)");
  sub->add_option("--pulloff", o.pulloff, "Measured pull-off force to compare with the fitted offset, e.g. 10nN");
  sub->add_option("--pulloff-u95", o.pulloff_u95, "Its 95 % uncertainty");
}

/// Lateral calibration factors, N/V.
inline constexpr units::Dimension kForcePerVolt{{-1, 0, 1, 1, 0, 0}};

/// A loop analysis as JSON (afm friction loop; the facets of afm friction wedge).
nlohmann::json loop_json(const friction::LoopResult& r);

/// The friction records of a result-like file: `afm friction setpoint --json` output, a
/// set-point series (analysed) or a Table A.2-style CSV (friction_table_cmd.cpp).
std::vector<friction::FrictionRecord> read_records(const std::string& file);

// The subcommands of `afm friction`, one file each (friction_<name>_cmd.cpp), added by
// setup_friction (friction_cmd.cpp).
void add_setpoint_cmd(CLI::App* fr_app);
void add_loop_cmd(CLI::App* fr_app);
void add_wedge_cmd(CLI::App* fr_app);
void add_load_cmd(CLI::App* fr_app);
void add_macro_cmd(CLI::App* fr_app);
void add_compare_cmd(CLI::App* fr_app);
void add_table_cmd(CLI::App* fr_app);
void add_generate_cmd(CLI::App* fr_app);

}  // namespace afm::cli::friction_cli
