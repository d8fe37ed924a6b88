// afm friction setpoint|loop|wedge|load|macro|compare|table|generate: friction from
// Ruan-Bhushan set-point series, lateral loops, load dependence and direct shear, and the
// thesis-style tables (docs/friction.md).
#include <algorithm>
#include <cctype>
#include <iterator>
#include <tuple>
#include <cmath>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "afm/error.hpp"
#include "afm/friction.hpp"
#include "afm/units.hpp"
#include "afm/utf8.hpp"
#include "cli_common.hpp"
#include "option_ranges.hpp"
#include "output.hpp"
#include "commands.hpp"
#include "friction_cli.hpp"

namespace afm::cli {

namespace {

namespace fr = afm::friction;
namespace ud = afm::units::dim;

constexpr units::Dimension kForcePerVolt{{-1, 0, 1, 1, 0, 0}};  // N/V

using friction_cli::parse_range;
using friction_cli::quantity_opt;
using friction_cli::split_list;

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// ---------------------------------------------------------------------------------------
// setpoint

struct SetpointCmd : friction_cli::SetpointFlags {
  std::vector<std::string> files;
  bool json = false;
  bool groups = false;
};

nlohmann::json setpoint_json(const std::string& file, const fr::SetpointSeries& s, const fr::SetpointResult& r) {
  nlohmann::json j;
  j["file"] = to_valid_utf8(file);
  j["probe"] = s.probe;
  j["sample"] = s.sample;
  j["environment"] = s.environment;
  j["mu"] = num(r.mu);
  j["u95"] = num(r.u95);
  j["standard_uncertainty"] = num(r.standard_uncertainty);
  j["coverage_factor"] = num(r.coverage_factor);
  j["effective_dof"] = num(r.effective_dof);
  j["linear_range"] = {r.linear_range.first, r.linear_range.second};
  j["setpoint_unit"] = s.setpoint_unit;
  j["slope_N0"] = num(r.slope_N0);
  j["slope_dN"] = num(r.slope_dN);
  j["slope_N0_se"] = num(r.slope_N0_se);
  j["slope_dN_se"] = num(r.slope_dN_se);
  j["slopes_correlation"] = num(r.slopes_correlation);
  j["geometry_factor"] = num(r.geometry_factor);
  j["points_used"] = r.points_used;
  j["points_excluded"] = r.points_excluded;
  j["adhesion_setpoints"] = r.adhesion_setpoints;
  j["range_method"] = r.range_method;
  nlohmann::json g = nlohmann::json::array();
  for (const auto& x : r.groups) {
    g.push_back({{"setpoint", x.setpoint}, {"readings", x.readings}, {"N0_N", x.N0_mean_N},
                 {"dN_N", x.dN_mean_N}, {"friction_N", x.friction_mean_N}, {"used", x.used},
                 {"regime", x.regime}});
  }
  j["setpoints"] = g;
  nlohmann::json b = nlohmann::json::array();
  for (const auto& t : r.budget) {
    b.push_back({{"input", t.name}, {"value", t.value}, {"standard_uncertainty", t.standard_uncertainty},
                 {"sensitivity", t.sensitivity}, {"variance_share", t.variance_share}});
  }
  j["budget"] = b;
  j["warnings"] = r.warnings;
  return j;
}

void print_setpoint(const std::string& file, const fr::SetpointSeries& s, const fr::SetpointResult& r,
                    bool groups) {
  const std::string pair = (s.probe.empty() ? "-" : s.probe) + "/" + (s.sample.empty() ? "-" : s.sample);
  fmt::print("{}\n  pair {} in {}\n", file, pair, s.environment.empty() ? "-" : s.environment);
  fmt::print("  mu = {:.4f} ± {:.4f} (95 %, k = {:.3f}, nu_eff = {:.1f})\n", r.mu, r.u95, r.coverage_factor,
             r.effective_dof);
  fmt::print("  linear range {:g} .. {:g} {} ({})\n", r.linear_range.first, r.linear_range.second,
             s.setpoint_unit, r.range_method);
  fmt::print("  d N0 / d setpoint = {:.5g} nN/{}   d(dN1+dN2) / d setpoint = {:.5g} nN/{}\n",
             r.slope_N0 / units::nN, s.setpoint_unit, r.slope_dN / units::nN, s.setpoint_unit);
  fmt::print("  geometry factor L/(2l) = {:.5g}\n", r.geometry_factor);
  fmt::print("  readings used {}, excluded {}\n", r.points_used, r.points_excluded);
  std::string adh;
  for (double v : r.adhesion_setpoints) adh += fmt::format("{}{:g}", adh.empty() ? "" : ", ", v);
  fmt::print("  adhesion-regime set-points ({}): {}\n", s.setpoint_unit, adh.empty() ? "none" : adh);
  if (groups) {
    fmt::print("  {:>10} {:>4} {:>10} {:>12} {:>12}  regime\n", "setpoint", "n", "N0 nN", "dN1+dN2 nN",
               "friction nN");
    for (const auto& g : r.groups) {
      fmt::print("  {:>10g} {:>4} {:>10.4g} {:>12.4g} {:>12.4g}  {}\n", g.setpoint, g.readings,
                 g.N0_mean_N / units::nN, g.dN_mean_N / units::nN, g.friction_mean_N / units::nN, g.regime);
    }
    fmt::print("  uncertainty budget (share of u_c^2):\n");
    for (const auto& t : r.budget) fmt::print("    {:<22} {:6.1f} %\n", t.name, 100.0 * t.variance_share);
  }
  for (const auto& w : r.warnings) fmt::print("  warning: {}\n", w);
}

int run_setpoint(const SetpointCmd& o) {
  const fr::SetpointOptions so = o.fit_options();
  const auto ro = o.read_options();
  // Flag values are usage errors (exit 1), checked once before any file is read.
  if (ro.spring_constant_N_per_m && !(*ro.spring_constant_N_per_m > 0.0))
    throw InvalidArgument(fmt::format("--spring-constant: expected k > 0, found {:g} N/m", *ro.spring_constant_N_per_m));
  if (ro.cantilever_angle_rad && !(*ro.cantilever_angle_rad >= 0.0 && *ro.cantilever_angle_rad < 90.0 * units::deg))
    throw InvalidArgument(fmt::format("--cantilever-angle: {:g} deg is out of range; expected 0 deg <= theta < 90 deg",
                                      *ro.cantilever_angle_rad / units::deg));
  std::vector<FileError> errors;
  nlohmann::json results = nlohmann::json::array();
  std::size_t ok = 0;
  for (const auto& file : o.files) {
    try {
      const auto s = fr::read_setpoint_series(file, ro);
      const auto r = fr::analyze_setpoints(s, so);
      if (o.json) results.push_back(setpoint_json(file, s, r));
      else print_setpoint(file, s, r, o.groups);
      ++ok;
    } catch (const Error& e) {
      std::string msg = e.what();
      errors.push_back({file, msg});
    }
  }
  if (o.json) {
    if (o.files.size() == 1 && ok == 1) {
      std::cout << results[0].dump(2) << "\n";
    } else {
      nlohmann::json out;
      out["results"] = results;
      out["errors"] = errors_json(errors);
      std::cout << out.dump(2) << "\n";
    }
  }
  report_errors(errors);
  return batch_exit_code(ok, errors);
}

// ---------------------------------------------------------------------------------------
// loop and wedge

struct LoopCmd {
  std::vector<std::string> files;
  std::string nid, channel = "Friction force";
  std::size_t line = 0, lines = 1;
  std::string calibration, calibration_u95;
  double edge = 0.1;
  bool json = false;
};

nlohmann::json loop_json(const fr::LoopResult& r) {
  nlohmann::json j;
  j["half_width"] = r.half_width;
  j["half_width_sd"] = r.half_width_sd;
  j["half_width_u95"] = r.half_width_u95;
  j["half_width_se"] = r.half_width_se;
  j["half_width_effective_points"] = r.half_width_effective_points;
  j["offset"] = r.offset;
  j["offset_sd"] = r.offset_sd;
  j["offset_u95"] = r.offset_u95;
  j["offset_se"] = r.offset_se;
  j["offset_effective_points"] = r.offset_effective_points;
  j["unit"] = r.unit;
  j["points_used"] = r.points_used;
  j["friction_N"] = opt(r.friction_N);
  j["friction_u95_N"] = opt(r.friction_u95_N);
  j["offset_N"] = opt(r.offset_N);
  j["offset_u95_N"] = opt(r.offset_u95_N);
  return j;
}

nlohmann::json lines_json(const fr::LinesSummary& s) {
  nlohmann::json j;
  j["lines"] = s.lines;
  j["half_width"] = s.half_width;
  j["half_width_sd"] = s.half_width_sd;
  j["half_width_u95"] = s.half_width_u95;
  j["offset"] = s.offset;
  j["offset_u95"] = s.offset_u95;
  j["unit"] = s.unit;
  j["friction_N"] = opt(s.friction_N);
  j["friction_u95_N"] = opt(s.friction_u95_N);
  return j;
}

int run_loop(const LoopCmd& o) {
  fr::LoopOptions lo;
  lo.edge_fraction = o.edge;
  lo.calibration_N_per_V = quantity_opt(o.calibration, kForcePerVolt, "--calibration");
  lo.calibration_u95_N_per_V = quantity_opt(o.calibration_u95, kForcePerVolt, "--calibration-u95").value_or(0.0);
  if (lo.calibration_u95_N_per_V > 0.0 && !lo.calibration_N_per_V) {
    throw InvalidArgument("--calibration-u95 needs --calibration");
  }
  lo.validate();
  if (o.lines < 1) throw InvalidArgument("--lines: expected at least 1");
  std::vector<FileError> errors;
  nlohmann::json results = nlohmann::json::array();
  std::vector<fr::LoopResult> done;
  // (file, NID line or none)
  std::vector<std::pair<std::string, std::optional<std::size_t>>> inputs;
  for (const auto& f : o.files) inputs.push_back({f, std::nullopt});
  for (std::size_t i = 0; !o.nid.empty() && i < o.lines; ++i) inputs.push_back({o.nid, o.line + i});
  if (inputs.empty()) throw InvalidArgument("afm friction loop: give line-scan files or --nid FILE");
  for (const auto& [file, nid_line] : inputs) {
    const std::string name = nid_line ? fmt::format("{} (line {})", file, *nid_line) : file;
    try {
      const auto r = fr::analyze_loop(nid_line ? fr::read_nid_lateral_line(file, *nid_line, o.channel)
                                               : fr::read_line_scan(file), lo);
      if (o.json) {
        auto j = loop_json(r);
        j["file"] = to_valid_utf8(file);
        if (nid_line) j["line"] = *nid_line;
        results.push_back(j);
      } else {
        fmt::print("{}\n  half loop width {:.6g} +- {:.2g} {} (95 %, {:.1f} effective of {} points; sd along the "
                   "line {:.3g}), offset {:.6g} +- {:.2g} {}\n",
                   name, r.half_width, r.half_width_u95, r.unit, r.half_width_effective_points, r.points_used,
                   r.half_width_sd, r.offset, r.offset_u95, r.unit);
        if (r.friction_N) fmt::print("  friction {:.5g} +- {:.2g} nN, offset {:.5g} +- {:.2g} nN\n",
                                     *r.friction_N / units::nN, *r.friction_u95_N / units::nN,
                                     *r.offset_N / units::nN, *r.offset_u95_N / units::nN);
        else fmt::print("  friction in N needs --calibration (N/V), e.g. from afm friction wedge\n");
      }
      done.push_back(r);
    } catch (const Error& e) {
      errors.push_back({name, e.what()});
    }
  }
  std::optional<fr::LinesSummary> summary;
  if (done.size() >= 2) {
    try {
      summary = fr::summarize_lines(done);
    } catch (const Error& e) {
      errors.push_back({"mean over lines", e.what()});
    }
  }
  if (o.json) {
    if (inputs.size() == 1 && done.size() == 1) {
      std::cout << results[0].dump(2) << "\n";
    } else {
      nlohmann::json j{{"results", results}, {"errors", errors_json(errors)}};
      j["mean_over_lines"] = summary ? lines_json(*summary) : nlohmann::json(nullptr);
      std::cout << j.dump(2) << "\n";
    }
  } else if (summary) {
    fmt::print("mean over {} lines (t-based, lines as repeats)\n  half loop width {:.6g} +- {:.2g} {} (sd {:.3g}), "
               "offset {:.6g} +- {:.2g} {}\n",
               summary->lines, summary->half_width, summary->half_width_u95, summary->unit, summary->half_width_sd,
               summary->offset, summary->offset_u95, summary->unit);
    if (summary->friction_N)
      fmt::print("  friction {:.5g} +- {:.2g} nN\n", *summary->friction_N / units::nN,
                 *summary->friction_u95_N / units::nN);
  }
  report_errors(errors);
  return batch_exit_code(done.size(), errors);
}

struct WedgeCmd {
  std::string flat, slope, angle, load, adhesion = "0N";
  std::string angle_u95, load_u95, adhesion_u95;
  double edge = 0.1;
  bool json = false;
};

nlohmann::json wedge_u_json(const fr::WedgeUncertainty& u) {
  nlohmann::json j;
  j["u95"] = u.u95;
  j["standard_uncertainty"] = u.standard_uncertainty;
  j["effective_dof"] = num(u.effective_dof);
  j["coverage_factor"] = u.coverage_factor;
  nlohmann::json b = nlohmann::json::array();
  for (const auto& t : u.budget) {
    b.push_back({{"input", t.input}, {"sensitivity", t.sensitivity},
                 {"standard_uncertainty", t.standard_uncertainty}, {"share", t.share}});
  }
  j["budget"] = b;
  return j;
}

int run_wedge(const WedgeCmd& o) {
  fr::WedgeInput in;
  in.facet_angle_rad = option_quantity(o.angle, ud::angle, "--angle", "deg");
  in.load_N = option_quantity(o.load, ud::force, "--load");
  in.adhesion_N = option_quantity(o.adhesion, ud::force, "--adhesion");
  in.facet_angle_u95_rad = quantity_opt(o.angle_u95, ud::angle, "--angle-u95", "deg").value_or(0.0);
  in.load_u95_N = quantity_opt(o.load_u95, ud::force, "--load-u95").value_or(0.0);
  in.adhesion_u95_N = quantity_opt(o.adhesion_u95, ud::force, "--adhesion-u95").value_or(0.0);
  fr::LoopOptions lo;
  lo.edge_fraction = o.edge;
  in.flat = fr::analyze_loop(fr::read_line_scan(o.flat), lo);
  in.slope = fr::analyze_loop(fr::read_line_scan(o.slope), lo);
  const auto r = fr::wedge_calibration(in);
  if (o.json) {
    nlohmann::json j;
    j["mu"] = r.mu;
    j["mu_u95"] = r.mu_u.u95;
    j["calibration_N_per_V"] = r.calibration_N_per_V;
    j["calibration_u95_N_per_V"] = r.calibration_u.u95;
    j["mu_flat"] = r.mu_flat;
    j["mu_flat_u95"] = r.mu_flat_u.u95;
    j["roots"] = r.roots;
    j["flat"] = loop_json(in.flat);
    j["slope"] = loop_json(in.slope);
    j["uncertainty"] = {{"mu", wedge_u_json(r.mu_u)},
                        {"calibration_N_per_V", wedge_u_json(r.calibration_u)},
                        {"mu_flat", wedge_u_json(r.mu_flat_u)}};
    j["note"] = r.note;
    std::cout << j.dump(2) << "\n";
  } else {
    fmt::print("wedge calibration (Varenberg et al. 2003)\n");
    fmt::print("  facet: W = {:.6g} +- {:.2g} V, Delta - Delta_flat = {:.6g} V; flat: W = {:.6g} +- {:.2g} V\n",
               in.slope.half_width, in.slope.half_width_u95, in.slope.offset - in.flat.offset,
               in.flat.half_width, in.flat.half_width_u95);
    fmt::print("  mu (facet) = {:.4f} +- {:.2g}   roots {:.4g}, {:.4g}\n", r.mu, r.mu_u.u95, r.roots[0], r.roots[1]);
    fmt::print("  lateral calibration alpha = {:.5g} +- {:.2g} nN/V (95 %, k = {:.3g})\n",
               r.calibration_N_per_V / units::nN, r.calibration_u.u95 / units::nN, r.calibration_u.coverage_factor);
    fmt::print("  mu (flat) = {:.4f} +- {:.2g}\n", r.mu_flat, r.mu_flat_u.u95);
    fmt::print("  alpha budget:");
    for (const auto& t : r.calibration_u.budget)
      if (t.standard_uncertainty > 0.0) fmt::print(" {} {:.0f} %", t.input, 100.0 * t.share);
    fmt::print("\n");
    if (!r.note.empty()) fmt::print("  note: {}\n", r.note);
  }
  return kOk;
}

// ---------------------------------------------------------------------------------------
// load

struct LoadCmd : friction_cli::LoadFlags {
  std::string file, tip_radius, modulus;
  bool json = false;
};

int run_load(const LoadCmd& o) {
  fr::LoadFitOptions fo = o.fit_options();
  fo.tip_radius_m = quantity_opt(o.tip_radius, ud::length, "--tip-radius");
  fo.reduced_modulus_Pa = quantity_opt(o.modulus, ud::pressure, "--reduced-modulus");
  fo.validate();
  const auto data = fr::read_load_series(o.file);
  const auto a = fr::fit_load_dependence(data, fo);
  if (o.json) {
    nlohmann::json j;
    j["file"] = to_valid_utf8(o.file);
    j["points"] = data.size();
    j["preferred_aic"] = a.preferred_aic;
    j["preferred_bic"] = a.preferred_bic;
    j["fits"] = nlohmann::json::array();
    for (const auto& f : a.fits) {
      nlohmann::json fj;
      fj["model"] = fr::to_string(f.model);
      fj["converged"] = f.converged;
      fj["message"] = f.message;
      for (const auto& p : f.parameters) fj["parameters"][p.name] = {{"value", p.value}, {"u95", p.u95}};
      fj["ssr"] = f.ssr;
      fj["aic"] = num(f.aic);
      fj["bic"] = num(f.bic);
      fj["adhesion_offset_N"] = f.adhesion_offset_N;
      fj["adhesion_offset_u95_N"] = f.adhesion_offset_u95_N;
      fj["agrees_with_pulloff"] = f.agrees_with_pulloff ? nlohmann::json(*f.agrees_with_pulloff) : nlohmann::json(nullptr);
      j["fits"].push_back(fj);
    }
    if (fo.pulloff_N) j["pulloff_N"] = *fo.pulloff_N;
    std::cout << j.dump(2) << "\n";
    return kOk;
  }
  fmt::print("{}: {} points\n", o.file, data.size());
  for (const auto& f : a.fits) {
    fmt::print("  {:<9} {}", fr::to_string(f.model), f.converged ? "" : "(not converged: " + f.message + ") ");
    for (const auto& p : f.parameters) {
      if (p.name.size() > 2 && p.name.substr(p.name.size() - 2) == "_N")
        fmt::print(" {} = {:.4g} ± {:.2g} nN ", p.name.substr(0, p.name.size() - 2), p.value / units::nN, p.u95 / units::nN);
      else if (p.name == "tau_Pa")
        fmt::print(" tau = {:.4g} ± {:.2g} MPa ", p.value / 1e6, p.u95 / 1e6);
      else
        fmt::print(" {} = {:.4g} ± {:.2g} ", p.name, p.value, p.u95);
    }
    fmt::print("  AIC {:.2f}  BIC {:.2f}", f.aic, f.bic);
    if (f.agrees_with_pulloff) fmt::print("  {}", *f.agrees_with_pulloff ? "offset agrees with pull-off" : "OFFSET DISAGREES WITH PULL-OFF");
    fmt::print("\n");
  }
  fmt::print("  preferred: {} (AIC), {} (BIC)\n", a.preferred_aic.empty() ? "-" : a.preferred_aic,
             a.preferred_bic.empty() ? "-" : a.preferred_bic);
  return kOk;
}

// ---------------------------------------------------------------------------------------
// macro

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

// ---------------------------------------------------------------------------------------
// friction records from any result-like file

std::vector<fr::FrictionRecord> read_records(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ParseError(file, {}, "cannot open: no such file");
  std::string head(256, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  const auto first = head.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && (head[first] == '{' || head[first] == '[')) {
    return fr::read_friction_results_json(file);
  }
  if (head.rfind("# afm-friction-setpoint:", 0) == 0) {
    const auto s = fr::read_setpoint_series(file);
    const auto r = fr::analyze_setpoints(s);
    if (s.probe.empty() || s.sample.empty() || s.environment.empty()) {
      throw ParseError(file, {}, "friction table: the series needs probe, sample and environment keys");
    }
    return {fr::FrictionRecord{s.probe, s.sample, s.environment, r.mu, r.u95, file}};
  }
  return fr::read_friction_table_csv(file);
}

struct TableCmd {
  std::vector<std::string> inputs;
  std::string format = "markdown";
  int digits = 3;
};

int run_table(const TableCmd& o) {
  const auto f = fr::parse_table_format(o.format);
  if (o.digits < 0 || o.digits > 10) throw InvalidArgument("--digits must be 0..10");
  std::vector<fr::FrictionRecord> recs;
  std::vector<FileError> errors;
  std::size_t ok = 0;
  for (const auto& file : o.inputs) {
    try {
      auto r = read_records(file);
      recs.insert(recs.end(), r.begin(), r.end());
      ++ok;
    } catch (const Error& e) {
      errors.push_back({file, e.what()});
    }
  }
  if (!recs.empty()) std::cout << fr::render_friction_table(recs, f, o.digits);
  report_errors(errors);
  return batch_exit_code(ok, errors);
}

}  // namespace

int run_friction_table(const std::vector<std::string>& inputs, const std::string& format, int digits) {
  TableCmd t;
  t.inputs = inputs;
  t.format = format;
  t.digits = digits;
  return run_table(t);
}

namespace {

// ---------------------------------------------------------------------------------------
// compare

struct CompareCmd {
  std::vector<std::string> micro;
  std::string macro, environment = "dry_air", materials;
  std::vector<std::string> aliases;
  bool json = false;
};

// One name inside the other, ignoring case ("FA" in "CFA").
bool names_overlap(const std::string& a, const std::string& b) {
  auto eq = [](char x, char y) { return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y)); };
  const auto& [shortn, longn] = a.size() <= b.size() ? std::tie(a, b) : std::tie(b, a);
  return !std::ranges::search(longn, shortn, eq).empty();
}

