#include "frontend/visual/stereo_matcher.h"

#include <gtest/gtest.h>

#include <opencv2/features2d.hpp>

#include "core/lie.h"
#include "tests/frontend/synthetic_scene.h"

namespace perch::frontend {
namespace {

class StereoMatcherTest : public ::testing::Test {
 protected:
  StereoMatcherTest() : camera_(test::TestCamera()), plane_(test::SharedTexture(), 0.004) {
    // Tilted view: disparities from about 20 to 35 px across the image.
    T_world_cam_ =
        test::LookDown(0.0, 0.0, 1.8) *
        core::SE3d(core::ExpSO3(Eigen::Vector3d(0.25, 0.1, 0.0)), Eigen::Vector3d::Zero());
    left_ = BuildPyramid(plane_.Render(camera_, T_world_cam_), 4);
    right_ = BuildPyramid(plane_.Render(camera_, T_world_cam_, camera_.baseline_m()), 4);
    std::vector<cv::KeyPoint> keypoints;
    cv::FAST(left_[0], keypoints, 20, true);
    cv::KeyPointsFilter::retainBest(keypoints, 300);
    for (const cv::KeyPoint& k : keypoints) {
      const Eigen::Vector2d uv(k.pt.x, k.pt.y);
      if (camera_.IsInImage(uv, 15.0)) corners_.push_back(uv);
    }
  }

  double TrueDisparity(const Eigen::Vector2d& uv) const {
    return camera_.DisparityFromDepth(
        test::TexturedPlane::PointOnPlane(camera_, T_world_cam_, uv).z());
  }

  StereoCamera camera_;
  test::TexturedPlane plane_;
  core::SE3d T_world_cam_;
  ImagePyramid left_, right_;
  std::vector<Eigen::Vector2d> corners_;
};

TEST_F(StereoMatcherTest, RecoversKnownDisparitiesToSubpixel) {
  const StereoMatcher matcher(StereoMatchingConfig{}, camera_);
  ASSERT_GT(corners_.size(), 200u);
  int matched = 0;
  double max_error = 0.0;
  for (const Eigen::Vector2d& uv : corners_) {
    StereoMatch match;
    if (!matcher.Match(left_, right_, uv, 0, &match)) continue;
    ++matched;
    max_error = std::max(max_error, std::abs(match.disparity_px - TrueDisparity(uv)));
  }
  // Features near the left edge have no partner in the right image.
  EXPECT_GT(matched, 0.8 * corners_.size());
  EXPECT_LT(max_error, 0.15);
}

TEST_F(StereoMatcherTest, MatchNearAPrediction) {
  const StereoMatcher matcher(StereoMatchingConfig{}, camera_);
  int matched = 0;
  for (const Eigen::Vector2d& uv : corners_) {
    StereoMatch match;
    if (!matcher.MatchNear(left_, right_, uv, TrueDisparity(uv) + 1.7, 0, &match)) continue;
    ++matched;
    EXPECT_NEAR(match.disparity_px, TrueDisparity(uv), 0.15);
  }
  EXPECT_GT(matched, 0.8 * corners_.size());
}

TEST_F(StereoMatcherTest, MatchesCoarseFeaturesAtTheirLevel) {
  const StereoMatcher matcher(StereoMatchingConfig{}, camera_);
  std::vector<cv::KeyPoint> keypoints;
  cv::FAST(left_[2], keypoints, 20, true);
  int matched = 0, tried = 0;
  for (const cv::KeyPoint& k : keypoints) {
    const Eigen::Vector2d uv = FromLevel(Eigen::Vector2d(k.pt.x, k.pt.y), 2);
    if (!camera_.IsInImage(uv, 40.0)) continue;
    ++tried;
    StereoMatch match;
    if (!matcher.Match(left_, right_, uv, 2, &match)) continue;
    ++matched;
    EXPECT_EQ(match.level, 2);
    EXPECT_NEAR(match.disparity_px, TrueDisparity(uv), 1.0);  // 0.25 px at level 2
  }
  ASSERT_GT(tried, 10);
  EXPECT_GT(matched, 0.7 * tried);
}

TEST_F(StereoMatcherTest, RejectsUnrelatedImages) {
  const StereoMatcher matcher(StereoMatchingConfig{}, camera_);
  const ImagePyramid other =
      BuildPyramid(plane_.Render(camera_, test::LookDown(0.9, 0.6, 1.8), camera_.baseline_m()), 3);
  int matched = 0;
  for (const Eigen::Vector2d& uv : corners_) {
    StereoMatch match;
    matched += matcher.Match(left_, other, uv, 0, &match) ? 1 : 0;
  }
  EXPECT_LT(matched, 0.04 * corners_.size());
}

TEST_F(StereoMatcherTest, RejectsRepetitiveTexture) {
  // Vertical stripes with a 10 px period match at many disparities.
  cv::Mat stripes(120, 300, CV_8U);
  for (int y = 0; y < stripes.rows; ++y) {
    for (int x = 0; x < stripes.cols; ++x) {
      stripes.at<uint8_t>(y, x) = static_cast<uint8_t>(128 + 90 * std::sin(2 * M_PI * x / 10.0));
    }
  }
  const ImagePyramid pyramid = BuildPyramid(stripes, 3);
  const StereoCamera camera(300, 120, 450, 450, 150, 60, 0.11, core::SE3d());
  const StereoMatcher matcher(StereoMatchingConfig{}, camera);
  StereoMatch match;
  EXPECT_FALSE(matcher.Match(pyramid, pyramid, Eigen::Vector2d(200, 60), 0, &match));
}

TEST(StereoCameraTest, TriangulationAndItsCovariance) {
  const StereoCamera camera = test::TestCamera();
  const Eigen::Vector2d uv(500, 100);
  const Eigen::Vector3d p = camera.Triangulate(uv, 20.0);
  EXPECT_NEAR(p.z(), 450 * 0.11 / 20.0, 1e-12);
  EXPECT_TRUE(camera.Project(p).isApprox(uv));
  // Numeric Jacobian of Triangulate against the analytic covariance.
  const double h = 1e-6;
  Eigen::Matrix3d J;
  J.col(0) = (camera.Triangulate(uv + Eigen::Vector2d(h, 0), 20.0) - p) / h;
  J.col(1) = (camera.Triangulate(uv + Eigen::Vector2d(0, h), 20.0) - p) / h;
  J.col(2) = (camera.Triangulate(uv, 20.0 + h) - p) / h;
  const Eigen::Matrix3d expected =
      J * Eigen::Vector3d(0.25, 0.25, 0.09).asDiagonal() * J.transpose();
  EXPECT_TRUE(camera.TriangulationCovariance(uv, 20.0, 0.5, 0.3).isApprox(expected, 1e-4));
}

}  // namespace
}  // namespace perch::frontend
