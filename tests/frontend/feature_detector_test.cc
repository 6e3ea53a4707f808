#include "frontend/visual/feature_detector.h"

#include <gtest/gtest.h>

#include <set>

#include "tests/frontend/synthetic_scene.h"

namespace perch::frontend {
namespace {

class FeatureDetectorTest : public ::testing::Test {
 protected:
  FeatureDetectorTest() : camera_(test::TestCamera()) {
    const test::TexturedPlane plane(test::SharedTexture(), 0.004);
    pyramid_ = BuildPyramid(plane.Render(camera_, test::LookDown(0, 0, 2.0)), 4);
  }

  StereoCamera camera_;
  ImagePyramid pyramid_;
};

TEST_F(FeatureDetectorTest, AtMostOneFeaturePerCellInsideTheBorder) {
  DetectorConfig config;
  config.max_features = 1000;
  const FeatureDetector detector(config, camera_.width(), camera_.height());
  const std::vector<Feature> features = detector.Detect(pyramid_, {});
  EXPECT_GT(features.size(), 0.7 * detector.num_cells());
  std::set<int> cells;
  for (const Feature& feature : features) {
    EXPECT_TRUE(cells.insert(detector.CellIndex(feature.uv_px)).second);
    EXPECT_TRUE(camera_.IsInImage(feature.uv_px, config.border_px));
    EXPECT_LT(feature.level, config.levels);
  }
}

TEST_F(FeatureDetectorTest, SkipsOccupiedCellsAndKeepsTheStrongest) {
  DetectorConfig config;
  config.max_features = 50;
  const FeatureDetector detector(config, camera_.width(), camera_.height());
  const std::vector<Eigen::Vector2d> occupied = {{100, 100}, {400, 300}};
  const std::vector<Feature> features = detector.Detect(pyramid_, occupied);
  ASSERT_EQ(features.size(), 50u);
  for (const Feature& feature : features) {
    EXPECT_NE(detector.CellIndex(feature.uv_px), detector.CellIndex(occupied[0]));
    EXPECT_NE(detector.CellIndex(feature.uv_px), detector.CellIndex(occupied[1]));
  }
  for (size_t i = 1; i < features.size(); ++i) {
    if (features[i].type == features[i - 1].type) {
      EXPECT_LE(features[i].score, features[i - 1].score);
    }
  }
}

TEST(FeatureDetectorEdgeletTest, FindsEdgeletsWhereThereAreNoCorners) {
  // A smooth horizontal ramp edge: no FAST corners, one strong gradient along x.
  cv::Mat image(240, 320, CV_8U);
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      image.at<uint8_t>(y, x) =
          cv::saturate_cast<uint8_t>(128 + 100 * std::tanh((x - 160.0) / 6.0));
    }
  }
  DetectorConfig config;
  const FeatureDetector detector(config, image.cols, image.rows);
  const std::vector<Feature> features = detector.Detect(BuildPyramid(image, 3), {});
  ASSERT_FALSE(features.empty());
  for (const Feature& feature : features) {
    EXPECT_EQ(feature.type, FeatureType::kEdgelet);
    EXPECT_NEAR(feature.uv_px.x(), 160.0, 2.0);
    EXPECT_NEAR(feature.grad_dir.x(), 1.0, 1e-6);
  }
  config.edgelets = false;
  EXPECT_TRUE(
      FeatureDetector(config, image.cols, image.rows).Detect(BuildPyramid(image, 3), {}).empty());
}

}  // namespace
}  // namespace perch::frontend
