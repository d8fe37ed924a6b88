// Friction, DEM and diagnosis figures (afm/figures.hpp, `afm plot friction|dem|diagnose`,
// `afm diagnose --plot`): built from shipped data (data/friction, data/dem) and from
// curves made by `afm simulate`; values checked against hand computations and the
// library results they draw, each figure rendered to PNG (size, ink) and SVG (labels).
//
// Speed: the DEM runs use the thesis scenario of data/dem/thesis_pc_air.toml at 200 um/s
// (instead of 1 um/s) and an 8 ns time step (instead of 2.5 ns; the convergence study caps
// it at 0.9 t_c/50 per stiffness, the ideal spring's contact allows 13 ns): about 100x
// fewer steps. The diagnosis runs on a 600-point curve with two candidate effects.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "afm/dem.hpp"
#include "afm/diagnose.hpp"
#include "afm/error.hpp"
#include "afm/figures.hpp"
#include "afm/friction.hpp"
#include "afm/io.hpp"
#include "afm/plot.hpp"
#include "png_check.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
namespace fr = afm::friction;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

std::string q(const fs::path& p) {
  std::string out = "'";  // (built up in steps: GCC 12 warns -Wrestrict on "'" + string)
  out += p.string();
  out += "'";
  return out;
}

const fs::path kSeries = afm::test::source_dir() / "data/friction/pc_pc_dry_air.csv";
const fs::path kLoad = afm::test::source_dir() / "data/friction/load_jkr.csv";
const fs::path kThesisToml = afm::test::source_dir() / "data/dem/thesis_pc_air.toml";

#define REQUIRE_GNUPLOT() \
  if (!afm::plot::find_gnuplot()) GTEST_FAIL() << "gnuplot is not installed (scripts/setup.sh installs it)"

void expect_png(const fs::path& p, unsigned w, unsigned h) {
  const auto img = afm::test::read_png(p);
  EXPECT_EQ(img.width, w);
  EXPECT_EQ(img.height, h);
  const double ink = afm::test::ink_fraction(img);
  EXPECT_GT(ink, 0.01) << p << ": plot area looks blank";
  EXPECT_LT(ink, 0.9) << p << ": plot area looks filled";
}

void expect_contains(const std::string& svg, const std::string& text) {
  EXPECT_NE(svg.find(text), std::string::npos) << "SVG lacks '" << text << "'";
}

const afm::plot::Series& series(const afm::plot::Figure& f, const std::string& label) {
  for (const auto& s : f.series)
    if (s.label == label) return s;
  throw std::runtime_error("no series '" + label + "' in figure '" + f.title + "'");
}

const afm::plot::Series* series_starting(const afm::plot::Figure& f, const std::string& prefix) {
  for (const auto& s : f.series)
    if (s.label.rfind(prefix, 0) == 0) return &s;
  return nullptr;
}

// The readings of the shipped series by hand: setpoint (V) -> list of (H0, dH1 + dH2) in V.
std::map<double, std::vector<std::pair<double, double>>> readings_by_hand() {
  std::ifstream f(kSeries);
  std::string line;
  std::map<double, std::vector<std::pair<double, double>>> out;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("setpoint", 0) == 0) continue;
    std::stringstream ss(line);
    std::string a, b, c, d;
    std::getline(ss, a, ',');
    std::getline(ss, b, ',');
    std::getline(ss, c, ',');
    std::getline(ss, d, ',');
    out[std::stod(a)].push_back({std::stod(b), std::stod(c) + std::stod(d)});
  }
  return out;
}

// The thesis scenario, cheap (see the header comment).
afm::dem::PulloffScenario cheap_scenario() {
  auto s = afm::dem::read_pulloff_scenario(kThesisToml.string());
  s.speed_m_per_s = 200e-6;
  s.time_step_s = 8e-9;
  return s;
}

}  // namespace

// ------------------------------------------------------------------------ friction

