#pragma once
// A 3D point of the local map: its depth lives in a depth filter seed along its bearing in
// the anchor keyframe, so p_world = T_world_anchor * (bearing_anchor / seed.mu).

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "frontend/visual/depth_filter.h"
#include "frontend/visual/feature.h"

namespace perch::frontend {

struct Landmark {
  uint64_t id = 0;
  FeatureType type = FeatureType::kCorner;
  uint64_t anchor_keyframe_id = 0;
  Eigen::Vector3d bearing_anchor = Eigen::Vector3d::UnitZ();  // unit, anchor camera frame
  DepthSeed seed;
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  std::vector<uint64_t> keyframe_ids;  // keyframes holding a feature of it, oldest first
  int successes = 0;                   // feature alignments that ended as pose inliers
  int consecutive_failures = 0;        // projections into the image that did not
};

}  // namespace perch::frontend
