#include "backend/analytic_reprojection_cost.h"

#include <ceres/manifold.h>

#include <Eigen/Geometry>

#include "core/lie.h"

namespace perch::backend {

RigCamera::RigCamera(const core::CameraCalibration& calibration)
    : model(calibration),
      R_cam_body(calibration.T_body_cam.inverse().rotationMatrix()),
      p_cam_body(calibration.T_body_cam.inverse().translation()) {}

template <int kNumCameras>
bool AnalyticReprojectionCost<kNumCameras>::Evaluate(double const* const* parameters,
                                                     double* residuals, double** jacobians) const {
  const double* pose = parameters[0];
  const Eigen::Map<const Eigen::Vector3d> p_world_body(pose);
  const Eigen::Matrix3d R_world_body =
      Eigen::Map<const Eigen::Quaterniond>(pose + 3).toRotationMatrix();
  const Eigen::Map<const Eigen::Vector3d> p_world(parameters[1]);
  const Eigen::Vector3d offset = p_world - p_world_body;
  const Eigen::Vector3d p_body = R_world_body.transpose() * offset;

  const bool want_jacobians =
      jacobians != nullptr && (jacobians[0] != nullptr || jacobians[1] != nullptr);
  Observation error;
  Eigen::Matrix<double, kResidualSize, 3> d_uv_d_p_body;
  for (int c = 0; c < kNumCameras; ++c) {
    const RigCamera& camera = *cameras_[c];
    const Eigen::Vector3d p_cam = camera.R_cam_body * p_body + camera.p_cam_body;
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> d_uv_d_p_cam;
    if (!camera.model.Project(p_cam, &uv, want_jacobians ? &d_uv_d_p_cam : nullptr)) return false;
    error.template segment<2>(2 * c) = uv - uv_observed_px_.template segment<2>(2 * c);
    if (want_jacobians) {
      d_uv_d_p_body.template middleRows<2>(2 * c) = d_uv_d_p_cam * camera.R_cam_body;
    }
  }
  Eigen::Map<Observation> residual(residuals);
  residual = sqrt_information_ * error;
  if (!want_jacobians) return true;

  // S B with B = d(uv)/d(p_world) = d(uv)/d(p_body) R_world_body^T.
  const Eigen::Matrix<double, kResidualSize, 3> SB =
      sqrt_information_ * d_uv_d_p_body * R_world_body.transpose();
  if (jacobians[0] != nullptr) {
    Eigen::Matrix<double, 4, 3, Eigen::RowMajor> Q;  // PlusJacobian of the quaternion part
    ceres::EigenQuaternionManifold().PlusJacobian(pose + 3, Q.data());
    Eigen::Map<Eigen::Matrix<double, kResidualSize, factors::kPoseSize, Eigen::RowMajor>> J(
        jacobians[0]);
    J.template leftCols<3>() = -SB;
    J.template rightCols<4>() = (2.0 * SB * core::Hat(offset)) * Q.transpose();
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, kResidualSize, 3, Eigen::RowMajor>> J(jacobians[1]);
    J = SB;
  }
  return true;
}

template class AnalyticReprojectionCost<1>;
template class AnalyticReprojectionCost<2>;

}  // namespace perch::backend
