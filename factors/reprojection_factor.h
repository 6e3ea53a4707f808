#pragma once
// Reprojection of a world landmark into the calibrated cameras of one keyframe.
//
// Parameter blocks: [pose_world_body (7, see factors/pose_manifold.h), p_world (3)].
// For each camera c (fixed extrinsic T_body_cam_c, intrinsics of core::CameraModel):
//   p_cam_c = T_cam_c_body * T_world_body^-1 * p_world
//   e_c     = project_c(p_cam_c) - uv_c_observed            [px, distorted image]
// Residual (2 N): r = sqrt_information * [e_0; ...; e_{N-1}]. Mono is N = 1, stereo N = 2
// with [left; right]. The factor returns false when the point is behind a camera (depth
// <= core::kMinProjectionDepthM) or outside its distortion's domain.
//
// Landmarks are 3D points in the world frame (project-wide decision), not inverse depth
// in an anchor keyframe:
// - stereo triangulates a metric depth when the landmark is created, so the conditioning
//   inverse depth buys for far monocular points is not needed;
// - a world point does not depend on any keyframe, so marginalizing the keyframe that
//   first saw it needs no re-anchoring (and no re-linearization of its other factors);
// - each point couples only to the poses observing it, a 3x3 diagonal block of the
//   Hessian that the Schur complement eliminates point by point.

#include <ceres/autodiff_cost_function.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

#include "core/camera_model.h"
#include "core/se3.h"
#include "factors/noise_model.h"
#include "factors/pose_manifold.h"

namespace perch::factors {

// One camera as the factor needs it: intrinsics for core::ProjectWithIntrinsics and the
// constant camera-from-body transform.
struct ReprojectionCamera {
  ReprojectionCamera(const core::CameraModel& camera, const core::SE3d& T_body_cam);

  core::DistortionModel model;
  std::array<double, core::kCameraIntrinsicsSize> intrinsics;
  double max_r2;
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
      T intrinsics[core::kCameraIntrinsicsSize];
      for (int i = 0; i < core::kCameraIntrinsicsSize; ++i) intrinsics[i] = T(camera.intrinsics[i]);
      T uv[2];
      if (!core::ProjectWithIntrinsics(camera.model, intrinsics, camera.max_r2, p_cam.data(), uv)) {
        return false;
      }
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

}  // namespace perch::factors
