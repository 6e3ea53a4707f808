#pragma once
// Calibration of a sensor rig as read from EuRoC `sensor.yaml` files (or written by the
// simulator). Plain data; camera models (camera_model.h) are built from CameraCalibration.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/se3.h"

namespace perch::core {

enum class DistortionModel {
  kNone,
  kRadialTangential,  // k1 k2 p1 p2 (EuRoC "radial-tangential", OpenCV's plumb bob)
  kEquidistant,       // k1 k2 k3 k4 (Kannala-Brandt fisheye, OpenCV's fisheye::)
};

struct CameraCalibration {
  std::string name;  // e.g. "cam0"
  int width = 0;
  int height = 0;
  double rate_hz = 0.0;
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  DistortionModel distortion_model = DistortionModel::kNone;
  std::vector<double> distortion;  // 4 coefficients for both models, empty for kNone
  SE3d T_body_cam;                 // camera to body (EuRoC T_BS)
};

// IMU noise in continuous time (EuRoC/Kalibr convention).
struct ImuCalibration {
  double rate_hz = 0.0;
  double gyro_noise_density = 0.0;   // rad/s/sqrt(Hz)
  double gyro_random_walk = 0.0;     // rad/s^2/sqrt(Hz)
  double accel_noise_density = 0.0;  // m/s^2/sqrt(Hz)
  double accel_random_walk = 0.0;    // m/s^3/sqrt(Hz)
  SE3d T_body_imu;                   // IMU to body (EuRoC T_BS; identity on EuRoC)
};

struct StereoRigCalibration {
  CameraCalibration left;   // cam0
  CameraCalibration right;  // cam1
  ImuCalibration imu;
};

}  // namespace perch::core
