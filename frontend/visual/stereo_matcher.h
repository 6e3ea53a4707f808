#pragma once
// Depth of left-image features by matching along the same row of the rectified right image:
// ZNCC of (2h+1)^2 patches over the disparities of [min_depth_m, max_depth_m] at pyramid
// level L + 1, refined at the feature's level L (a corner found at a coarse level has no
// structure at full resolution) with a parabola through the ZNCC peak and then by aligning the
// left patch along the right row (frontend/visual/patch_alignment.h, gain and bias), accepted
// when the peak is high, unique (uniqueness_margin over the best score more than 2 px away)
// and the right-to-left search returns to the left pixel (left-right consistency).

#include <Eigen/Core>

#include "frontend/visual/image_pyramid.h"
#include "frontend/visual/stereo_camera.h"
#include "frontend/visual/visual_frontend_config.h"

namespace perch::frontend {

struct StereoMatch {
  double disparity_px = 0.0;  // u_left - u_right in level-0 pixels
  double zncc = 0.0;          // at the refinement level
  int level = 0;              // refinement level; the disparity error scales with 2^level
};

class StereoMatcher {
 public:
  StereoMatcher(const StereoMatchingConfig& config, const StereoCamera& camera);

  // Full search for a feature of `level`; both pyramids need levels up to level + 1.
  bool Match(const ImagePyramid& left, const ImagePyramid& right, const Eigen::Vector2d& uv_left,
             int level, StereoMatch* match) const;
  // Search at `level` within prior_search_px (level-0 pixels, at least 2 pixels of the level)
  // of a predicted disparity (a landmark whose depth is known), with the same acceptance
  // tests except uniqueness.
  bool MatchNear(const ImagePyramid& left, const ImagePyramid& right,
                 const Eigen::Vector2d& uv_left, double predicted_disparity_px, int level,
                 StereoMatch* match) const;

  double min_disparity_px() const { return min_disparity_px_; }
  double max_disparity_px() const { return max_disparity_px_; }

 private:
  // Subpixel disparity (pixels of the images given) by 1D patch alignment from the
  // parabola's estimate; false when it fails or moves more than a pixel.
  bool AlignAlongRow(const cv::Mat& left, const cv::Mat& right, const Eigen::Vector2d& uv_left,
                     StereoMatch* match) const;
  // Left-right consistency at `level`: the right patch at uv_left - disparity searched along
  // the left row comes back within max_left_right_px.
  bool ConsistentBack(const ImagePyramid& left, const ImagePyramid& right,
                      const Eigen::Vector2d& uv_left, int level, const StereoMatch& match,
                      bool full_search) const;

  StereoMatchingConfig config_;
  double min_disparity_px_;
  double max_disparity_px_;
};

}  // namespace perch::frontend
