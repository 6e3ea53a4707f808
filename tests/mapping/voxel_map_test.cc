#include "mapping/voxel_map.h"

#include <gtest/gtest.h>

#include <limits>

#include "core/config.h"

namespace perch::mapping {
namespace {

VoxelMapConfig Config(double voxel_size_m, double extent_m, int64_t max_voxels) {
  VoxelMapConfig config;
  config.voxel_size_m = voxel_size_m;
  config.extent_m = extent_m;
  config.max_voxels = max_voxels;
  config.Validate();
  return config;
}

PointCloud Grid(int n, float spacing) {
  PointCloud cloud;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) cloud.emplace_back(i * spacing, j * spacing, 0.0f);
  }
  return cloud;
}

TEST(VoxelMapTest, RevisitsUpdateMeansWithoutGrowing) {
  VoxelMap map(Config(0.1, 100.0, 1000000));
  // 0.1 m apart, shifted by a quarter voxel: one point per voxel, at 0.025 + 0.1 k.
  const PointCloud cloud = Grid(20, 0.1f);
  const core::SE3d T_world_cam(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.025, 0.025, 0.05));
  map.Insert(cloud, T_world_cam);
  ASSERT_EQ(map.size(), 400u);
  for (int pass = 0; pass < 5; ++pass) {
    const core::SE3d shifted(Eigen::Matrix3d::Identity(),
                             Eigen::Vector3d(0.025, 0.025, 0.05 + 0.01 * pass));
    map.Insert(cloud, shifted);
  }
  EXPECT_EQ(map.size(), 400u);
  std::vector<uint32_t> counts;
  const PointCloud points = map.Points(&counts);
  ASSERT_EQ(points.size(), 400u);
  for (size_t i = 0; i < points.size(); ++i) {
    EXPECT_EQ(counts[i], 6u);
    // Heights 0.05 (first insert) and 0.05 .. 0.09: mean 0.0583.
    EXPECT_NEAR(points[i].z(), (0.05 + 0.05 + 0.06 + 0.07 + 0.08 + 0.09) / 6.0, 1e-5);
  }
  EXPECT_EQ(map.stats().points_inserted, 2400);
  map.Clear();
  EXPECT_EQ(map.size(), 0u);
  EXPECT_EQ(map.stats().points_inserted, 0);
}

TEST(VoxelMapTest, ExtentAndVoxelCapBoundTheMap) {
  VoxelMap map(Config(0.1, 1.0, 50));  // the cube [-0.5, 0.5]^3
  const float nan = std::numeric_limits<float>::quiet_NaN();
  map.Insert({{0.6f, 0.0f, 0.0f}, {0.0f, 0.0f, -0.7f}, {nan, 0.0f, 0.0f}}, core::SE3d());
  EXPECT_EQ(map.size(), 0u);
  EXPECT_EQ(map.stats().points_outside_extent, 2);
  EXPECT_EQ(map.stats().points_non_finite, 1);
  map.Insert(Grid(10, 0.1f),
             core::SE3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.45, -0.45, 0.0)));
  EXPECT_EQ(map.size(), 50u);
  EXPECT_EQ(map.stats().points_map_full, 50);
  EXPECT_EQ(map.stats().points_inserted, 50);
}

TEST(VoxelMapTest, PointsAreInWorldFrameAndSorted) {
  VoxelMap map(Config(1.0, 100.0, 100));
  const core::SE3d T_world_cam(
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
      Eigen::Vector3d(10.0, 0.0, 0.0));
  map.Insert({{2.5f, 0.5f, 0.5f}, {-3.5f, 0.5f, 0.5f}}, T_world_cam);
  const PointCloud points = map.Points();
  ASSERT_EQ(points.size(), 2u);
  // Sorted by voxel index (x, then y, then z).
  EXPECT_TRUE(points[0].isApprox(Eigen::Vector3f(9.5f, -3.5f, 0.5f), 1e-5f));
  EXPECT_TRUE(points[1].isApprox(Eigen::Vector3f(9.5f, 2.5f, 0.5f), 1e-5f));
}

TEST(VoxelMapTest, ConfigValidation) {
  VoxelMapConfig config;
  config.voxel_size_m = 1e-6;
  EXPECT_THROW(config.Validate(), core::ConfigValueError);
  config = VoxelMapConfig();
  config.max_voxels = 0;
  EXPECT_THROW(config.Validate(), core::ConfigValueError);
}

}  // namespace
}  // namespace perch::mapping
