#include "option_ranges.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>

#include <fmt/format.h>

#include "afm/error.hpp"

namespace afm::cli {

namespace {

namespace d = units::dim;
constexpr units::Dimension kViscosity{{-1, 1, -1, 0, 0, 0}};      // Pa*s
constexpr units::Dimension kVolume{{3, 0, 0, 0, 0, 0}};           // m^3
constexpr units::Dimension kLateralCalibration{{-1, 0, 1, 1, 0, 0}};  // N/V
constexpr double kInf = INFINITY;

// The physical range of every option, wide enough for any AFM or DEM set-up a person would
// run, narrow enough to refuse what no one would (a 1 m deflection, a 1e308 nm tip).
// Sources of the bounds: cantilever stiffnesses 1e-4..1e3 N/m and InvOLS 1..1000 nm/V
// (Butt, Cappella & Kappl 2005, Surf. Sci. Rep. 59, 1), Hamaker constants |A| < 1e-18 J
// (Israelachvili 2011, Intermolecular and Surface Forces, Table 13.2), Poisson ratios
// -1 < nu <= 0.5 (thermodynamic stability of an isotropic solid), Young's moduli from soft
// gels (1 Pa) to diamond (1.2 TPa). Each bound keeps a factor of ten or more of margin.
// The dimension tells apart a flag that two commands use for different quantities
// (--noise: a deflection in `afm simulate`, a force in `afm friction generate`).
const OptionRange kRanges[] = {
    // Calibration and geometry of the probe.
    {"--spring-constant", d::stiffness, 1e-5, 1e5, "N/m", 1.0, "a cantilever spring constant", true, false},
    {"--k", d::stiffness, 1e-5, 1e5, "N/m", 1.0, "a cantilever spring constant", true, false},
    {"--spring-constant-u", d::stiffness, 0.0, 1e5, "N/m", 1.0, "an uncertainty of the spring constant", false, false},
    {"--k-u", d::stiffness, 0.0, 1e5, "N/m", 1.0, "an uncertainty of the spring constant", false, false},
    {"--spring-constant-u95", d::stiffness, 0.0, 1e5, "N/m", 1.0, "an uncertainty of the spring constant", false, false},
    {"--sensitivity", d::sensitivity, 1e-12, 1e-3, "nm/V", 1e-9, "a deflection sensitivity (InvOLS)", true, false},
    {"--z-sensitivity", d::sensitivity, 1e-12, 1e-3, "nm/V", 1e-9, "a z (piezo) sensitivity", true, false},
    {"--z-sensitivity-u95", d::sensitivity, 0.0, 1e-3, "nm/V", 1e-9, "an uncertainty of the z sensitivity", false, false},
    {"--tip-radius", d::length, 1e-10, 1e-3, "nm", 1e-9, "a tip radius", true, false},
    {"--radius", d::length, 1e-10, 1e-3, "nm", 1e-9, "a tip or asperity radius", true, false},
    {"--tip-radius-u", d::length, 0.0, 1e-3, "nm", 1e-9, "an uncertainty of the radius", false, false},
    {"--radius-u", d::length, 0.0, 1e-3, "nm", 1e-9, "an uncertainty of the radius", false, false},
    {"--radii", d::length, 1e-10, 1e-3, "nm", 1e-9, "an asperity radius", true, false},
    {"--radii-u", d::length, 0.0, 1e-3, "nm", 1e-9, "an uncertainty of an asperity radius", false, false},
    {"--asperity-radius", d::length, 1e-11, 1e-3, "nm", 1e-9, "an asperity radius", true, false},
    {"--cantilever-length", d::length, 1e-6, 1e-2, "um", 1e-6, "a cantilever length", true, false},
    {"--cantilever-length-u95", d::length, 0.0, 1e-2, "um", 1e-6, "an uncertainty of the cantilever length", false, false},
    {"--tip-height", d::length, 1e-8, 1e-3, "um", 1e-6, "a tip height", true, false},
    {"--tip-height-u95", d::length, 0.0, 1e-3, "um", 1e-6, "an uncertainty of the tip height", false, false},
    {"--cantilever-angle", d::angle, 0.0, 90 * units::deg, "deg", units::deg, "a cantilever tilt angle", false, true},
    {"--cantilever-angle-u95", d::angle, 0.0, 90 * units::deg, "deg", units::deg, "an uncertainty of the tilt angle", false, false},
    {"--angle", d::angle, 0.0, 90 * units::deg, "deg", units::deg, "a facet angle", true, true},
    {"--angle-u95", d::angle, 0.0, 90 * units::deg, "deg", units::deg, "an uncertainty of the facet angle", false, false},
    {"--calibration", kLateralCalibration, 0.0, 1.0, "nN/V", 1e-9, "a lateral calibration factor", true, false},
    {"--calibration-u95", kLateralCalibration, 0.0, 1.0, "nN/V", 1e-9, "an uncertainty of the lateral calibration", false, false},
    // Measured values: deflections, forces, energies.
    {"--deflection", d::length, 0.0, 1e-4, "nm", 1e-9, "a pull-off deflection", true, false},
    {"--deflection-u", d::length, 0.0, 1e-4, "nm", 1e-9, "an uncertainty of the deflection", false, false},
    {"--force", d::force, 0.0, 1e-3, "nN", 1e-9, "a pull-off force", true, false},
    {"--force-u", d::force, 0.0, 1e-3, "nN", 1e-9, "an uncertainty of the force", false, false},
    {"--pulloff", d::force, 0.0, 1e-3, "nN", 1e-9, "a pull-off force", false, false},
    {"--pulloff-u95", d::force, 0.0, 1e-3, "nN", 1e-9, "an uncertainty of the pull-off force", false, false},
    {"--adhesion", d::force, 0.0, 1e-3, "nN", 1e-9, "an adhesion force", false, false},
    {"--adhesion-u95", d::force, 0.0, 1e-3, "nN", 1e-9, "an uncertainty of the adhesion", false, false},
    {"--load", d::force, -1e-3, 1e-3, "nN", 1e-9, "a normal load", false, false},
    {"--load-u95", d::force, 0.0, 1e-3, "nN", 1e-9, "an uncertainty of the load", false, false},
    {"--f0", d::force, -1e-3, 1e-3, "nN", 1e-9, "a friction force at zero load", false, false},
    {"--lc", d::force, 0.0, 1e-3, "nN", 1e-9, "a critical load", false, false},
    {"--noise", d::force, 0.0, 1e-3, "nN", 1e-9, "a force noise level", false, false},
    {"--noise", d::length, 0.0, 1e-4, "nm", 1e-9, "a deflection noise level", false, false},
    {"--hamaker", d::energy, -1e-17, 1e-17, "J", 1.0, "a Hamaker constant", false, false},
    {"--medium-reference", d::energy, -1e-17, 1e-17, "J", 1.0, "a Hamaker constant", false, false},
    {"--medium-reference-u", d::energy, 0.0, 1e-17, "J", 1.0, "an uncertainty of a Hamaker constant", false, false},
    // Distances of the models and of the simulated approach.
    {"--d0", d::length, 1e-12, 1e-7, "nm", 1e-9, "a cut-off distance", true, false},
    {"--cutoff", d::length, 1e-12, 1e-7, "nm", 1e-9, "a cut-off distance", true, false},
    {"--outer-cutoff", d::length, 1e-11, 1e-3, "nm", 1e-9, "an outer cut-off distance", true, false},
    {"--apex-height", d::length, 0.0, 1e-3, "nm", 1e-9, "a height below the apex", true, false},
    {"--min-prominence", d::length, 0.0, 1e-3, "nm", 1e-9, "a peak prominence", true, false},
    {"--pixel-size", d::length, 1e-12, 1e-3, "nm", 1e-9, "a pixel size", true, false},
    {"--half-angle", d::angle, 0.0, 90 * units::deg, "deg", units::deg, "a half-opening angle", true, true},
    {"--max-indentation", d::length, 0.0, 1e-3, "nm", 1e-9, "an indentation depth", true, false},
    {"--thickness", d::length, 0.0, 1.0, "um", 1e-6, "a sample thickness", true, false},
    // Incompressible samples (cells, gels: nu = 0.5) are the usual case of an indentation fit.
    {"--sample-poisson", d::none, -1.0, 0.5, "", 1.0, "a Poisson ratio", true, false},
    {"--force-fraction", d::none, 0.0, 1.0, "", 1.0, "a fraction of the maximum force", true, false},
    // The Maugis parameter: 0.01 is DMT, 100 JKR to 0.1 % in the pull-off coefficient.
    {"--md-lambda", d::none, 0.0, 1e3, "", 1.0, "a Maugis parameter", true, false},
    {"--start-gap", d::length, 0.0, 1e-3, "nm", 1e-9, "a start gap", false, false},
    {"--press-travel", d::length, 0.0, 1e-3, "nm", 1e-9, "a travel beyond contact", false, false},
    {"--retract-beyond", d::length, 0.0, 1e-3, "nm", 1e-9, "a retract distance", false, false},
    {"--output-spacing", d::length, 1e-13, 1e-4, "nm", 1e-9, "a sample spacing", true, false},
    {"--baseline-offset", d::length, -1e-4, 1e-4, "nm", 1e-9, "a deflection offset", false, false},
    {"--interference-amplitude", d::length, 0.0, 1e-4, "nm", 1e-9, "an interference amplitude", false, false},
    {"--interference-period", d::length, 1e-10, 1.0, "nm", 1e-9, "an interference period", true, false},
    {"--debye-length", d::length, 1e-11, 1e-3, "nm", 1e-9, "a Debye length", true, false},
    // Speeds, times, stiffnesses of the simulated set-up.
    {"--speed", d::velocity, 1e-12, 1.0, "um/s", 1e-6, "a piezo speed", true, false},
    {"--retract-speed", d::velocity, 1e-12, 1.0, "um/s", 1e-6, "a piezo speed", true, false},
    {"--drift-rate", d::velocity, -1e-3, 1e-3, "nm/s", 1e-9, "a drift rate", false, false},
    {"--gap-drift-rate", d::velocity, -1e-3, 1e-3, "nm/s", 1e-9, "a drift rate", false, false},
    {"--time-step", d::time, 1e-18, 1e-3, "ns", 1e-9, "a time step", true, false},
    {"--cantilever-stiffness", d::stiffness, 1e-5, 1e9, "N/m", 1.0, "a stiffness", true, false},
    {"--piezo-stiffness", d::stiffness, 1e-5, 1e9, "N/m", 1.0, "a stiffness", true, false},
    {"--tip-wall-stiffness", d::stiffness, 1e-5, 1e9, "N/m", 1.0, "a stiffness", true, false},
    {"--contact-stiffness", d::stiffness, 1e-5, 1e9, "N/m", 1.0, "a stiffness", true, false},
    {"--series-stiffness", d::stiffness, 1e-5, 1e9, "N/m", 1.0, "a stiffness", true, false},
    {"--stiffness", d::none, 1e-5, 1e9, "N/m", 1.0, "a stiffness in N/m", true, false},
    // Materials and environment.
    {"--E1", d::pressure, 1.0, 1e13, "GPa", 1e9, "a Young's modulus", true, false},
    {"--E2", d::pressure, 1.0, 1e13, "GPa", 1e9, "a Young's modulus", true, false},
    {"--youngs-modulus", d::pressure, 1.0, 1e13, "GPa", 1e9, "a Young's modulus", true, false},
    {"--probe-youngs-modulus", d::pressure, 1.0, 1e13, "GPa", 1e9, "a Young's modulus", true, false},
    {"--reduced-modulus", d::pressure, 1.0, 1e13, "GPa", 1e9, "a reduced modulus", true, false},
    {"--nu1", d::none, -1.0, 0.5, "", 1.0, "a Poisson ratio", true, true},
    {"--nu2", d::none, -1.0, 0.5, "", 1.0, "a Poisson ratio", true, true},
    {"--poisson", d::none, -1.0, 0.5, "", 1.0, "a Poisson ratio", true, true},
    {"--probe-poisson", d::none, -1.0, 0.5, "", 1.0, "a Poisson ratio", true, true},
    {"--surface-tension", d::stiffness, 0.0, 1.0, "N/m", 1.0, "a surface tension", true, false},
    {"--contact-angle", d::angle, 0.0, 180 * units::deg, "deg", units::deg, "a contact angle", false, false},
    {"--bridge-volume", kVolume, 0.0, 1e-9, "m^3", 1.0, "a liquid bridge volume", true, false},
    {"--viscosity", kViscosity, 0.0, 1e6, "Pa*s", 1.0, "a viscosity", true, false},
    {"--tip-potential", d::voltage, -10.0, 10.0, "mV", 1e-3, "a surface potential", false, false},
    {"--sample-potential", d::voltage, -10.0, 10.0, "mV", 1e-3, "a surface potential", false, false},
    {"--ionic-strength", d::concentration, 0.0, 1e4, "mol/m^3", 1.0, "an ionic strength", true, false},
    {"--permittivity", d::none, 1.0, 1e4, "", 1.0, "a relative permittivity", false, false},
    {"--humidity", d::none, 0.0, 1.0, "", 1.0, "a relative humidity (0..1)", false, false},
    {"--ph", d::none, 0.0, 14.0, "", 1.0, "a pH", false, false},
    {"--mu", d::none, 0.0, 100.0, "", 1.0, "a friction coefficient", false, false},
    {"--vd-slope", d::none, -1.0, 1.0, "", 1.0, "a virtual-deflection slope (m/m)", false, false},
    // Dimensionless settings of the analyses.
    {"--alpha", d::none, 0.0, 1.0, "", 1.0, "a parameter between 0 and 1", false, false},
    {"--asperity-fraction", d::none, 0.0, 1.0, "", 1.0, "a ratio a/R", false, false},
    {"--baseline-fraction", d::none, 0.0, 1.0, "", 1.0, "a fraction", true, false},
    {"--edge-fraction", d::none, 0.0, 0.5, "", 1.0, "a fraction of a line", false, true},
    {"--d0-u-rel", d::none, 0.0, 1.0, "", 1.0, "a relative uncertainty", false, false},
    {"--drag-coefficient", d::none, 0.0, 1e6, "", 1.0, "a multiple of Stokes drag", true, false},
    {"--min-delta-bic", d::none, 0.0, 1e9, "", 1.0, "a BIC decrease", false, false},
    {"--false-alarm", d::none, 0.0, 1.0, "", 1.0, "a probability between 0 and 1", true, true},
    // Counts and sizes.
    {"--width", d::none, 16, 20000, "", 1.0, "a width in pixels", false, false},
    {"--height", d::none, 16, 20000, "", 1.0, "a height in pixels", false, false},
    {"--digits", d::none, 0, 17, "", 1.0, "a number of decimals", false, false},
    {"--mc-draws", d::none, 100, 1e8, "", 1.0, "a number of Monte Carlo draws", false, false},
    {"--threads", d::none, 0, 1024, "", 1.0, "a number of threads", false, false},
    {"--bins", d::none, 0, 1e5, "", 1.0, "a number of bins", false, false},
    {"--points", d::none, 10, 1e8, "", 1.0, "a number of points", false, false},
    {"--fit-radius", d::none, 1, 1000, "", 1.0, "a radius in pixels", false, false},
    {"--neighbourhood", d::none, 1, 1000, "", 1.0, "a window half-width in pixels", false, false},
    {"--max-peaks", d::none, 1, 1e7, "", 1.0, "a number of peaks", false, false},
    {"--max-curves", d::none, 0, 1e9, "", 1.0, "a number of curves", false, false},
    {"--max-figures", d::none, 0, 1e5, "", 1.0, "a number of figures", false, false},
    {"--lines", d::none, 1, 1e6, "", 1.0, "a number of lines", false, false},
    {"--dem-max-steps", d::none, 1, 1e13, "", 1.0, "a number of time steps", false, false},
};

// A bound with an SI prefix that keeps its mantissa in [1, 1000): "0.1 nm" is "100 pm",
// 1e-3 m is "1 mm". Units without a prefix (deg, m^3, Pa*s, mol/m^3) print as they are.
std::string bound(double v, const OptionRange& r) {
  if (r.unit.empty()) return fmt::format("{:g}", v);
  const bool prefixed = r.unit_SI != 1.0 && r.unit != "deg";
  if (!prefixed && r.unit_SI != 1.0) return fmt::format("{:g} {}", v / r.unit_SI, r.unit);
  const std::string_view base = prefixed ? r.unit.substr(1) : r.unit;
  if (base.find_first_of("^*") != std::string_view::npos || base.rfind("mol", 0) == 0 || base == "J" ||
      v == 0.0)
    return fmt::format("{:g} {}", v, base);
  static constexpr const char* kPrefix[] = {"f", "p", "n", "u", "m", "", "k", "M", "G", "T"};
  int e = static_cast<int>(std::floor(std::log10(std::abs(v)) / 3.0));
  e = std::clamp(e, -5, 4);
  return fmt::format("{:g} {}{}", v / std::pow(10.0, 3 * e), kPrefix[e + 5], base);
}

}  // namespace

const OptionRange* find_option_range(std::string_view flag, const units::Dimension& dimension) {
  for (const auto& r : kRanges)
    if (r.flag == flag && r.dimension == dimension) return &r;
  return nullptr;
}

std::string range_violation(std::string_view flag, const units::Dimension& dimension, double v,
                            std::string_view text) {
  if (!std::isfinite(v)) return fmt::format("'{}' is not a finite value", text);
  const OptionRange* r = find_option_range(flag, dimension);
  if (r == nullptr) return {};
  const bool low_ok = r->open_low ? v > r->low : v >= r->low;
  const bool high_ok = r->open_high ? v < r->high : v <= r->high;
  if (low_ok && high_ok) return {};
  return fmt::format("{} is outside the range {}{} .. {}{} ({})", text, r->open_low ? "> " : "", bound(r->low, *r),
                     r->open_high ? "< " : "", bound(r->high, *r), r->what);
}

double option_quantity(std::string_view text, const units::Dimension& expected, std::string_view flag,
                       std::string_view default_unit) {
  if (text.find_first_not_of(" \t") == std::string_view::npos)
    throw InvalidArgument(fmt::format("{}: empty value (give a number with its unit)", flag));
  return option_value(flag, expected, units::parse_quantity(text, expected, flag, default_unit), text);
}

double option_value(std::string_view flag, const units::Dimension& dimension, double v, std::string_view text) {
  if (auto why = range_violation(flag, dimension, v, text); !why.empty())
    throw InvalidArgument(fmt::format("{}: {}", flag, why));
  return v;
}

namespace {

std::string check_value(const std::string& flag, const std::string& text) {
  if (text.find_first_not_of(" \t") == std::string::npos) return "empty value";
  if (find_option_range(flag, units::dim::none) == nullptr) return {};
  double v = 0.0;
  try {
    v = units::parse_quantity(text, units::dim::none, flag);
  } catch (const Error&) {
    return {};  // not a plain number: the option's own conversion reports it
  }
  return range_violation(flag, units::dim::none, v, text);
}

void add_checks(CLI::App& app) {
  for (CLI::Option* opt : app.get_options()) {
    if (opt->get_type_size_max() == 0 || opt->get_lnames().empty()) continue;  // flags, positionals
    const std::string flag = "--" + opt->get_lnames().front();
    opt->check(CLI::Validator([flag](std::string& s) { return check_value(flag, s); }, "", "range"));
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) add_checks(*sub);
}

}  // namespace

void add_option_checks(CLI::App& app) { add_checks(app); }

}  // namespace afm::cli
