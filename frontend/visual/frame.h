#pragma once
// Frames and keyframes of the visual frontend. Poses are of the rectified left camera
// ("cam", frontend/visual/stereo_camera.h) in the frontend's world frame.

#include <cstdint>
#include <vector>

#include "core/se3.h"
#include "frontend/visual/feature.h"
#include "frontend/visual/image_pyramid.h"

namespace perch::frontend {

// A landmark's feature in one image.
struct TrackedFeature {
  uint64_t landmark_id = 0;
  Feature feature;  // level: where it was detected (keyframes) or aligned (frames)
};

struct Frame {
  int64_t t_ns = 0;
  core::SE3d T_world_cam;
  ImagePyramid pyramid;                  // left image
  std::vector<TrackedFeature> features;  // pose-refinement inliers
};

struct Keyframe {
  uint64_t id = 0;
  int64_t t_ns = 0;
  core::SE3d T_world_cam;
  ImagePyramid pyramid;                  // left image, the reference of feature alignment
  std::vector<TrackedFeature> features;  // one per landmark it observes
};

}  // namespace perch::frontend
