#pragma once
// Consistency of the window's covariances (backend.window.covariance) against the ground
// truth: the normalized estimation error squared, NEES = e^T P^-1 e, per keyframe, of the
// pose (6 dof) and the velocity (3 dof), with e = estimate - truth in the tangent of
// backend::KeyframeGraph::StateCovariance ([dp, dtheta] world, dv world). A consistent
// estimator has a mean NEES equal to the degrees of freedom.
//
// The truth is moved into the estimate's world frame at the first evaluated keyframe: by
// its position and yaw when gravity fixes roll and pitch (IMU pipelines), by its whole pose
// otherwise. The window's covariances are then relative to that keyframe only if its
// prior holds the gauge tightly (backend.factors.priors position_sigma_m, yaw_sigma_rad and,
// without IMU, roll_pitch_sigma_rad far below the errors studied; docs/vio.md).

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "backend/states.h"
#include "core/sensor_types.h"
#include "factors/imu_preintegration.h"

namespace perch::tools {

struct KeyframeNees {
  int64_t t_ns = 0;  // IMU clock, as the ground truth
  double pose = 0.0;
  double position = 0.0;  // the 3-dof parts of the pose's
  double rotation = 0.0;
  double velocity = 0.0;  // NaN without velocity covariance
  double position_error_m = 0.0;
  double rotation_error_deg = 0.0;
  // Roll/pitch part of the rotation error (about world x and y) and its 1-sigma.
  double tilt_error_deg = 0.0;
  double tilt_sigma_deg = 0.0;
};

struct NeesOptions {
  bool gravity_aligned = true;  // tie position and yaw only (see the header comment)
  int64_t first_t_ns = 0;       // camera clock: keyframes before it are not evaluated
  int64_t time_offset_ns = 0;   // t_imu = t_camera - time_offset_ns
  int64_t max_truth_gap_ns = 20'000'000;
};

// Keyframes with a covariance and ground truth on both sides within max_truth_gap_ns
// (interpolated), except the first such keyframe, where the worlds are tied. Throws
// core::InputError when the truth has no rotation, or no velocity while the covariances have one.
std::vector<KeyframeNees> KeyframeNeesAgainstTruth(
    const std::map<int64_t, backend::KeyframeState>& states,
    const std::map<int64_t, factors::Matrix9d>& covariances,
    const std::vector<core::GroundTruthState>& truth, const NeesOptions& options);

std::string KeyframeNeesCsv(const std::vector<KeyframeNees>& nees);

// The covariances as keyframe_covariances.csv: per keyframe (stamped in the IMU clock) the
// 45 upper-triangle entries, row by row, of the 9x9 [dp, dtheta, dv] (NaN without IMU).
std::string KeyframeCovariancesCsv(const std::map<int64_t, factors::Matrix9d>& covariances,
                                   int64_t time_offset_ns);

struct NeesSummary {
  size_t keyframes = 0;
  double mean_pose = 0.0;  // ideal 6
  double mean_position = 0.0;
  double mean_rotation = 0.0;
  double mean_velocity = 0.0;  // ideal 3; NaN without velocity covariance
};
NeesSummary SummarizeNees(const std::vector<KeyframeNees>& nees);

}  // namespace perch::tools
