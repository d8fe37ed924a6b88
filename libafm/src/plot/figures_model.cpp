// Figure builders for the model-side analyses: the friction set-point method and load
// fits, the DEM pull-off and its convergence study, the discrepancy diagnosis.
// docs/plots-model.md describes each figure.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>

#include <fmt/format.h>

#include "afm/baseline.hpp"
#include "afm/dem.hpp"
#include "afm/diagnose.hpp"
#include "afm/error.hpp"
#include "afm/figures.hpp"
#include "afm/friction.hpp"

namespace afm::figures {

namespace {

constexpr double kNano = 1e9;  // SI -> n-prefixed unit
constexpr const char* kBlue = "#0072B2";
constexpr const char* kOrange = "#D55E00";
constexpr const char* kGreen = "#009E73";
constexpr const char* kGrey = "#999999";
constexpr const char* kBlack = "#000000";

std::string file_name(const std::string& path) {
  return path.empty() ? std::string() : std::filesystem::path(path).filename().string();
}

// One set-point panel: group means (used / excluded), the linear region, the fitted line.
plot::Figure setpoint_panel(const friction::SetpointSeries& s, const friction::SetpointResult& r, bool dN) {
  plot::Figure f;
  const std::string unit = s.setpoint_unit;
  f.x_label = fmt::format("set-point ({})", unit);
  f.y_label = dN ? "lateral signal dN1 + dN2 (nN)" : "normal load N0 (nN)";
  f.title = dN ? "dN1 + dN2 vs set-point" : "N0 vs set-point";
  plot::Series used, excluded;
  // Points larger than the fit line and drawn after it, so that the line never hides them.
  used.label = "used (linear region)";
  used.style = plot::Style::points;
  used.color = kBlue;
  used.point_size = 1.1;
  excluded.label = "excluded";
  excluded.style = plot::Style::points;
  excluded.color = kGrey;
  excluded.shape = plot::Shape::circle;
  excluded.point_size = 1.1;
  double sx = 0.0, sy = 0.0, n = 0.0;
  for (const auto& g : r.groups) {
    const double y = (dN ? g.dN_mean_N : g.N0_mean_N) * kNano;
    plot::Series& ser = g.used ? used : excluded;
    ser.x.push_back(g.setpoint);
    ser.y.push_back(y);
    if (g.used) {
      const double w = static_cast<double>(g.readings);
      sx += w * g.setpoint;
      sy += w * y;
      n += w;
    }
  }
  // Least squares passes through the centroid of the readings it used; the slope is per
  // SI set-point unit, the axis is in the column's unit.
  if (n > 0.0) {
    const double slope = (dN ? r.slope_dN : r.slope_N0) * s.setpoint_unit_factor * kNano;
    const double cx = sx / n, cy = sy / n;
    plot::Series fit;
    fit.label = fmt::format("fit: slope {:.4g} nN/{}", slope, unit);
    fit.color = kOrange;
    fit.width = 1.2;
    for (double x : {r.linear_range.first, r.linear_range.second}) {
      fit.x.push_back(x);
      fit.y.push_back(cy + slope * (x - cx));
    }
    f.series.push_back(std::move(fit));
  }
  if (!used.x.empty()) f.series.push_back(std::move(used));
  if (!excluded.x.empty()) f.series.push_back(std::move(excluded));
  f.pad = 0.05;
  plot::Band band;
  band.from = r.linear_range.first;
  band.to = r.linear_range.second;
  band.label = "linear region";
  band.color = "#9ecae1";
  f.bands.push_back(band);
  f.key = "top left";
  return f;
}

// Friction of a fitted load model at `load_N`; NaN outside the model's domain.
double model_friction(const friction::LoadFit& fit, double load_N) {
  auto value = [&](const char* name) {
    const auto* p = fit.find(name);
    if (p == nullptr)
      throw InvalidArgument(fmt::format("friction load figure: the {} fit has no parameter {}",
                                        friction::to_string(fit.model), name));
    return p->value;
  };
  if (fit.model == friction::LoadModel::amontons) return value("mu") * (load_N + value("L_adh_N"));
  const double alpha = fit.model == friction::LoadModel::dmt   ? 0.0
                       : fit.model == friction::LoadModel::jkr ? 1.0
                                                               : value("alpha");
  const double Lc = value("Lc_N");
  if (load_N < -Lc) return std::numeric_limits<double>::quiet_NaN();
  return friction::cos_friction_N(value("f0_N"), Lc, alpha, load_N);
}

std::vector<double> scaled(const std::vector<double>& v, double f, double shift = 0.0) {
  std::vector<double> out;
  out.reserve(v.size());
  for (double x : v) out.push_back((x + shift) * f);
  return out;
}

// The y range of a residual panel without its spikes: a few samples at the snap-off (where
// a jump a sample early or late leaves the full jump as residual) would otherwise set the
// scale and flatten the rest. The range is the 1st..99th percentile of the residuals,
// widened by half its width on each side and holding 0; nullopt when every residual lies
// inside it already (no clipping needed).
std::optional<std::pair<double, double>> residual_range(const plot::Figure& res) {
  std::vector<double> v;
  for (const auto& s : res.series)
    for (double y : s.y)
      if (std::isfinite(y)) v.push_back(y);
  if (v.size() < 20) return std::nullopt;
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) { return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))]; };
  const double lo = at(0.01), hi = at(0.99), w = hi - lo;
  if (!(w > 0)) return std::nullopt;
  const double a = std::min(0.0, lo - 0.5 * w), b = std::max(0.0, hi + 0.5 * w);
  if (v.front() >= a && v.back() <= b) return std::nullopt;
  return std::pair{a, b};
}

}  // namespace

