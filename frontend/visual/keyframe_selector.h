#pragma once
// When a tracked frame becomes a keyframe: on scene change (few features, a low fraction of
// the last keyframe's features still tracked, translation large against the scene depth,
// large parallax) or after max_interval_s, never sooner than min_interval_s.

#include "frontend/visual/visual_frontend_config.h"

namespace perch::frontend {

enum class KeyframeReason {
  kNone,
  kFewFeatures,      // tracked features below min_features
  kTrackedFraction,  // fraction of the last keyframe's features still tracked below minimum
  kTranslation,      // translation from the last keyframe / median depth above maximum
  kParallax,         // median rotation-compensated feature displacement above maximum
  kTime,             // max_interval_s since the last keyframe
};

const char* KeyframeReasonName(KeyframeReason reason);

// Measurements of the current frame against the last keyframe.
struct KeyframeCriteria {
  double seconds_since_keyframe = 0.0;
  int tracked_features = 0;       // inliers in the current frame
  int keyframe_features = 0;      // features the last keyframe holds
  int tracked_from_keyframe = 0;  // of those, tracked in the current frame
  double translation_m = 0.0;     // camera translation since the last keyframe
  double median_depth_m = 0.0;    // of the tracked features in the current frame
  double median_parallax_px = 0.0;
};

class KeyframeSelector {
 public:
  explicit KeyframeSelector(const KeyframeConfig& config) : config_(config) {}

  // The first criterion that fires, in the order of KeyframeReason.
  KeyframeReason Decide(const KeyframeCriteria& criteria) const;

 private:
  KeyframeConfig config_;
};

}  // namespace perch::frontend