// For each macro material with no micro record, the --alias that would match it: a micro
// material of the environment that no macro row names and that contains the macro name or
// is contained in it; else the list of such micro materials.
std::vector<std::string> alias_suggestions(const fr::Comparison& c, const std::vector<fr::FrictionRecord>& micro) {
  std::vector<std::string> loose;  // micro materials without a macro row
  for (const auto& r : micro) {
    if (r.environment != c.environment) continue;
    for (const auto* name : {&r.probe, &r.sample}) {
      const bool has_macro = std::ranges::any_of(c.materials, [&](const auto& m) { return m.material == *name; });
      if (!has_macro && std::ranges::find(loose, *name) == loose.end()) loose.push_back(*name);
    }
  }
  std::vector<std::string> notes;
  for (const auto& m : c.materials) {
    if (!m.macro || m.micro_pairs > 0) continue;
    std::vector<std::string> hits;
    std::ranges::copy_if(loose, std::back_inserter(hits), [&](const auto& n) { return names_overlap(n, m.material); });
    if (!hits.empty()) {
      std::string note = fmt::format("'{}' has no micro record; --alias {}={} would match the micro material '{}'",
                                     m.material, m.material, hits.front(), hits.front());
      if (hits.size() > 1)
        note += fmt::format(" (also named like it: {})", fmt::join(hits.begin() + 1, hits.end(), ", "));
      notes.push_back(note);
    } else if (!loose.empty()) {
      notes.push_back(fmt::format("'{}' has no micro record; micro materials without a macro row: {} "
                                  "(--alias MACRO=MICRO pairs them)", m.material, fmt::join(loose, ", ")));
    }
  }
  return notes;
}