TEST(PlotFriction, SetpointPanelsHoldTheSeriesAndTheFit) {
  const auto s = fr::read_setpoint_series(kSeries);
  const auto r = fr::analyze_setpoints(s);
  const auto mp = afm::figures::friction_setpoint(s, r);
  ASSERT_EQ(mp.panels.size(), 2u);
  const auto& n0 = mp.panels[0];
  const auto& dn = mp.panels[1];
  EXPECT_EQ(n0.x_label, "set-point (V)");
  EXPECT_EQ(n0.y_label, "normal load N0 (nN)");
  EXPECT_EQ(dn.y_label, "lateral signal dN1 + dN2 (nN)");
  // Every set-point's mean, by hand: N0 = k z_s mean(H0) with k = 0.31 N/m, z_s = 18.5 nm/V.
  const auto by_hand = readings_by_hand();
  ASSERT_EQ(by_hand.size(), 13u);
  std::map<double, double> n0_fig, dn_fig;
  for (const auto* ser : {&series(n0, "used (linear region)"), &series(n0, "excluded")})
    for (std::size_t i = 0; i < ser->x.size(); ++i) n0_fig[ser->x[i]] = ser->y[i];
  for (const auto* ser : {&series(dn, "used (linear region)"), &series(dn, "excluded")})
    for (std::size_t i = 0; i < ser->x.size(); ++i) dn_fig[ser->x[i]] = ser->y[i];
  ASSERT_EQ(n0_fig.size(), 13u);
  // Hand least squares over the readings in the linear region.
  double sx = 0, sy = 0, sxx = 0, sxy = 0, n = 0;
  for (const auto& [sp, rows] : by_hand) {
    double h0 = 0, dh = 0;
    for (const auto& [a, b] : rows) {
      h0 += a;
      dh += b;
    }
    h0 /= static_cast<double>(rows.size());
    dh /= static_cast<double>(rows.size());
    ASSERT_TRUE(n0_fig.count(sp)) << sp;
    EXPECT_NEAR(n0_fig[sp], 0.31 * 18.5e-9 * h0 * 1e9, 1e-9) << "set-point " << sp;
    EXPECT_NEAR(dn_fig[sp], 0.31 * 18.5e-9 * dh * 1e9, 1e-9) << "set-point " << sp;
    if (sp < r.linear_range.first - 1e-12 || sp > r.linear_range.second + 1e-12) continue;
    for (const auto& [a, b] : rows) {
      const double y = 0.31 * 18.5e-9 * a * 1e9;
      sx += sp;
      sy += y;
      sxx += sp * sp;
      sxy += sp * y;
      n += 1;
    }
  }
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  const double intercept = (sy - slope * sx) / n;
  // The fit is drawn first, under the points (so that it cannot hide them).
  const auto& fit = n0.series.front();
  EXPECT_EQ(fit.label.rfind("fit: slope", 0), 0u) << fit.label;
  ASSERT_EQ(fit.x.size(), 2u);
  EXPECT_DOUBLE_EQ(fit.x[0], r.linear_range.first);
  EXPECT_DOUBLE_EQ(fit.x[1], r.linear_range.second);
  const double fig_slope = (fit.y[1] - fit.y[0]) / (fit.x[1] - fit.x[0]);
  EXPECT_NEAR(fig_slope, r.slope_N0 * 1e9, 1e-9 * std::fabs(r.slope_N0 * 1e9));
  EXPECT_NEAR(fig_slope, slope, 1e-9 * std::fabs(slope));
  EXPECT_NEAR(fit.y[0], intercept + slope * fit.x[0], 1e-9);
  const auto& fit_dn = dn.series.front();
  EXPECT_NEAR((fit_dn.y[1] - fit_dn.y[0]) / (fit_dn.x[1] - fit_dn.x[0]), r.slope_dN * 1e9,
              1e-9 * std::fabs(r.slope_dN * 1e9));
  // The linear region is the shaded band.
  ASSERT_EQ(n0.bands.size(), 1u);
  EXPECT_DOUBLE_EQ(n0.bands[0].from, r.linear_range.first);
  EXPECT_DOUBLE_EQ(n0.bands[0].to, r.linear_range.second);
  char mu[32];
  std::snprintf(mu, sizeof mu, "mu = %.4f", r.mu);
  EXPECT_NE(mp.title.find(mu), std::string::npos) << mp.title;
}

