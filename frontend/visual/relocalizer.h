#pragma once
// Relocalization after tracking loss: matches ORB descriptors of the current image's FAST
// corners against those of a recent keyframe's landmark features (Lowe's ratio test), solves
// the absolute pose with RANSAC (frontend/visual/absolute_pose_ransac.h) and refines it on the
// inliers (frontend/visual/pose_refiner.h). Keyframes are tried newest first. Descriptors
// are computed only here, so tracking never pays for them.

#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <vector>

#include "core/se3.h"
#include "frontend/visual/image_pyramid.h"
#include "frontend/visual/local_map.h"
#include "frontend/visual/pose_refiner.h"
#include "frontend/visual/stereo_camera.h"
#include "frontend/visual/visual_frontend_config.h"

namespace perch::frontend {

struct RelocalizationResult {
  bool ok = false;
  core::SE3d T_world_cam;
  uint64_t keyframe_id = 0;  // the keyframe it succeeded against
  int matches = 0;           // descriptor matches against that keyframe
  int inliers = 0;           // after pose refinement
};

class Relocalizer {
 public:
  Relocalizer(const VisualFrontendConfig& config, const StereoCamera& camera);

  RelocalizationResult Relocalize(const ImagePyramid& cur, const LocalMap& map) const;

 private:
  struct Described {
    std::vector<cv::KeyPoint> keypoints;  // class_id: index into the caller's list
    cv::Mat descriptors;
  };
  // ORB descriptors at the given pixels, oriented by the intensity centroid; keypoints too
  // close to the border are dropped.
  Described Describe(const cv::Mat& image, const std::vector<Eigen::Vector2d>& pixels) const;
  RelocalizationResult TryKeyframe(const Keyframe& keyframe, const Described& cur,
                                   const LocalMap& map) const;

  RelocalizationConfig config_;
  StereoCamera camera_;
  PoseRefiner refiner_;
  cv::Ptr<cv::ORB> orb_;
};

}  // namespace perch::frontend
