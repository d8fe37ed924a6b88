// The fit flags shared by `afm fit` and `afm plot curve --fit`: model, probe geometry, fit
// range, thickness correction and elastic constants, parsed through the option-range table.
#pragma once

#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "afm/contact.hpp"
#include "afm/curve.hpp"
#include "afm/fit.hpp"
#include "afm/plot.hpp"

namespace afm::cli {

struct FitFlags {
  std::string model = "hertz";
  std::string half_angle;  ///< the radius is the input option --tip-radius (InputOptions)
  std::string contact_point = "free";
  std::string max_indentation, force_fraction;
  std::string thickness;
  bool slip = false;
  bool piezo_z = false;
  std::string poisson = "0.5";
  std::string probe_youngs_modulus, probe_poisson = "0.25";
  std::string d0 = "0.165nm";
  std::string md_lambda;  ///< md: a fixed Maugis parameter; empty: tied to E*, W and D0
  std::string criterion = "bic";
  std::string branch = "approach";
  std::string contact_method = "rov";
  /// Parsed and validated options (InvalidArgument naming the flag: exit 1).
  fit::Options options() const;
  /// The options as given, for the JSON output ("radius": the --tip-radius given).
  nlohmann::json json(const std::string& tip_radius) const;
};

/// The fit flags; `tip_radius` is the InputOptions' --tip-radius (add_input_options first),
/// which a hidden --radius also writes (the fit's former name for it; not with --tip-radius).
void add_fit_flags(CLI::App* sub, FitFlags& f, std::string& tip_radius);

/// `afm plot curve --fit`: force against indentation on the fitted branch, the fitted model
/// over it and the fit range shaded, E* (and W) with their 95 % intervals in the title.
plot::Figure fit_figure(const ForceCurve& curve, const fit::Options& options);

/// `afm hamaker --from-fit`: A = 24 pi D0^2 gamma (gamma = W/2) per fitted curve, the 95 %
/// half-width from W's and D0's (relative, in quadrature). from_fit.cpp.
int run_hamaker_from_fit(const std::string& path, double d0_m, double d0_u_rel, bool json);
/// `afm tabor --from-fit`: the Tabor parameter, lambda and both regime rules per fitted curve.
int run_tabor_from_fit(const std::string& path, double d0_m, contact::TaborConvention convention, bool json);

}  // namespace afm::cli
