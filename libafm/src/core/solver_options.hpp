// The Ceres options of libafm's small dense least-squares fits (not installed): dense QR,
// silent, the stopping tolerances given by the caller (they differ between fits).
#pragma once

#include <ceres/ceres.h>

namespace afm {

struct SolverTolerances {
  double function = 1e-12;
  double gradient = 1e-14;
  double parameter = 1e-12;
  int max_iterations = 200;
};

inline ceres::Solver::Options dense_solver_options(const SolverTolerances& t) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = t.max_iterations;
  so.function_tolerance = t.function;
  so.gradient_tolerance = t.gradient;
  so.parameter_tolerance = t.parameter;
  so.logging_type = ceres::SILENT;
  return so;
}

}  // namespace afm
