// Internal hook of diagnose.cpp for dem_check.cpp: the diagnosis' own gap (alignment,
// regions, residual, pull-off error) of a model curve that did not come from the
// quasi-static simulator.
#pragma once

#include "afm/curve.hpp"
#include "afm/diagnose.hpp"

namespace afm::diagnose::detail {

/// Gap of `model_curve` (in the simulator's frame: z = 0 at the start of the approach,
/// undeflected gap start_gap_m of the base model, deflection in metres) against `measured`,
/// prepared with `options` as diagnose() prepares it: the same alignment (fitted piezo
/// shift and deflection offset), the same regions and residual.
Gap gap_of_model_curve(const ForceCurve& measured, const Options& options, const ForceCurve& model_curve);

}  // namespace afm::diagnose::detail
