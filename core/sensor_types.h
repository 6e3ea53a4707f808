#pragma once
// Plain sensor and measurement records shared by readers, frontends and the backend.

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>

#include "core/se3.h"

namespace perch::core {

// One IMU sample in the IMU frame: angular velocity [rad/s], specific force [m/s^2].
struct ImuSample {
  int64_t t_ns = 0;
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();
};

// Ground-truth state of the body (IMU) frame in the world frame. EuRoC's
// state_groundtruth_estimate0 has all fields; vicon0/leica0 have only the pose (or only
// the position), which `has_*` records.
struct GroundTruthState {
  int64_t t_ns = 0;
  SE3d T_world_body;
  Eigen::Vector3d v_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();
  bool has_rotation = true;
  bool has_velocity_and_biases = true;
};

// One stereo pair from a camera table: left (cam0) and right (cam1) frames whose stamps
// agree within the pairing tolerance. The pair is stamped with the left frame.
struct StereoFrame {
  int64_t t_ns = 0;
  int64_t t_right_ns = 0;
  std::filesystem::path left_path;
  std::filesystem::path right_path;
};

}  // namespace perch::core
