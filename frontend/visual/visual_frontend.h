#pragma once
// The semi-direct stereo visual frontend (after SVO: Forster et al., ICRA 2014 and T-RO
// 2017), designed to feed perch's factor graph. Per frame: rectification (raw input), image
// pyramid, sparse image alignment against the previous frame seeded by the gyro rotation,
// feature alignment of the local map's landmarks, robust pose refinement, depth filter
// updates and culling; on keyframes (frontend/visual/keyframe_selector.h) new landmarks by
// stereo matching and the backend's measurements.
//
// Output conventions (the backend must follow them):
// - FrameResult::T_world_body for every frame; T_world_body = T_world_cam * T_cam_body with
//   cam the RECTIFIED left camera and T_body_cam = StereoRectifier::rectified_left().T_body_cam.
// - Observations are in RECTIFIED pixels of the left (camera_index 0) and right
//   (camera_index 1) images, not raw distorted pixels: the backend must model them with the
//   rectified cameras StereoRectifier::rectified_left()/rectified_right() (distortion-free
//   calibrations whose T_body_cam is T_body_rect). Corner sigmas are
//   pose_refinement.corner_sigma_px x 2^level, edgelets report the larger
//   keyframe.edgelet_observation_sigma_px x 2^level because only their position across the
//   edge is measured.
// - New landmarks come with their stereo-triangulated world position and its first-order
//   covariance (pixel and disparity noise).
// - On tracking loss the frontend relocalizes against recent keyframes (status
//   kRelocalized) or starts a new map at the predicted pose (kReinitialized; kLost when even
//   that fails); the status says so and the pose of such frames is the prediction.

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "core/calibration.h"
#include "core/stereo_rectifier.h"
#include "frontend/tracker.h"
#include "frontend/visual/frame.h"
#include "frontend/visual/frame_tracker.h"
#include "frontend/visual/keyframe_builder.h"
#include "frontend/visual/keyframe_selector.h"
#include "frontend/visual/local_map.h"
#include "frontend/visual/relocalizer.h"
#include "frontend/visual/stereo_camera.h"
#include "frontend/visual/stereo_images.h"
#include "frontend/visual/visual_frontend_config.h"

namespace perch::frontend {

// Wall time of the stages of the last ProcessFrame call [ms].
struct VisualFrameTimings {
  double rectify_ms = 0.0;
  double pyramid_ms = 0.0;
  double sparse_alignment_ms = 0.0;
  double feature_alignment_ms = 0.0;
  double pose_refinement_ms = 0.0;
  double map_update_ms = 0.0;  // depth filters and culling
  double keyframe_ms = 0.0;    // detection, stereo matching, measurements
  double relocalization_ms = 0.0;
  double total_ms = 0.0;  // the whole call, rectification included
};

class VisualFrontend : public Tracker {
 public:
  // Takes raw or rectified stereo pairs of this rig. Throws core::InputError or
  // core::DegenerateInputError when the rig cannot be rectified (core/stereo_rectifier.h),
  // and core::ConfigValueError when config.Validate() fails.
  VisualFrontend(const VisualFrontendConfig& config, const core::StereoRigCalibration& rig);
  // Takes rectified pairs of an ideal rig only (synthetic images).
  VisualFrontend(const VisualFrontendConfig& config, const StereoCamera& camera);

  std::string name() const override { return "visual"; }
  void SetInitialPose(const core::SE3d& T_world_body) override;
  // Throws core::InputError for a frame without stereo images, with images of the wrong size
  // or type, raw images without a rig calibration, or a t_ns not after the previous one.
  FrameResult ProcessFrame(const FrameInput& input) override;
  void UpdateFromBackend(const BackendUpdate& update) override;
  // T_world_body of the local map's keyframes.
  std::map<int64_t, core::SE3d> KeyframePoses() const override;

  const StereoCamera& camera() const { return camera_; }
  // Every stage's time of the last frame (FrameResult::timings has the main ones).
  const VisualFrameTimings& last_timings() const { return timings_; }
  const LocalMap& map() const { return map_; }

 private:
  // The camera is the rectifier's when not given.
  VisualFrontend(const VisualFrontendConfig& config,
                 std::unique_ptr<core::StereoRectifier> rectifier,
                 const std::optional<StereoCamera>& camera);

  void PrepareImages(const FrameInput& input, cv::Mat* left, cv::Mat* right);
  // T_cur_last predicted from the gyro (rotation) and the last motion (translation).
  core::SE3d MotionPrior(const FrameInput& input) const;
  // A new map from this frame alone; kLost (and no map) when stereo gives too few landmarks.
  void StartMap(Frame* frame, const cv::Mat& right, TrackingStatus status, FrameResult* result);
  void Track(Frame* frame, const cv::Mat& right, const core::SE3d& T_cur_last_prior,
             FrameResult* result);
  // Relocalization, then a new map; true when tracking goes on with the old map.
  bool Recover(Frame* frame, TrackingOutcome* outcome);
  void MakeKeyframe(Frame* frame, const cv::Mat& right, FrameResult* result);
  KeyframeCriteria Criteria(const Frame& frame) const;
  void RecordOutcome(const TrackingOutcome& outcome, FrameResult* result);

  VisualFrontendConfig config_;
  std::unique_ptr<core::StereoRectifier> rectifier_;  // before camera_, which may need it
  StereoCamera camera_;
  FrameTracker tracker_;
  KeyframeBuilder keyframe_builder_;
  KeyframeSelector keyframe_selector_;
  Relocalizer relocalizer_;
  LocalMap map_;

  core::SE3d T_world_body_initial_;
  bool has_last_ = false;
  Frame last_;
  core::SE3d last_motion_;  // T_cur_last of the last tracked frame
  uint64_t next_keyframe_id_ = 0;
  uint64_t next_landmark_id_ = 0;
  KeyframeReason last_keyframe_reason_ = KeyframeReason::kNone;
  VisualFrameTimings timings_;
};

}  // namespace perch::frontend
