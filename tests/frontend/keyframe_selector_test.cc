#include "frontend/visual/keyframe_selector.h"

#include <gtest/gtest.h>

namespace perch::frontend {
namespace {

KeyframeCriteria Steady() {
  KeyframeCriteria c;
  c.seconds_since_keyframe = 0.5;
  c.tracked_features = 150;
  c.keyframe_features = 160;
  c.tracked_from_keyframe = 140;
  c.translation_m = 0.05;
  c.median_depth_m = 2.0;
  c.median_parallax_px = 5.0;
  return c;
}

class KeyframeSelectorTest : public ::testing::Test {
 protected:
  KeyframeSelectorTest() {
    config_.min_tracked_fraction = 0.6;
    config_.max_translation_over_depth = 0.12;
    config_.max_parallax_px = 40.0;
    config_.max_interval_s = 2.0;
    config_.min_interval_s = 0.1;
    config_.min_features = 50;
  }
  KeyframeReason Decide(const KeyframeCriteria& c) const {
    return KeyframeSelector(config_).Decide(c);
  }
  KeyframeConfig config_;
};

TEST_F(KeyframeSelectorTest, SteadyTrackingNeedsNoKeyframe) {
  EXPECT_EQ(Decide(Steady()), KeyframeReason::kNone);
}

TEST_F(KeyframeSelectorTest, EachCriterionFires) {
  KeyframeCriteria c = Steady();
  c.tracked_features = 49;
  EXPECT_EQ(Decide(c), KeyframeReason::kFewFeatures);

  c = Steady();
  c.tracked_from_keyframe = 95;  // 59 % of 160
  EXPECT_EQ(Decide(c), KeyframeReason::kTrackedFraction);
  c.tracked_from_keyframe = 96;  // 60 %
  EXPECT_EQ(Decide(c), KeyframeReason::kNone);

  c = Steady();
  c.translation_m = 0.25;  // 12.5 % of the 2 m depth
  EXPECT_EQ(Decide(c), KeyframeReason::kTranslation);
  c.median_depth_m = 10.0;  // the same translation is small against a far scene
  EXPECT_EQ(Decide(c), KeyframeReason::kNone);

  c = Steady();
  c.median_parallax_px = 41.0;
  EXPECT_EQ(Decide(c), KeyframeReason::kParallax);

  c = Steady();
  c.seconds_since_keyframe = 2.0;
  EXPECT_EQ(Decide(c), KeyframeReason::kTime);
}

TEST_F(KeyframeSelectorTest, NothingBeforeTheMinimumInterval) {
  KeyframeCriteria c = Steady();
  c.tracked_features = 10;
  c.translation_m = 1.0;
  c.seconds_since_keyframe = 0.05;
  EXPECT_EQ(Decide(c), KeyframeReason::kNone);
}

TEST_F(KeyframeSelectorTest, SceneChangeOutranksTime) {
  KeyframeCriteria c = Steady();
  c.seconds_since_keyframe = 5.0;
  c.translation_m = 0.5;
  EXPECT_EQ(Decide(c), KeyframeReason::kTranslation);
  EXPECT_STREQ(KeyframeReasonName(Decide(c)), "translation");
}

}  // namespace
}  // namespace perch::frontend
