#include "tools/surveyed_ground.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

namespace perch::tools {
namespace {

// 20 x 20 m of level ground at height 0.5 m in 0.1 m cells, centred on the origin.
sim::LandingTruth LevelTruth() {
  sim::LandingTruth truth;
  truth.num_x = truth.num_y = 201;
  truth.origin_x_m = truth.origin_y_m = -10.0;
  const size_t n = static_cast<size_t>(truth.num_x) * truth.num_y;
  truth.height_m.assign(n, 0.5f);
  truth.safe.assign(n, 1);
  return truth;
}

// 100 x 80 pixels, fx 100: the view 5 m above the ground spans 5 x 4 m.
constexpr RectifiedPair kPair{100, 80, 100.0, 100.0, 49.5, 39.5, 0.5};

// Looking straight down from 5 m above the ground at (x, y); camera x = world x.
core::SE3d DownFrom(double x, double y) {
  return core::SE3d(Eigen::Matrix3d(Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal()),
                    Eigen::Vector3d(x, y, 5.5));
}

bool At(const sim::LandingTruth& truth, const std::vector<uint8_t>& cells, double x, double y) {
  const int ix = static_cast<int>(std::lround((x - truth.origin_x_m) / truth.config.cell_size_m));
  const int iy = static_cast<int>(std::lround((y - truth.origin_y_m) / truth.config.cell_size_m));
  return cells[truth.Index(ix, iy)] != 0;
}

TEST(SurveyedGroundTest, KeepsTheStereoViewLessAFootprint) {
  const sim::LandingTruth truth = LevelTruth();
  const std::vector<uint8_t> cells = SurveyedCells(truth, {DownFrom(0.0, 0.0)}, kPair);
  ASSERT_EQ(cells.size(), truth.safe.size());
  // The left image spans x in [-2.475, 2.475] m; the right one, 0.5 m to the right, starts
  // at x = -1.975. The footprint radius is 0.4 m.
  EXPECT_TRUE(At(truth, cells, 0.0, 0.0));
  EXPECT_TRUE(At(truth, cells, -1.5, 0.0));
  EXPECT_FALSE(At(truth, cells, -1.7, 0.0));  // its footprint leaves the right image
  EXPECT_TRUE(At(truth, cells, 2.0, 1.5));
  EXPECT_FALSE(At(truth, cells, 2.2, 0.0));  // its footprint leaves the left image
  EXPECT_FALSE(At(truth, cells, 0.0, 1.8));  // and here the bottom of both
  EXPECT_FALSE(At(truth, cells, 5.0, 5.0));
  int surveyed = 0;
  for (const uint8_t c : cells) surveyed += c;
  // About (4.45 - 0.8) x (3.95 - 0.8) m.
  EXPECT_NEAR(surveyed, 3.65 * 3.15 / 0.01, 60);
}

TEST(SurveyedGroundTest, UnitesTheViewsAndNeedsTheWholeFootprintInTheGrid) {
  const sim::LandingTruth truth = LevelTruth();
  const std::vector<uint8_t> one = SurveyedCells(truth, {DownFrom(0.0, 0.0)}, kPair);
  const std::vector<uint8_t> two =
      SurveyedCells(truth, {DownFrom(0.0, 0.0), DownFrom(3.0, 0.0)}, kPair);
  EXPECT_FALSE(At(truth, one, 3.0, 0.0));
  EXPECT_TRUE(At(truth, two, 3.0, 0.0));
  EXPECT_TRUE(At(truth, two, 0.0, 0.0));
  // Over the grid's corner, the cells within a footprint of the border stay out.
  const std::vector<uint8_t> corner = SurveyedCells(truth, {DownFrom(9.0, 9.0)}, kPair);
  EXPECT_TRUE(At(truth, corner, 9.0, 9.0));
  EXPECT_FALSE(At(truth, corner, 9.8, 9.0));
  EXPECT_TRUE(SurveyedCells(truth, {}, kPair) == std::vector<uint8_t>(truth.safe.size(), 0));
}

}  // namespace
}  // namespace perch::tools