plot::Multiplot friction_setpoint(const friction::SetpointSeries& s, const friction::SetpointResult& r,
                                  const std::string& title) {
  plot::Multiplot mp;
  const std::string pair = s.probe.empty() && s.sample.empty() ? std::string()
                                                                : fmt::format("{}/{} ", s.probe, s.sample);
  mp.title = !title.empty() ? title
                            : fmt::format("{}{}{}: mu = {:.4f} ± {:.4f} (95 %)", pair,
                                          s.environment.empty() ? "" : "in " + s.environment + ", ",
                                          file_name(s.source), r.mu, r.u95);
  mp.rows = 1;
  mp.cols = 2;
  mp.panels.push_back(setpoint_panel(s, r, false));
  mp.panels.push_back(setpoint_panel(s, r, true));
  return mp;
}

plot::Figure friction_load(const std::vector<friction::LoadPoint>& data, const friction::LoadAnalysis& a,
                           const std::string& chosen_in, const std::string& title) {
  if (data.empty()) throw InvalidArgument("friction load figure: no data points");
  const std::string chosen = chosen_in.empty() ? a.preferred_aic : chosen_in;
  bool found = chosen.empty();
  for (const auto& fit : a.fits)
    if (fit.converged && friction::to_string(fit.model) == chosen) found = true;
  if (!found)
    throw InvalidArgument("friction load figure: model '" + chosen + "' was not fitted or did not converge");
  plot::Figure f;
  f.title = !title.empty() ? title
                           : chosen.empty() ? "friction vs load (no converged fit)"
                                            : fmt::format("friction vs load, chosen model: {}{}", chosen,
                                                          chosen == a.preferred_aic ? " (lowest AIC)" : "");
  f.x_label = "normal load L (nN)";
  f.y_label = "friction force f (nN)";
  plot::Series pts;
  pts.label = "measured";
  pts.style = plot::Style::points;
  pts.color = kBlack;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& p : data) {
    pts.x.push_back(p.load_N * kNano);
    pts.y.push_back(p.friction_N * kNano);
    lo = std::min(lo, p.load_N);
    hi = std::max(hi, p.load_N);
  }
  f.series.push_back(std::move(pts));
  const char* colors[] = {kBlue, kOrange, kGreen, "#CC79A7"};
  constexpr int kSamples = 200;
  for (const auto& fit : a.fits) {
    if (!fit.converged) continue;
    const std::string name = friction::to_string(fit.model);
    plot::Series ser;
    ser.color = colors[static_cast<int>(fit.model) % 4];
    ser.label = fmt::format("{}{} (AIC {:.1f})", name, name == chosen ? ", chosen" : "", fit.aic);
    ser.dashed = name != chosen;
    ser.width = name == chosen ? 2.5 : 1.3;
    for (int i = 0; i <= kSamples; ++i) {
      const double L = lo + (hi - lo) * i / kSamples;
      ser.x.push_back(L * kNano);
      ser.y.push_back(model_friction(fit, L) * kNano);
    }
    f.series.push_back(std::move(ser));
  }
  f.key = "top left";
  f.pad = 0.04;
  return f;
}