int run_compare(const CompareCmd& o) {
  std::vector<fr::FrictionRecord> micro;
  for (const auto& f : o.micro) {
    auto r = read_records(f);
    micro.insert(micro.end(), r.begin(), r.end());
  }
  if (!o.materials.empty()) {
    const auto keep = split_list(o.materials);
    auto in = [&](const std::string& m) { return std::find(keep.begin(), keep.end(), m) != keep.end(); };
    std::erase_if(micro, [&](const fr::FrictionRecord& r) { return !(in(r.probe) && in(r.sample)); });
  }
  std::vector<std::pair<std::string, std::string>> al;
  for (const auto& a : o.aliases) {
    const auto eq = a.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == a.size())
      throw InvalidArgument("--alias: expected MACRO=MICRO (e.g. FA=CFA), found '" + a + "'");
    al.emplace_back(a.substr(0, eq), a.substr(eq + 1));
  }
  const auto macro = fr::read_macro_table_csv(o.macro);
  const auto c = fr::compare_micro_macro(micro, macro, o.environment, al);
  const auto notes = alias_suggestions(c, micro);
  if (o.json) {
    nlohmann::json j;
    j["environment"] = c.environment;
    j["micro_range"] = {c.micro_min, c.micro_max};
    j["macro_range"] = {c.macro_min, c.macro_max};
    j["orders_of_magnitude"] = c.orders_of_magnitude;
    j["materials"] = nlohmann::json::array();
    for (const auto& m : c.materials) {
      j["materials"].push_back({{"material", m.material}, {"micro_self", opt(m.micro_self)},
                                {"micro_min", opt(m.micro_min)}, {"micro_max", opt(m.micro_max)},
                                {"micro_pairs", m.micro_pairs}, {"macro", opt(m.macro)}, {"ratio", opt(m.ratio)}});
    }
    j["notes"] = notes;
    std::cout << j.dump(2) << "\n";
    return kOk;
  }
  for (const auto& n : notes) std::cerr << "afm: note: " << n << "\n";
  auto f3 = [](const std::optional<double>& v) { return v ? fmt::format("{:.3f}", *v) : std::string("-"); };
  fmt::print("micro (AFM, {}) vs macro (direct shear, pure material)\n", c.environment);
  fmt::print("| material | micro self-pair | micro pairs (n) | macro | macro/micro |\n|---|---|---|---|---|\n");
  for (const auto& m : c.materials) {
    const std::string range = m.micro_pairs ? fmt::format("{} .. {} ({})", f3(m.micro_min), f3(m.micro_max), m.micro_pairs) : "-";
    fmt::print("| {} | {} | {} | {} | {} |\n", m.material, f3(m.micro_self), range, f3(m.macro),
               m.ratio ? fmt::format("{:.1f}", *m.ratio) : std::string("-"));
  }
  fmt::print("micro range {:.3f} .. {:.3f}, macro range {:.2f} .. {:.2f}: macro is {:.2f} orders of magnitude above micro (medians)\n",
             c.micro_min, c.micro_max, c.macro_min, c.macro_max, c.orders_of_magnitude);
  return kOk;
}

