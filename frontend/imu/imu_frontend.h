#pragma once
// IMU frontend: holds a flight's IMU samples and calibration, cuts the segment between two
// camera stamps (the input of IMU preintegration, which the caller runs) and integrates the
// gyro between two frames into the tracker's rotation prior (FrameInput::gyro_rotation_prior).
//
// Clocks: camera stamps are t_imu + td, td the camera-IMU time offset
// (backend.factors.time_offset, docs/vio.md). Every method takes camera stamps and cuts
// the samples at t_cam - td with the current estimate of td (SetTimeOffset; 0 until set).
//
// An interval the samples do not cover, or one with t1 <= t0, gives std::nullopt: a
// flight's IMU may start late, end early or have gaps, and the caller counts such frames
// and keyframes instead of stopping.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <vector>

#include "core/calibration.h"
#include "core/imu_segment.h"
#include "core/sensor_types.h"

namespace perch::frontend {

class ImuFrontend {
 public:
  // `samples` in strictly increasing t_ns (as the dataset readers deliver them), IMU clock;
  // may be empty (every interval is then uncovered).
  ImuFrontend(std::vector<core::ImuSample> samples, const core::ImuCalibration& calibration);

  const std::vector<core::ImuSample>& samples() const { return samples_; }
  const core::ImuCalibration& calibration() const { return calibration_; }

  // td [ns]: t_imu = t_cam - td.
  void SetTimeOffset(int64_t time_offset_ns) { time_offset_ns_ = time_offset_ns; }
  int64_t time_offset_ns() const { return time_offset_ns_; }

  // The samples between camera stamps t0_ns and t1_ns, i.e. [t0_ns - td, t1_ns - td] in the
  // IMU clock, end samples interpolated (core::CutImuSegment).
  std::optional<core::ImuSegment> CutCameraInterval(int64_t t0_ns, int64_t t1_ns) const;

  // Body rotation R_prev_cur from camera stamp t0_ns to t1_ns (p_prev = R_prev_cur p_cur):
  // the gyro minus `gyro_bias` (IMU frame, rad/s), midpoint rule between the segment's
  // samples, rotated into the body frame with T_body_imu.
  std::optional<Eigen::Quaterniond> GyroRotation(int64_t t0_ns, int64_t t1_ns,
                                                 const Eigen::Vector3d& gyro_bias) const;

 private:
  std::vector<core::ImuSample> samples_;
  core::ImuCalibration calibration_;
  int64_t time_offset_ns_ = 0;
};

}  // namespace perch::frontend
