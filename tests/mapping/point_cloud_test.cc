#include "mapping/point_cloud.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>

#include "core/error.h"
#include "mapping/kd_tree.h"

namespace perch::mapping {
namespace {

const float kNan = std::numeric_limits<float>::quiet_NaN();
const float kInf = std::numeric_limits<float>::infinity();

TEST(PointCloudTest, VoxelDownsampleAveragesEachVoxel) {
  const PointCloud cloud = {{0.01f, 0.02f, 0.03f}, {0.05f, 0.06f, 0.07f},  // voxel (0, 0, 0)
                            {-0.05f, 0.0f, 0.0f},                          // voxel (-1, 0, 0)
                            {kNan, 0.0f, 0.0f},    {0.0f, kInf, 0.0f},
                            {1e9f, 0.0f, 0.0f}};  // beyond the index range
  const PointCloud out = VoxelDownsample(cloud, 0.1);
  ASSERT_EQ(out.size(), 2u);
  // In the order of their first points.
  EXPECT_TRUE(out[0].isApprox(Eigen::Vector3f(0.03f, 0.04f, 0.05f)));
  EXPECT_TRUE(out[1].isApprox(Eigen::Vector3f(-0.05f, 0.0f, 0.0f)));
  EXPECT_EQ(VoxelDownsample(cloud, 0.0).size(), 4u);  // finite points only
}

TEST(PointCloudTest, VoxelDownsampleAveragesIntensitiesWithThePoints) {
  const PointCloud cloud = {
      {0.01f, 0.02f, 0.03f}, {kNan, 0.0f, 0.0f}, {0.05f, 0.06f, 0.07f}, {-0.05f, 0.0f, 0.0f}};
  const Intensities intensities = {10.0f, 99.0f, 30.0f, 200.0f};
  Intensities out_intensities;
  const PointCloud out = VoxelDownsample(cloud, intensities, 0.1, &out_intensities);
  ASSERT_EQ(out.size(), 2u);
  ASSERT_EQ(out_intensities.size(), 2u);
  EXPECT_FLOAT_EQ(out_intensities[0], 20.0f);
  EXPECT_FLOAT_EQ(out_intensities[1], 200.0f);
  // Without voxels: the finite points with theirs.
  VoxelDownsample(cloud, intensities, 0.0, &out_intensities);
  EXPECT_EQ(out_intensities, (Intensities{10.0f, 30.0f, 200.0f}));
  // None in, none out; a count that does not match is an error.
  VoxelDownsample(cloud, {}, 0.1, &out_intensities);
  EXPECT_TRUE(out_intensities.empty());
  EXPECT_THROW(VoxelDownsample(cloud, Intensities(3, 1.0f), 0.1, &out_intensities),
               core::InputError);
}

TEST(PointCloudTest, VoxelDownsampleGivesTheSameVoxelsInAnyInputOrder) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  PointCloud cloud(5000);
  for (Eigen::Vector3f& p : cloud) p = Eigen::Vector3f(u(rng), u(rng), u(rng));
  PointCloud shuffled = cloud;
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  PointCloud a = VoxelDownsample(cloud, 0.5), b = VoxelDownsample(shuffled, 0.5);
  ASSERT_EQ(a.size(), b.size());
  const auto by_xyz = [](const Eigen::Vector3f& p, const Eigen::Vector3f& q) {
    return std::lexicographical_compare(p.data(), p.data() + 3, q.data(), q.data() + 3);
  };
  std::sort(a.begin(), a.end(), by_xyz);
  std::sort(b.begin(), b.end(), by_xyz);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(a[i].isApprox(b[i], 1e-5f));
  EXPECT_LE(a.size(), 12u * 12u * 12u);
}

TEST(PointCloudTest, TransformAndFiniteOnly) {
  const core::SE3d T(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                     Eigen::Vector3d(1.0, 2.0, 3.0));
  const PointCloud cloud = {{1.0f, 0.0f, 0.0f}, {kNan, 1.0f, 1.0f}};
  const PointCloud out = TransformCloud(T, cloud);
  EXPECT_TRUE(out[0].isApprox((T * Eigen::Vector3d(1.0, 0.0, 0.0)).cast<float>()));
  EXPECT_FALSE(IsFinite(out[1]));
  EXPECT_EQ(FiniteOnly(out).size(), 1u);
}

// KD-tree answers against brute force, with duplicates and a search radius.
TEST(KdTreeTest, MatchesBruteForce) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(-5.0f, 5.0f);
  PointCloud cloud(3000);
  for (Eigen::Vector3f& p : cloud) p = Eigen::Vector3f(u(rng), u(rng), 0.1f * u(rng));
  for (int i = 0; i < 50; ++i) cloud.push_back(cloud[i]);  // duplicates
  const KdTree tree(cloud);
  std::vector<int> knn;
  for (int q = 0; q < 300; ++q) {
    const Eigen::Vector3f query(u(rng), u(rng), u(rng));
    std::vector<std::pair<float, int>> all;
    for (size_t i = 0; i < cloud.size(); ++i) {
      all.emplace_back((cloud[i] - query).squaredNorm(), static_cast<int>(i));
    }
    std::sort(all.begin(), all.end());
    float distance_sq;
    const int nearest = tree.Nearest(query, 1e9f, &distance_sq);
    ASSERT_GE(nearest, 0);
    EXPECT_FLOAT_EQ(distance_sq, all[0].first);
    EXPECT_FLOAT_EQ((cloud[nearest] - query).squaredNorm(), all[0].first);
    // Nothing closer than the radius: -1.
    EXPECT_EQ(tree.Nearest(query, 0.999f * all[0].first, &distance_sq), -1);
    tree.KNearest(query, 7, 1e9f, &knn);
    ASSERT_EQ(knn.size(), 7u);
    for (int k = 0; k < 7; ++k) {
      EXPECT_FLOAT_EQ((cloud[knn[k]] - query).squaredNorm(), all[k].first);
    }
    // A radius that holds exactly three of them.
    tree.KNearest(query, 7, 0.5f * (all[2].first + all[3].first), &knn);
    EXPECT_EQ(knn.size(), all[2].first < all[3].first ? 3u : knn.size());
  }
  const KdTree empty{PointCloud()};
  float distance_sq;
  EXPECT_EQ(empty.Nearest(Eigen::Vector3f::Zero(), 1.0f, &distance_sq), -1);
  empty.KNearest(Eigen::Vector3f::Zero(), 3, 1.0f, &knn);
  EXPECT_TRUE(knn.empty());
}

}  // namespace
}  // namespace perch::mapping