// ---------------------------------------------------------------------------------------
// generate

struct GenerateCmd {
  std::string kind;  // setpoint | load | shear
  unsigned long long seed = 1;
  std::optional<double> mu;  // unset: each generator's own default (set-point 0.028, shear 0.75)
  std::string probe = "PC", sample = "PC", environment = "air";
  std::string out;
  // load
  std::string f0 = "2nN", lc = "10nN", noise;
  double alpha = 1.0;
};

int run_generate(const GenerateCmd& o) {
  std::ostringstream s;
  if (o.kind == "setpoint") {
    fr::SetpointGeneratorOptions g;
    g.mu = o.mu.value_or(g.mu);
    g.probe = o.probe;
    g.sample = o.sample;
    g.environment = o.environment;
    auto series = fr::generate_setpoint_series(g, o.seed);
    std::ostringstream body;
    fr::write_setpoint_series(series, body);
    // The magic line must come first: put the provenance comment after it.
    std::string b = body.str();
    const auto nl = b.find('\n');
    s << b.substr(0, nl + 1)
      << fmt::format("# generated: afm friction generate setpoint --mu {:g} --seed {} --probe {} --sample {} --environment {}\n",
                     g.mu, o.seed, o.probe, o.sample, o.environment)
      << b.substr(nl + 1);
  } else if (o.kind == "load") {
    fr::LoadGeneratorOptions g;
    g.f0_N = option_quantity(o.f0, ud::force, "--f0");
    g.Lc_N = option_quantity(o.lc, ud::force, "--lc");
    g.alpha = o.alpha;
    g.load_min_N = -0.8 * g.Lc_N;
    g.load_max_N = 6.0 * g.Lc_N;
    if (!o.noise.empty()) g.noise_N = option_quantity(o.noise, ud::force, "--noise");
    s << fmt::format("# generated: afm friction generate load --f0 {} --lc {} --alpha {:g} --seed {}{}\n", o.f0, o.lc,
                     o.alpha, o.seed, o.noise.empty() ? "" : " --noise " + o.noise);
    s << "load_nN,friction_nN\n";
    for (const auto& p : fr::generate_load_series(g, o.seed))
      s << fmt::format("{:.6g},{:.6g}\n", p.load_N / units::nN, p.friction_N / units::nN);
  } else if (o.kind == "shear") {
    fr::ShearGeneratorOptions g;
    g.mu = o.mu.value_or(g.mu);
    s << fmt::format("# generated: afm friction generate shear --mu {:g} --seed {}\n", g.mu, o.seed);
    s << "normal_stress_kPa,shear_stress_kPa\n";
    for (const auto& p : fr::generate_direct_shear(g, o.seed))
      s << fmt::format("{:.6g},{:.6g}\n", p.normal_stress_Pa / 1e3, p.shear_stress_Pa / 1e3);
  } else {
    throw InvalidArgument("afm friction generate: kind must be setpoint, load or shear, found '" + o.kind + "'");
  }
  if (o.out.empty()) {
    std::cout << s.str();
  } else {
    write_output_text(o.out, s.str());
  }
  return kOk;
}

}  // namespace

