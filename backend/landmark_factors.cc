#include "backend/landmark_factors.h"

#include <cmath>
#include <iterator>
#include <map>
#include <utility>

#include "factors/robust_loss.h"

namespace perch::backend {

LandmarkFactors::LandmarkFactors(const VisualFactorConfig& config,
                                 const core::StereoRigCalibration& rig, PoseBlocks* poses,
                                 FactorGraph* graph, HealthCounters* counters)
    : config_(config), poses_(poses), graph_(graph), counters_(counters) {
  if (!config_.enabled) return;
  cameras_.reserve(2);  // factors keep pointers into it
  cameras_.emplace_back(rig.left);
  if (rig.right.width > 0) cameras_.emplace_back(rig.right);
}

void LandmarkFactors::AddKeyframe(const KeyframeInput& input) {
  if (!config_.enabled) return;
  AddNewLandmarks(input);
  AddObservations(input);
}

std::vector<double*> LandmarkFactors::BeginOldestRemoval(int64_t t_ns) {
  const KeyframeLandmarks& keyframe = by_keyframe_[t_ns];
  // Observations of landmarks anchored elsewhere are dropped, not marginalized.
  for (uint64_t id : keyframe.observed) {
    auto it = landmarks_.find(id);
    if (it == landmarks_.end() || it->second.state.anchor_t_ns == t_ns) continue;
    RemoveObservation(&it->second, t_ns);
    SyncLandmark(&it->second);
  }
  std::vector<double*> anchored;
  for (uint64_t id : keyframe.anchored) {
    auto it = landmarks_.find(id);
    if (it != landmarks_.end() && it->second.in_problem) {
      anchored.push_back(it->second.state.p_world.data());
    }
  }
  return anchored;
}

void LandmarkFactors::FinishOldestRemoval(int64_t t_ns) {
  ++removals_;
  for (auto it = retired_.begin(); it != retired_.end();) {
    it = it->second.removal + kRetiredKeyframes < removals_ ? retired_.erase(it) : std::next(it);
  }
  for (uint64_t id : by_keyframe_[t_ns].anchored) {
    auto it = landmarks_.find(id);
    if (it != landmarks_.end()) RetireLandmark(it->second);
    EraseLandmark(id);
  }
  by_keyframe_.erase(t_ns);
}

void LandmarkFactors::RemoveNewest(int64_t t_ns) {
  const KeyframeLandmarks& keyframe = by_keyframe_[t_ns];
  for (uint64_t id : keyframe.anchored) EraseLandmark(id);
  for (uint64_t id : keyframe.observed) {
    auto it = landmarks_.find(id);
    if (it == landmarks_.end()) continue;
    RemoveObservation(&it->second, t_ns);
    SyncLandmark(&it->second);
  }
  by_keyframe_.erase(t_ns);
}

void LandmarkFactors::SourceDisabled() {
  for (auto& [id, landmark] : landmarks_) {
    for (LandmarkObservation& observation : landmark.observations) observation.factor.reset();
    SyncLandmark(&landmark);
  }
}

std::optional<uint64_t> LandmarkFactors::FirstNonFinite() const {
  for (const auto& [id, landmark] : landmarks_) {
    const std::array<double, 3>& p = landmark.state.p_world;
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) return id;
  }
  return std::nullopt;
}

std::vector<double*> LandmarkFactors::AllBlocks() {
  std::vector<double*> blocks;
  blocks.reserve(landmarks_.size());
  for (auto& [id, landmark] : landmarks_) blocks.push_back(landmark.state.p_world.data());
  return blocks;
}

std::vector<LandmarkState> LandmarkFactors::States() const {
  std::vector<LandmarkState> states;
  for (const auto& [id, landmark] : landmarks_) {
    if (landmark.in_problem) states.push_back(landmark.state);
  }
  return states;
}

size_t LandmarkFactors::NumStates() const {
  size_t count = 0;
  for (const auto& [id, landmark] : landmarks_) count += landmark.in_problem ? 1 : 0;
  return count;
}

void LandmarkFactors::AddNewLandmarks(const KeyframeInput& input) {
  for (const core::NewLandmark& new_landmark : input.new_landmarks) {
    if (!new_landmark.p_world_initial.allFinite() || landmarks_.count(new_landmark.id) > 0) {
      ++counters_->rejected_new_landmarks;
      continue;
    }
    LandmarkRecord& landmark = landmarks_[new_landmark.id];
    landmark.state.id = new_landmark.id;
    landmark.state.anchor_t_ns = input.t_ns;
    Eigen::Map<Eigen::Vector3d>(landmark.state.p_world.data()) = new_landmark.p_world_initial;
    by_keyframe_[input.t_ns].anchored.push_back(new_landmark.id);
  }
}

bool LandmarkFactors::ValidObservation(const core::FeatureObservation& observation) const {
  return observation.camera_index >= 0 &&
         observation.camera_index < static_cast<int>(cameras_.size()) &&
         observation.uv_px.allFinite() && std::isfinite(observation.sigma_px) &&
         observation.sigma_px > 0.0;
}

