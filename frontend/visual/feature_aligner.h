#pragma once
// Feature alignment (SVO, ICRA 2014, sec. IV-B): refines the predicted projection of a
// landmark in the current frame by aligning the patch of its reference keyframe, warped by
// the affine approximation of the relative motion, at the pyramid level whose scale fits.
// Corners move in 2D, edgelets only along their (warped) gradient direction.

#include <Eigen/Core>
#include <vector>

#include "core/se3.h"
#include "frontend/visual/feature.h"
#include "frontend/visual/image_pyramid.h"
#include "frontend/visual/stereo_camera.h"
#include "frontend/visual/visual_frontend_config.h"

namespace perch::frontend {

struct AlignedFeature {
  Eigen::Vector2d uv_px = Eigen::Vector2d::Zero();      // level 0
  int level = 0;                                        // level the alignment ran at
  Eigen::Vector2d grad_dir = Eigen::Vector2d::UnitX();  // edgelets: direction in this frame
};

class FeatureAligner {
 public:
  FeatureAligner(const FeatureAlignmentConfig& config, const StereoCamera& camera);

  // `feature` is the landmark's observation in the reference keyframe `ref`, p_ref the
  // landmark in that keyframe's camera frame, T_cur_ref the current pose estimate and
  // uv_predicted_px the landmark's projection with it. False when the patch leaves either
  // image, the alignment fails, or it moves farther than max_displacement_px.
  bool Align(const ImagePyramid& ref, const Feature& feature, const Eigen::Vector3d& p_ref,
             const core::SE3d& T_cur_ref, const ImagePyramid& cur,
             const Eigen::Vector2d& uv_predicted_px, AlignedFeature* aligned) const;

 private:
  FeatureAlignmentConfig config_;
  StereoCamera camera_;
};

}  // namespace perch::frontend
