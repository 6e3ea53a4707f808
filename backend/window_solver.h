#pragma once
// perch's own Levenberg-Marquardt for the sliding window: Ceres' trust-region rules on a
// ceres::Problem (its cost functions, losses and manifolds), with the landmarks
// Schur-eliminated one 3x3 block at a time and the reduced system of the keyframe states
// solved densely.
//
// Why not ceres::Solve. A window's reprojection blocks mix 4 rows (stereo) and 2 rows
// (mono), and Ceres 2.1 compiles no <4,3,6> Schur eliminator, so its DENSE_SCHUR runs the
// dynamic-size eliminator, plus per-residual bookkeeping (array validity checks, program
// evaluation) that cost much of a window update (docs/backend.md: measurements). Here each
// residual block is evaluated once per linearization into one tangent Jacobian, and the
// Schur complement uses fixed 6x3 couplings.
//
// The iteration is Ceres' (TrustRegionMinimizer with the LevenbergMarquardt strategy, no
// Jacobi scaling, which perch's window already used): regularizer diag(J^T J) / radius
// clamped to [1e-6, 1e32], a configurable initial radius (Ceres' default is 1e4), a step is taken
// when the actual over the model cost decrease exceeds 1e-3, then radius /= max(1/3, 1 - (2 rho -
// 1)^3), else radius /= v, v *= 2. It stops at max_iterations (iterations counted with or without a
// taken step), when |cost change| <= function_tolerance * cost (the step is then not
// taken, as in Ceres), at a step below 1e-8 (|x| + 1e-8), or when max |gradient| <= 1e-10.
// Robust losses are applied as Ceres' Corrector does (Triggs et al.'s second-order
// correction of the residual and Jacobian).
//
// Eliminated blocks: the given landmark blocks that are not constant, have 3 tangent
// dimensions, and whose residual blocks touch no other eliminated block and no block of
// more than 6 tangent dimensions; every other non-constant block is a dense variable.

#include <ceres/problem.h>

#include <string>
#include <vector>

namespace perch::backend {

// What a solve did; filled by this solver and from ceres::Solver::Summary alike.
struct SolveSummary {
  bool usable = false;  // false: the states are not a solution (evaluation failed)
  std::string message;
  int iterations = 0;  // with or without a taken step
  double initial_cost = 0.0;
  double final_cost = 0.0;
  // Wall seconds: Jacobian evaluations (linearizations), cost-only evaluations and the
  // linear solves (Schur complement, Cholesky, back-substitution).
  double jacobian_s = 0.0;
  double residual_s = 0.0;
  double linear_solver_s = 0.0;
  std::string report;  // a one-line report, or Ceres' full report
};

struct WindowSolverOptions {
  int max_iterations = 8;
  double function_tolerance = 1e-4;
  double initial_radius = 1e12;  // SolverConfig::initial_trust_region_radius
};

// Minimizes the problem in place; the state blocks hold the result (the last taken step),
// also when the summary is not usable.
SolveSummary SolveWindow(ceres::Problem* problem, const std::vector<double*>& landmark_blocks,
                         const WindowSolverOptions& options);

}  // namespace perch::backend