void LandmarkFactors::AddObservations(const KeyframeInput& input) {
  const std::vector<core::FeatureObservation>& observations = input.observations.observations;
  if (input.observations.t_ns != input.t_ns) {
    counters_->rejected_observations += static_cast<int64_t>(observations.size());
    return;
  }
  std::map<uint64_t, LandmarkObservation> by_landmark;  // ordered: deterministic factors
  for (const core::FeatureObservation& observation : observations) {
    if (!ValidObservation(observation)) {
      ++counters_->rejected_observations;
      continue;
    }
    if (landmarks_.count(observation.landmark_id) == 0 &&
        !RedeclareLandmark(observation.landmark_id, input.t_ns)) {
      ++counters_->unknown_landmark_observations;
      continue;
    }
    LandmarkObservation& entry = by_landmark[observation.landmark_id];
    const int camera = observation.camera_index;
    if (entry.seen[camera]) {
      ++counters_->rejected_observations;
      continue;
    }
    entry.t_ns = input.t_ns;
    entry.seen[camera] = true;
    entry.uv_px[camera] = observation.uv_px;
    entry.sigma_px[camera] = observation.sigma_px * config_.pixel_sigma_scale;
  }
  for (auto& [id, observation] : by_landmark) {
    LandmarkRecord& landmark = landmarks_.at(id);
    landmark.observations.push_back(observation);
    by_keyframe_[input.t_ns].observed.push_back(id);
    SyncLandmark(&landmark);
  }
}

void LandmarkFactors::SyncLandmark(LandmarkRecord* landmark) {
  const bool wanted =
      graph_->IsSourceEnabled(FactorSource::kVisual) &&
      static_cast<int>(landmark->observations.size()) >= config_.min_observing_keyframes;
  double* block = landmark->state.p_world.data();
  if (!wanted) {
    if (!landmark->in_problem) return;
    graph_->RemoveBlock(block);  // and its factors
    for (LandmarkObservation& observation : landmark->observations) observation.factor.reset();
    landmark->in_problem = false;
    return;
  }
  if (!landmark->in_problem) {
    graph_->AddVectorBlock(block, 3);
    landmark->in_problem = true;
  }
  for (LandmarkObservation& observation : landmark->observations) {
    if (!observation.factor.has_value()) AddVisualFactor(landmark, &observation);
  }
}

// One factor per (landmark, keyframe): a stereo pair is one 4-row residual block, which
// halves the solver's per-block overhead compared to two mono blocks (measured in
// tools/bench/backend_bench.cc, even though mixed 2- and 4-row blocks keep Ceres off its
// fixed-size Schur eliminators).
void LandmarkFactors::AddVisualFactor(LandmarkRecord* landmark, LandmarkObservation* observation) {
  std::unique_ptr<ceres::CostFunction> cost;
  if (observation->seen[0] && observation->seen[1]) {
    Eigen::Vector4d uv;
    uv << observation->uv_px[0], observation->uv_px[1];
    const Eigen::Vector4d inverse_sigmas(
        1.0 / observation->sigma_px[0], 1.0 / observation->sigma_px[0],
        1.0 / observation->sigma_px[1], 1.0 / observation->sigma_px[1]);
    cost = std::make_unique<factors::ReprojectionCostFunction<2>>(
        std::array<const factors::ReprojectionCamera*, 2>{&cameras_[0], &cameras_[1]}, uv,
        inverse_sigmas.asDiagonal());
  } else {
    const int camera = observation->seen[0] ? 0 : 1;
    cost = std::make_unique<factors::ReprojectionCostFunction<1>>(
        std::array<const factors::ReprojectionCamera*, 1>{&cameras_[camera]},
        observation->uv_px[camera], Eigen::Matrix2d::Identity() / observation->sigma_px[camera]);
  }
  observation->factor =
      graph_->AddFactor(FactorSource::kVisual, std::move(cost),
                        std::unique_ptr<ceres::LossFunction>(factors::MakeLoss(config_.loss)),
                        {poses_->Find(observation->t_ns), landmark->state.p_world.data()});
}

void LandmarkFactors::RemoveObservation(LandmarkRecord* landmark, int64_t t_ns) {
  auto& observations = landmark->observations;
  for (auto it = observations.begin(); it != observations.end(); ++it) {
    if (it->t_ns != t_ns) continue;
    if (it->factor.has_value()) graph_->RemoveFactor(*it->factor);
    observations.erase(it);
    return;
  }
}

void LandmarkFactors::RetireLandmark(const LandmarkRecord& landmark) {
  retired_[landmark.state.id] = {landmark.state.p_world, removals_};
}

bool LandmarkFactors::RedeclareLandmark(uint64_t id, int64_t t_ns) {
  const auto retired = retired_.find(id);
  if (retired == retired_.end()) return false;
  LandmarkRecord& landmark = landmarks_[id];
  landmark.state.id = id;
  landmark.state.anchor_t_ns = t_ns;
  landmark.state.p_world = retired->second.p_world;
  by_keyframe_[t_ns].anchored.push_back(id);
  retired_.erase(retired);
  ++counters_->redeclared_landmarks;
  return true;
}

void LandmarkFactors::EraseLandmark(uint64_t id) {
  auto it = landmarks_.find(id);
  if (it == landmarks_.end()) return;
  if (it->second.in_problem) graph_->RemoveBlock(it->second.state.p_world.data());
  landmarks_.erase(it);
}

std::vector<double*> LandmarkFactors::Blocks() {
  std::vector<double*> blocks;
  for (auto& [id, landmark] : landmarks_) {
    if (landmark.in_problem) blocks.push_back(landmark.state.p_world.data());
  }
  return blocks;
}

}  // namespace perch::backend
