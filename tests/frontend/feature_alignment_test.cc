#include <gtest/gtest.h>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/lie.h"
#include "frontend/visual/feature_aligner.h"
#include "frontend/visual/patch_alignment.h"
#include "tests/frontend/synthetic_scene.h"

namespace perch::frontend {
namespace {

constexpr int kPatch = 8;

std::vector<Eigen::Vector2d> Corners(const cv::Mat& image, int count, double border) {
  std::vector<cv::KeyPoint> keypoints;
  cv::FAST(image, keypoints, 25, true);
  cv::KeyPointsFilter::retainBest(keypoints, count * 3);
  std::vector<Eigen::Vector2d> corners;
  for (const cv::KeyPoint& k : keypoints) {
    const Eigen::Vector2d uv(k.pt.x, k.pt.y);
    if (uv.x() < border || uv.y() < border || uv.x() > image.cols - border ||
        uv.y() > image.rows - border) {
      continue;
    }
    corners.push_back(uv);
    if (static_cast<int>(corners.size()) == count) break;
  }
  return corners;
}

// cur(A u + t) = gain * ref(u) + bias.
struct AffinePair {
  cv::Mat ref, cur;
  Eigen::Matrix2d A;
  Eigen::Vector2d t;
};

AffinePair MakeAffinePair(double gain, double bias) {
  AffinePair pair;
  pair.ref = test::SharedTexture()(cv::Rect(100, 100, 400, 400)).clone();
  const double angle = 0.2;
  pair.A << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
  pair.A *= 1.1;
  pair.A(0, 1) += 0.05;
  pair.t = Eigen::Vector2d(12.3, -20.6);
  const cv::Mat M = (cv::Mat_<double>(2, 3) << pair.A(0, 0), pair.A(0, 1), pair.t.x(), pair.A(1, 0),
                     pair.A(1, 1), pair.t.y());
  cv::Mat warped;
  cv::warpAffine(pair.ref, warped, M, pair.ref.size(), cv::INTER_LINEAR);
  warped.convertTo(pair.cur, CV_8U, gain, bias);
  return pair;
}

TEST(PatchAlignmentTest, Align2DRecoversAffineWarpWithGainAndBiasToSubpixel) {
  const AffinePair pair = MakeAffinePair(0.85, 20.0);
  const std::vector<Eigen::Vector2d> corners = Corners(pair.ref, 30, 60.0);
  ASSERT_EQ(corners.size(), 30u);
  int converged = 0;
  for (const Eigen::Vector2d& uv_ref : corners) {
    std::vector<float> patch;
    ASSERT_TRUE(WarpPatch(pair.A, pair.ref, uv_ref, 0, kPatch + 2, &patch));
    const Eigen::Vector2d truth = pair.A * uv_ref + pair.t;
    Eigen::Vector2d uv = truth + Eigen::Vector2d(1.6, -1.3);
    const PatchAlignmentResult result = AlignPatch2D(pair.cur, patch, kPatch, {20, 0.01}, &uv);
    if (!result.converged) continue;
    ++converged;
    EXPECT_LT((uv - truth).norm(), 0.1) << uv_ref.transpose();
    EXPECT_NEAR(result.gain, 0.85, 0.1);
  }
  EXPECT_GE(converged, 27);
}

TEST(PatchAlignmentTest, Align1DMovesOnlyAlongTheDirection) {
  // A smooth vertical edge: intensity depends on x only.
  cv::Mat image(60, 60, CV_8U);
  for (int y = 0; y < 60; ++y) {
    for (int x = 0; x < 60; ++x)
      image.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(128 + 100 * std::tanh((x - 30.3) / 2.0));
  }
  // The template is the edge at x = 30.3 sampled around (30.3, 30).
  std::vector<float> patch((kPatch + 2) * (kPatch + 2));
  for (int y = 0; y < kPatch + 2; ++y) {
    for (int x = 0; x < kPatch + 2; ++x) {
      patch[y * (kPatch + 2) + x] = static_cast<float>(128 + 100 * std::tanh((x - 4.5) / 2.0));
    }
  }
  Eigen::Vector2d uv(32.0, 31.0);
  const PatchAlignmentResult result =
      AlignPatch1D(image, patch, kPatch, Eigen::Vector2d::UnitX(), {20, 0.01}, &uv);
  ASSERT_TRUE(result.converged);
  EXPECT_NEAR(uv.x(), 30.3, 0.05);
  EXPECT_DOUBLE_EQ(uv.y(), 31.0);
}

TEST(PatchAlignmentTest, FailsOnAFlatImage) {
  const cv::Mat flat(50, 50, CV_8U, cv::Scalar(100));
  const std::vector<float> patch((kPatch + 2) * (kPatch + 2), 100.0f);
  Eigen::Vector2d uv(25, 25);
  EXPECT_FALSE(AlignPatch2D(flat, patch, kPatch, {}, &uv).converged);
}

TEST(PatchAlignmentTest, SearchLevelFollowsTheScale) {
  EXPECT_EQ(SearchLevel(Eigen::Matrix2d::Identity(), 4), 0);
  EXPECT_EQ(SearchLevel(2.0 * Eigen::Matrix2d::Identity(), 4), 1);
  EXPECT_EQ(SearchLevel(4.0 * Eigen::Matrix2d::Identity(), 4), 2);
  EXPECT_EQ(SearchLevel(16.0 * Eigen::Matrix2d::Identity(), 3), 3);
}

class FeatureAlignerTest : public ::testing::Test {
 protected:
  FeatureAlignerTest() : camera_(test::TestCamera()), plane_(test::SharedTexture(), 0.004) {
    T_world_ref_ = test::LookDown(0.0, 0.0, 2.0);
    T_ref_cur_ =
        core::SE3d(core::ExpSO3(Eigen::Vector3d(0.05, -0.03, 0.2)), Eigen::Vector3d(0.2, 0.1, 0.3));
    ref_ = BuildPyramid(plane_.Render(camera_, T_world_ref_), 5);
    cur_ = BuildPyramid(plane_.Render(camera_, T_world_ref_ * T_ref_cur_), 5);
  }

