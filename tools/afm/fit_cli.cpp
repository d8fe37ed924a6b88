#include "fit_cli.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "afm/adhesion.hpp"
#include "afm/error.hpp"
#include "afm/units.hpp"
#include "cli_common.hpp"
#include "contact_cli.hpp"
#include "option_ranges.hpp"

namespace afm::cli {

namespace cc = contact_cli;

fit::Options FitFlags::options() const {
  namespace d = units::dim;
  fit::Options o;
  o.model = fit::parse_model(model);
  // The radius: --tip-radius (or its alias --radius), applied as the curves' tip radius.
  o.half_angle_rad = half_angle.empty() ? std::nullopt
                                        : std::optional<double>(option_quantity(half_angle, d::angle, "--half-angle", "deg"));
  if (contact_point == "free") {
    o.contact_point_free = true;
  } else if (contact_point == "fixed") {
    o.contact_point_free = false;
  } else {
    throw InvalidArgument("--contact-point: expected free or fixed, found '" + contact_point + "'");
  }
  o.max_indentation_m = cc::quantity(max_indentation, d::length, "--max-indentation");
  if (!force_fraction.empty()) o.max_force_fraction = cc::plain(force_fraction, "--force-fraction");
  o.thickness_m = cc::quantity(thickness, d::length, "--thickness");
  o.bonded = !slip;
  o.use_measured_height = !piezo_z;
  o.sample_poisson = cc::plain(poisson, "--sample-poisson");
  o.probe_youngs_modulus_Pa = cc::quantity(probe_youngs_modulus, d::pressure, "--probe-youngs-modulus");
  o.probe_poisson = cc::plain(probe_poisson, "--probe-poisson");
  o.cutoff_m = cc::positive_quantity(d0, d::length, "--d0");
  if (!md_lambda.empty()) o.maugis_lambda = cc::plain(md_lambda, "--md-lambda");
  o.criterion = fit::parse_criterion(criterion);
  if (branch == "approach") {
    o.auto_branch = fit::Branch::approach;
  } else if (branch == "retract") {
    o.auto_branch = fit::Branch::retract;
  } else {
    throw InvalidArgument("--branch: expected approach or retract, found '" + branch + "'");
  }
  o.pulloff.contact.method = adhesion::parse_contact_method(contact_method);
  o.validate();
  return o;
}

nlohmann::json FitFlags::json(const std::string& tip_radius) const {
  return {{"model", model},
          {"radius", tip_radius},
          {"half_angle", half_angle},
          {"contact_point", contact_point},
          {"max_indentation", max_indentation},
          {"force_fraction", force_fraction},
          {"thickness", thickness},
          {"thickness_bonded", !slip},
          {"piezo_z", piezo_z},
          {"sample_poisson", poisson},
          {"probe_youngs_modulus", probe_youngs_modulus},
          {"probe_poisson", probe_poisson},
          {"d0", d0},
          {"md_lambda", md_lambda},
          {"criterion", criterion},
          {"branch", branch},
          {"contact_method", contact_method}};
}

void add_fit_flags(CLI::App* sub, FitFlags& f, std::string& tip_radius) {
  sub->add_option("--model", f.model,
                  "hertz (paraboloid), sphere (Sneddon), cone (Sneddon), pyramid (Bilodeau), blunted-cone "
                  "(Briscoe), dmt, jkr, md (Maugis-Dugdale), jkr-two-point (retract; Sun et al.), or auto (by AIC/BIC)")
      ->capture_default_str();
  // The tip radius is --tip-radius (add_input_options); --radius stays as a hidden alias.
  add_hidden_aliases(sub, {{"--radius", "--tip-radius", &tip_radius}});
  sub->add_option("--half-angle", f.half_angle, "Half-opening angle of a cone/pyramid, e.g. 20deg (bare: deg)");
  sub->add_option("--contact-point", f.contact_point, "free (fitted) or fixed (from the contact-point analysis)")
      ->capture_default_str();
  sub->add_option("--max-indentation", f.max_indentation, "Fit range: indentation up to this depth, e.g. 500nm");
  sub->add_option("--force-fraction", f.force_fraction, "Fit range: force up to this fraction of the maximum (0..1]");
  sub->add_option("--thickness", f.thickness, "Sample thickness for the Dimitriadis correction (hertz, sphere)");
  sub->add_flag("--slip", f.slip, "Dimitriadis: the layer slides on its substrate (default: bonded)");
  sub->add_flag("--piezo-z", f.piezo_z,
                "Indentation from the piezo z even when the file has a measured height (default: measured)");
  sub->add_option("--sample-poisson", f.poisson, "Sample Poisson ratio (E from E*; 0.5 incompressible)")->capture_default_str();
  sub->add_option("--probe-youngs-modulus", f.probe_youngs_modulus, "Probe Young's modulus (default: rigid)");
  sub->add_option("--probe-poisson", f.probe_poisson, "Probe Poisson ratio")->capture_default_str();
  sub->add_option("--d0", f.d0, "Cut-off distance D0 for the Hamaker constant and the Tabor parameter")
      ->capture_default_str();
  sub->add_option("--md-lambda", f.md_lambda,
                  "md: hold the Maugis parameter lambda at this value (default: 1.157 mu(W) from E*, W, R and --d0)");
  sub->add_option("--criterion", f.criterion, "--model auto: aic or bic")->capture_default_str();
  sub->add_option("--branch", f.branch, "--model auto: compare the approach models or (retract) dmt, jkr and md")
      ->capture_default_str();
  sub->add_option("--contact-method", f.contact_method, "Initial contact point: rov or piecewise")
      ->capture_default_str();
}

plot::Figure fit_figure(const ForceCurve& curve, const fit::Options& options) {
  fit::Options o = options;
  if (!o.radius_m && curve.meta.tip_radius_m) o.radius_m = curve.meta.tip_radius_m;
  const fit::Result r = fit::fit_curve(curve, o);
  if (r.model != o.model) o.model = r.model;  // auto: draw the chosen model
  const fit::BranchData b = fit::branch_data(curve, r.branch, o);
  const double zc = r.contact_point_z_m.value, k = b.spring_constant_N_per_m;
  plot::Figure fig;
  fig.x_label = "indentation (nm)";
  fig.y_label = "force (nN)";
  fig.key = "top left";
  plot::Series data{fmt::format("{} (baseline subtracted)", fit::to_string(r.branch)), {}, {}, {}, plot::Style::points, "#1f77b4", 1.0, false};
  double lo = 1e300, hi = -1e300, dmin = 1e300, dmax = -1e300;
  for (std::size_t i = 0; i < b.z_m.size(); ++i) {
    const double delta = b.z_m[i] - zc - b.deflection_m[i];
    if (delta < -2.0 * r.max_indentation_m) continue;
    data.x.push_back(delta / 1e-9);
    data.y.push_back(k * b.deflection_m[i] / 1e-9);
    dmin = std::min(dmin, delta);
    dmax = std::max(dmax, delta);
    if (b.z_m[i] >= r.fit_z_lo_m && b.z_m[i] <= r.fit_z_hi_m) {
      lo = std::min(lo, delta);
      hi = std::max(hi, delta);
    }
  }
  fig.series.push_back(std::move(data));
  plot::Series model{fmt::format("{} fit", fit::to_string(r.model)), {}, {}, {}, plot::Style::line, "#d62728", 2.0, false};
  // Adhesive laws over the fitted range only (JKR and MD reach negative depths before the
  // snap-off; beyond it the lever is free and the law does not apply).
  const double from = fit::is_adhesive(r.model) ? (hi > lo ? lo : 0.0) : dmin, to = dmax;
  const double W = r.work_of_adhesion_J_per_m2 ? r.work_of_adhesion_J_per_m2->value : 0.0;
  for (int i = 0; i <= 400; ++i) {
    const double delta = from + (to - from) * i / 400.0;
    model.x.push_back(delta / 1e-9);
    model.y.push_back(fit::model_force_N(r.model, o, r.reduced_modulus_Pa.value, W, delta) / 1e-9);
  }
  fig.series.push_back(std::move(model));
  if (hi > lo) fig.bands.push_back({lo / 1e-9, hi / 1e-9, "fit range", "#e8e8e8", true});
  fig.title = fmt::format("{}: E* = {:.4g} +- {:.2g} kPa{}", fit::to_string(r.model), r.reduced_modulus_Pa.value / 1e3,
                          r.reduced_modulus_Pa.u95 / 1e3,
                          r.work_of_adhesion_J_per_m2
                              ? fmt::format(", W = {:.4g} +- {:.2g} mJ/m^2", W / 1e-3, r.work_of_adhesion_J_per_m2->u95 / 1e-3)
                              : std::string());
  return fig;
}

}  // namespace afm::cli
