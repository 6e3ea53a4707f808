#include "frontend/visual/relocalizer.h"

#include <gtest/gtest.h>

#include <opencv2/features2d.hpp>
#include <random>

#include "core/lie.h"
#include "frontend/visual/absolute_pose_ransac.h"
#include "tests/frontend/synthetic_scene.h"

namespace perch::frontend {
namespace {

double AngleDeg(const core::SE3d& a, const core::SE3d& b) {
  return core::AngleBetween(a.quaternion(), b.quaternion()) * 180.0 / M_PI;
}

class AbsolutePoseRansacTest : public ::testing::TestWithParam<AbsolutePoseAlgorithm> {};

TEST_P(AbsolutePoseRansacTest, RecoversThePoseDespiteOutliers) {
  const core::SE3d T_world_cam(core::ExpSO3(Eigen::Vector3d(0.3, -0.2, 1.0)),
                               Eigen::Vector3d(1.0, 2.0, -0.5));
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> xy(-1.0, 1.0);
  std::uniform_real_distribution<double> depth(2.0, 8.0);
  std::normal_distribution<double> noise(0.0, 0.5 / 450.0);  // half a pixel
  std::vector<Eigen::Vector3d> bearings, points;
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d p_cam = Eigen::Vector3d(xy(rng), xy(rng), 1.0) * depth(rng);
    points.push_back(T_world_cam * p_cam);
    Eigen::Vector3d ray = p_cam / p_cam.z() + Eigen::Vector3d(noise(rng), noise(rng), 0.0);
    if (i % 3 == 0) ray = Eigen::Vector3d(xy(rng), xy(rng), 1.0);  // a third are outliers
    bearings.push_back(ray.normalized());
  }
  const AbsolutePoseResult result =
      SolveAbsolutePoseRansac(bearings, points, GetParam(), 2.0, 450.0, 500);
  ASSERT_TRUE(result.ok);
  EXPECT_LT((result.T_world_cam.translation() - T_world_cam.translation()).norm(), 0.03);
  EXPECT_LT(AngleDeg(result.T_world_cam, T_world_cam), 0.3);
  EXPECT_GE(result.inliers.size(), 60u);
  for (const int i : result.inliers) EXPECT_NE(i % 3, 0) << i;
}

TEST_P(AbsolutePoseRansacTest, TooFewCorrespondences) {
  const std::vector<Eigen::Vector3d> three(3, Eigen::Vector3d::UnitZ());
  EXPECT_FALSE(SolveAbsolutePoseRansac(three, three, GetParam(), 2.0, 450.0, 100).ok);
}

INSTANTIATE_TEST_SUITE_P(Solvers, AbsolutePoseRansacTest,
                         ::testing::Values(AbsolutePoseAlgorithm::kKneip,
                                           AbsolutePoseAlgorithm::kEpnp));

// A map of one keyframe over the textured plane, and a view from elsewhere.
class RelocalizerTest : public ::testing::Test {
 protected:
  RelocalizerTest() : camera_(test::TestCamera()), plane_(test::SharedTexture(), 0.004) {
    Keyframe keyframe;
    keyframe.id = 1;
    keyframe.T_world_cam = test::LookDown(0.0, 0.0, 2.0);
    keyframe.pyramid = BuildPyramid(plane_.Render(camera_, keyframe.T_world_cam), 3);
    std::vector<cv::KeyPoint> corners;
    cv::FAST(keyframe.pyramid[0], corners, 20, true);
    cv::KeyPointsFilter::retainBest(corners, 300);
    Keyframe& added = map_.AddKeyframe(keyframe);
    uint64_t id = 100;
    for (const cv::KeyPoint& corner : corners) {
      Landmark landmark;
      landmark.id = id++;
      landmark.anchor_keyframe_id = added.id;
      const Eigen::Vector2d uv(corner.pt.x, corner.pt.y);
      const Eigen::Vector3d p_cam =
          test::TexturedPlane::PointOnPlane(camera_, added.T_world_cam, uv);
      landmark.bearing_anchor = p_cam.normalized();
      landmark.seed.mu = 1.0 / p_cam.norm();
      landmark.seed.sigma2 = 1e-4;
      map_.AddLandmark(landmark);
      TrackedFeature feature;
      feature.landmark_id = landmark.id;
      feature.feature.uv_px = uv;
      map_.AddObservation(added.id, feature);
    }
  }

  StereoCamera camera_;
  test::TexturedPlane plane_;
  LocalMap map_;
};

TEST_F(RelocalizerTest, RelocalizesAfterAJump) {
  const core::SE3d T_world_cam =
      test::LookDown(0.25, -0.15, 1.8) *
      core::SE3d(core::ExpSO3(Eigen::Vector3d(0.05, -0.04, 0.5)), Eigen::Vector3d::Zero());
  const ImagePyramid cur = BuildPyramid(plane_.Render(camera_, T_world_cam), 3);
  const Relocalizer relocalizer(VisualFrontendConfig{}, camera_);
  const RelocalizationResult result = relocalizer.Relocalize(cur, map_);
  ASSERT_TRUE(result.ok);
  EXPECT_EQ(result.keyframe_id, 1u);
  EXPECT_GT(result.inliers, 50);
  EXPECT_LT((result.T_world_cam.translation() - T_world_cam.translation()).norm(), 0.01);
  EXPECT_LT(AngleDeg(result.T_world_cam, T_world_cam), 0.2);
}

TEST_F(RelocalizerTest, FailsOnAnotherPlace) {
  const ImagePyramid elsewhere = BuildPyramid(test::TexturedPlane(test::MakeTexture(512, 99), 0.004)
                                                  .Render(camera_, test::LookDown(0, 0, 1.0)),
                                              3);
  const Relocalizer relocalizer(VisualFrontendConfig{}, camera_);
  EXPECT_FALSE(relocalizer.Relocalize(elsewhere, map_).ok);
}

}  // namespace
}  // namespace perch::frontend
