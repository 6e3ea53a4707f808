#pragma once
// The reprojection residual of factors/reprojection_factor.h with analytic Jacobians:
// reprojection factors are most of a window's residual blocks, and their Jet<10>
// evaluation was most of a window update's time (tools/bench/backend_bench.cc).
//
// Residual (2 N), identical to factors::ReprojectionFactor<N>:
//   p_body = R_world_body^T (p_world - p_world_body),  p_cam_c = R_cam_body p_body + p_cam_body,
//   r = S * [project_c(p_cam_c) - uv_c]_c,  parameter blocks [pose (7), p_world (3)].
// Returns false when a point does not project (behind a camera, outside the distortion's
// domain), as the autodiff factor does.
//
// Jacobians. With E = d(uv)/d(p_body) (2N x 3, from core::CameraModel::Project) and
// B = E R_world_body^T, in the solver tangent of the pose manifold [dp, d] (q <- Exp(2 d) q,
// factors/pose_manifold.h):
//   dr/dp = -S B,   dr/dd = 2 S B Hat(p_world - p_world_body),   dr/dp_world = S B.
// Ceres multiplies the pose block's ambient Jacobian by the manifold's PlusJacobian P
// (7 x 6, orthonormal columns), so the ambient Jacobian returned is J_tangent P^T, for
// which J P = J_tangent. It is the true ambient derivative only up to components along
// the quaternion's normal, which no solver step uses.
//
// First-estimate Jacobians (backend/fej_cost_function.h): WithFrozenValues gives a copy
// whose residual is taken at the current values and whose J_tangent is taken at the frozen
// pose and/or landmark, returned as J_tangent P(current)^T; that is what FejCostFunction
// returns (J_tangent(x~) P0^T P0 P^T, with P0^T P0 = I), without its second evaluation.

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>
#include <array>
#include <memory>
#include <vector>

#include "backend/fej_cost_function.h"
#include "core/calibration.h"
#include "core/camera_model.h"
#include "factors/pose_manifold.h"

namespace perch::backend {

// A camera with its fixed extrinsics, shared by the factors of a rig.
struct RigCamera {
  // Throws core::InputError for an unusable calibration (see core::CameraModel).
  explicit RigCamera(const core::CameraCalibration& calibration);

  core::CameraModel model;
  Eigen::Matrix3d R_cam_body;
  Eigen::Vector3d p_cam_body;
};

template <int kNumCameras>
class AnalyticReprojectionCost final
    : public ceres::SizedCostFunction<2 * kNumCameras, factors::kPoseSize, 3>,
      public FirstEstimateCostFunction {
 public:
  static constexpr int kResidualSize = 2 * kNumCameras;
  using Observation = Eigen::Matrix<double, kResidualSize, 1>;
  using SqrtInformation = Eigen::Matrix<double, kResidualSize, kResidualSize>;

  // The cameras must outlive the cost function.
  AnalyticReprojectionCost(const std::array<const RigCamera*, kNumCameras>& cameras,
                           const Observation& uv_observed_px,
                           const SqrtInformation& sqrt_information)
      : cameras_(cameras), uv_observed_px_(uv_observed_px), sqrt_information_(sqrt_information) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

  std::unique_ptr<ceres::CostFunction> WithFrozenValues(
      const std::vector<const double*>& frozen_values) const override;

 private:
  // S B and p_world - p_world_body at a linearization point.
  struct Linearization {
    Eigen::Matrix<double, kResidualSize, 3> SB;
    Eigen::Vector3d offset;
  };

  // The whitened residual at (pose, p_world), and its linearization there when asked for.
  bool ResidualAt(const double* pose, const double* p_world, double* residuals,
                  Linearization* linearization) const;

  std::array<const RigCamera*, kNumCameras> cameras_;
  Observation uv_observed_px_;
  SqrtInformation sqrt_information_;
  // First estimates (nullptr: Jacobians at the current value).
  const double* frozen_pose_ = nullptr;
  const double* frozen_p_world_ = nullptr;
};

extern template class AnalyticReprojectionCost<1>;
extern template class AnalyticReprojectionCost<2>;

}  // namespace perch::backend
