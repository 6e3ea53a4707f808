#pragma once
// Turns a tracked frame into a keyframe of the local map and produces what the backend gets
// for it: observations of every landmark the keyframe holds, in the left (camera_index 0)
// and, where stereo matching succeeds, the right (camera_index 1) RECTIFIED image, and the
// landmarks created here. New landmarks come from features detected in grid cells without a
// tracked feature, triangulated by stereo matching; their depth filter starts from the
// stereo inverse distance and its uncertainty. Features without a stereo match are dropped.

#include <cstdint>
#include <vector>

#include "core/measurements.h"
#include "frontend/visual/feature_detector.h"
#include "frontend/visual/frame.h"
#include "frontend/visual/local_map.h"
#include "frontend/visual/stereo_camera.h"
#include "frontend/visual/stereo_matcher.h"
#include "frontend/visual/visual_frontend_config.h"

namespace perch::frontend {

struct KeyframeOutput {
  core::KeyframeObservations observations;
  std::vector<core::NewLandmark> new_landmarks;
};

class KeyframeBuilder {
 public:
  KeyframeBuilder(const VisualFrontendConfig& config, const StereoCamera& camera);

  // Adds `frame` (its tracked features become the keyframe's features) as keyframe
  // `keyframe_id`; new landmark ids are taken from *next_landmark_id.
  KeyframeOutput Build(const Frame& frame, const ImagePyramid& right, uint64_t keyframe_id,
                       uint64_t* next_landmark_id, LocalMap* map) const;

 private:
  // Observation sigma for a feature aligned or detected at `level`.
  double Sigma(const Feature& feature) const;
  // Stereo matching runs at the feature's level (with one coarser level above it).
  int StereoLevel(const Feature& feature) const;
  double DisparitySigma(const Feature& feature) const;
  // Right-image pixel of a landmark already in the map, by a search around its predicted
  // disparity; false without a match.
  bool MatchTracked(const Frame& frame, const ImagePyramid& right, const TrackedFeature& tracked,
                    const LocalMap& map, double* disparity_px) const;
  void AddObservations(const TrackedFeature& tracked, double sigma_px, const double* disparity_px,
                       core::KeyframeObservations* observations) const;
  Landmark MakeLandmark(uint64_t id, uint64_t keyframe_id, const Feature& feature,
                        double disparity_px) const;
  core::NewLandmark Announce(const Landmark& landmark, const Frame& frame, const Feature& feature,
                             double disparity_px) const;

  VisualFrontendConfig config_;
  StereoCamera camera_;
  FeatureDetector detector_;
  StereoMatcher stereo_;
};

}  // namespace perch::frontend
