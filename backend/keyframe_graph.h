#pragma once
// Keyframe and landmark states plus the factors the measurements of each keyframe make;
// the common part of the sliding-window and batch smoothers.
//
// Per keyframe (states in backend/states.h):
// - IMU (factors.imu.enabled): velocity and bias blocks, an IMU factor from the previous
//   keyframe when the segment spans exactly [previous t, t]. A keyframe without that link
//   (the first, or after a rejected segment) gets the velocity and bias priors instead.
// - Priors (factors.priors): on the first keyframe, the pose prior (the gauge) and the
//   velocity and bias priors.
// - Visual: one reprojection factor per (landmark, keyframe), stereo when both cameras
//   saw it (factors::ReprojectionCostFunction, factors/reprojection_factor.h, with analytic
//   Jacobians). A landmark becomes a state once
//   visual.min_observing_keyframes keyframes see it (its earlier observations then get their
//   factors too), and stops being one when removals bring it below.
// - Time offset (factors.time_offset.enabled): one 1-double block td shared by all IMU
//   factors (their 9th block), with a prior at the first keyframe; the segments must span
//   [previous t - td0, t - td0] for the td0 the input says they were cut with.
// - Relative poses: one factor per measurement between two keyframes in the graph, with the
//   relative-pose config (factors.icp) whatever its producer; counted as source "icp".
// Bad inputs are rejected one by one and counted (HealthCounters); they never throw.
//
// Removing a keyframe (RemoveOldestKeyframe) either marginalizes it with the landmarks it
// anchors into a prior (VINS-Mono style; its observations of other landmarks are dropped,
// since folding them in would need those landmarks marginalized too and would densify the
// prior), or drops its factors (and holds the new oldest pose constant as the gauge).
// A landmark leaves with its anchor keyframe. If the next keyframes still observe its id
// (a long track), it is re-declared: a new landmark state under the same id, anchored at
// the first keyframe that observes it again and started from the retired estimate (counted
// as redeclared_landmarks). The old observations stay in the prior, the new ones are new
// information, so nothing is counted twice. An id not observed again within
// kRetiredKeyframes removals is forgotten; later observations of it count as
// unknown_landmark_observations.

#include <Eigen/Core>
#include <array>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "backend/backend_config.h"
#include "backend/factor_graph.h"
#include "backend/health.h"
#include "backend/keyframe_input.h"
#include "backend/rejection.h"
#include "backend/states.h"
#include "backend/window_solver.h"
#include "core/calibration.h"
#include "factors/imu_preintegration.h"
#include "factors/reprojection_factor.h"

namespace perch::backend {

class KeyframeGraph {
 public:
  // Throws core::InputError when a camera calibration is unusable. A rig whose right camera
  // has width 0 is monocular.
  KeyframeGraph(const BackendConfig& config, const core::StereoRigCalibration& rig);

  // Adds the keyframe's states and factors; `initial` (its t_ns is ignored) overrides the
  // initial value, otherwise it comes from the pose guess and the IMU prediction. Returns
  // why the keyframe was not added (times not increasing), or no rejection.
  Rejection AddKeyframe(const KeyframeInput& input,
                        const std::optional<KeyframeState>& initial = std::nullopt);

  // Removes the oldest keyframe: marginalized into a prior when `marginalize`, else its
  // factors are dropped. Returns its last estimate.
  KeyframeState RemoveOldestKeyframe(bool marginalize, bool first_estimate_jacobians);
  // Removes the newest keyframe and everything it brought (the health fallback).
  void RemoveNewestKeyframe();

  // Runs the solver (backend/window_solver.h or Ceres), then checks the result; returns no
  // rejection when healthy. Does not restore anything (see Snapshot / Restore).
  Rejection SolveAndCheck(const SolverConfig& solver, SolveSummary* summary);
  // Re-integrates the IMU segments whose bias estimate moved beyond the thresholds.
  void ReintegrateImu();

  // Copies of all state values, to undo a solve.
  struct Snapshot {
    std::vector<std::pair<double*, std::vector<double>>> blocks;
  };
  Snapshot TakeSnapshot();
  void Restore(const Snapshot& snapshot);

  // Marginal covariance of a keyframe's pose and velocity in the tangent [dp (world),
  // dtheta (world, left), dv (world)], from ceres::Covariance on the current problem;
  // without the IMU the velocity rows and columns are NaN. Nullopt when not computable.
  std::optional<factors::Matrix9d> StateCovariance(int64_t t_ns);

  size_t NumKeyframes() const { return keyframes_.size(); }
  bool HasKeyframe(int64_t t_ns) const { return keyframes_.count(t_ns) > 0; }
  const KeyframeState& Keyframe(int64_t t_ns) const { return keyframes_.at(t_ns).state; }
  KeyframeState& MutableKeyframe(int64_t t_ns) { return keyframes_.at(t_ns).state; }
  const KeyframeState& Newest() const { return keyframes_.rbegin()->second.state; }
  const KeyframeState& Oldest() const { return keyframes_.begin()->second.state; }
  std::vector<KeyframeState> Keyframes() const;
  // Landmarks that are states of the problem, by id.
  std::vector<LandmarkState> Landmarks() const;
  size_t NumLandmarkStates() const;

