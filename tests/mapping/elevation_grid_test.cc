#include "mapping/elevation_grid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/config.h"
#include "tests/support/test_data.h"

namespace perch::mapping {
namespace {

ElevationGridConfig Config(double cell, double size_x, double size_y, double cx, double cy) {
  ElevationGridConfig config;
  config.cell_size_m = cell;
  config.size_x_m = size_x;
  config.size_y_m = size_y;
  config.center_x_m = cx;
  config.center_y_m = cy;
  config.Validate();
  return config;
}

TEST(ElevationGridTest, CellsCentredOnTheGridAroundTheCentre) {
  const ElevationGrid grid(Config(0.5, 2.0, 1.0, 10.0, -3.0));
  EXPECT_EQ(grid.num_x(), 4);
  EXPECT_EQ(grid.num_y(), 2);
  EXPECT_DOUBLE_EQ(grid.origin_x_m(), 9.25);
  EXPECT_DOUBLE_EQ(grid.origin_y_m(), -3.25);
  int ix, iy;
  ASSERT_TRUE(grid.CellOf(9.0, -3.5, &ix, &iy));  // lower-left corner
  EXPECT_EQ(ix, 0);
  EXPECT_EQ(iy, 0);
  ASSERT_TRUE(grid.CellOf(10.99, -2.51, &ix, &iy));
  EXPECT_EQ(ix, 3);
  EXPECT_EQ(iy, 1);
  EXPECT_FALSE(grid.CellOf(11.01, -3.0, &ix, &iy));
  EXPECT_FALSE(grid.CellOf(8.99, -3.0, &ix, &iy));
  EXPECT_FALSE(grid.CellOf(std::nan(""), -3.0, &ix, &iy));
}

TEST(ElevationGridTest, CellStatisticsOfHeights) {
  ElevationGrid grid(Config(1.0, 3.0, 3.0, 0.0, 0.0));
  grid.Insert({{0.1f, 0.2f, 1.0f},
               {-0.3f, 0.4f, 2.0f},
               {0.0f, 0.0f, 4.0f},
               {1.2f, 0.0f, -1.0f},
               {5.0f, 0.0f, 0.0f},
               {0.0f, 0.0f, std::nanf("")}});
  const ElevationCell& centre = grid.cell(1, 1);
  EXPECT_EQ(centre.count, 3u);
  EXPECT_FLOAT_EQ(centre.mean_m, 7.0f / 3.0f);
  EXPECT_FLOAT_EQ(centre.variance_m2(), 7.0f / 3.0f);  // heights 1, 2, 4
  EXPECT_FLOAT_EQ(centre.min_m, 1.0f);
  EXPECT_FLOAT_EQ(centre.max_m, 4.0f);
  EXPECT_EQ(grid.cell(2, 1).count, 1u);
  EXPECT_EQ(grid.num_observed(), 2u);
  EXPECT_EQ(grid.points_inserted(), 4);
  EXPECT_EQ(grid.points_outside(), 2);
  // Camera-frame insertion applies the pose.
  ElevationGrid posed(Config(1.0, 3.0, 3.0, 0.0, 0.0));
  posed.Insert({{0.0f, 0.0f, 5.0f}},
               core::SE3d(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix(),
                          Eigen::Vector3d(1.0, 0.0, 6.0)));
  EXPECT_EQ(posed.cell(2, 1).count, 1u);
  EXPECT_NEAR(posed.cell(2, 1).mean_m, 1.0f, 1e-5f);
  // Rejected points are counted apart and leave the heights alone.
  grid.InsertRejected({{0.1f, 0.1f, 9.0f}, {0.2f, 0.0f, 9.0f}, {9.0f, 0.0f, 0.0f}}, core::SE3d());
  EXPECT_EQ(grid.cell(1, 1).rejected, 2u);
  EXPECT_EQ(grid.cell(1, 1).count, 3u);
  EXPECT_FLOAT_EQ(grid.cell(1, 1).mean_m, 7.0f / 3.0f);
  EXPECT_EQ(grid.points_inserted(), 4);
}

TEST(ElevationGridTest, GridCoveringCloudSpansTheBoundingBox) {
  const ElevationGridConfig config = GridCoveringCloud(
      {{-1.0f, 2.0f, 0.0f}, {3.0f, 2.5f, 1.0f}, {std::nanf(""), 0, 0}}, 0.1, 100.0);
  const ElevationGrid grid(config);
  int ix, iy;
  EXPECT_TRUE(grid.CellOf(-1.0, 2.0, &ix, &iy));
  EXPECT_TRUE(grid.CellOf(3.0, 2.5, &ix, &iy));
  EXPECT_NEAR(grid.num_x(), 41, 1);
  EXPECT_NEAR(grid.num_y(), 6, 1);
  const ElevationGridConfig clipped = GridCoveringCloud({{-50.0f, 0, 0}, {50.0f, 0, 0}}, 0.5, 20.0);
  EXPECT_NEAR(clipped.size_x_m, 20.0, 0.5);
  EXPECT_EQ(ElevationGrid(GridCoveringCloud({}, 0.1, 10.0)).num_x(), 1);
}

TEST(ElevationGridTest, WritesImagesAndHeader) {
  ElevationGrid grid(Config(0.5, 2.0, 1.0, 0.0, 0.0));
  grid.Insert({{-0.75f, -0.25f, 1.5f}, {0.75f, 0.25f, 2.25f}});
  const auto dir = test::MakeTempDir() / "grid";
  WriteElevationGrid(grid, dir);
  const cv::Mat height = cv::imread((dir / "height.tiff").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(height.type(), CV_32F);
  ASSERT_EQ(height.size(), cv::Size(4, 2));
  EXPECT_FLOAT_EQ(height.at<float>(0, 0), 1.5f);
  EXPECT_FLOAT_EQ(height.at<float>(1, 3), 2.25f);
  EXPECT_TRUE(std::isnan(height.at<float>(0, 1)));
  const cv::Mat mm = cv::imread((dir / "height_mm.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(mm.type(), CV_16U);
  EXPECT_EQ(mm.at<uint16_t>(0, 0), 1);  // offset 1.5 m, +1 mm marks "observed"
  EXPECT_EQ(mm.at<uint16_t>(1, 3), 751);
  EXPECT_EQ(mm.at<uint16_t>(0, 1), 0);
  const cv::Mat count = cv::imread((dir / "count.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(count.at<uint16_t>(1, 3), 1);
  const cv::Mat rejected = cv::imread((dir / "rejected.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(rejected.type(), CV_16U);
  EXPECT_EQ(rejected.at<uint16_t>(1, 3), 0);
  const cv::Mat preview = cv::imread((dir / "height_preview.png").string());
  EXPECT_EQ(preview.size(), cv::Size(4, 2));
  std::ifstream in(dir / "elevation.yaml");
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("cell_size_m: 0.5"), std::string::npos) << text.str();
  EXPECT_NE(text.str().find("height_offset_m: 1.5"), std::string::npos) << text.str();
  EXPECT_NE(text.str().find("observed_cells: 2"), std::string::npos) << text.str();
}

}  // namespace
}  // namespace perch::mapping
