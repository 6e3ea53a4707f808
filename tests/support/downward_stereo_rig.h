#pragma once
// The stereo rig of the synthetic flights (tests/backend/synthetic_vio.h) and of the
// reprojection tests: header-only, so benchmarks can use it without the test support
// library.

#include <Eigen/Core>

#include "core/calibration.h"
#include "core/se3.h"
#include "tests/support/synthetic_motion.h"

namespace perch::test {

// 640 x 480 pinhole cameras looking down (camera z = -body z), 11 cm stereo baseline.
inline core::StereoRigCalibration DownwardStereoRig() {
  core::StereoRigCalibration rig;
  core::CameraCalibration camera;
  camera.width = 640;
  camera.height = 480;
  camera.rate_hz = 20.0;
  camera.fx = 380.0;
  camera.fy = 380.0;
  camera.cx = 320.0;
  camera.cy = 240.0;
  Eigen::Matrix3d R_body_cam;
  R_body_cam.col(0) = -Eigen::Vector3d::UnitY();
  R_body_cam.col(1) = -Eigen::Vector3d::UnitX();
  R_body_cam.col(2) = -Eigen::Vector3d::UnitZ();
  rig.left = camera;
  rig.left.name = "cam0";
  rig.left.T_body_cam = core::SE3d(R_body_cam, Eigen::Vector3d(0.05, 0.0, -0.05));
  rig.right = camera;
  rig.right.name = "cam1";
  rig.right.T_body_cam =
      rig.left.T_body_cam * core::SE3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.11, 0, 0));
  rig.imu = EurocImuCalibration();
  return rig;
}

}  // namespace perch::test