plot::Figure dem_curves(const ForceCurve& dem_curve, const ForceCurve& quasi_static, const ForceCurve* measured,
                        const DemFigureOptions& o) {
  plot::Figure f;
  f.title = !o.title.empty() ? o.title
            : measured != nullptr ? "DEM vs measured: " + file_name(measured->meta.source_file)
                                  : "DEM pull-off curve";
  f.x_label = "piezo position z (nm), toward the sample";
  f.y_label = o.force ? "force F (nN)" : "cantilever deflection d (nm)";
  struct Source {
    const ForceCurve* c;
    const char* name;
    const char* color;
    double width;
    bool dashed;
  };
  const Source sources[] = {{measured, "measured", kBlack, 1.2, false},
                            {&dem_curve, "DEM", kBlue, 2.0, false},
                            {&quasi_static, "quasi-static", kOrange, 1.5, true}};
  for (const Source& src : sources) {
    if (src.c == nullptr) continue;
    const ForceCurve& c = *src.c;
    double z_shift = 0.0, d_shift = 0.0;
    if (src.c == measured) {
      // As scenario_from_curve maps it: the approach starts at z = 0 of the simulation,
      // whose baseline is zero deflection.
      const auto ia = c.index_of(SegmentKind::approach);
      if (!ia || c.segments[*ia].size() < 3)
        throw InvalidArgument("DEM figure: the measured curve has no approach segment");
      const Segment& a = c.segments[*ia];
      const auto [zlo, zhi] = std::minmax_element(a.z_m.begin(), a.z_m.end());
      z_shift = -*zlo;
      const auto d = c.deflection_m(*ia);
      const auto bl = baseline::fit(a.z_m, d, *zlo, *zlo + 0.3 * (*zhi - *zlo), false, 4.0, 2);
      if (bl.valid) d_shift = -bl.offset;
    }
    for (std::size_t i = 0; i < c.segments.size(); ++i) {
      const Segment& seg = c.segments[i];
      if (seg.kind != SegmentKind::approach && seg.kind != SegmentKind::retract) continue;
      plot::Series ser;
      ser.label = fmt::format("{} {}", src.name, to_string(seg.kind));
      ser.color = src.color;
      ser.width = seg.kind == SegmentKind::retract ? src.width : 0.8 * src.width;
      ser.dashed = src.dashed || seg.kind == SegmentKind::approach;
      ser.x = scaled(seg.z_m, kNano, z_shift);
      const double k = !o.force ? 1.0 : src.c == measured ? c.spring_constant() : dem_curve.spring_constant();
      ser.y = scaled(c.deflection_m(i), kNano * k, d_shift);
      f.series.push_back(std::move(ser));
    }
  }
  f.key = "bottom left";
  f.pad = 0.04;
  return f;
}

plot::Figure dem_convergence(const dem::ConvergenceStudy& st, const std::string& title) {
  if (st.points.empty()) throw InvalidArgument("DEM convergence figure: the study has no points");
  plot::Figure f;
  f.title = !title.empty() ? title
                           : fmt::format("pull-off convergence (cantilever k = {:.3g} N/m)", st.cantilever_stiffness_N_per_m);
  f.x_label = "piezo/tip particle stiffness K (N/m)";
  f.y_label = "pull-off deflection (nm)";
  f.log_x = true;
  plot::Series ser;
  ser.label = "three-particle DEM";
  ser.style = plot::Style::linespoints;
  ser.color = kBlue;
  for (const auto& p : st.points) {
    ser.x.push_back(p.piezo_tip_stiffness_N_per_m);
    ser.y.push_back(p.pulloff_deflection_m * kNano);
  }
  f.series.push_back(std::move(ser));
  plot::RefLine ref;
  ref.value = st.ideal_spring_pulloff_deflection_m * kNano;
  ref.vertical = false;
  ref.label = fmt::format("ideal spring {:.3f} nm", ref.value);
  ref.color = kOrange;
  f.lines.push_back(ref);
  // Keep the reference line inside the view.
  double lo = ref.value, hi = ref.value;
  for (double y : f.series.front().y) {
    lo = std::min(lo, y);
    hi = std::max(hi, y);
  }
  const double pad = 0.08 * std::max(hi - lo, 1e-3 * std::fabs(hi) + 1e-12);
  f.y_range = std::make_pair(lo - pad, hi + pad);
  f.key = "top right";
  return f;
}

