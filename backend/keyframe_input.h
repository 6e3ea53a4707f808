#pragma once
// What the frontends deliver for one keyframe: the backend's whole input per update.

#include <cstdint>
#include <optional>
#include <vector>

#include "core/imu_segment.h"
#include "core/measurements.h"
#include "core/se3.h"

namespace perch::backend {

struct KeyframeInput {
  int64_t t_ns = 0;
  // IMU samples from the previous keyframe's time to t_ns, both minus imu_time_offset_ns
  // (the camera-IMU time offset estimate they were cut with; absent for the first keyframe
  // or without IMU).
  std::optional<core::ImuSegment> imu;
  int64_t imu_time_offset_ns = 0;
  // Observations at this keyframe (observations.t_ns must equal t_ns).
  core::KeyframeObservations observations;
  // Landmarks first seen here; their observations are in `observations`.
  std::vector<core::NewLandmark> new_landmarks;
  // Relative poses between this keyframe and earlier ones still in the graph.
  std::vector<core::RelativePoseMeasurement> relative_poses;
  // The visual frontend's pose estimate, the initial value of the new pose.
  std::optional<core::SE3d> T_world_body_guess;
};

}  // namespace perch::backend