TEST(PlotFriction, SetpointCliRendersPngAndSvg) {
  REQUIRE_GNUPLOT();
  const auto dir = afm::test::temp_dir("plot_friction_sp");
  auto r = afm::test::run_afm("plot friction " + q(kSeries) + " -o " + q(dir / "sp.png") + " --width 1000 --height 450");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_png(dir / "sp.png", 1000, 450);
  r = afm::test::run_afm("plot friction " + q(kSeries) + " -o " + q(dir / "sp.svg"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto svg = slurp(dir / "sp.svg");
  for (const char* t : {"set-point (V)", "normal load N0 (nN)", "lateral signal dN1 + dN2 (nN)", "linear region",
                        "used (linear region)", "excluded", "fit: slope"})
    expect_contains(svg, t);
  // Neither or both inputs: a usage error.
  r = afm::test::run_afm("plot friction -o " + q(dir / "x.svg"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("either a set-point series file or --load"), std::string::npos) << r.err;
  fs::remove_all(dir);
}

TEST(PlotFriction, LoadFigureDrawsTheFittedModels) {
  const auto data = fr::read_load_series(kLoad);
  const auto a = fr::fit_load_dependence(data);
  ASSERT_FALSE(a.preferred_aic.empty());
  const auto f = afm::figures::friction_load(data, a);
  EXPECT_EQ(f.x_label, "normal load L (nN)");
  EXPECT_EQ(f.y_label, "friction force f (nN)");
  EXPECT_NE(f.title.find("chosen model: " + a.preferred_aic), std::string::npos) << f.title;
  const auto& pts = series(f, "measured");
  ASSERT_EQ(pts.x.size(), data.size());
  EXPECT_NEAR(pts.x.front(), -8.0, 1e-9);     // first row of load_jkr.csv: -8 nN, 1.26598 nN
  EXPECT_NEAR(pts.y.front(), 1.26598, 1e-9);
  std::size_t converged = 0, solid = 0;
  for (const auto& fit : a.fits) {
    if (!fit.converged) continue;
    ++converged;
    const std::string name = fr::to_string(fit.model);
    const auto* ser = series_starting(f, name);
    ASSERT_NE(ser, nullptr) << name;
    EXPECT_EQ(ser->dashed, name != a.preferred_aic) << name;
    if (!ser->dashed) ++solid;
    // The curve is the model with the fitted parameters: check the last sample by hand.
    const double L = ser->x.back() * 1e-9;
    double expect = 0;
    if (fit.model == fr::LoadModel::amontons) {
      expect = fit.find("mu")->value * (L + fit.find("L_adh_N")->value);
    } else {
      const double alpha = fit.model == fr::LoadModel::dmt ? 0.0
                           : fit.model == fr::LoadModel::jkr ? 1.0 : fit.find("alpha")->value;
      const double f0 = fit.find("f0_N")->value, Lc = fit.find("Lc_N")->value;
      // COS contact area (Carpick, Ogletree & Salmeron 1999): f0 ((alpha + sqrt(1 + L/Lc)) / (1 + alpha))^(4/3).
      expect = f0 * std::pow((alpha + std::sqrt(1 + L / Lc)) / (1 + alpha), 4.0 / 3.0);
    }
    EXPECT_NEAR(ser->y.back(), expect * 1e9, 1e-9) << name;
    EXPECT_NEAR(ser->x.back(), pts.x.back(), 1e-9);
    EXPECT_NEAR(ser->x.front(), -8.0, 1e-9);
  }
  EXPECT_EQ(converged, 4u);
  EXPECT_EQ(solid, 1u);
  // Marking another model; an unfitted one is refused.
  const auto g = afm::figures::friction_load(data, a, "amontons");
  EXPECT_FALSE(series_starting(g, "amontons")->dashed);
  fr::LoadFitOptions only;
  only.models = {fr::LoadModel::jkr};
  EXPECT_THROW(afm::figures::friction_load(data, fr::fit_load_dependence(data, only), "dmt"), afm::InvalidArgument);
}

TEST(PlotFriction, LoadCliRendersPngAndSvg) {
  REQUIRE_GNUPLOT();
  const auto dir = afm::test::temp_dir("plot_friction_load");
  auto r = afm::test::run_afm("plot friction --load " + q(kLoad) + " -o " + q(dir / "l.png") + " --width 700 --height 500");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_png(dir / "l.png", 700, 500);
  r = afm::test::run_afm("plot friction --load " + q(kLoad) + " --models jkr,amontons --mark amontons -o " +
                         q(dir / "l.svg"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto svg = slurp(dir / "l.svg");
  for (const char* t : {"normal load L (nN)", "friction force f (nN)", "measured", "amontons, chosen", "jkr (AIC",
                        "chosen model: amontons"})
    expect_contains(svg, t);
  EXPECT_EQ(svg.find("dmt"), std::string::npos);
  r = afm::test::run_afm("plot friction --load " + q(kLoad) + " --mark unicorn -o " + q(dir / "x.svg"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  fs::remove_all(dir);
}

// ------------------------------------------------------------------------ DEM

TEST(PlotDem, CurvesAgainstASimulatedMeasurement) {
  REQUIRE_GNUPLOT();
  const auto dir = afm::test::temp_dir("plot_dem");
  // A smooth-sphere curve from the quasi-static simulator (thesis PC probe, but k = 3.1 N/m:
  // a 10x shorter retract than with 0.31 N/m).
  auto r = afm::test::run_afm("simulate -o " + q(dir / "m.csv") + " --points 800 --spring-constant 3.1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto measured = afm::io::read_all(dir / "m.csv").at(0);
  auto s = afm::dem::scenario_from_curve(measured, cheap_scenario());
  s.asperity_fraction = 0.0;  // the simulated measurement is smooth
  const auto run = afm::dem::run_pulloff(s);
  const auto qs = afm::dem::quasi_static_pulloff(s);
  const auto f = afm::figures::dem_curves(run.curve, qs, &measured);
  EXPECT_EQ(f.x_label, "piezo position z (nm), toward the sample");
  EXPECT_EQ(f.y_label, "cantilever deflection d (nm)");
  ASSERT_EQ(f.series.size(), 6u);
  const auto& dem_ret = series(f, "DEM retract");
  ASSERT_EQ(dem_ret.y.size(), run.curve.segments[1].size());
  EXPECT_DOUBLE_EQ(dem_ret.y.back(), run.curve.segments[1].deflection.back() * 1e9);
  // The measured approach starts at z = 0, like the simulation's.
  const auto& m_app = series(f, "measured approach");
  EXPECT_NEAR(*std::min_element(m_app.x.begin(), m_app.x.end()), 0.0, 1e-9);
  // Smooth sphere: the pull-off is A R / (6 D0^2) / k = 67.95 nN / 3.1 N/m = 21.92 nm; the
  // DEM's three-particle chain at K = 310 N/m adds k/K = 1 %, its dashpots at 200 um/s about 1 %.
  const auto& m_ret = series(f, "measured retract");
  const double dem_min = *std::min_element(dem_ret.y.begin(), dem_ret.y.end());
  const double meas_min = *std::min_element(m_ret.y.begin(), m_ret.y.end());
  EXPECT_NEAR(-meas_min, 0.111e-20 * 10e-6 / (6 * 0.165e-9 * 0.165e-9) / 3.1 * 1e9, 0.01 * 21.92);
  EXPECT_NEAR(dem_min / meas_min, 1.01, 0.015);
  // The CLI: --from-curve is also the measured curve drawn.
  r = afm::test::run_afm("plot dem --from-curve " + q(dir / "m.csv") +
                         " --asperity-fraction 0 --speed 200 --time-step 8 -o " + q(dir / "d.svg"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto svg = slurp(dir / "d.svg");
  for (const char* t : {"piezo position z (nm), toward the sample", "cantilever deflection d (nm)", "DEM retract",
                        "quasi-static retract", "measured retract"})
    expect_contains(svg, t);
  r = afm::test::run_afm("plot dem --config " + q(kThesisToml) + " --speed 200 --time-step 8 --force -o " +
                         q(dir / "d.png") + " --width 800 --height 600");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_png(dir / "d.png", 800, 600);
  fs::remove_all(dir);
}

TEST(PlotDem, ConvergenceFigureIsTheLibraryStudy) {
  REQUIRE_GNUPLOT();
  const auto s = cheap_scenario();
  const std::vector<double> K = {0.31, 3.1, 31, 310};
  const auto st = afm::dem::convergence_study(s, K);
  ASSERT_EQ(st.points.size(), 4u);
  // Thesis Fig. 5.6: the chain 1/K + 1/k makes the ratio to the ideal spring 1 + k/K.
  for (const auto& p : st.points)
    EXPECT_NEAR(p.ratio_to_ideal_spring / (1 + 0.31 / p.piezo_tip_stiffness_N_per_m), 1.0, 0.02)
        << p.piezo_tip_stiffness_N_per_m;
  const auto f = afm::figures::dem_convergence(st);
  EXPECT_TRUE(f.log_x);
  EXPECT_EQ(f.x_label, "piezo/tip particle stiffness K (N/m)");
  EXPECT_EQ(f.y_label, "pull-off deflection (nm)");
  ASSERT_EQ(f.series.size(), 1u);
  ASSERT_EQ(f.series[0].x.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(f.series[0].x[i], K[i]);
    EXPECT_DOUBLE_EQ(f.series[0].y[i], st.points[i].pulloff_deflection_m * 1e9);
  }
  ASSERT_EQ(f.lines.size(), 1u);
  EXPECT_FALSE(f.lines[0].vertical);
  EXPECT_DOUBLE_EQ(f.lines[0].value, st.ideal_spring_pulloff_deflection_m * 1e9);
  // `afm dem convergence` prints the same study.
  const std::string flags = " --config " + q(kThesisToml) + " --speed 200 --time-step 8 --stiffness 0.31,3.1,31,310";
  auto r = afm::test::run_afm("dem convergence --json" + flags);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["ideal_spring_pulloff_deflection_m"].get<double>(), st.ideal_spring_pulloff_deflection_m,
              1e-9 * st.ideal_spring_pulloff_deflection_m);
  ASSERT_EQ(j["rows"].size(), 4u);
  // (The flags' "200" um/s and "8" ns parse to values an ulp off 200e-6 and 8e-9: 1e-9.)
  for (std::size_t i = 0; i < 4; ++i) {
    const double d = st.points[i].pulloff_deflection_m;
    EXPECT_NEAR(j["rows"][i]["pulloff_deflection_m"].get<double>(), d, 1e-9 * d);
    EXPECT_NEAR(j["rows"][i]["time_step_s"].get<double>(), st.points[i].time_step_s, 1e-24);
    EXPECT_NEAR(j["rows"][i]["steps"].get<double>(), static_cast<double>(st.points[i].steps), 1.0);
  }
  const auto dir = afm::test::temp_dir("plot_dem_conv");
  r = afm::test::run_afm("plot dem --convergence" + flags + " -o " + q(dir / "c.svg"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto svg = slurp(dir / "c.svg");
  for (const char* t : {"piezo/tip particle stiffness K (N/m)", "pull-off deflection (nm)", "three-particle DEM",
                        "ideal spring"})
    expect_contains(svg, t);
  afm::plot::render(f, dir / "c.png", {640, 480});
  expect_png(dir / "c.png", 640, 480);
  r = afm::test::run_afm("plot dem --convergence --stiffness 0,3 -o " + q(dir / "x.svg"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THROW(afm::dem::convergence_study(s, {-1.0}), afm::InvalidArgument);
  fs::remove_all(dir);
}

// ------------------------------------------------------------------------ diagnosis

TEST(PlotDiagnose, PanelsPerStageWithGapsAndResiduals) {
  REQUIRE_GNUPLOT();
  const auto dir = afm::test::temp_dir("plot_diag");
  // A PC-probe curve with two hidden effects (asperity contact, virtual deflection).
  auto r = afm::test::run_afm("simulate -o " + q(dir / "m.csv") +
                              " --points 600 --start-gap 60 --press-travel 40 --noise 0.2 --seed 21"
                              " --asperity --asperity-fraction 0.332 --virtual-deflection --vd-slope 0.01");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto curve = afm::io::read_all(dir / "m.csv").at(0);
  afm::diagnose::Options o;
  o.candidates = {"asperity", "virtual_deflection"};
  const auto res = afm::diagnose::diagnose(curve, o);
  ASSERT_GE(res.steps.size(), 1u);
  const auto mp = afm::figures::diagnosis(res);
  const std::size_t stages = res.steps.size() + 1;
  EXPECT_EQ(mp.cols, stages);
  EXPECT_EQ(mp.rows, 2u);
  ASSERT_EQ(mp.panels.size(), 2 * stages);
  char gap[64];
  std::snprintf(gap, sizeof gap, "base model: gap %.3g nN", res.initial.rms_nN);
  EXPECT_EQ(mp.panels[0].title, gap);
  std::snprintf(gap, sizeof gap, "gap %.3g nN", res.steps.back().gap_after.rms_nN);
  EXPECT_NE(mp.panels[stages - 1].title.find(gap), std::string::npos) << mp.panels[stages - 1].title;
  EXPECT_NE(mp.panels[1].title.find("+ " + res.steps[0].effect), std::string::npos) << mp.panels[1].title;
  // The residual row is measured - model, in nN (k = 0.31 N/m).
  const double k = 0.31;
  for (std::size_t st = 0; st < stages; ++st) {
    const auto& top = mp.panels[st];
    const auto& bottom = mp.panels[stages + st];
    EXPECT_EQ(top.y_label, "force F (nN)");
    EXPECT_EQ(bottom.y_label, "measured - model (nN)");
    const auto& ret = series(bottom, "retract");
    const auto& seg = res.measured.segments[1];
    const auto& mseg = res.models[st].segments[1];
    ASSERT_EQ(ret.y.size(), seg.size());
    for (std::size_t j : {std::size_t(0), seg.size() / 2, seg.size() - 1}) {
      if (!std::isfinite(mseg.deflection[j])) continue;
      EXPECT_NEAR(ret.y[j], (seg.deflection[j] - mseg.deflection[j]) * k * 1e9, 1e-9) << "stage " << st;
    }
  }
  afm::plot::render(mp, dir / "diag.png", {1200, 700});
  expect_png(dir / "diag.png", 1200, 700);
  // The CLI: afm plot diagnose and afm diagnose --plot.
  r = afm::test::run_afm("plot diagnose " + q(dir / "m.csv") + " --candidates asperity,virtual_deflection -o " +
                         q(dir / "d.svg"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto svg = slurp(dir / "d.svg");
  for (const char* t : {"piezo position z (nm)", "force F (nN)", "measured - model (nN)", "base model: gap",
                        "model retract", "measured retract"})
    expect_contains(svg, t);
  r = afm::test::run_afm("diagnose --json --candidates asperity,virtual_deflection " + q(dir / "m.csv") + " --plot " +
                         q(dir / "p.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["steps"].size(), res.steps.size());
  const auto img = afm::test::read_png(dir / "p.png");
  EXPECT_EQ(img.width, static_cast<unsigned>(std::max<std::size_t>(900, 380 * stages)));
  EXPECT_EQ(img.height, 720u);
  EXPECT_GT(afm::test::ink_fraction(img), 0.01);
  fs::remove_all(dir);
}
