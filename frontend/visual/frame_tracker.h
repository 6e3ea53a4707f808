#pragma once
// Tracking of one frame against the local map (SVO's motion estimation, ICRA 2014, sec. IV):
// 1. sparse image alignment against the previous frame, from a motion prior;
// 2. reprojection of the map's landmarks, at most one per grid cell (the best tracked
//    first), each refined by feature alignment against the keyframe that saw it from the
//    closest direction;
// 3. pose refinement on the aligned features with a robust loss.
// Landmark success/failure counts are updated in the map.

#include <Eigen/Core>
#include <vector>

#include "core/se3.h"
#include "frontend/visual/feature_aligner.h"
#include "frontend/visual/frame.h"
#include "frontend/visual/local_map.h"
#include "frontend/visual/pose_refiner.h"
#include "frontend/visual/sparse_image_alignment.h"
#include "frontend/visual/stereo_camera.h"
#include "frontend/visual/visual_frontend_config.h"

namespace perch::frontend {

struct TrackingOutcome {
  core::SE3d T_world_cam;
  SparseAlignmentResult sparse;
  bool sparse_used = false;  // false when the alignment failed and the prior was kept
  int reprojected = 0;       // grid cells with a landmark to try
  int aligned = 0;           // successful feature alignments
  int inliers = 0;
  double rms_inlier_sigmas = 0.0;
  std::vector<TrackedFeature> features;  // the inliers, at their aligned pixels
  double sparse_ms = 0.0, feature_ms = 0.0, refine_ms = 0.0;
};

class FrameTracker {
 public:
  FrameTracker(const VisualFrontendConfig& config, const StereoCamera& camera);

  TrackingOutcome Track(const Frame& last, const core::SE3d& T_cur_last_prior,
                        const ImagePyramid& cur, LocalMap* map) const;
  // Steps 2 and 3 from a pose guess (after relocalization).
  TrackingOutcome TrackFromPose(const core::SE3d& T_world_cam_guess, const ImagePyramid& cur,
                                LocalMap* map) const;

 private:
  struct Aligned {
    uint64_t landmark_id;
    AlignedFeature feature;
  };
  // Points of the previous frame's features in its camera frame: the measured bearing at the
  // landmark's distance.
  std::vector<Eigen::Vector3d> AlignmentPoints(const Frame& last, const LocalMap& map) const;
  // Landmark ids per grid cell of their projection, best tracked first.
  std::vector<std::vector<uint64_t>> ProjectMap(const core::SE3d& T_cam_world,
                                                const LocalMap& map) const;
  const Keyframe* ReferenceKeyframe(const Landmark& landmark, const core::SE3d& T_world_cam,
                                    const LocalMap& map) const;
  bool AlignLandmark(const Landmark& landmark, const core::SE3d& T_world_cam,
                     const ImagePyramid& cur, const LocalMap& map, AlignedFeature* aligned) const;
  std::vector<Aligned> AlignFeatures(const core::SE3d& T_world_cam, const ImagePyramid& cur,
                                     LocalMap* map, TrackingOutcome* outcome) const;
  void RefinePose(const std::vector<Aligned>& aligned, LocalMap* map,
                  TrackingOutcome* outcome) const;

  VisualFrontendConfig config_;
  StereoCamera camera_;
  SparseImageAlignment sparse_alignment_;
  FeatureAligner feature_aligner_;
  PoseRefiner pose_refiner_;
  int grid_cols_, grid_rows_;
};

}  // namespace perch::frontend
