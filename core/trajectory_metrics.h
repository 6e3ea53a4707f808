#pragma once
// Trajectory error metrics, defined as evo defines them so the numbers agree with evo,
// the TUM benchmark scripts and rpg_trajectory_evaluation:
//   ATE  per matched pose: |p_est - p_gt| and the angle of R_est^-1 R_gt (estimate aligned
//        beforehand, see trajectory_alignment.h).
//   RPE  per pose pair (i, j): E = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j) with Q ground truth and P
//        the estimate; errors are |translation(E)| and the rotation angle of E.
//   Drift (KITTI devkit): for sub-trajectories of given ground-truth path lengths, the
//        translation error in % of the length and the rotation error in deg/m.
// Statistics use the population standard deviation and numpy's median (mean of the two
// middle values for even counts).

#include <cstddef>
#include <utility>
#include <vector>

#include "core/trajectory_alignment.h"

namespace perch::core {

struct ErrorStats {
  size_t count = 0;
  double rmse = 0.0;
  double mean = 0.0;
  double median = 0.0;
  double std = 0.0;
  double min = 0.0;
  double max = 0.0;
};

// Throws DegenerateInputError on an empty list.
ErrorStats ComputeStats(const std::vector<double>& errors);

struct AbsoluteErrors {
  std::vector<double> translation_m;
  std::vector<double> rotation_deg;  // empty when rotations were not compared
  ErrorStats translation;
  ErrorStats rotation;
};

// `matched.estimate` must already be aligned. Rotation errors are computed only when
// `with_rotation` (position-only ground truth has none).
AbsoluteErrors ComputeAbsoluteErrors(const MatchedTrajectories& matched, bool with_rotation);

enum class DeltaUnit { kFrames, kSeconds, kMeters };

// "frames", "s", "m".
const char* DeltaUnitName(DeltaUnit unit);

struct RpeOptions {
  double delta = 1.0;
  DeltaUnit unit = DeltaUnit::kMeters;
  bool all_pairs = false;           // false: consecutive, non-overlapping pairs (evo default)
  double relative_tolerance = 0.1;  // all-pairs mode: accept |distance - delta| <= tol * delta
};

using IndexPair = std::pair<size_t, size_t>;

// Pose pairs (i < j) of `poses` that are `delta` apart, with evo's rules:
//   frames   consecutive (0, d), (d, 2d), ...; all pairs (i, i + d).
//   metres   path length along `poses`. Consecutive: the indices where the path walked
//            since the previous index first reaches delta (the first index is where the
//            path from pose 0 reaches it), pairs between successive indices. All pairs:
//            for each i the j > i whose path length from i is nearest delta, within tol.
//   seconds  consecutive from pose 0: next j is the first with t_j - t_i >= delta; all
//            pairs: for each i the j nearest t_i + delta, within tol.
// Throws DegenerateInputError for a delta <= 0 (or a non-integer frame count).
std::vector<IndexPair> SelectRpePairs(const Trajectory& poses, const RpeOptions& options);

struct RelativeErrors {
  std::vector<IndexPair> pairs;
  std::vector<double> translation_m;
  std::vector<double> rotation_deg;
  ErrorStats translation;
  ErrorStats rotation;
};

// Pairs are selected on the estimate (as evo does). Throws DegenerateInputError when no
// pair is `delta` apart.
RelativeErrors ComputeRelativeErrors(const MatchedTrajectories& matched, const RpeOptions& options);

// Sum of the distances between successive positions.
double PathLength(const Trajectory& trajectory);

struct DriftOptions {
  std::vector<double> lengths_m;
  size_t step_frames = 10;  // start a sub-trajectory every N poses (KITTI devkit: 10)
};

// KITTI's 100..800 m for paths of at least 800 m; otherwise 1, 2, 5, 10, 20, 50, ... m
// up to the path length.
std::vector<double> DefaultDriftLengths(double path_length_m);

struct DriftRow {
  double length_m = 0.0;
  size_t num_segments = 0;
  double translation_percent = 0.0;  // mean |t_err| / length * 100
  double rotation_deg_per_m = 0.0;   // mean angle(R_err) / length
};

struct DriftTable {
  std::vector<DriftRow> rows;  // only lengths with at least one sub-trajectory
  size_t num_segments = 0;
  double translation_percent = 0.0;  // mean over all segments of all lengths (KITTI score)
  double rotation_deg_per_m = 0.0;
};

// A segment starts at every step_frames-th pose and ends at the first pose whose
// ground-truth path length from the start exceeds the length; its error pose is
// (P_first^-1 P_last)^-1 (Q_first^-1 Q_last). Lengths without segments are left out.
DriftTable ComputeDrift(const MatchedTrajectories& matched, const DriftOptions& options);

}  // namespace perch::core
