#include "factors/reprojection_factor.h"

#include <ceres/manifold.h>
#include <glog/logging.h>

#include <Eigen/Geometry>

#include "core/lie.h"

namespace perch::factors {

ReprojectionCamera::ReprojectionCamera(const core::CameraCalibration& calibration)
    : ReprojectionCamera(core::CameraModel(calibration), calibration.T_body_cam) {}

ReprojectionCamera::ReprojectionCamera(const core::CameraModel& camera,
                                       const core::SE3d& T_body_cam)
    : model(camera),
      R_cam_body(T_body_cam.inverse().rotationMatrix()),
      p_cam_body(T_body_cam.inverse().translation()) {}

template <int kNumCameras>
bool ReprojectionCostFunction<kNumCameras>::ResidualAt(const double* pose, const double* p_world,
                                                       double* residuals,
                                                       Linearization* linearization) const {
  const Eigen::Map<const Eigen::Vector3d> p_world_body(pose);
  const Eigen::Matrix3d R_world_body =
      Eigen::Map<const Eigen::Quaterniond>(pose + 3).toRotationMatrix();
  const Eigen::Vector3d offset = Eigen::Map<const Eigen::Vector3d>(p_world) - p_world_body;
  const Eigen::Vector3d p_body = R_world_body.transpose() * offset;

  Observation error;
  Eigen::Matrix<double, kResidualSize, 3> d_uv_d_p_body;
  for (int c = 0; c < kNumCameras; ++c) {
    const ReprojectionCamera& camera = *cameras_[c];
    const Eigen::Vector3d p_cam = camera.R_cam_body * p_body + camera.p_cam_body;
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> d_uv_d_p_cam;
    if (!camera.model.Project(p_cam, &uv, linearization != nullptr ? &d_uv_d_p_cam : nullptr)) {
      return false;
    }
    error.template segment<2>(2 * c) = uv - uv_observed_px_.template segment<2>(2 * c);
    if (linearization != nullptr) {
      d_uv_d_p_body.template middleRows<2>(2 * c) = d_uv_d_p_cam * camera.R_cam_body;
    }
  }
  Eigen::Map<Observation> residual(residuals);
  residual = sqrt_information_ * error;
  if (linearization != nullptr) {
    // S B with B = d(uv)/d(p_world) = d(uv)/d(p_body) R_world_body^T.
    linearization->SB = sqrt_information_ * d_uv_d_p_body * R_world_body.transpose();
    linearization->offset = offset;
  }
  return true;
}

template <int kNumCameras>
bool ReprojectionCostFunction<kNumCameras>::Evaluate(double const* const* parameters,
                                                     double* residuals, double** jacobians) const {
  const bool want_jacobians =
      jacobians != nullptr && (jacobians[0] != nullptr || jacobians[1] != nullptr);
  const bool frozen = frozen_pose_ != nullptr || frozen_p_world_ != nullptr;
  Linearization linearization;
  if (!ResidualAt(parameters[0], parameters[1], residuals,
                  want_jacobians && !frozen ? &linearization : nullptr)) {
    return false;
  }
  if (!want_jacobians) return true;
  if (frozen) {
    Observation unused;
    if (!ResidualAt(frozen_pose_ != nullptr ? frozen_pose_ : parameters[0],
                    frozen_p_world_ != nullptr ? frozen_p_world_ : parameters[1], unused.data(),
                    &linearization)) {
      return false;
    }
  }
  const Eigen::Matrix<double, kResidualSize, 3>& SB = linearization.SB;
  if (jacobians[0] != nullptr) {
    // PlusJacobian of the quaternion part at the current value (Ceres multiplies by it).
    Eigen::Matrix<double, 4, 3, Eigen::RowMajor> Q;
    ceres::EigenQuaternionManifold().PlusJacobian(parameters[0] + 3, Q.data());
    Eigen::Map<Eigen::Matrix<double, kResidualSize, kPoseSize, Eigen::RowMajor>> J(jacobians[0]);
    J.template leftCols<3>() = -SB;
    J.template rightCols<4>() = (2.0 * SB * core::Hat(linearization.offset)) * Q.transpose();
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, kResidualSize, 3, Eigen::RowMajor>> J(jacobians[1]);
    J = SB;
  }
  return true;
}

template <int kNumCameras>
std::unique_ptr<ceres::CostFunction> ReprojectionCostFunction<kNumCameras>::WithFrozenValues(
    const std::vector<const double*>& frozen_values) const {
  CHECK_EQ(frozen_values.size(), 2u);
  auto frozen =
      std::make_unique<ReprojectionCostFunction>(cameras_, uv_observed_px_, sqrt_information_);
  frozen->frozen_pose_ = frozen_values[0];
  frozen->frozen_p_world_ = frozen_values[1];
  return frozen;
}

template class ReprojectionCostFunction<1>;
template class ReprojectionCostFunction<2>;

}  // namespace perch::factors