  // Ablation at run time: switching a source off removes its factors (landmarks leave the
  // problem with their visual factors); switching it on affects later measurements (a
  // landmark returns with all its observations at its next one).
  void SetSourceEnabled(FactorSource source, bool enabled);

  FactorGraph& graph() { return graph_; }
  const FactorGraph& graph() const { return graph_; }
  HealthCounters& counters() { return counters_; }
  const HealthCounters& counters() const { return counters_; }
  const BackendConfig& config() const { return config_; }
  bool uses_imu() const { return config_.factors.imu.enabled; }
  bool uses_time_offset() const { return uses_imu() && config_.factors.time_offset.enabled; }
  // The camera-IMU time offset estimate td [s] (the prior's mean until it is a state).
  double time_offset_s() const { return time_offset_[0]; }

  // The state blocks of a keyframe in the problem (pose first).
  std::vector<double*> KeyframeBlocks(int64_t t_ns);
  // Blocks of landmarks that are states of the problem.
  std::vector<double*> LandmarkBlocks();

 private:
  struct LandmarkObservation {
    int64_t t_ns = 0;
    std::array<bool, 2> seen{false, false};  // by camera 0 / 1
    std::array<Eigen::Vector2d, 2> uv_px{Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
    std::array<double, 2> sigma_px{1.0, 1.0};
    std::optional<FactorId> factor;  // none while the landmark is not in the problem
  };
  struct LandmarkRecord {
    LandmarkState state;
    std::vector<LandmarkObservation> observations;  // at most one per keyframe
    bool in_problem = false;
  };
  struct KeyframeRecord {
    KeyframeState state;
    // Segment from the previous keyframe, when linked by an IMU factor.
    std::unique_ptr<factors::ImuPreintegration> imu;
    double imu_time_offset_s = 0.0;  // td0 the segment was cut with
    std::optional<FactorId> imu_factor;
    std::vector<uint64_t> observed;  // landmarks observed here
    std::vector<uint64_t> anchored;  // landmarks introduced here
  };

  // The segment's preintegration and IMU factor, or nullptr when it cannot link the
  // keyframe to `previous` (counted).
  std::unique_ptr<factors::ImuPreintegration> Preintegrate(
      const KeyframeInput& input, const KeyframeRecord* previous,
      std::unique_ptr<ceres::CostFunction>* factor);
  KeyframeState InitialState(const KeyframeInput& input, const KeyframeRecord* previous,
                             const factors::ImuPreintegration* imu) const;
  void AddStateBlocks(KeyframeState* state);
  void AddPriors(KeyframeRecord* keyframe, bool first);
  void AddImuFactor(KeyframeRecord* previous, KeyframeRecord* keyframe,
                    std::unique_ptr<ceres::CostFunction> factor);
  // The IMU factor's cost of a preintegration (with the time-offset block when used).
  std::unique_ptr<ceres::CostFunction> ImuCost(const factors::ImuPreintegration& imu,
                                               double time_offset_s) const;
  void AddTimeOffsetBlock();
  void AddNewLandmarks(const KeyframeInput& input, KeyframeRecord* keyframe);
  void AddObservations(const KeyframeInput& input, KeyframeRecord* keyframe);
  void AddRelativePoses(const KeyframeInput& input);
  bool ValidObservation(const core::FeatureObservation& observation) const;

  // Brings a landmark's problem membership and factors in line with its observations.
  void SyncLandmark(LandmarkRecord* landmark);
  void AddVisualFactor(LandmarkRecord* landmark, LandmarkObservation* observation);
  void RemoveObservation(LandmarkRecord* landmark, int64_t t_ns);
  void EraseLandmark(uint64_t id);
  // Remembers a landmark leaving with its anchor, so that a continuing track re-declares it.
  void RetireLandmark(const LandmarkRecord& landmark);
  // Re-declares a retired landmark anchored at `keyframe`; false if `id` is not retired.
  bool RedeclareLandmark(uint64_t id, KeyframeRecord* keyframe);
  void RemoveKeyframeBlocks(KeyframeRecord* keyframe);

  Rejection CheckStates();
  SolveSummary SolveWithCeres(const SolverConfig& solver);

  BackendConfig config_;
  core::StereoRigCalibration rig_;
  std::vector<factors::ReprojectionCamera> cameras_;  // before graph_: the factors point at them
  FactorGraph graph_;
  std::map<int64_t, KeyframeRecord> keyframes_;  // map nodes: stable state addresses
  std::map<uint64_t, LandmarkRecord> landmarks_;
  // Landmarks that left with their anchor: last estimate and the removal that retired them.
  struct RetiredLandmark {
    std::array<double, 3> p_world;
    int64_t removal = 0;
  };
  static constexpr int64_t kRetiredKeyframes = 3;
  std::unordered_map<uint64_t, RetiredLandmark> retired_;
  int64_t removals_ = 0;
  HealthCounters counters_;
  std::array<double, 1> time_offset_{};  // td [s]; a state once the first keyframe is added
  bool time_offset_in_problem_ = false;
};

}  // namespace perch::backend