plot::Multiplot diagnosis(const diagnose::Result& r, const std::string& title) {
  if (r.models.empty() || r.measured.segments.empty())
    throw InvalidArgument("diagnosis figure: the result holds no measured and model curves");
  if (r.models.size() != r.steps.size() + 1)
    throw InvalidArgument(fmt::format("diagnosis figure: {} model curves for {} steps (expected steps + 1)",
                                      r.models.size(), r.steps.size()));
  const ForceCurve& m = r.measured;
  const double k = m.spring_constant();
  plot::Multiplot mp;
  mp.title = !title.empty() ? title : "diagnosis: " + file_name(m.meta.source_file);
  mp.rows = 2;
  mp.cols = r.models.size();
  std::vector<plot::Figure> residuals;
  for (std::size_t st = 0; st < r.models.size(); ++st) {
    const ForceCurve& mod = r.models[st];
    if (mod.segments.size() != m.segments.size())
      throw InvalidArgument("diagnosis figure: model and measured curves differ in segments");
    const diagnose::Gap& gap = st == 0 ? r.initial : r.steps[st - 1].gap_after;
    plot::Figure top, res;
    top.title = st == 0 ? fmt::format("base model: gap {:.3g} nN", gap.rms_nN)
                        : fmt::format("step {}: + {}, gap {:.3g} nN", st, r.steps[st - 1].effect, gap.rms_nN);
    top.x_label = "piezo position z (nm)";
    top.y_label = "force F (nN)";
    res.title = fmt::format("residual, stage {}", st);
    res.x_label = "piezo position z (nm)";
    res.y_label = "measured - model (nN)";
    for (std::size_t i = 0; i < m.segments.size(); ++i) {
      const Segment& ms = m.segments[i];
      const Segment& ds = mod.segments[i];
      if (ms.size() != ds.size())
        throw InvalidArgument("diagnosis figure: model and measured curves differ in length");
      const char* seg = to_string(ms.kind);
      plot::Series meas, model, diff;
      meas.label = fmt::format("measured {}", seg);
      meas.style = plot::Style::points;
      meas.color = ms.kind == SegmentKind::retract ? "#888888" : "#bbbbbb";
      meas.x = scaled(ms.z_m, kNano);
      meas.y = scaled(m.deflection_m(i), kNano * k);
      model.label = fmt::format("model {}", seg);
      model.color = ms.kind == SegmentKind::retract ? kOrange : kBlue;
      model.width = 2.0;
      model.x = meas.x;
      model.y = scaled(mod.deflection_m(i), kNano * k);
      diff.label = seg;
      diff.color = model.color;
      diff.width = 1.0;
      diff.x = meas.x;
      for (std::size_t j = 0; j < meas.y.size(); ++j) diff.y.push_back(meas.y[j] - model.y[j]);
      top.series.push_back(std::move(meas));
      top.series.push_back(std::move(model));
      res.series.push_back(std::move(diff));
    }
    plot::RefLine zero;
    zero.value = 0.0;
    zero.vertical = false;
    res.lines.push_back(zero);
    if (const auto clip = residual_range(res)) {
      res.y_range = clip;
      res.title += " (spikes clipped)";
    }
    // Room above and below the curves, so that the pull-off minimum stays off the axis;
    // x stays as the residual row's.
    double lo = INFINITY, hi = -INFINITY;
    for (const auto& ser : top.series)
      for (double y : ser.y)
        if (std::isfinite(y)) lo = std::min(lo, y), hi = std::max(hi, y);
    if (hi > lo) top.y_range = std::make_pair(lo - 0.06 * (hi - lo), hi + 0.06 * (hi - lo));
    top.key = st == 0 ? "bottom left" : "off";
    res.key = st == 0 ? "top left" : "off";
    mp.panels.push_back(std::move(top));
    residuals.push_back(std::move(res));
  }
  for (auto& p : residuals) mp.panels.push_back(std::move(p));
  return mp;
}

}  // namespace afm::figures
