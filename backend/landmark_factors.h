#pragma once
// Landmark states and their reprojection factors (factors.visual), part of KeyframeGraph.
//
// One reprojection factor per (landmark, keyframe), stereo when both cameras saw it
// (factors::ReprojectionCostFunction, analytic Jacobians). A landmark becomes a state once
// visual.min_observing_keyframes keyframes see it (its earlier observations then get their
// factors too), and stops being one when removals bring it below.
//
// A landmark leaves with its anchor keyframe (the one that introduced it): marginalized
// with it, or dropped. If the next keyframes still observe its id (a long track), it is
// re-declared: a new landmark state under the same id, anchored at the first keyframe that
// observes it again and started from the retired estimate (counted as
// redeclared_landmarks). The old observations stay in the prior, the new ones are new
// information, so nothing is counted twice. An id not observed again within
// kRetiredKeyframes removals is forgotten; later observations of it count as
// unknown_landmark_observations. Bad observations and landmarks are rejected one by one
// and counted.

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <unordered_map>
#include <vector>

#include "backend/backend_config.h"
#include "backend/factor_graph.h"
#include "backend/health.h"
#include "backend/keyframe_input.h"
#include "backend/pose_constraints.h"
#include "backend/states.h"
#include "core/calibration.h"
#include "factors/reprojection_factor.h"

namespace perch::backend {

class LandmarkFactors {
 public:
  // Stores the pointers only (the graph may not be constructed yet); they must outlive it.
  // A rig whose right camera has width 0 is monocular.
  LandmarkFactors(const VisualFactorConfig& config, const core::StereoRigCalibration& rig,
                  PoseBlocks* poses, FactorGraph* graph, HealthCounters* counters);

  // The keyframe's new landmarks and observations (its pose is in the graph).
  void AddKeyframe(const KeyframeInput& input);
  // Removing the oldest keyframe t_ns, in two steps around its marginalization: drops its
  // observations of landmarks anchored elsewhere and returns the blocks of the landmark
  // states it anchors; then retires and erases those landmarks.
  std::vector<double*> BeginOldestRemoval(int64_t t_ns);
  void FinishOldestRemoval(int64_t t_ns);
  // Removes everything the newest keyframe t_ns brought.
  void RemoveNewest(int64_t t_ns);
  // After the graph switched the visual source off: landmarks leave the problem.
  void SourceDisabled();

  // The id of a landmark whose estimate is not finite, if any.
  std::optional<uint64_t> FirstNonFinite() const;
  // Every landmark's block (states or not), to snapshot.
  std::vector<double*> AllBlocks();
  // Landmarks that are states of the problem: their blocks, states and number.
  std::vector<double*> Blocks();
  std::vector<LandmarkState> States() const;
  size_t NumStates() const;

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
  struct KeyframeLandmarks {
    std::vector<uint64_t> observed;  // landmarks observed at the keyframe
    std::vector<uint64_t> anchored;  // landmarks introduced there
  };

  void AddNewLandmarks(const KeyframeInput& input);
  void AddObservations(const KeyframeInput& input);
  bool ValidObservation(const core::FeatureObservation& observation) const;
  // Brings a landmark's problem membership and factors in line with its observations.
  void SyncLandmark(LandmarkRecord* landmark);
  void AddVisualFactor(LandmarkRecord* landmark, LandmarkObservation* observation);
  void RemoveObservation(LandmarkRecord* landmark, int64_t t_ns);
  void EraseLandmark(uint64_t id);
  // Remembers a landmark leaving with its anchor, so that a continuing track re-declares it.
  void RetireLandmark(const LandmarkRecord& landmark);
  // Re-declares a retired landmark anchored at t_ns; false if `id` is not retired.
  bool RedeclareLandmark(uint64_t id, int64_t t_ns);

  VisualFactorConfig config_;
  std::vector<factors::ReprojectionCamera> cameras_;  // the factors point at them
  PoseBlocks* poses_;
  FactorGraph* graph_;
  HealthCounters* counters_;
  std::map<uint64_t, LandmarkRecord> landmarks_;
  std::map<int64_t, KeyframeLandmarks> by_keyframe_;
  // Landmarks that left with their anchor: last estimate and the removal that retired them.
  struct RetiredLandmark {
    std::array<double, 3> p_world;
    int64_t removal = 0;
  };
  static constexpr int64_t kRetiredKeyframes = 3;
  std::unordered_map<uint64_t, RetiredLandmark> retired_;
  int64_t removals_ = 0;
};

}  // namespace perch::backend
