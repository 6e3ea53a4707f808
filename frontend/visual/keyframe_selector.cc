#include "frontend/visual/keyframe_selector.h"

namespace perch::frontend {

const char* KeyframeReasonName(KeyframeReason reason) {
  switch (reason) {
    case KeyframeReason::kNone:
      return "none";
    case KeyframeReason::kFewFeatures:
      return "few_features";
    case KeyframeReason::kTrackedFraction:
      return "tracked_fraction";
    case KeyframeReason::kTranslation:
      return "translation";
    case KeyframeReason::kParallax:
      return "parallax";
    case KeyframeReason::kTime:
      return "time";
  }
  return "unknown";
}

KeyframeReason KeyframeSelector::Decide(const KeyframeCriteria& c) const {
  if (c.seconds_since_keyframe < config_.min_interval_s) return KeyframeReason::kNone;
  if (c.tracked_features < config_.min_features) return KeyframeReason::kFewFeatures;
  if (c.keyframe_features > 0 &&
      c.tracked_from_keyframe < config_.min_tracked_fraction * c.keyframe_features) {
    return KeyframeReason::kTrackedFraction;
  }
  if (c.median_depth_m > 0.0 &&
      c.translation_m > config_.max_translation_over_depth * c.median_depth_m) {
    return KeyframeReason::kTranslation;
  }
  if (c.median_parallax_px > config_.max_parallax_px) return KeyframeReason::kParallax;
  if (c.seconds_since_keyframe >= config_.max_interval_s) return KeyframeReason::kTime;
  return KeyframeReason::kNone;
}

}  // namespace perch::frontend
