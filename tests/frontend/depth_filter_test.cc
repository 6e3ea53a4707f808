#include "frontend/visual/depth_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/lie.h"

namespace perch::frontend {
namespace {

DepthSeed Seed(double mu, double sigma) {
  DepthSeed seed;
  seed.mu = mu;
  seed.sigma2 = sigma * sigma;
  seed.range = 1.0 / 0.4;  // inverse distances of points farther than 0.4 m
  return seed;
}

TEST(DepthFilterTest, ConvergesWithOutliers) {
  const double truth = 1.0 / 3.0;  // 3 m
  const double tau = 0.02;
  DepthSeed seed = Seed(0.6, 0.3);
  std::mt19937 rng(5);
  std::normal_distribution<double> inlier(truth, tau);
  std::uniform_real_distribution<double> outlier(0.0, seed.range);
  std::bernoulli_distribution is_inlier(0.7);
  for (int i = 0; i < 60; ++i) {
    EXPECT_TRUE(UpdateDepthSeed(is_inlier(rng) ? inlier(rng) : outlier(rng), tau * tau, &seed));
  }
  EXPECT_EQ(seed.updates, 60);
  EXPECT_NEAR(seed.mu, truth, 0.01);
  EXPECT_LT(std::sqrt(seed.sigma2), 0.006);
  EXPECT_GT(seed.InlierRatio(), 0.6);
}

TEST(DepthFilterTest, OutliersOnlyLowerTheInlierRatio) {
  DepthSeed seed = Seed(1.0 / 3.0, 0.01);
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> outlier(0.0, seed.range);
  for (int i = 0; i < 30; ++i) UpdateDepthSeed(outlier(rng), 1e-4, &seed);
  EXPECT_LT(seed.InlierRatio(), 0.3);
}

TEST(DepthFilterTest, RejectsUnusableMeasurements) {
  DepthSeed seed = Seed(0.5, 0.1);
  const DepthSeed before = seed;
  EXPECT_FALSE(UpdateDepthSeed(std::nan(""), 1e-4, &seed));
  EXPECT_FALSE(UpdateDepthSeed(-0.1, 1e-4, &seed));
  EXPECT_FALSE(UpdateDepthSeed(0.5, 0.0, &seed));
  EXPECT_EQ(seed.updates, 0);
  EXPECT_DOUBLE_EQ(seed.mu, before.mu);
}

TEST(DepthFilterTest, TriangulatesTheDistanceAlongTheReferenceRay) {
  const core::SE3d T_ref_cur(core::ExpSO3(Eigen::Vector3d(0.0, 0.1, 0.02)),
                             Eigen::Vector3d(0.3, 0.05, 0.0));
  const Eigen::Vector3d p_ref(0.4, -0.2, 2.5);
  const Eigen::Vector3d f_ref = p_ref.normalized();
  const Eigen::Vector3d f_cur = (T_ref_cur.inverse() * p_ref).normalized();
  double distance = 0.0;
  ASSERT_TRUE(TriangulateDistance(T_ref_cur, f_ref, f_cur, &distance));
  EXPECT_NEAR(distance, p_ref.norm(), 1e-9);
  // Without a baseline the rays coincide.
  EXPECT_FALSE(TriangulateDistance(core::SE3d(), f_ref, f_ref, &distance));
}

TEST(DepthFilterTest, TriangulationSigmaGrowsAsTheBaselineShrinks) {
  const Eigen::Vector3d f_ref = Eigen::Vector3d(0.1, 0.0, 1.0).normalized();
  const double angle = 2.0 * std::atan(1.0 / (2.0 * 450.0));  // one pixel at fx = 450
  const double wide = TriangulationSigma(
      core::SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.3, 0, 0)), f_ref, 3.0, angle);
  const double narrow = TriangulationSigma(
      core::SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.03, 0, 0)), f_ref, 3.0, angle);
  // Stereo rule of thumb: sigma_z ~ z^2 / (f b) per pixel.
  EXPECT_NEAR(wide, 9.0 / (450.0 * 0.3), 0.2 * 9.0 / (450.0 * 0.3));
  EXPECT_GT(narrow, 8.0 * wide);
  EXPECT_TRUE(std::isinf(TriangulationSigma(core::SE3d(), f_ref, 3.0, angle)));
}

TEST(DepthFilterTest, InverseDistanceVariance) {
  EXPECT_NEAR(std::sqrt(InverseDistanceVariance(2.0, 0.02)), 0.02 / 4.0, 1e-5);
  EXPECT_TRUE(std::isinf(InverseDistanceVariance(2.0, 2.0)));
}

}  // namespace
}  // namespace perch::frontend