  StereoCamera camera_;
  test::TexturedPlane plane_;
  core::SE3d T_world_ref_, T_ref_cur_;
  ImagePyramid ref_, cur_;
};

TEST_F(FeatureAlignerTest, RefinesPredictionsUnderPerspectiveMotion) {
  const FeatureAligner aligner(FeatureAlignmentConfig{}, camera_);
  const core::SE3d T_cur_ref = T_ref_cur_.inverse();
  int tried = 0, aligned_count = 0;
  for (int level = 0; level < 2; ++level) {
    for (const Eigen::Vector2d& corner : Corners(ref_[level], 25, 30.0)) {
      Feature feature;
      feature.uv_px = FromLevel(corner, level);
      feature.level = level;
      const Eigen::Vector3d p_ref =
          test::TexturedPlane::PointOnPlane(camera_, T_world_ref_, feature.uv_px);
      const Eigen::Vector3d p_cur = T_cur_ref * p_ref;
      const Eigen::Vector2d truth = camera_.Project(p_cur);
      if (!camera_.IsInImage(truth, 30.0)) continue;
      ++tried;
      AlignedFeature aligned;
      if (!aligner.Align(ref_, feature, p_ref, T_cur_ref, cur_, truth + Eigen::Vector2d(2.0, -1.5),
                         &aligned)) {
        continue;
      }
      ++aligned_count;
      EXPECT_LT((aligned.uv_px - truth).norm(), 0.15 * (1 << aligned.level)) << level;
    }
  }
  ASSERT_GT(tried, 30);
  EXPECT_GE(aligned_count, 0.9 * tried);
}

TEST_F(FeatureAlignerTest, RejectsPredictionsFarFromTheMatch) {
  FeatureAlignmentConfig config;
  config.max_displacement_px = 1.0;
  const FeatureAligner aligner(config, camera_);
  const core::SE3d T_cur_ref = T_ref_cur_.inverse();
  const Eigen::Vector2d corner = Corners(ref_[0], 1, 60.0).front();
  Feature feature;
  feature.uv_px = corner;
  const Eigen::Vector3d p_ref = test::TexturedPlane::PointOnPlane(camera_, T_world_ref_, corner);
  const Eigen::Vector2d truth = camera_.Project(T_cur_ref * p_ref);
  AlignedFeature aligned;
  EXPECT_FALSE(aligner.Align(ref_, feature, p_ref, T_cur_ref, cur_,
                             truth + Eigen::Vector2d(2.5, 0.0), &aligned));
}

}  // namespace
}  // namespace perch::frontend
