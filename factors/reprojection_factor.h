#pragma once
// Reprojection of a world landmark into the calibrated cameras of one keyframe, in two
// forms with the same residual: ReprojectionFactor (autodiff, the reference) and
// ReprojectionCostFunction (analytic Jacobians and its own first-estimate copies, what the
// backend uses: reprojection factors are most of a window's residual blocks, and autodiff
// was most of a window update's time; docs/backend.md: measurements).
// Both take the cameras as ReprojectionCamera.
//
// Parameter blocks: [pose_world_body (7, see factors/pose_manifold.h), p_world (3)].
// For each camera c (fixed extrinsic T_body_cam_c, intrinsics of core::CameraModel):
//   p_cam_c = T_cam_c_body * T_world_body^-1 * p_world
//   e_c     = project_c(p_cam_c) - uv_c_observed            [px, distorted image]
// Residual (2 N): r = S [e_0; ...; e_{N-1}], S = sqrt_information. Mono is N = 1, stereo
// N = 2 with [left; right]. Both forms return false when the point is behind a camera
// (depth <= core::kMinProjectionDepthM) or outside its distortion's domain.
//
// Landmarks are 3D points in the world frame (project-wide decision), not inverse depth
// in an anchor keyframe:
// - stereo triangulates a metric depth when the landmark is created, so the conditioning
//   inverse depth buys for far monocular points is not needed;
// - a world point does not depend on any keyframe, so marginalizing the keyframe that
//   first saw it needs no re-anchoring (and no re-linearization of its other factors);
// - each point couples only to the poses observing it, a 3x3 diagonal block of the
//   Hessian that the Schur complement eliminates point by point.
//
// Analytic Jacobians. With p_body = R_world_body^T (p_world - p_world_body),
// E = d(uv)/d(p_body) (2N x 3, from core::CameraModel::Project) and B = E R_world_body^T,
// in the solver tangent of the pose manifold [dp, d] (q <- Exp(2 d) q):
//   dr/dp = -S B,   dr/dd = 2 S B Hat(p_world - p_world_body),   dr/dp_world = S B.
// Ceres multiplies the pose block's ambient Jacobian by the manifold's PlusJacobian P
// (7 x 6, orthonormal columns), so the ambient Jacobian returned is J_tangent P^T, for
// which J P = J_tangent. It is the true ambient derivative only up to components along
// the quaternion's normal, which no solver step uses.
//
// First-estimate Jacobians (factors/fej_cost_function.h): WithFrozenValues gives a copy
// whose residual is taken at the current values and whose J_tangent is taken at the frozen
// pose and/or landmark, returned as J_tangent P(current)^T; that is what FejCostFunction
// returns (J_tangent(x~) P0^T P0 P^T, with P0^T P0 = I), without its second evaluation.

#include <ceres/autodiff_cost_function.h>
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <vector>

#include "core/calibration.h"
#include "core/camera_model.h"
#include "core/se3.h"
#include "factors/fej_cost_function.h"
#include "factors/noise_model.h"
#include "factors/pose_manifold.h"

namespace perch::factors {

// One camera of a rig as both forms need it: its model and the constant camera-from-body
// transform.
struct ReprojectionCamera {
  // Throws core::InputError for an unusable calibration (see core::CameraModel).
  explicit ReprojectionCamera(const core::CameraCalibration& calibration);
  ReprojectionCamera(const core::CameraModel& camera, const core::SE3d& T_body_cam);

  core::CameraModel model;
  Eigen::Matrix3d R_cam_body;
  Eigen::Vector3d p_cam_body;
};

template <int kNumCameras>
class ReprojectionFactor {
 public:
  static constexpr int kResidualSize = 2 * kNumCameras;
  using Observation = Eigen::Matrix<double, kResidualSize, 1>;
  using SqrtInformation = Eigen::Matrix<double, kResidualSize, kResidualSize>;

  // uv_observed_px stacks the pixels of the cameras in order.
  ReprojectionFactor(const std::array<ReprojectionCamera, kNumCameras>& cameras,
                     const Observation& uv_observed_px, const SqrtInformation& sqrt_information)
      : cameras_(cameras), uv_observed_px_(uv_observed_px), sqrt_information_(sqrt_information) {}

  static ceres::CostFunction* Create(const std::array<ReprojectionCamera, kNumCameras>& cameras,
                                     const Observation& uv_observed_px,
                                     const SqrtInformation& sqrt_information) {
    return new ceres::AutoDiffCostFunction<ReprojectionFactor, kResidualSize, kPoseSize, 3>(
        new ReprojectionFactor(cameras, uv_observed_px, sqrt_information));
  }

  template <typename T>
  bool operator()(const T* pose_world_body, const T* p_world_ptr, T* residual_ptr) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> p_world(p_world_ptr);
    const Eigen::Matrix<T, 3, 1> p_body =
        PoseQuaternion(pose_world_body).conjugate() * (p_world - PosePosition(pose_world_body));
    Eigen::Matrix<T, kResidualSize, 1> error;
    for (int c = 0; c < kNumCameras; ++c) {
      const ReprojectionCamera& camera = cameras_[c];
      const Eigen::Matrix<T, 3, 1> p_cam =
          camera.R_cam_body.template cast<T>() * p_body + camera.p_cam_body.template cast<T>();
      T uv[2];
      if (!camera.model.Project(p_cam.data(), uv)) return false;
      error(2 * c) = uv[0] - T(uv_observed_px_(2 * c));
      error(2 * c + 1) = uv[1] - T(uv_observed_px_(2 * c + 1));
    }
    Eigen::Map<Eigen::Matrix<T, kResidualSize, 1>> residual(residual_ptr);
    residual = Whiten(sqrt_information_, error);
    return true;
  }

 private:
  std::array<ReprojectionCamera, kNumCameras> cameras_;
  Observation uv_observed_px_;
  SqrtInformation sqrt_information_;
};

using MonoReprojectionFactor = ReprojectionFactor<1>;
using StereoReprojectionFactor = ReprojectionFactor<2>;

// ReprojectionFactor's residual with the analytic Jacobians of the header comment.
template <int kNumCameras>
class ReprojectionCostFunction final
    : public ceres::SizedCostFunction<2 * kNumCameras, kPoseSize, 3>,
      public FirstEstimateCostFunction {
 public:
  static constexpr int kResidualSize = ReprojectionFactor<kNumCameras>::kResidualSize;
  using Observation = typename ReprojectionFactor<kNumCameras>::Observation;
  using SqrtInformation = typename ReprojectionFactor<kNumCameras>::SqrtInformation;

  // The cameras are not copied: they must outlive the cost function (a rig's factors share
  // them).
  ReprojectionCostFunction(const std::array<const ReprojectionCamera*, kNumCameras>& cameras,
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

  std::array<const ReprojectionCamera*, kNumCameras> cameras_;
  Observation uv_observed_px_;
  SqrtInformation sqrt_information_;
  // First estimates (nullptr: Jacobians at the current value).
  const double* frozen_pose_ = nullptr;
  const double* frozen_p_world_ = nullptr;
};

extern template class ReprojectionCostFunction<1>;
extern template class ReprojectionCostFunction<2>;

}  // namespace perch::factors
