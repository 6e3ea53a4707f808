#include "tools/keyframe_leveling.h"

#include <gtest/gtest.h>

#include <cmath>

namespace perch::tools {
namespace {

constexpr int64_t kStepNs = 1'000'000'000;

core::SE3d Along(int k) { return core::SE3d(Eigen::Quaterniond::Identity(), {2.0 * k, 0, 5}); }

// Keyframes 0..5 along x; keyframe k left the window with keyframe k+1 as anchor. After
// keyframe 2 left, the window turned its world by `tilt` about the pivot (keyframe 0):
// keyframes 3.. are final in the turned world, keyframe 3 was anchored before the turn.
struct Flight {
  std::map<int64_t, core::SE3d> poses;
  std::map<int64_t, LevelingAnchor> anchors;
};

Flight MakeFlight(const core::SE3d& turn) {
  Flight f;
  for (int k = 0; k < 6; ++k) f.poses[k * kStepNs] = k >= 3 ? turn * Along(k) : Along(k);
  for (int k = 0; k < 5; ++k) {
    f.anchors[k * kStepNs] = {(k + 1) * kStepNs, k >= 3 ? turn * Along(k + 1) : Along(k + 1)};
  }
  return f;
}

TEST(KeyframeLevelingTest, PastKeyframesTurnWithTheTiltTheWindowLearnedAfterThem) {
  const Eigen::Vector3d pivot = Along(0).translation();
  const Eigen::Quaterniond tilt(Eigen::AngleAxisd(0.004, Eigen::Vector3d::UnitY()));
  const core::SE3d turn(tilt, pivot - tilt * pivot);
  const Flight f = MakeFlight(turn);
  const std::map<int64_t, core::SE3d> leveling = LevelingCorrections(f.poses, f.anchors, pivot);
  ASSERT_EQ(leveling.size(), 6u);
  for (int k = 0; k < 6; ++k) {
    // Every keyframe ends in the turned world: the past is turned like the window.
    const core::SE3d leveled = leveling.at(k * kStepNs) * f.poses.at(k * kStepNs);
    const core::SE3d expected = turn * Along(k);
    EXPECT_LT((leveled.translation() - expected.translation()).norm(), 1e-9) << k;
    EXPECT_LT(leveled.quaternion().angularDistance(expected.quaternion()), 1e-9) << k;
  }
}

// A heading change (a loop closure's correction) is not propagated to the past.
TEST(KeyframeLevelingTest, HeadingAndPositionChangesStayWithTheWindow) {
  const Eigen::Quaterniond yaw(Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitZ()));
  const Flight f = MakeFlight(core::SE3d(yaw, {0.3, -0.2, 0.1}));
  const std::map<int64_t, core::SE3d> leveling =
      LevelingCorrections(f.poses, f.anchors, Along(0).translation());
  for (const auto& [t_ns, correction] : leveling) {
    EXPECT_LT(correction.quaternion().angularDistance(Eigen::Quaterniond::Identity()), 1e-12);
    EXPECT_LT(correction.translation().norm(), 1e-12);
  }
}

TEST(KeyframeLevelingTest, KeyframesWithoutAnchorTakeTheNewerCorrection) {
  const Eigen::Vector3d pivot = Along(0).translation();
  const Eigen::Quaterniond tilt(Eigen::AngleAxisd(0.004, Eigen::Vector3d::UnitX()));
  Flight f = MakeFlight(core::SE3d(tilt, pivot - tilt * pivot));
  f.anchors.erase(0);
  const std::map<int64_t, core::SE3d> leveling = LevelingCorrections(f.poses, f.anchors, pivot);
  EXPECT_LT(leveling.at(0).quaternion().angularDistance(leveling.at(kStepNs).quaternion()), 1e-12);
  EXPECT_GT(leveling.at(0).quaternion().angularDistance(Eigen::Quaterniond::Identity()), 0.003);
}

}  // namespace
}  // namespace perch::tools
