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
