#pragma once
// Plain measurement records that frontends emit and the backend turns into factors
// (factors/). Frontends never see factors; these structs are the whole interface.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "core/se3.h"

namespace perch::core {

// Who made a measurement: selects its config section and factor source in the backend
// (backend/backend_config.h) and names it in reports. Stored as a byte in recordings.
enum class Producer : uint8_t { kIcp = 0 };
constexpr int kNumProducers = 1;

// A relative motion between two keyframes (ICP alignment, visual odometry, loop closure).
// T_from_to ~ T_world_from^-1 * T_world_to. Its error is a right perturbation in the `to`
// body frame with tangent order [dp, dtheta]:
//   T_from_to_true = T_from_to * (Exp(dtheta), dp),  [dp; dtheta] ~ N(0, information^-1).
// The information may be rank-deficient: zero along directions the measurement does not
// observe (ICP on flat ground constrains only height, roll and pitch).
struct RelativePoseMeasurement {
  int64_t t_from_ns = 0;
  int64_t t_to_ns = 0;
  SE3d T_from_to;
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Zero();
  Producer producer = Producer::kIcp;
  // A loop closure to a keyframe that may have left the sliding window. It carries the
  // pose of `from` the measurement was made against (required): a backend that no longer
  // estimates `from` holds it there; one that does (the batch smoother) ignores it.
  bool loop_closure = false;
  std::optional<SE3d> T_world_from;
};

// One image measurement of a landmark in camera `camera_index` (0 = left, 1 = right).
struct FeatureObservation {
  uint64_t landmark_id = 0;
  int camera_index = 0;
  // Pixel in the camera the backend's rig calibration describes (the visual frontend
  // emits rectified pixels, with the rectified rig).
  Eigen::Vector2d uv_px = Eigen::Vector2d::Zero();
  double sigma_px = 1.0;  // isotropic pixel noise
};

// All observations made at one keyframe.
struct KeyframeObservations {
  int64_t t_ns = 0;
  std::vector<FeatureObservation> observations;
};

// A landmark first seen by the frontend, with its triangulated position.
struct NewLandmark {
  uint64_t id = 0;
  Eigen::Vector3d p_world_initial = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();  // of p_world_initial [m^2]
};

}  // namespace perch::core
