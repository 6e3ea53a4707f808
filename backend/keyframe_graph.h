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
// - Visual: landmark states and reprojection factors (backend/landmark_factors.h).
// - Time offset (factors.time_offset.enabled): one 1-double block td shared by all IMU
//   factors (their 9th block), with a prior at the first keyframe; the segments must span
//   [previous t - td0, t - td0] for the td0 the input says they were cut with.
// - Pose constraints (relative poses, backend/pose_constraints.h): each registered kind's
//   builder adds its factors, after all the others.
// Bad inputs are rejected one by one and counted (HealthCounters); they never throw.
//
// Removing a keyframe (RemoveOldestKeyframe) either marginalizes it with the landmarks it
// anchors into a prior (VINS-Mono style; its observations of other landmarks are dropped,
// since folding them in would need those landmarks marginalized too and would densify the
// prior), or drops its factors (and holds the new oldest pose constant as the gauge).

#include <Eigen/Core>
#include <array>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "backend/backend_config.h"
#include "backend/factor_graph.h"
#include "backend/health.h"
#include "backend/keyframe_input.h"
#include "backend/landmark_factors.h"
#include "backend/pose_constraints.h"
#include "backend/rejection.h"
#include "backend/states.h"
#include "backend/window_solver.h"
#include "core/calibration.h"
#include "factors/imu_preintegration.h"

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
  std::vector<LandmarkState> Landmarks() const { return landmarks_.States(); }
  size_t NumLandmarkStates() const { return landmarks_.NumStates(); }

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
  std::vector<double*> LandmarkBlocks() { return landmarks_.Blocks(); }

 private:
  // The keyframe poses, as the pose-constraint builders see them.
  class PoseLookup : public PoseBlocks {
   public:
    explicit PoseLookup(KeyframeGraph* graph) : graph_(graph) {}
    double* Find(int64_t t_ns) override {
      const auto it = graph_->keyframes_.find(t_ns);
      return it == graph_->keyframes_.end() ? nullptr : it->second.state.pose.data();
    }

   private:
    KeyframeGraph* graph_;
  };
  struct KeyframeRecord {
    KeyframeState state;
    // Segment from the previous keyframe, when linked by an IMU factor.
    std::unique_ptr<factors::ImuPreintegration> imu;
    double imu_time_offset_s = 0.0;  // td0 the segment was cut with
    std::optional<FactorId> imu_factor;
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
  void RemoveKeyframeBlocks(KeyframeRecord* keyframe);

  Rejection CheckStates();
  SolveSummary SolveWithCeres(const SolverConfig& solver);

  BackendConfig config_;
  core::StereoRigCalibration rig_;
  PoseLookup poses_;
  HealthCounters counters_;
  LandmarkFactors landmarks_;  // before graph_: the factors point at its cameras
  FactorGraph graph_;
  std::map<int64_t, KeyframeRecord> keyframes_;  // map nodes: stable state addresses
  std::vector<std::unique_ptr<PoseConstraintBuilder>> pose_constraints_;  // registration order
  std::array<double, 1> time_offset_{};  // td [s]; a state once the first keyframe is added
  bool time_offset_in_problem_ = false;
};

}  // namespace perch::backend
