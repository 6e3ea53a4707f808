#include "frontend/visual/sparse_image_alignment.h"

#include <gtest/gtest.h>

#include <opencv2/features2d.hpp>
#include <random>

#include "core/lie.h"
#include "tests/frontend/synthetic_scene.h"

namespace perch::frontend {
namespace {

class SparseImageAlignmentTest : public ::testing::Test {
 protected:
  SparseImageAlignmentTest() : camera_(test::TestCamera()), plane_(test::SharedTexture(), 0.004) {
    T_world_ref_ = test::LookDown(0.0, 0.0, 2.0);
    const Eigen::Vector3d phi(0.012, -0.02, 0.015);  // about 1.5 deg
    T_ref_cur_ = core::SE3d(core::ExpSO3(phi), Eigen::Vector3d(0.03, -0.02, 0.015));
    ref_ = BuildPyramid(plane_.Render(camera_, T_world_ref_), 5);
    cur_ = BuildPyramid(plane_.Render(camera_, T_world_ref_ * T_ref_cur_), 5);
    std::vector<cv::KeyPoint> corners;
    cv::FAST(ref_[0], corners, 20, true);
    cv::KeyPointsFilter::retainBest(corners, 200);
    for (const cv::KeyPoint& corner : corners) {
      const Eigen::Vector2d uv(corner.pt.x, corner.pt.y);
      if (!camera_.IsInImage(uv, 20.0)) continue;
      p_ref_.push_back(test::TexturedPlane::PointOnPlane(camera_, T_world_ref_, uv));
    }
  }

  // Translation [m] and rotation [deg] errors of an estimate of T_cur_ref.
  void ExpectNear(const core::SE3d& T_cur_ref, double max_translation_m, double max_angle_deg) {
    const core::SE3d error = T_cur_ref * T_ref_cur_;
    EXPECT_LT(error.translation().norm(), max_translation_m);
    EXPECT_LT(core::LogSO3(error.quaternion()).norm() * 180.0 / M_PI, max_angle_deg);
  }

  StereoCamera camera_;
  test::TexturedPlane plane_;
  core::SE3d T_world_ref_;
  core::SE3d T_ref_cur_;
  ImagePyramid ref_;
  ImagePyramid cur_;
  std::vector<Eigen::Vector3d> p_ref_;
};

TEST_F(SparseImageAlignmentTest, RecoversMotionFromIdentity) {
  ASSERT_GT(p_ref_.size(), 100u);
  const SparseImageAlignment alignment(SparseAlignmentConfig{}, camera_);
  core::SE3d T_cur_ref;  // identity: the true motion moves points by about 15 px
  const SparseAlignmentResult result = alignment.Align(ref_, cur_, p_ref_, &T_cur_ref);
  EXPECT_TRUE(result.converged);
  EXPECT_EQ(result.num_points, static_cast<int>(p_ref_.size()));
  EXPECT_LT(result.mean_abs_residual, 5.0);
  ExpectNear(T_cur_ref, 0.003, 0.05);
}

TEST_F(SparseImageAlignmentTest, RecoversMotionWithRotationPriorAndAFewPixelsOff) {
  const SparseImageAlignment alignment(SparseAlignmentConfig{}, camera_);
  // The gyro gives the rotation; the translation guess is off by 3 cm (about 7 px).
  core::SE3d T_cur_ref(T_ref_cur_.quaternion().conjugate(), Eigen::Vector3d::Zero());
  const SparseAlignmentResult result = alignment.Align(ref_, cur_, p_ref_, &T_cur_ref);
  EXPECT_TRUE(result.converged);
  ExpectNear(T_cur_ref, 0.003, 0.05);
}

TEST_F(SparseImageAlignmentTest, RobustToPointsWithWrongDepth) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> factor(0.5, 0.8);
  std::vector<Eigen::Vector3d> corrupted = p_ref_;
  for (size_t i = 0; i < corrupted.size(); i += 5) corrupted[i] *= factor(rng);  // 20 %
  const SparseImageAlignment alignment(SparseAlignmentConfig{}, camera_);
  core::SE3d T_cur_ref(T_ref_cur_.quaternion().conjugate(), Eigen::Vector3d::Zero());
  EXPECT_TRUE(alignment.Align(ref_, cur_, corrupted, &T_cur_ref).converged);
  ExpectNear(T_cur_ref, 0.006, 0.1);
}

TEST_F(SparseImageAlignmentTest, HuberLossAlsoConverges) {
  SparseAlignmentConfig config;
  config.robust = {RobustLoss::kHuber, 1.345};
  const SparseImageAlignment alignment(config, camera_);
  core::SE3d T_cur_ref;
  EXPECT_TRUE(alignment.Align(ref_, cur_, p_ref_, &T_cur_ref).converged);
  ExpectNear(T_cur_ref, 0.003, 0.05);
}

TEST_F(SparseImageAlignmentTest, FailsWithTooFewPoints) {
  const SparseImageAlignment alignment(SparseAlignmentConfig{}, camera_);
  const std::vector<Eigen::Vector3d> few(p_ref_.begin(), p_ref_.begin() + 5);
  core::SE3d T_cur_ref;
  EXPECT_FALSE(alignment.Align(ref_, cur_, few, &T_cur_ref).converged);
}

}  // namespace
}  // namespace perch::frontend
