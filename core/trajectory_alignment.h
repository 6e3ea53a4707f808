#pragma once
// Pairing an estimated trajectory with ground truth, and aligning the estimate's world
// frame to the ground truth's before absolute errors are computed.
//
// Alignment finds p_gt ~ s * R_gt_est * p_est + t_gt_est from matched positions:
//   kSE3, kSim3     Umeyama's closed form (1991), as in evo (scale fixed to 1 for kSE3)
//   kPositionYaw    4-DoF (x, y, z, yaw about +z): the yaw from the 2D cross-covariance
//                   of the centred xy positions, the translation from the centroids. This
//                   is what VIO can be aligned by: roll and pitch are observable.
//   kOrigin         the first matched estimate pose onto the first ground-truth pose
//                   (evo's --align_origin): the only defined alignment of a trajectory
//                   without spread (a vehicle standing still), where Umeyama's rotation
//                   is fitted to noise.
// Undefined alignments (too few pairs, no spread) throw DegenerateInputError, never NaN.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>

#include "core/trajectory.h"

namespace perch::core {

// Matched poses: ground_truth[k] and estimate[k] describe the same instant.
struct MatchedTrajectories {
  Trajectory ground_truth;
  Trajectory estimate;
};

// Pairs each estimate pose (its time plus `offset_ns`) with the nearest ground-truth pose
// within `max_dt_ns`, as evo's associate_trajectories does, but strictly one-to-one: when
// several estimate poses have the same nearest ground-truth pose, only the closest in
// time keeps it, so no ground-truth pose is counted twice. Pairs stay in time order.
// Throws DegenerateInputError when nothing matches, with both time ranges in the message.
MatchedTrajectories AssociateByTime(const Trajectory& ground_truth, const Trajectory& estimate,
                                    int64_t max_dt_ns, int64_t offset_ns = 0);

// Pairs poses with the same row number (t_ns of KITTI files), for files without time.
MatchedTrajectories AssociateByIndex(const Trajectory& ground_truth, const Trajectory& estimate);

enum class AlignmentMode { kNone, kSE3, kSim3, kPositionYaw, kOrigin };

// "none", "se3", "sim3", "posyaw", "origin".
const char* AlignmentModeName(AlignmentMode mode);

struct AlignmentOptions {
  AlignmentMode mode = AlignmentMode::kSE3;
  size_t align_first_n = 0;  // estimate from the first N pairs only; 0 = all pairs
};

struct AlignmentResult {
  AlignmentMode mode = AlignmentMode::kNone;
  Eigen::Matrix3d R_gt_est = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_gt_est = Eigen::Vector3d::Zero();
  double scale = 1.0;
  size_t num_pairs = 0;  // pairs the alignment was estimated from
};

// Throws DegenerateInputError for fewer than 3 pairs, positions without spread, collinear
// positions (kSE3/kSim3: rotation about the line undefined) or no horizontal spread
// (kPositionYaw). kNone returns the identity without looking at the poses.
AlignmentResult EstimateAlignment(const MatchedTrajectories& matched,
                                  const AlignmentOptions& options);

// Maps estimate poses into the ground-truth frame: p -> s R p + t, R_world_body -> R R_world_body.
Trajectory ApplyAlignment(const AlignmentResult& alignment, const Trajectory& estimate);

}  // namespace perch::core
