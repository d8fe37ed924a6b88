// afm hamaker: the Hamaker constant from a pull-off (thesis eq. 3.5) with GUM uncertainty
// (autodiff sensitivities, budget) and a Monte Carlo interval; from summary numbers or
// from an `afm pulloff --json` result.
#include <cmath>
#include <iostream>
#include <memory>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/hamaker.hpp"
#include "afm/units.hpp"
#include "afm/utf8.hpp"
#include "cli_common.hpp"
#include "option_ranges.hpp"
#include "pulloff_json.hpp"
#include "commands.hpp"
#include "contact_cli.hpp"
#include "fit_cli.hpp"

namespace afm::cli {

namespace {

namespace cc = contact_cli;

struct HamakerOptions {
  std::string deflection, deflection_u, k, k_u, force, force_u, radius, radius_u;
  std::string d0 = "0.165nm";
  std::string d0_u_rel = "0.10";
  std::string model = "dmt";
  bool model_defaulted = false;  // --model not given
  std::string rule = "thesis";
  std::string stated = "95";
  std::string E1, nu1, E2, nu2;
  std::vector<std::string> correlations;
  std::string medium_reference, medium_reference_u;
  std::string from_pulloff;
  std::string from_fit;
  std::string material, group, environment;
  std::size_t draws = 200000;
  std::uint64_t seed = 20120501;
  bool no_mc = false;
  bool json = false;
  bool assume_typical_u = false;  // k and R without a stated uncertainty get typical ones
};

contact::HamakerRequest base_request(const HamakerOptions& o) {
  contact::HamakerRequest q;
  q.cutoff_m = cc::positive_quantity(o.d0, units::dim::length, "--d0");
  q.cutoff_u_rel = cc::plain(o.d0_u_rel, "--d0-u-rel");
  if (o.stated == "95" || o.stated == "expanded95" || o.stated == "95%") {
    q.stated = uncertainty::Stated::expanded95;
  } else if (o.stated == "standard") {
    q.stated = uncertainty::Stated::standard;
  } else {
    throw InvalidArgument("--uncertainty: expected 95 or standard, found '" + o.stated + "'");
  }
  q.model = contact::parse_model_choice(o.model);
  q.rule = contact::parse_regime_rule(o.rule);
  const bool any_elastic = !o.E1.empty() || !o.nu1.empty() || !o.E2.empty() || !o.nu2.empty();
  if (any_elastic) {
    if (o.E1.empty() || o.nu1.empty() || o.E2.empty() || o.nu2.empty())
      throw InvalidArgument("--E1, --nu1, --E2, --nu2: give all four elastic constants");
    contact::ElasticPair e;
    e.E1_Pa = option_quantity(o.E1, units::dim::pressure, "--E1");
    e.nu1 = cc::plain(o.nu1, "--nu1");
    e.E2_Pa = option_quantity(o.E2, units::dim::pressure, "--E2");
    e.nu2 = cc::plain(o.nu2, "--nu2");
    q.elastic = e;
  }
  for (const auto& c : o.correlations) {
    // "a,b,r"
    const auto p1 = c.find(','), p2 = c.rfind(',');
    if (p1 == std::string::npos || p2 == p1)
      throw InvalidArgument("--correlation: expected NAME,NAME,r (e.g. k,deflection,-0.3), found '" + c + "'");
    q.correlations.push_back({c.substr(0, p1), c.substr(p1 + 1, p2 - p1 - 1),
                              units::parse_number(c.substr(p2 + 1), "--correlation r")});
  }
  if (!o.medium_reference.empty()) {
    q.medium_reference_J = cc::positive_quantity(o.medium_reference, units::dim::energy, "--medium-reference");
    if (!o.medium_reference_u.empty())
      q.medium_reference_u_J = option_quantity(o.medium_reference_u, units::dim::energy, "--medium-reference-u");
  }
  q.monte_carlo = !o.no_mc;
  q.mc.draws = o.draws;
  q.mc.seed = o.seed;
  return q;
}

std::optional<double> uq(const std::string& t, const units::Dimension& d, const char* f) {
  return cc::quantity(t, d, f);
}

// The uncertainty of k or R: the option's value; else, with --assume-typical-u, the typical
// relative standard uncertainty of afm/hamaker.hpp in the request's convention (noted in
// `assumed`); else 0, which the library warns about.
double input_u(const std::string& text, double value, double typical_rel, const units::Dimension& d,
               const char* option, const HamakerOptions& o, uncertainty::Stated stated,
               std::vector<std::string>& assumed) {
  if (!text.empty()) return option_quantity(text, d, option);
  if (!o.assume_typical_u) return 0.0;
  assumed.push_back(fmt::format("{} not given: a typical {:.0f} % standard uncertainty is assumed "
                                "(--assume-typical-u)", option, 100.0 * typical_rel));
  const double u = typical_rel * value;
  return stated == uncertainty::Stated::expanded95 ? uncertainty::kCoverageFactor95 * u : u;
}

nlohmann::json result_json(const contact::HamakerResult& r, const contact::HamakerRequest& q) {
  nlohmann::json j;
  j["model"] = std::string(contact::to_string(r.model));
  j["model_reason"] = r.model_reason;
  j["hamaker_J"] = r.hamaker.value;
  j["u95_J"] = r.hamaker.gum.expanded_uncertainty;
  j["u_standard_J"] = r.hamaker.gum.standard_uncertainty;
  j["coverage"] = 0.95;
  j["coverage_factor"] = r.hamaker.gum.coverage_factor;
  j["inputs_stated_as"] = std::string(uncertainty::to_string(r.stated));
  j["budget"] = cc::budget_json(r.hamaker.gum);
  j["monte_carlo"] = r.hamaker.mc ? cc::monte_carlo_json(*r.hamaker.mc, "_J") : nlohmann::json(nullptr);
  j["tabor"] = opt(r.tabor);
  j["tabor_convention"] = "thesis";
  j["tabor_work_of_adhesion"] = opt(r.tabor_work_of_adhesion);
  j["maugis_lambda"] = opt(r.maugis_lambda);
  const auto& regime = q.rule == contact::RegimeRule::thesis ? r.regime_thesis : r.regime_map;
  j["regime"] = regime ? nlohmann::json(std::string(contact::to_string(*regime))) : nlohmann::json(nullptr);
  j["regime_rule"] = std::string(contact::to_string(q.rule));
  j["regime_johnson_greenwood"] =
      r.regime_map ? nlohmann::json(std::string(contact::to_string(*r.regime_map))) : nlohmann::json(nullptr);
  j["pulloff_force_N"] = r.pulloff_force_N;
  j["coefficient"] = r.coefficient;
  nlohmann::json in = nlohmann::json::array();
  for (const auto& x : r.inputs)
    in.push_back({{"name", x.name}, {"value", x.value}, {"u_standard", x.standard_uncertainty}, {"unit", x.unit}});
  j["inputs"] = in;
  if (r.combined) {
    nlohmann::json c;
    c["relation"] = "A131 = A132^2 / A_ref (thesis eq. 3.9)";
    c["reference_J"] = *q.medium_reference_J;
    c["hamaker_J"] = r.combined->value;
    c["u95_J"] = r.combined->gum.expanded_uncertainty;
    c["budget"] = cc::budget_json(r.combined->gum);
    c["monte_carlo"] = r.combined->mc ? cc::monte_carlo_json(*r.combined->mc, "_J") : nlohmann::json(nullptr);
    j["A131"] = c;
  }
  j["warnings"] = r.warnings;
  return j;
}

void print_text(const contact::HamakerResult& r, const contact::HamakerRequest& q, const std::string& title) {
  constexpr double u = units::hamaker_unit_J;
  if (!title.empty()) fmt::print("{}\n", title);
  fmt::print("  model: {} ({})\n", contact::to_string(r.model), r.model_reason);
  fmt::print("  pull-off force: {:.4g} nN, coefficient c = {:.4f}\n", r.pulloff_force_N / 1e-9, r.coefficient);
  fmt::print("  Hamaker constant: {:.2f} +- {:.2f} x 1e-20 J (95 %, k = {:.2f}; inputs stated as {})\n",
             r.hamaker.value / u, r.hamaker.gum.expanded_uncertainty / u, r.hamaker.gum.coverage_factor,
             uncertainty::to_string(r.stated));
  fmt::print("  budget (share of variance):");
  for (const auto& b : r.hamaker.gum.budget) fmt::print(" {} {:.1f} %", b.input, 100.0 * b.share + 0.0);  // + 0.0: no "-0.0"
  fmt::print("\n");
  if (r.hamaker.mc) {
    const auto& m = *r.hamaker.mc;
    fmt::print("  Monte Carlo ({} draws, seed {}): mean {:.2f}, 95 % interval [{:.2f}, {:.2f}] x 1e-20 J{}{}\n",
               m.draws, m.seed, m.mean / u, m.low / u, m.high / u, m.asymmetric ? ", asymmetric" : "",
               m.gum_validated ? ", GUM validated"
                               : ", GUM interval not validated: its ends differ from the Monte Carlo ones by more "
                                 "than the numerical tolerance (JCGM 101 section 8), so quote the Monte Carlo "
                                 "interval");
  }
  if (r.tabor) {
    fmt::print("  Tabor parameter {:.3f} (thesis convention; {:.3f} with W), Maugis lambda {:.3f}: {} by the "
               "thesis rule, {} on the Johnson-Greenwood map\n",
               *r.tabor, *r.tabor_work_of_adhesion, *r.maugis_lambda, contact::to_string(*r.regime_thesis),
               contact::to_string(*r.regime_map));
  }
  if (r.combined) {
    fmt::print("  A131 = A132^2 / {:.3g}e-20 J (eq. 3.9): {:.2f} +- {:.2f} x 1e-20 J", *q.medium_reference_J / u,
               r.combined->value / u, r.combined->gum.expanded_uncertainty / u);
    if (r.combined->mc)
      fmt::print(", Monte Carlo [{:.2f}, {:.2f}]", r.combined->mc->low / u, r.combined->mc->high / u);
    fmt::print("\n");
  }
}

// The library says "DMT as requested"; when nobody asked, say that DMT is only the default.
contact::HamakerResult estimate(const contact::HamakerRequest& q, const HamakerOptions& o) {
  contact::HamakerResult r = contact::estimate_hamaker(q);
  if (o.model_defaulted && q.model == contact::ModelChoice::dmt)
    r.model_reason = "DMT, the default; --model auto chooses DMT, JKR or Maugis-Dugdale by the Tabor parameter";
  return r;
}

// A result that is not finite is never printed as a number (inputs at the edge of their
// ranges can still overflow the model): the run stops with the value that overflowed.
void require_finite(const contact::HamakerResult& r) {
  auto check = [](double v, const char* what) {
    if (!std::isfinite(v))
      throw InvalidArgument(fmt::format("hamaker: the inputs give a non-finite {} ({}); check the option values", what, v));
  };
  check(r.pulloff_force_N, "pull-off force");
  check(r.coefficient, "coefficient c");
  check(r.hamaker.value, "Hamaker constant");
  check(r.hamaker.gum.expanded_uncertainty, "uncertainty of the Hamaker constant");
  if (r.hamaker.mc) {
    check(r.hamaker.mc->mean, "Monte Carlo mean");
    check(r.hamaker.mc->low, "Monte Carlo interval");
    check(r.hamaker.mc->high, "Monte Carlo interval");
  }
  if (r.combined) check(r.combined->value, "A131");
}

void warn(const contact::HamakerResult& r, const std::vector<std::string>& assumed) {
  bool unstated = false;
  for (const auto& w : r.warnings) {
    std::cerr << "afm: warning: " << w << "\n";
    unstated = unstated || w.find("no uncertainty stated") != std::string::npos;
  }
  for (const auto& a : assumed) std::cerr << "afm: note: " << a << "\n";
  if (unstated)
    std::cerr << "afm: note: state it (--deflection-u, --spring-constant-u, --tip-radius-u, --force-u), or give "
                 "--assume-typical-u for typical k and R uncertainties (10 %, docs/contact.md)\n";
}

// What the interval of a one-curve group holds (it is not a spread of pull-offs).
std::string single_curve_note(const contact::PulloffGroup& g) {
  return g.curve_noise_m
             ? "no spread from one curve: the interval holds D0, k, R and this curve's baseline noise "
               "only, not the curve-to-curve scatter"
             : "no spread from one curve: the interval holds D0, k and R only (no pull-off uncertainty "
               "in the result), not the curve-to-curve scatter";
}

int run_from_pulloff(const HamakerOptions& o) {
  // A group with populations (PC: A and B) gives one row per population, as the thesis.
  const auto groups =
      contact::split_populations(read_pulloff_result(o.from_pulloff, /*accept_single_curve=*/true));
  const auto k_flag = uq(o.k, units::dim::stiffness, "--spring-constant");
  const auto r_flag = uq(o.radius, units::dim::length, "--tip-radius");
  nlohmann::json results = nlohmann::json::array();
  std::vector<FileError> errors;
  std::size_t ok = 0;
  for (const auto& g : groups) {
    try {
      const contact::HamakerRequest base = base_request(o);
      // --model auto / md need the moduli: the options win, else what the curves state.
      const bool elastic_from_files = !base.elastic && g.elastic.has_value();
      contact::HamakerRequest q = contact::hamaker_request_from(g, base, {k_flag, r_flag}, o.from_pulloff);
      std::vector<std::string> assumed;
      q.spring_constant_u_N_per_m = input_u(o.k_u, *q.spring_constant_N_per_m, contact::kTypicalSpringConstantURel,
                                            units::dim::stiffness, "--spring-constant-u", o, q.stated, assumed);
      q.radius_u_m = input_u(o.radius_u, q.radius_m, contact::kTypicalRadiusURel, units::dim::length,
                             "--tip-radius-u", o, q.stated, assumed);
      const auto r = estimate(q, o);
      require_finite(r);
      warn(r, assumed);
      nlohmann::json j = result_json(r, q);
      j["assumed_uncertainties"] = assumed;
      j["elastic_from"] = q.elastic ? nlohmann::json(elastic_from_files ? "metadata" : "options") : nlohmann::json(nullptr);
      j["key"] = g.population.empty() ? g.key : g.key + " (" + g.population + ")";
      j["material"] = g.key;
      j["group"] = g.population;
      j["environment"] = g.environment.empty() ? o.environment : g.environment;
      j["n"] = g.n;
      j["single_curve"] = g.single_curve;
      if (g.single_curve) {
        j["single_curve_note"] = single_curve_note(g);
        j["deflection_spread"] = nullptr;
        j["curve_noise_m"] = opt(g.curve_noise_m);
      }
      results.push_back(j);
      if (!o.json) {
        print_text(r, q, g.population.empty() ? fmt::format("group {} (n = {})", g.key, g.n)
                                               : fmt::format("group {}, population {} (n = {})", g.key,
                                                             g.population, g.n));
        if (g.single_curve) fmt::print("  n = 1: {}\n", single_curve_note(g));
        if (elastic_from_files)
          fmt::print("  moduli from the curves' metadata: probe E {:.4g} GPa, nu {:.3g}; sample E {:.4g} GPa, nu {:.3g}\n",
                     q.elastic->E1_Pa / 1e9, q.elastic->nu1, q.elastic->E2_Pa / 1e9, q.elastic->nu2);
      }
      ++ok;
    } catch (const Error& e) {
      errors.push_back({o.from_pulloff + " group " + g.key, e.what()});
    }
  }
  if (o.json) {
    nlohmann::json out;
    out["results"] = results;
    out["errors"] = errors_json(errors);
    std::cout << out.dump(2) << "\n";
  }
  report_errors(errors);
  return batch_exit_code(ok, errors);
}

int run_hamaker(const HamakerOptions& o) {
  if (!o.from_pulloff.empty()) return run_from_pulloff(o);
  if (!o.from_fit.empty())
    return run_hamaker_from_fit(o.from_fit, cc::positive_quantity(o.d0, units::dim::length, "--d0"),
                                cc::plain(o.d0_u_rel, "--d0-u-rel"), o.json);
  contact::HamakerRequest q = base_request(o);
  std::vector<std::string> assumed;
  if (!o.force.empty()) {
    if (!o.deflection.empty() || !o.k.empty())
      throw InvalidArgument("--force: give either --force or --deflection with --spring-constant, not both");
    q.force_N = option_quantity(o.force, units::dim::force, "--force");
    if (!o.force_u.empty()) q.force_u_N = option_quantity(o.force_u, units::dim::force, "--force-u");
  } else {
    if (o.deflection.empty()) throw InvalidArgument("--deflection (or --force, or --from-pulloff) is required");
    if (o.k.empty()) throw InvalidArgument("--spring-constant is required with --deflection");
    q.deflection_m = option_quantity(o.deflection, units::dim::length, "--deflection");
    if (!o.deflection_u.empty())
      q.deflection_u_m = option_quantity(o.deflection_u, units::dim::length, "--deflection-u");
    q.spring_constant_N_per_m = option_quantity(o.k, units::dim::stiffness, "--spring-constant");
    q.spring_constant_u_N_per_m = input_u(o.k_u, *q.spring_constant_N_per_m, contact::kTypicalSpringConstantURel,
                                          units::dim::stiffness, "--spring-constant-u", o, q.stated, assumed);
  }
  if (o.radius.empty()) throw InvalidArgument("--tip-radius is required");
  q.radius_m = option_quantity(o.radius, units::dim::length, "--tip-radius");
  q.radius_u_m = input_u(o.radius_u, q.radius_m, contact::kTypicalRadiusURel, units::dim::length, "--tip-radius-u", o,
                         q.stated, assumed);
  const auto r = estimate(q, o);
  require_finite(r);
  warn(r, assumed);
  if (o.json) {
    nlohmann::json j = result_json(r, q);
    j["assumed_uncertainties"] = assumed;
    j["material"] = to_valid_utf8(o.material);
    j["group"] = to_valid_utf8(o.group);
    j["environment"] = to_valid_utf8(o.environment);
    std::cout << j.dump(2) << "\n";
  } else {
    print_text(r, q, "");
  }
  return kOk;
}

}  // namespace

void setup_hamaker(CLI::App& app) {
  auto o = std::make_shared<HamakerOptions>();
  auto* sub = app.add_subcommand(
      "hamaker", "Hamaker constant from a pull-off, A = 12 D0^2 F/(c R), with GUM and Monte Carlo 95 %");
  sub->add_option("--deflection", o->deflection, "Pull-off deflection with unit, e.g. 104.54nm");
  sub->add_option("--deflection-u", o->deflection_u, "Its uncertainty (see --uncertainty), e.g. 1.40nm");
  sub->add_option("--spring-constant", o->k, "Spring constant, e.g. 0.485N/m");
  sub->add_option("--spring-constant-u", o->k_u, "Its uncertainty, e.g. 0.006N/m");
  sub->add_option("--force", o->force, "Pull-off force instead of deflection and k, e.g. 50.7nN");
  sub->add_option("--force-u", o->force_u, "Its uncertainty, e.g. 0.68nN");
  sub->add_option("--tip-radius", o->radius, "Tip (or equivalent asperity) radius, e.g. 76.98nm");
  sub->add_option("--tip-radius-u", o->radius_u, "Its uncertainty, e.g. 10.39nm");
  sub->add_option("--d0", o->d0, "Cut-off distance D0 (default 0.165nm, Israelachvili)");
  sub->add_option("--d0-u-rel", o->d0_u_rel, "Relative uncertainty of D0 (default 0.10, as the thesis)");
  auto* model = sub->add_option("--model", o->model,
                                "dmt (default), jkr, md (Maugis-Dugdale) or auto (by the Tabor parameter)");
  sub->add_option("--rule", o->rule, "Rule for --model auto: thesis (mu_T <1 DMT, >5 JKR; default) or map "
                                     "(Johnson-Greenwood lambda)");
  sub->add_option("--uncertainty", o->stated,
                  "How the uncertainties are stated: 95 (95 % half-widths, the thesis; default) or standard");
  sub->add_option("--E1", o->E1, "Young's modulus of the probe, e.g. 280GPa (md, auto, Tabor)");
  sub->add_option("--nu1", o->nu1, "Poisson ratio of the probe");
  sub->add_option("--E2", o->E2, "Young's modulus of the sample");
  sub->add_option("--nu2", o->nu2, "Poisson ratio of the sample");
  sub->add_option("--correlation", o->correlations,
                  "Correlation between two inputs (D0, deflection, k, R or F): NAME,NAME,r; repeatable");
  sub->add_option("--medium-reference", o->medium_reference,
                  "In a medium: A(probe, medium), e.g. 4.85e-20J (Si3N4 in water); adds A131 = A132^2/A_ref (eq. 3.9)");
  sub->add_option("--medium-reference-u", o->medium_reference_u, "Its uncertainty (default 0)");
  sub->add_option("--from-fit", o->from_fit,
                  "afm fit --json result (dmt/jkr fits): A = 24 pi D0^2 gamma, gamma = W/2, per curve");
  sub->add_option("--from-pulloff", o->from_pulloff,
                  "An `afm pulloff --json` result: one Hamaker constant per group (k, R from flags or the file)");
  sub->add_option("--material", o->material, "Label carried into the JSON (for `afm table`)");
  sub->add_option("--group", o->group, "Label carried into the JSON (e.g. A, B)");
  sub->add_option("--environment", o->environment, "Label carried into the JSON (e.g. air, water)");
  sub->add_option("--mc-draws", o->draws, "Monte Carlo draws (default 200000)");
  sub->add_option("--seed", o->seed, "Monte Carlo seed (default 20120501)");
  sub->add_flag("--no-mc", o->no_mc, "Skip the Monte Carlo propagation");
  sub->add_flag("--assume-typical-u", o->assume_typical_u,
                "Where --spring-constant-u or --tip-radius-u is not given, assume a typical 10 % standard uncertainty "
                "(thermal k calibration; imaged tip radius; docs/contact.md) instead of 0");
  sub->add_flag("--json", o->json, "JSON output (SI units)");
  add_hidden_aliases(sub, {{"--k", "--spring-constant", &o->k},
                           {"--k-u", "--spring-constant-u", &o->k_u},
                           {"--radius", "--tip-radius", &o->radius},
                           {"--radius-u", "--tip-radius-u", &o->radius_u}});
  sub->footer(kExitCodesHelp);
  set_action(sub, [o, model] {
    o->model_defaulted = model->count() == 0;
    return run_hamaker(*o);
  });
}

}  // namespace afm::cli
