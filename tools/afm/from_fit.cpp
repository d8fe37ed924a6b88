// `afm hamaker --from-fit RESULT.json` and `afm tabor --from-fit RESULT.json`: the Hamaker
// constant and the Tabor parameter of every curve of an `afm fit --json` result from its
// fitted W and E* (issue 17 item 4).
#include <cmath>
#include <fstream>
#include <iostream>

#include <fmt/format.h>

#include "afm/contact.hpp"
#include "afm/error.hpp"
#include "cli_common.hpp"
#include "fit_cli.hpp"

namespace afm::cli {

namespace {

struct FitEntry {
  std::string key;  ///< "file (curve i)"
  double estar = 0.0, W = 0.0, W_u95 = 0.0, R = 0.0;
};

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("{}: cannot open the afm fit result", path));
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw Error(fmt::format("{}: byte {}: not JSON, expected the output of afm fit --json ({})", path, e.byte, e.what()));
  }
}

/// The curves of an afm fit result that carry E*, W and R; the others are listed in `errors`.
std::vector<FitEntry> fit_entries(const std::string& path, std::vector<FileError>& errors) {
  const nlohmann::json j = read_json(path);
  if (!j.is_object() || !j.contains("curves") || !j["curves"].is_array())
    throw Error(fmt::format("{}: expected the JSON of afm fit --json (an object with \"curves\")", path));
  std::vector<FitEntry> out;
  for (std::size_t i = 0; i < j["curves"].size(); ++i) {
    const auto& c = j["curves"][i];
    const std::string key = fmt::format("{} (curve {})", c.value("file", path), c.value("index", i));
    auto number = [&](const char* k) -> std::optional<double> {
      if (!c.contains(k) || !c[k].is_number()) return std::nullopt;
      return c[k].get<double>();
    };
    const auto estar = number("reduced_modulus_Pa"), W = number("work_of_adhesion_J_per_m2"), R = number("radius_m");
    if (!estar || !W || !R || !(*W > 0.0)) {
      errors.push_back({key, fmt::format("curves[{}]: needs reduced_modulus_Pa, a positive work_of_adhesion_J_per_m2 "
                                         "and radius_m (fit with --model dmt, jkr or md)", i)});
      continue;
    }
    out.push_back({key, *estar, *W, number("work_of_adhesion_J_per_m2_u95").value_or(0.0), *R});
  }
  return out;
}

}  // namespace

int run_hamaker_from_fit(const std::string& path, double d0, double d0_u_rel, bool json) {
  std::vector<FileError> errors;
  const auto entries = fit_entries(path, errors);
  nlohmann::json results = nlohmann::json::array();
  for (const auto& e : entries) {
    const double A = forces::hamaker_from_work_of_adhesion(e.W, d0);
    // A = 12 pi D0^2 W: relative 95 % half-widths add in quadrature, D0 counted twice.
    const double u95 = A * std::hypot(e.W_u95 / e.W, 2.0 * d0_u_rel);
    if (json) {
      results.push_back({{"key", e.key}, {"hamaker_J", A}, {"u95_J", u95}, {"work_of_adhesion_J_per_m2", e.W},
                         {"d0_m", d0}, {"d0_u_rel", d0_u_rel}, {"relation", "A = 24 pi D0^2 gamma, gamma = W/2"}});
    } else {
      fmt::print("{}: A = {:.4g} +- {:.2g} x 1e-20 J (from W = {:.4g} mJ/m^2, D0 = {:.4g} nm +- {:.0f} %)\n", e.key,
                 A / 1e-20, u95 / 1e-20, e.W / 1e-3, d0 / 1e-9, 100 * d0_u_rel);
    }
  }
  if (json) std::cout << nlohmann::json{{"results", results}, {"errors", errors_json(errors)}}.dump(2) << "\n";
  report_errors(errors);
  return batch_exit_code(entries.size(), errors);
}

int run_tabor_from_fit(const std::string& path, double d0, contact::TaborConvention conv, bool json) {
  std::vector<FileError> errors;
  const auto entries = fit_entries(path, errors);
  nlohmann::json results = nlohmann::json::array();
  for (const auto& e : entries) {
    const double A = forces::hamaker_from_work_of_adhesion(e.W, d0);
    const double mu = contact::tabor_parameter(A, e.R, e.estar, d0, conv);
    const double lambda = contact::maugis_parameter(A, e.R, e.estar, d0);
    const auto regime = contact::regime_thesis_rule(mu);
    const auto map = contact::regime_johnson_greenwood(lambda);
    if (json) {
      results.push_back({{"key", e.key}, {"tabor", mu}, {"convention", std::string(contact::to_string(conv))},
                         {"maugis_lambda", lambda}, {"regime", std::string(contact::to_string(regime))},
                         {"regime_johnson_greenwood", std::string(contact::to_string(map))},
                         {"effective_modulus_Pa", e.estar}, {"work_of_adhesion_J_per_m2", e.W},
                         {"md_pulloff_coefficient", contact::md_pulloff_coefficient(lambda)}});
    } else {
      fmt::print("{}: Tabor {:.3g} ({} convention), lambda {:.3g}; {} by the thesis rule, {} on the "
                 "Johnson-Greenwood map (E* = {:.4g} kPa, W = {:.4g} mJ/m^2 from the fit)\n",
                 e.key, mu, contact::to_string(conv), lambda, contact::to_string(regime), contact::to_string(map),
                 e.estar / 1e3, e.W / 1e-3);
    }
  }
  if (json) std::cout << nlohmann::json{{"results", results}, {"errors", errors_json(errors)}}.dump(2) << "\n";
  report_errors(errors);
  return batch_exit_code(entries.size(), errors);
}

}  // namespace afm::cli
