// Figure builders: turn libafm data and results into plot::Figure values that
// plot::render() draws. Shared by `afm plot` and `afm report`.
#pragma once

#include <string>

#include "afm/curve.hpp"
#include "afm/plot.hpp"

namespace afm::figures {

struct CurveFigureOptions {
  bool force = false;  ///< force (nN) instead of deflection (nm) on the y axis
  std::string title;   ///< default: the source file name
};

/// Approach and retract (and other segments) of one curve: deflection or force vs z.
plot::Figure curve(const ForceCurve& c, const CurveFigureOptions& o = {});

}  // namespace afm::figures

// ---------------------------------------------------------------------------------------
// friction, DEM, diagnosis figures (src/plot/figures_model.cpp; docs/plots-model.md)

#include <vector>

namespace afm::friction {
struct SetpointSeries;
struct SetpointResult;
struct LoadPoint;
struct LoadAnalysis;
}  // namespace afm::friction
namespace afm::dem {
struct ConvergenceStudy;
}  // namespace afm::dem
namespace afm::diagnose {
struct Result;
}  // namespace afm::diagnose

namespace afm::figures {

/// Ruan-Bhushan set-point series (thesis Figs. 3.21/3.22): two panels, N0 and (dN1 + dN2)
/// in nN vs set-point, the group means of the readings used and of those excluded, the
/// linear region shaded and the fitted lines of analyze_setpoints (slopes slope_N0 and
/// slope_dN, through the centroid of the readings used, as least squares gives).
plot::Multiplot friction_setpoint(const friction::SetpointSeries& s, const friction::SetpointResult& r,
                                  const std::string& title = {});

/// Friction vs load (nN) with every converged fit of fit_load_dependence as a curve over
/// the data's load range; `chosen` (a model name; empty: the AIC-preferred one) is drawn
/// solid and named in the title, the others dashed.
plot::Figure friction_load(const std::vector<friction::LoadPoint>& data, const friction::LoadAnalysis& a,
                           const std::string& chosen = {}, const std::string& title = {});

struct DemFigureOptions {
  bool force = false;  ///< force (nN) instead of deflection (nm)
  std::string title;
};
/// Simulated vs measured curve (thesis Fig. 5.5): the DEM curve, the quasi-static curve of
/// the same scenario, and (when given) the measured one, shifted so its approach starts at
/// z = 0 as scenario_from_curve maps it and its approach baseline (the far 30 % of the
/// approach, constant) subtracted. Deflection or force vs piezo z.
plot::Figure dem_curves(const ForceCurve& dem_curve, const ForceCurve& quasi_static, const ForceCurve* measured,
                        const DemFigureOptions& o = {});

/// Pull-off deflection vs piezo/tip particle stiffness (thesis Fig. 5.6), log x, the
/// ideal-spring value as a horizontal reference line.
plot::Figure dem_convergence(const dem::ConvergenceStudy& st, const std::string& title = {});

/// Diagnosis: one column per stage (base model, then after each added effect), the top row
/// measured vs model force (nN) vs z with the stage's RMS gap in the panel title ("base
/// model: gap 16.4 nN", "step 1: + asperity, gap 0.139 nN"), the
/// bottom row the residual measured - model. Panels: top row first (stages 0..n), then
/// the residual row; 2 (steps + 1) panels in all.
plot::Multiplot diagnosis(const diagnose::Result& r, const std::string& title = {});

}  // namespace afm::figures
