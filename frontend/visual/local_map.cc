#include "frontend/visual/local_map.h"

#include <algorithm>
#include <cassert>

namespace perch::frontend {

Keyframe& LocalMap::AddKeyframe(Keyframe keyframe) {
  assert(keyframes_.empty() || keyframes_.back().id < keyframe.id);
  keyframes_.push_back(std::move(keyframe));
  return keyframes_.back();
}

Landmark& LocalMap::AddLandmark(Landmark landmark) {
  Landmark& added = landmarks_[landmark.id] = std::move(landmark);
  UpdatePosition(&added);
  return added;
}

void LocalMap::AddObservation(uint64_t keyframe_id, const TrackedFeature& feature) {
  Keyframe* keyframe = FindKeyframe(keyframe_id);
  Landmark* landmark = FindLandmark(feature.landmark_id);
  assert(keyframe != nullptr && landmark != nullptr);
  keyframe->features.push_back(feature);
  landmark->keyframe_ids.push_back(keyframe_id);
}

void LocalMap::RemoveOldestKeyframe() {
  if (keyframes_.empty()) return;
  const uint64_t removed = keyframes_.front().id;
  std::vector<uint64_t> observed;
  for (const TrackedFeature& feature : keyframes_.front().features) {
    observed.push_back(feature.landmark_id);
  }
  keyframes_.pop_front();
  for (const uint64_t id : observed) {
    Landmark* landmark = FindLandmark(id);
    if (landmark == nullptr) continue;
    auto& ids = landmark->keyframe_ids;
    ids.erase(std::remove(ids.begin(), ids.end(), removed), ids.end());
    if (ids.empty() || (landmark->anchor_keyframe_id == removed && !Reanchor(landmark))) {
      RemoveLandmark(id);
    }
  }
}

void LocalMap::RemoveLandmark(uint64_t landmark_id) {
  const Landmark* landmark = FindLandmark(landmark_id);
  if (landmark == nullptr) return;
  for (const uint64_t keyframe_id : landmark->keyframe_ids) {
    Keyframe* keyframe = FindKeyframe(keyframe_id);
    if (keyframe == nullptr) continue;
    auto& features = keyframe->features;
    features.erase(
        std::remove_if(features.begin(), features.end(),
                       [&](const TrackedFeature& f) { return f.landmark_id == landmark_id; }),
        features.end());
  }
  landmarks_.erase(landmark_id);
}

void LocalMap::Clear() {
  keyframes_.clear();
  landmarks_.clear();
}

void LocalMap::UpdatePosition(Landmark* landmark) const {
  const Keyframe* anchor = FindKeyframe(landmark->anchor_keyframe_id);
  assert(anchor != nullptr);
  landmark->p_world = anchor->T_world_cam * (landmark->bearing_anchor / landmark->seed.mu);
}

bool LocalMap::SetPosition(const Eigen::Vector3d& p_world, Landmark* landmark) const {
  const Keyframe* anchor = FindKeyframe(landmark->anchor_keyframe_id);
  assert(anchor != nullptr);
  const Eigen::Vector3d p_anchor = anchor->T_world_cam.inverse() * p_world;
  const double distance = p_anchor.norm();
  if (!(distance > 0.0) || p_anchor.z() <= 0.0) return false;
  const double mu = 1.0 / distance;
  landmark->seed.sigma2 *= (mu / landmark->seed.mu) * (mu / landmark->seed.mu);
  landmark->seed.mu = mu;
  landmark->bearing_anchor = p_anchor / distance;
  landmark->p_world = p_world;
  return true;
}

bool LocalMap::Reanchor(Landmark* landmark) {
  const uint64_t old_anchor = landmark->anchor_keyframe_id;
  landmark->anchor_keyframe_id = landmark->keyframe_ids.front();
  if (SetPosition(landmark->p_world, landmark)) return true;
  landmark->anchor_keyframe_id = old_anchor;
  return false;
}

Keyframe* LocalMap::FindKeyframe(uint64_t id) {
  for (Keyframe& keyframe : keyframes_) {
    if (keyframe.id == id) return &keyframe;
  }
  return nullptr;
}

const Keyframe* LocalMap::FindKeyframe(uint64_t id) const {
  return const_cast<LocalMap*>(this)->FindKeyframe(id);
}

Landmark* LocalMap::FindLandmark(uint64_t id) {
  const auto it = landmarks_.find(id);
  return it == landmarks_.end() ? nullptr : &it->second;
}

const Landmark* LocalMap::FindLandmark(uint64_t id) const {
  return const_cast<LocalMap*>(this)->FindLandmark(id);
}

}  // namespace perch::frontend
