#pragma once
// Estimated states: what the Ceres parameter blocks hold (project-wide layout, see
// factors/pose_manifold.h).
//
// KeyframeState blocks:
//   pose [7]        p_world_body (x y z), q_world_body (x y z w, Eigen memory order)
//   velocity [3]    v_world of the body [m/s]
//   gyro_bias [3]   IMU frame [rad/s]
//   accel_bias [3]  IMU frame [m/s^2]
// LandmarkState: p_world [3], a point in the world frame [m].
// The backend stores states at stable addresses (Ceres keeps raw pointers to them).

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "core/se3.h"
#include "factors/pose_manifold.h"

namespace perch::backend {

struct KeyframeState {
  int64_t t_ns = 0;
  std::array<double, factors::kPoseSize> pose{0, 0, 0, 0, 0, 0, 1};
  std::array<double, 3> velocity{};
  std::array<double, 3> gyro_bias{};
  std::array<double, 3> accel_bias{};

  core::SE3d T_world_body() const { return factors::PoseFromArray(pose.data()); }
  void SetPose(const core::SE3d& T_world_body) { pose = factors::PoseToArray(T_world_body); }
  Eigen::Vector3d v_world() const { return Eigen::Vector3d(velocity.data()); }
  Eigen::Vector3d gyro_bias_vector() const { return Eigen::Vector3d(gyro_bias.data()); }
  Eigen::Vector3d accel_bias_vector() const { return Eigen::Vector3d(accel_bias.data()); }
  void SetVelocity(const Eigen::Vector3d& v) { Eigen::Map<Eigen::Vector3d>(velocity.data()) = v; }
  void SetGyroBias(const Eigen::Vector3d& b) { Eigen::Map<Eigen::Vector3d>(gyro_bias.data()) = b; }
  void SetAccelBias(const Eigen::Vector3d& b) {
    Eigen::Map<Eigen::Vector3d>(accel_bias.data()) = b;
  }
};

struct LandmarkState {
  uint64_t id = 0;
  std::array<double, 3> p_world{};
  int64_t anchor_t_ns = 0;  // the keyframe that introduced it (marginalized with it)

  Eigen::Vector3d position() const { return Eigen::Vector3d(p_world.data()); }
};

}  // namespace perch::backend
