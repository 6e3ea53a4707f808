#pragma once
// Relative-pose factor between two keyframes (ICP, odometry, loop closures), with a full and
// possibly rank-deficient 6x6 information matrix.
//
// Parameter blocks: [pose_world_i (7), pose_world_j (7)] (layout in factors/pose_manifold.h).
// Measurement T_i_j ~ T_world_i^-1 * T_world_j with the error convention of
// core::RelativePoseMeasurement: a right perturbation in frame j, tangent order [dp, dtheta],
//   T_i_j_true = T_i_j * (Exp(dtheta), dp).
// Residual (6):
//   E = T_i_j^-1 * T_world_i^-1 * T_world_j = (R_e, t_e),   e = [t_e; LogSO3(R_e)],
//   r = S * e  with S^T S = information.
// e is the first-order inverse of the perturbation above (t_e = dp, LogSO3(R_e) = dtheta
// exactly; the SE(3) log would differ from it only at second order, and this form needs no
// SE(3) Jacobian under autodiff).
//
// A rank-deficient information (ICP on flat ground observes only height, roll and pitch)
// gives S from its eigen decomposition with one row sqrt(lambda_k) v_k^T per eigenvalue above
// 1e-12 of the largest (factors::SqrtInformationFromInformation) and zero rows for the rest.
// The residual keeps 6 rows, the zero rows contributing nothing, which is simpler than a
// dynamic residual size: the factor constrains nothing along the null directions.
// The factor always evaluates (it never returns false).

#include <ceres/autodiff_cost_function.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/lie.h"
#include "core/measurements.h"
#include "core/se3.h"
#include "factors/noise_model.h"
#include "factors/pose_manifold.h"

namespace perch::factors {

class RelativePoseFactor {
 public:
  // Throws core::DegenerateInputError when the information is not symmetric positive
  // semidefinite.
  RelativePoseFactor(const core::SE3d& T_i_j_measured, const core::Matrix6d& information);

  static ceres::CostFunction* Create(const core::SE3d& T_i_j_measured,
                                     const core::Matrix6d& information);
  static ceres::CostFunction* Create(const core::RelativePoseMeasurement& measurement);
  // The same factor with pose i held at T_world_i (a loop closure to a keyframe that is no
  // longer estimated), one parameter block [pose_world_j (7)].
  static ceres::CostFunction* CreateFromFixed(const core::SE3d& T_world_i,
                                              const core::SE3d& T_i_j_measured,
                                              const core::Matrix6d& information);

  template <typename T>
  bool operator()(const T* pose_world_i, const T* pose_world_j, T* residual_ptr) const {
    const Eigen::Quaternion<T> q_i_inv = PoseQuaternion(pose_world_i).conjugate();
    const Eigen::Quaternion<T> q_i_j = q_i_inv * PoseQuaternion(pose_world_j);
    const Eigen::Matrix<T, 3, 1> p_i_j =
        q_i_inv * (PosePosition(pose_world_j) - PosePosition(pose_world_i));
    const Eigen::Quaternion<T> q_meas_inv = q_j_i_measured_.cast<T>();
    Eigen::Matrix<T, 6, 1> error;
    error.template head<3>() = q_meas_inv * (p_i_j - p_i_j_measured_.cast<T>());
    error.template tail<3>() = core::LogSO3(q_meas_inv * q_i_j);
    Eigen::Map<Eigen::Matrix<T, 6, 1>> residual(residual_ptr);
    residual = Whiten(sqrt_information_, error);
    return true;
  }

  const core::Matrix6d& sqrt_information() const { return sqrt_information_; }

 private:
  Eigen::Quaterniond q_j_i_measured_;  // rotation of T_i_j_measured^-1
  Eigen::Vector3d p_i_j_measured_;
  core::Matrix6d sqrt_information_;
};

}  // namespace perch::factors
