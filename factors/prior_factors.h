#pragma once
// Absolute priors on single state blocks (initialization, gauge fixing, bias anchoring).
//
// PosePriorFactor, block [pose_world_body (7), factors/pose_manifold.h]:
//   r = S * PoseMinus(x, x_prior) = S * [p - p_prior; LogSO3(q * q_prior^-1)],
//   the pose tangent [dp (world), dtheta (world, left: q = Exp(dtheta) q_prior)], so
//   S^T S is the inverse covariance of that tangent around the prior mean.
// Vector3PriorFactor, one 3-double block (velocity v_world [m/s], gyro bias [rad/s],
//   accel bias [m/s^2]):  r = S * (x - x_prior).
// Both always evaluate (they never return false).

#include <ceres/autodiff_cost_function.h>

#include <Eigen/Core>
#include <array>

#include "core/lie.h"
#include "core/se3.h"
#include "factors/noise_model.h"
#include "factors/pose_manifold.h"

namespace perch::factors {

class PosePriorFactor {
 public:
  PosePriorFactor(const core::SE3d& T_world_body_prior, const core::Matrix6d& sqrt_information)
      : pose_prior_(PoseToArray(T_world_body_prior)), sqrt_information_(sqrt_information) {}

  static ceres::CostFunction* Create(const core::SE3d& T_world_body_prior,
                                     const core::Matrix6d& sqrt_information) {
    return new ceres::AutoDiffCostFunction<PosePriorFactor, 6, kPoseSize>(
        new PosePriorFactor(T_world_body_prior, sqrt_information));
  }

  template <typename T>
  bool operator()(const T* pose_world_body, T* residual_ptr) const {
    T prior[kPoseSize];
    for (int i = 0; i < kPoseSize; ++i) prior[i] = T(pose_prior_[i]);
    Eigen::Map<Eigen::Matrix<T, 6, 1>> residual(residual_ptr);
    residual = Whiten(sqrt_information_, PoseMinus(pose_world_body, prior));
    return true;
  }

 private:
  std::array<double, kPoseSize> pose_prior_;
  core::Matrix6d sqrt_information_;
};

class Vector3PriorFactor {
 public:
  Vector3PriorFactor(const Eigen::Vector3d& prior, const Eigen::Matrix3d& sqrt_information)
      : prior_(prior), sqrt_information_(sqrt_information) {}

  static ceres::CostFunction* Create(const Eigen::Vector3d& prior,
                                     const Eigen::Matrix3d& sqrt_information) {
    return new ceres::AutoDiffCostFunction<Vector3PriorFactor, 3, 3>(
        new Vector3PriorFactor(prior, sqrt_information));
  }

  template <typename T>
  bool operator()(const T* x, T* residual_ptr) const {
    const Eigen::Matrix<T, 3, 1> error =
        Eigen::Map<const Eigen::Matrix<T, 3, 1>>(x) - prior_.cast<T>();
    Eigen::Map<Eigen::Matrix<T, 3, 1>> residual(residual_ptr);
    residual = Whiten(sqrt_information_, error);
    return true;
  }

 private:
  Eigen::Vector3d prior_;
  Eigen::Matrix3d sqrt_information_;
};

// r = (x - prior) / sigma on a 1-double block (e.g. the camera-IMU time offset).
class ScalarPriorFactor {
 public:
  ScalarPriorFactor(double prior, double sigma) : prior_(prior), sigma_(sigma) {}

  static ceres::CostFunction* Create(double prior, double sigma) {
    return new ceres::AutoDiffCostFunction<ScalarPriorFactor, 1, 1>(
        new ScalarPriorFactor(prior, sigma));
  }

  template <typename T>
  bool operator()(const T* x, T* residual) const {
    residual[0] = (x[0] - T(prior_)) / T(sigma_);
    return true;
  }

 private:
  double prior_;
  double sigma_;
};

}  // namespace perch::factors
