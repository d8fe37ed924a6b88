// afm tabor: Tabor and Maugis parameters, the contact regime, and the pull-off
// coefficients (exact Maugis-Dugdale and Carpick-Ogletree-Salmeron) for a contact.
#include <iostream>
#include <memory>

#include <fmt/format.h>

#include "afm/contact.hpp"
#include "afm/error.hpp"
#include "afm/hamaker.hpp"
#include "afm/units.hpp"
#include "cli_common.hpp"
#include "option_ranges.hpp"
#include "commands.hpp"
#include "contact_cli.hpp"
#include "fit_cli.hpp"

namespace afm::cli {

namespace {

namespace cc = contact_cli;

struct TaborOptions {
  std::string hamaker, radius, E1, nu1, E2, nu2;
  std::string d0 = "0.165nm";
  std::string convention = "thesis";
  std::string from_fit;
  bool json = false;
};

int run_tabor(const TaborOptions& o) {
  if (!o.from_fit.empty())
    return run_tabor_from_fit(o.from_fit, cc::positive_quantity(o.d0, units::dim::length, "--d0"),
                              contact::parse_tabor_convention(o.convention), o.json);
  const double a = cc::positive_quantity(o.hamaker, units::dim::energy, "--hamaker");
  const double r = cc::positive_quantity(o.radius, units::dim::length, "--tip-radius");
  const double d0 = cc::positive_quantity(o.d0, units::dim::length, "--d0");
  for (auto [t, f] : {std::pair{&o.E1, "--E1"}, {&o.nu1, "--nu1"}, {&o.E2, "--E2"}, {&o.nu2, "--nu2"}})
    if (t->empty()) throw InvalidArgument(std::string(f) + " is required");
  contact::ElasticPair e;
  e.E1_Pa = option_quantity(o.E1, units::dim::pressure, "--E1");
  e.nu1 = cc::plain(o.nu1, "--nu1");
  e.E2_Pa = option_quantity(o.E2, units::dim::pressure, "--E2");
  e.nu2 = cc::plain(o.nu2, "--nu2");
  e.validate();
  const auto conv = contact::parse_tabor_convention(o.convention);
  const double estar = e.effective_modulus_Pa();
  const double mu = contact::tabor_parameter(a, r, estar, d0, conv);
  const double mu_thesis = contact::tabor_parameter(a, r, estar, d0, contact::TaborConvention::thesis);
  const double mu_w = contact::tabor_parameter(a, r, estar, d0, contact::TaborConvention::work_of_adhesion);
  const double lambda = contact::maugis_parameter(a, r, estar, d0);
  const contact::Regime regime = contact::regime_thesis_rule(mu);
  const contact::Regime map = contact::regime_johnson_greenwood(lambda);
  const double c_md = contact::md_pulloff_coefficient(lambda);
  const double c_cos = contact::cos_pulloff_coefficient(lambda);
  if (o.json) {
    nlohmann::json j;
    j["tabor"] = mu;
    j["maugis_lambda"] = lambda;
    j["regime"] = std::string(contact::to_string(regime));
    j["convention"] = std::string(contact::to_string(conv));
    j["regime_rule"] = "thesis (mu_T < 1 DMT, > 5 JKR, MD between)";
    j["regime_johnson_greenwood"] = std::string(contact::to_string(map));
    j["tabor_thesis"] = mu_thesis;
    j["tabor_work_of_adhesion"] = mu_w;
    j["maugis_lambda_basis"] = "1.157 x Tabor parameter with the work of adhesion (Johnson & Greenwood 1997)";
    j["effective_modulus_Pa"] = estar;
    j["work_of_adhesion_J_per_m2"] = forces::work_of_adhesion(a, d0);
    j["md_pulloff_coefficient"] = c_md;
    j["cos_pulloff_coefficient"] = c_cos;
    std::cout << j.dump(2) << "\n";
  } else {
    fmt::print("Tabor parameter: {:.3f} ({} convention; thesis {:.3f}, work of adhesion {:.3f})\n", mu,
               contact::to_string(conv), mu_thesis, mu_w);
    fmt::print("Maugis parameter lambda: {:.3f} (1.157 x the work-of-adhesion Tabor parameter)\n", lambda);
    fmt::print("Regime: {} by the thesis rule on {:.3f}; {} on the Johnson-Greenwood map\n",
               contact::to_string(regime), mu, contact::to_string(map));
    fmt::print("E* = {:.4g} GPa, W = {:.4g} J/m^2; pull-off coefficient c(lambda) = {:.4f} (exact MD), "
               "{:.4f} (COS)\n", estar / 1e9, forces::work_of_adhesion(a, d0), c_md, c_cos);
  }
  return kOk;
}

}  // namespace

void setup_tabor(CLI::App& app) {
  auto o = std::make_shared<TaborOptions>();
  auto* sub = app.add_subcommand("tabor", "Tabor / Maugis parameter and the contact regime (DMT, MD, JKR)");
  sub->add_option("--hamaker", o->hamaker, "Hamaker constant, e.g. 12.8e-20J");
  sub->add_option("--tip-radius", o->radius, "Tip radius, e.g. 35nm");
  sub->add_option("--E1", o->E1, "Young's modulus of body 1, e.g. 70.7GPa");
  sub->add_option("--nu1", o->nu1, "Poisson ratio of body 1 (-1 < nu < 0.5)");
  sub->add_option("--E2", o->E2, "Young's modulus of body 2, e.g. 280GPa");
  sub->add_option("--nu2", o->nu2, "Poisson ratio of body 2");
  sub->add_option("--d0", o->d0, "Cut-off distance D0 (default 0.165nm)");
  sub->add_option("--convention", o->convention,
                  "thesis (gamma = A/(24 pi D0^2), Table 3.3; default) or work-of-adhesion (W, textbook)");
  sub->add_option("--from-fit", o->from_fit,
                  "afm fit --json result (dmt/jkr fits): the Tabor parameter from each curve's fitted E* and W "
                  "(then --hamaker, --tip-radius, --E1.. are not needed)");
  sub->add_flag("--json", o->json, "JSON output");
  add_hidden_aliases(sub, {{"--radius", "--tip-radius", &o->radius}});
  sub->footer(kExitCodesHelp);
  set_action(sub, [o] { return run_tabor(*o); });
}

}  // namespace afm::cli
