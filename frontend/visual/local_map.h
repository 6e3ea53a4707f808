#pragma once
// The frontend's local map: a window of keyframes and the landmarks they observe. Landmarks
// without any keyframe feature left are removed with their last keyframe; landmarks
// anchored in a removed keyframe move their anchor to their oldest remaining keyframe.

#include <cstdint>
#include <deque>
#include <map>
#include <vector>

#include "core/se3.h"
#include "frontend/visual/frame.h"
#include "frontend/visual/landmark.h"

namespace perch::frontend {

class LocalMap {
 public:
  // Keyframes come newest last; ids must increase.
  Keyframe& AddKeyframe(Keyframe keyframe);
  // The landmark's anchor keyframe must exist; p_world is set from the seed.
  Landmark& AddLandmark(Landmark landmark);
  // Records a feature of `landmark_id` in keyframe `keyframe_id` (both must exist).
  void AddObservation(uint64_t keyframe_id, const TrackedFeature& feature);

  void RemoveOldestKeyframe();
  void RemoveLandmark(uint64_t landmark_id);
  void Clear();

  // Recomputes p_world from the seed and the anchor pose.
  void UpdatePosition(Landmark* landmark) const;
  // Moves the landmark to p_world: the bearing and the seed mean follow, the seed keeps its
  // relative uncertainty. False (nothing changed) when p_world is not in front of the anchor.
  bool SetPosition(const Eigen::Vector3d& p_world, Landmark* landmark) const;

  Keyframe* FindKeyframe(uint64_t id);
  const Keyframe* FindKeyframe(uint64_t id) const;
  Landmark* FindLandmark(uint64_t id);
  const Landmark* FindLandmark(uint64_t id) const;

  std::deque<Keyframe>& keyframes() { return keyframes_; }
  const std::deque<Keyframe>& keyframes() const { return keyframes_; }
  std::map<uint64_t, Landmark>& landmarks() { return landmarks_; }
  const std::map<uint64_t, Landmark>& landmarks() const { return landmarks_; }

 private:
  bool Reanchor(Landmark* landmark);

  std::deque<Keyframe> keyframes_;
  std::map<uint64_t, Landmark> landmarks_;
};

}  // namespace perch::frontend
