#pragma once
// Marginalization prior: what the residuals attached to removed states (an old keyframe,
// its velocity and biases, landmarks) say about the states that remain, as one linear factor.
//
// Tangents. Euclidean blocks use their coordinates, pose blocks the pose tangent
// [dp, dtheta] of factors/pose_manifold.h: Minus(x, x0) = [p - p0; LogSO3(q * q0^-1)]
// (left perturbation, metres and radians).
//
// Linearization at x0. The residual blocks attached to the marginalized blocks give
// r_i + J_i delta, and with the tangent ordered [marginalized m | kept k]
//   H = sum J_i^T J_i,   b = sum J_i^T r_i        (b is the gradient of 0.5 sum |r_i|^2),
//   H* = H_kk - H_km H_mm^+ H_mk,   b* = b_k - H_km H_mm^+ b_m   (Schur complement),
// the Gauss-Newton system of the kept blocks with m optimized out (the exact marginal for
// linear residuals). H_mm^+ is a generalized inverse: directions of m that nothing
// constrains carry no information and are dropped.
//
// Significant directions are found on the Jacobi-scaled matrix Hs = D H D, D =
// diag(H)^-1/2, so that the test does not depend on units: in a window the bias blocks
// can carry 1e8 times the information of a position (small random walk), and a threshold
// relative to H's own largest eigenvalue would drop real information about the others.
// The prior. With Hs* = D H* D = V diag(lambda) V^T, keeping the eigenvalues above
// relative_eigen_threshold * lambda_max (the others are the unobservable directions: global
// position and yaw for VIO, all six for a pose graph),
//   J = diag(sqrt(lambda)) V^T D^-1  (rank x n),   r0 = diag(1 / sqrt(lambda)) V^T D b*,
//   r(x) = J * Minus(x, x0) + r0,   so 0.5 |r|^2 = 0.5 d^T H* d + b*^T d + const, d = Minus.
// x0 stays FIXED: J never changes (first-estimate Jacobians), so re-linearizing at moved
// estimates cannot turn the prior's null directions into spurious information.

#include <ceres/cost_function.h>
#include <ceres/problem.h>

#include <Eigen/Core>
#include <memory>
#include <vector>

namespace perch::factors {

// Below this fraction of the largest eigenvalue a direction counts as unconstrained. Null
// directions of a consistent linearization come out at rounding level (about 1e-15 of the
// largest eigenvalue); 1e-10 stays clear of that and keeps weak but real information.
constexpr double kDefaultRelativeEigenThreshold = 1e-10;

enum class BlockKind {
  kEuclidean,  // tangent = ambient coordinates
  kPose,       // 7-double pose block, 6-dim pose tangent
};

// A block of the prior with its value at the linearization point.
struct LinearizationPoint {
  BlockKind kind = BlockKind::kEuclidean;
  Eigen::VectorXd x0;  // ambient values

  int AmbientSize() const { return static_cast<int>(x0.size()); }
  int TangentSize() const;
};

// r(x) = J * Minus(x, x0) + r0 over the kept blocks, parameter blocks in `kept` order.
class MarginalizationPrior final : public ceres::CostFunction {
 public:
  // jacobian: rank x (sum of tangent sizes), residual: rank, rank >= 1.
  MarginalizationPrior(std::vector<LinearizationPoint> kept, Eigen::MatrixXd jacobian,
                       Eigen::VectorXd residual);

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

  const std::vector<LinearizationPoint>& kept() const { return kept_; }
  const Eigen::MatrixXd& jacobian() const { return jacobian_; }
  const Eigen::VectorXd& residual_at_linearization() const { return residual_; }
  // H* = J^T J and b* = J^T r0 over the kept tangents (b* projected onto the range of H*).
  Eigen::MatrixXd Information() const { return jacobian_.transpose() * jacobian_; }
  Eigen::VectorXd Gradient() const { return jacobian_.transpose() * residual_; }

 private:
  std::vector<LinearizationPoint> kept_;
  Eigen::MatrixXd jacobian_;
  Eigen::VectorXd residual_;
};

// Schur-complements the first `marginalized_size` tangent coordinates out of the system
// (H, b) and factors the result into a prior on `kept` (whose tangent sizes fill the rest
// of H). Returns nullptr when nothing about the kept blocks is left (rank 0).
std::unique_ptr<MarginalizationPrior> MarginalizeLinearSystem(
    const Eigen::MatrixXd& H, const Eigen::VectorXd& b, int marginalized_size,
    std::vector<LinearizationPoint> kept,
    double relative_eigen_threshold = kDefaultRelativeEigenThreshold);

struct MarginalizationResult {
  std::unique_ptr<MarginalizationPrior> prior;  // nullptr when no information is left
  std::vector<double*> kept_blocks;             // the prior's parameter blocks, in order
  // Residual blocks folded into the prior; the caller removes them with the marginalized
  // blocks before adding the prior.
  std::vector<ceres::ResidualBlockId> marginalized_residuals;
  int num_failed_residuals = 0;  // attached residual blocks that did not evaluate, left out
};

// Linearizes, at the current parameter values, every residual block of `problem` attached
// to a block of `marginalized_blocks` and returns the prior on the other blocks they touch.
// The problem is not modified.
// - Jacobians: EvaluateResidualBlock returns them in each manifold's solver tangent (for
//   poses Ceres' half-angle quaternion tangent, see pose_manifold.h); they are converted to
//   the pose tangent by the chain rule J_pose = J_solver * (dMinus/dx * PlusJacobian)^-1.
// - Loss functions are applied: with apply_loss_function = true, EvaluateResidualBlock
//   returns Ceres' corrected residual and Jacobian (Triggs et al., "Bundle Adjustment - A
//   Modern Synthesis"), r~ = sqrt(rho') r / (1 - a), J~ = sqrt(rho') (I - a r r^T / |r|^2) J,
//   so that J~^T r~ = rho' J^T r is the robust gradient and J~^T J~ the robust Gauss-Newton
//   Hessian, the same model the solver used. The prior freezes these weights.
// - Constant blocks are fixed values, not states: their residuals count, the prior does not
//   include them.
// - Residual blocks are visited in the problem's order and kept blocks numbered by first
//   appearance, so equal problems give identical priors.
// Supported manifolds: none, ceres::EuclideanManifold<3>, PoseManifold (CHECKed).
MarginalizationResult Marginalize(const ceres::Problem& problem,
                                  const std::vector<double*>& marginalized_blocks,
                                  double relative_eigen_threshold = kDefaultRelativeEigenThreshold);

}  // namespace perch::factors