void setup_friction(CLI::App& app) {
  auto* fr_app = app.add_subcommand("friction", "Friction: set-point method, loops, load fits, direct shear, tables");
  fr_app->require_subcommand(1);
  fr_app->footer(kExitCodesHelp);

  {
    auto o = std::make_shared<SetpointCmd>();
    auto* sub = fr_app->add_subcommand("setpoint", "mu from Ruan-Bhushan set-point series (thesis eq. 3.11)");
    sub->add_option("files", o->files, "Set-point series (# afm-friction-setpoint: 1)")->required();
    sub->add_flag("--json", o->json, "JSON output (one object per file; {results, errors} for several)");
    sub->add_flag("--groups", o->groups, "Text output: list every set-point and the uncertainty budget");
    friction_cli::add_setpoint_flags(sub, *o);
    sub->footer(kExitCodesHelp);
    set_action(sub, [o] { return run_setpoint(*o); });
  }
  {
    auto o = std::make_shared<LoopCmd>();
    auto* sub = fr_app->add_subcommand("loop", "Friction from trace/retrace line scans (half the loop width)");
    sub->add_option("files", o->files, "Line scans: [position,] trace, retrace columns");
    sub->add_option("--nid", o->nid, "Nanosurf NID lateral-force image: use one line of its forward/backward frames");
    sub->add_option("--line", o->line, "Line of the NID image (0-based, default 0)");
    sub->add_option("--channel", o->channel, "NID channel name (default 'Friction force')");
    sub->add_option("--lines", o->lines, "With --nid: this many lines from --line on, averaged (default 1)");
    sub->add_option("--calibration", o->calibration, "Lateral calibration factor with unit, e.g. 25nN/V");
    sub->add_option("--calibration-u95", o->calibration_u95, "Its 95 % uncertainty, e.g. 1.2nN/V (default 0)");
    sub->add_option("--edge-fraction", o->edge, "Fraction of the line dropped at each end (default 0.1)");
    sub->add_flag("--json", o->json, "JSON output");
    set_action(sub, [o] { return run_loop(*o); });
  }
  {
    auto o = std::make_shared<WedgeCmd>();
    auto* sub = fr_app->add_subcommand("wedge", "Lateral calibration by the wedge method (Ogletree 1996 / Varenberg 2003)");
    sub->add_option("--flat", o->flat, "Line scan on the flat facet")->required();
    sub->add_option("--slope", o->slope, "Line scan on the sloped facet")->required();
    sub->add_option("--angle", o->angle, "Facet angle, e.g. 54.74deg")->required();
    sub->add_option("--load", o->load, "Applied normal load, e.g. 50nN")->required();
    sub->add_option("--adhesion", o->adhesion, "Adhesion (pull-off) force, e.g. 8nN (default 0)");
    sub->add_option("--angle-u95", o->angle_u95, "95 % uncertainty of the facet angle, e.g. 0.5deg (default 0)");
    sub->add_option("--load-u95", o->load_u95, "95 % uncertainty of the load, e.g. 2nN (default 0)");
    sub->add_option("--adhesion-u95", o->adhesion_u95, "95 % uncertainty of the adhesion, e.g. 1nN (default 0)");
    sub->add_option("--edge-fraction", o->edge, "Fraction of each line dropped at each end (default 0.1)");
    sub->add_flag("--json", o->json, "JSON output");
    set_action(sub, [o] { return run_wedge(*o); });
  }
  {
    auto o = std::make_shared<LoadCmd>();
    auto* sub = fr_app->add_subcommand("load", "Friction vs load fits: Amontons, DMT, JKR, COS; AIC/BIC");
    sub->add_option("file", o->file, "Table with load_<unit>, friction_<unit> columns")->required();
    friction_cli::add_load_flags(sub, *o);
    sub->add_option("--tip-radius", o->tip_radius, "Tip radius (with --reduced-modulus: shear strength tau)");
    sub->add_option("--reduced-modulus", o->modulus, "Reduced modulus E*, e.g. 50GPa");
    sub->add_flag("--json", o->json, "JSON output");
    set_action(sub, [o] { return run_load(*o); });
  }
  {
    auto o = std::make_shared<MacroCmd>();
    auto* sub = fr_app->add_subcommand("macro", "Macro-scale mu from direct shear (thesis eq. 4.6)");
    sub->add_option("files", o->files, "Tables with normal_stress_<unit>, shear_stress_<unit> columns")->required();
    sub->add_flag("--json", o->json, "JSON output");
    set_action(sub, [o] { return run_macro(*o); });
  }
  {
    auto o = std::make_shared<CompareCmd>();
    auto* sub = fr_app->add_subcommand("compare", "Micro- vs macro-scale friction per material (thesis Fig. 4.18)");
    sub->add_option("--micro", o->micro, "Micro-scale values: Table A.2-style CSV, result JSON or series")->required();
    sub->add_option("--macro", o->macro, "Macro-scale values: Table B.7-style CSV")->required();
    sub->add_option("--environment", o->environment, "Micro-scale environment column (default dry_air)");
    sub->add_option("--alias", o->aliases, "Macro name = micro name, e.g. FA=CFA (repeatable)");
    sub->add_option("--materials", o->materials, "Keep only micro pairs of these materials, e.g. PC,GGBFS,CFA");
    sub->add_flag("--json", o->json, "JSON output");
    set_action(sub, [o] { return run_compare(*o); });
  }
  {
    auto o = std::make_shared<TableCmd>();
    auto* sub = fr_app->add_subcommand(
        "table", "Thesis-style friction table, pair x environment (like Table A.2); also reached as `afm table friction`");
    sub->add_option("--input", o->inputs, "Result JSON files, set-point series or Table A.2-style CSVs")->required();
    sub->add_option("--format", o->format, "markdown, csv, latex or json (default markdown)");
    sub->add_option("--digits", o->digits, "Decimals (default 3)");
    set_action(sub, [o] { return run_table(*o); });
  }
  {
    auto o = std::make_shared<GenerateCmd>();
    auto* sub = fr_app->add_subcommand("generate", "Reproducible synthetic data (set-point series, load series, direct shear)");
    sub->add_option("kind", o->kind, "setpoint, load or shear")->required();
    sub->add_option("--seed", o->seed, "Random seed (default 1)");
    sub->add_option("--mu", o->mu, fmt::format("True friction coefficient (default: setpoint {:g}, shear {:g})",
                                                     fr::SetpointGeneratorOptions{}.mu, fr::ShearGeneratorOptions{}.mu));
    sub->add_option("--probe", o->probe, "Probe material (setpoint)");
    sub->add_option("--sample", o->sample, "Sample material (setpoint)");
    sub->add_option("--environment", o->environment, "Environment (setpoint)");
    sub->add_option("--f0", o->f0, "Friction at zero load (load), default 2nN");
    sub->add_option("--lc", o->lc, "Critical load Lc (load), default 10nN");
    sub->add_option("--alpha", o->alpha, "COS transition parameter 0 (DMT) .. 1 (JKR) (load), default 1");
    sub->add_option("--noise", o->noise, "Friction noise sd (load), default 0.05nN");
    sub->add_option("-o,--output", o->out, "Write to this file instead of standard output");
    add_hidden_aliases(sub, {{"--out", "--output", &o->out}});
    set_action(sub, [o] { return run_generate(*o); });
  }
}

}  // namespace afm::cli
