#include "frontend/visual/local_map.h"

#include <gtest/gtest.h>

#include "frontend/visual/map_maintenance.h"
#include "tests/frontend/synthetic_scene.h"

namespace perch::frontend {
namespace {

Keyframe MakeKeyframe(uint64_t id, double x_m) {
  Keyframe keyframe;
  keyframe.id = id;
  keyframe.t_ns = static_cast<int64_t>(id) * 100;
  keyframe.T_world_cam = test::LookDown(x_m, 0.0, 2.0);
  return keyframe;
}

// A landmark at p_world anchored in `anchor`, observed by the keyframes `observers`.
void AddLandmark(LocalMap* map, uint64_t id, const Eigen::Vector3d& p_world, uint64_t anchor,
                 const std::vector<uint64_t>& observers) {
  Landmark landmark;
  landmark.id = id;
  landmark.anchor_keyframe_id = anchor;
  const Eigen::Vector3d p_anchor = map->FindKeyframe(anchor)->T_world_cam.inverse() * p_world;
  landmark.bearing_anchor = p_anchor.normalized();
  landmark.seed.mu = 1.0 / p_anchor.norm();
  landmark.seed.sigma2 = 1e-4;
  landmark.seed.range = 2.5;
  landmark.seed.a = DepthFilterConfig{}.prior_inlier_a;
  landmark.seed.b = DepthFilterConfig{}.prior_outlier_b;
  map->AddLandmark(landmark);
  for (const uint64_t keyframe : observers) {
    TrackedFeature feature;
    feature.landmark_id = id;
    map->AddObservation(keyframe, feature);
  }
}

TEST(LocalMapTest, RemovingTheOldestKeyframeReanchorsAndDropsOrphans) {
  LocalMap map;
  map.AddKeyframe(MakeKeyframe(1, 0.0));
  map.AddKeyframe(MakeKeyframe(2, 0.3));
  const Eigen::Vector3d p_shared(0.1, 0.2, 0.0), p_orphan(-0.2, 0.1, 0.0);
  AddLandmark(&map, 10, p_shared, 1, {1, 2});
  AddLandmark(&map, 11, p_orphan, 1, {1});
  EXPECT_TRUE(map.FindLandmark(10)->p_world.isApprox(p_shared, 1e-12));
  map.RemoveOldestKeyframe();
  EXPECT_EQ(map.keyframes().size(), 1u);
  EXPECT_EQ(map.FindLandmark(11), nullptr);
  const Landmark* shared = map.FindLandmark(10);
  ASSERT_NE(shared, nullptr);
  EXPECT_EQ(shared->anchor_keyframe_id, 2u);
  EXPECT_TRUE(shared->p_world.isApprox(p_shared, 1e-12));
  Landmark copy = *shared;
  map.UpdatePosition(&copy);  // the seed in the new anchor gives the same point
  EXPECT_TRUE(copy.p_world.isApprox(p_shared, 1e-12));
}

TEST(LocalMapTest, RemoveLandmarkClearsItsKeyframeFeatures) {
  LocalMap map;
  map.AddKeyframe(MakeKeyframe(1, 0.0));
  AddLandmark(&map, 10, Eigen::Vector3d(0, 0, 0), 1, {1});
  AddLandmark(&map, 11, Eigen::Vector3d(0.1, 0, 0), 1, {1});
  map.RemoveLandmark(10);
  ASSERT_EQ(map.keyframes().front().features.size(), 1u);
  EXPECT_EQ(map.keyframes().front().features.front().landmark_id, 11u);
  map.Clear();
  EXPECT_TRUE(map.keyframes().empty());
  EXPECT_TRUE(map.landmarks().empty());
}

TEST(LocalMapTest, SetPositionKeepsTheRelativeUncertainty) {
  LocalMap map;
  map.AddKeyframe(MakeKeyframe(1, 0.0));
  AddLandmark(&map, 10, Eigen::Vector3d(0, 0, 0), 1, {1});  // 2 m below the camera
  Landmark* landmark = map.FindLandmark(10);
  ASSERT_TRUE(map.SetPosition(Eigen::Vector3d(0, 0, 1.0), landmark));  // now 1 m
  EXPECT_NEAR(landmark->seed.mu, 1.0, 1e-12);
  EXPECT_NEAR(landmark->seed.sigma2, 4e-4, 1e-12);
  EXPECT_FALSE(map.SetPosition(Eigen::Vector3d(0, 0, 3.0), landmark));  // behind the camera
}

TEST(MapMaintenanceTest, DepthFilterPullsAWrongDepthToTheTruth) {
  const StereoCamera camera = test::TestCamera();
  LocalMap map;
  map.AddKeyframe(MakeKeyframe(1, 0.0));
  const Eigen::Vector3d truth(0.2, -0.1, 0.0);
  AddLandmark(&map, 10, truth, 1, {1});
  Landmark* landmark = map.FindLandmark(10);
  landmark->seed.mu *= 0.95;  // 5 % too far
  landmark->seed.sigma2 = std::pow(0.1 * landmark->seed.mu, 2);
  for (int i = 1; i <= 10; ++i) {
    Frame frame;
    frame.T_world_cam = test::LookDown(0.05 * i, 0.02 * i, 2.0);
    TrackedFeature tracked;
    tracked.landmark_id = 10;
    tracked.feature.uv_px = camera.Project(frame.T_world_cam.inverse() * truth);
    frame.features.push_back(tracked);
    UpdateDepthFilters(camera, DepthFilterConfig{}, frame, &map);
  }
  EXPECT_GE(landmark->seed.updates, 8);  // the first frames have too little parallax
  EXPECT_LT((landmark->p_world - truth).norm(), 0.01);
  EXPECT_GT(landmark->seed.InlierRatio(), 0.5);
  EXPECT_EQ(CullLandmarks(TrackingConfig{}, DepthFilterConfig{}, &map), 0);
}

TEST(MapMaintenanceTest, CullsInconsistentAndFailingLandmarks) {
  const StereoCamera camera = test::TestCamera();
  LocalMap map;
  map.AddKeyframe(MakeKeyframe(1, 0.0));
  AddLandmark(&map, 10, Eigen::Vector3d(0.2, -0.1, 0.0), 1, {1});
  AddLandmark(&map, 11, Eigen::Vector3d(-0.2, 0.1, 0.0), 1, {1});
  // Landmark 10 is seen where no single depth explains the views (a moving object): each
  // frame sees a different point of the anchor ray.
  const Keyframe& anchor = map.keyframes().front();
  const Eigen::Vector3d ray =
      anchor.T_world_cam.rotationMatrix() * map.FindLandmark(10)->bearing_anchor;
  const double distances[] = {0.6, 6.0, 1.0, 9.0, 0.8, 4.0, 0.7, 7.0, 1.2, 5.0};
  for (int i = 1; i <= 10; ++i) {
    Frame frame;
    frame.T_world_cam = test::LookDown(0.05 * i, 0.0, 2.0);
    TrackedFeature tracked;
    tracked.landmark_id = 10;
    const Eigen::Vector3d seen = anchor.T_world_cam.translation() + distances[i - 1] * ray;
    tracked.feature.uv_px = camera.Project(frame.T_world_cam.inverse() * seen);
    frame.features.push_back(tracked);
    UpdateDepthFilters(camera, DepthFilterConfig{}, frame, &map);
  }
  map.FindLandmark(11)->consecutive_failures = TrackingConfig{}.max_failed_alignments;
  EXPECT_EQ(CullLandmarks(TrackingConfig{}, DepthFilterConfig{}, &map), 2);
  EXPECT_TRUE(map.landmarks().empty());
}

}  // namespace
}  // namespace perch::frontend
