#pragma once
// First-estimate Jacobians (Huang, Mourikis, Roumeliotis, "A First-Estimates Jacobian EKF
// for Improving SLAM Consistency", 2008; used for sliding windows by OKVIS, Basalt, ...).
//
// Why: the marginalization prior is linear, linearized once. If factors touching the same
// states are later linearized at other estimates, the window's Hessian no longer shares the
// prior's null space, and the unobservable directions (global position and yaw for VIO)
// become falsely observable: the estimator grows overconfident and drifts in yaw.
//
// What: for a factor r(x_1 ... x_n) some of whose blocks have a frozen linearization point
// x_k^0, FejCostFunction returns the residual at the current estimate but the Jacobians at
// x~ = (x_k^0 for frozen blocks, x_k for the others), all blocks of the factor at one
// consistent point.
//
// Manifolds: Ceres multiplies a block's (ambient) Jacobian by the manifold's PlusJacobian
// P(x) at the CURRENT x. For a frozen block with a manifold the decorator returns
//   J_out = (J_ambient(x~) P(x^0)) P(x)^+,   P^+ = (P^T P)^-1 P^T,
// so the solver's tangent Jacobian J_out P(x) = J_ambient(x~) P(x^0) is the tangent
// Jacobian at the first estimate. For the pose manifold P has orthonormal columns (unit
// quaternion), so P^+ = P^T and fixed-size products suffice; the decorator runs for most
// factors of a window, so it avoids heap allocations.

#include <ceres/cost_function.h>
#include <ceres/manifold.h>

#include <Eigen/Core>
#include <memory>
#include <vector>

namespace perch::factors {

// A cost function that can take its Jacobians at frozen values itself. The decorator
// evaluates its inner cost twice and re-projects every manifold Jacobian; the analytic
// reprojection cost (factors/reprojection_factor.h; most of a window's factors, nearly all
// on frozen poses) does it in one pass at the price of one more projection
// (tools/bench/backend_bench.cc).
class FirstEstimateCostFunction {
 public:
  virtual ~FirstEstimateCostFunction() = default;
  // The same residual with Jacobians at x~ as defined above, in the solver tangent of the
  // CURRENT values (what the decorator produces). frozen_values as for FejCostFunction.
  virtual std::unique_ptr<ceres::CostFunction> WithFrozenValues(
      const std::vector<const double*>& frozen_values) const = 0;
};

class FejCostFunction final : public ceres::CostFunction {
 public:
  // `inner` is not owned and must outlive this. frozen_values[k] points at block k's
  // frozen value (nullptr: not frozen), manifolds[k] is block k's manifold (nullptr:
  // Euclidean). Both have one entry per parameter block of `inner`.
  FejCostFunction(const ceres::CostFunction* inner, std::vector<const double*> frozen_values,
                  std::vector<const ceres::Manifold*> manifolds);

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

  const ceres::CostFunction* inner() const { return inner_; }

 private:
  const ceres::CostFunction* inner_;
  std::vector<const double*> frozen_values_;
  std::vector<const ceres::Manifold*> manifolds_;
  std::vector<bool> is_pose_;  // manifold is PoseManifold (fast path)
  // PlusJacobian at the frozen value, for frozen pose blocks.
  std::vector<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> frozen_plus_jacobians_;
};

}  // namespace perch::factors
