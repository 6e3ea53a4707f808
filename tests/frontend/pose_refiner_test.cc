#include "frontend/visual/pose_refiner.h"

#include <gtest/gtest.h>

#include <random>

#include "core/lie.h"
#include "tests/frontend/synthetic_scene.h"

namespace perch::frontend {
namespace {

class PoseRefinerTest : public ::testing::Test {
 protected:
  PoseRefinerTest() : camera_(test::TestCamera()) {
    T_cam_world_ =
        core::SE3d(core::ExpSO3(Eigen::Vector3d(0.1, -0.2, 0.05)), Eigen::Vector3d(0.3, -0.1, 0.2));
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(30.0, camera_.width() - 30.0);
    std::uniform_real_distribution<double> v(30.0, camera_.height() - 30.0);
    std::uniform_real_distribution<double> depth(1.0, 6.0);
    std::normal_distribution<double> noise(0.0, 0.5);
    const core::SE3d T_world_cam = T_cam_world_.inverse();
    for (int i = 0; i < 150; ++i) {
      const Eigen::Vector2d uv(u(rng), v(rng));
      PoseObservation observation;
      observation.p_world = T_world_cam * (camera_.Bearing(uv) * depth(rng));
      observation.uv_px = uv + Eigen::Vector2d(noise(rng), noise(rng));
      observation.sigma_px = 0.5;
      if (i % 5 == 0) observation.uv_px = Eigen::Vector2d(u(rng), v(rng));  // 20 % outliers
      observations_.push_back(observation);
    }
  }

  core::SE3d Perturbed(double angle_rad, double translation_m) const {
    return core::SE3d(core::ExpSO3(Eigen::Vector3d(angle_rad, -angle_rad, 0.5 * angle_rad)),
                      Eigen::Vector3d(translation_m, 0.5 * translation_m, -translation_m)) *
           T_cam_world_;
  }

  void ExpectNearTruth(const core::SE3d& T_cam_world, double max_m, double max_deg) const {
    const core::SE3d error = T_cam_world * T_cam_world_.inverse();
    EXPECT_LT(error.translation().norm(), max_m);
    EXPECT_LT(core::LogSO3(error.quaternion()).norm() * 180.0 / M_PI, max_deg);
  }

  StereoCamera camera_;
  core::SE3d T_cam_world_;
  std::vector<PoseObservation> observations_;
};

TEST_F(PoseRefinerTest, ConvergesWithOutliersUnderTukey) {
  const PoseRefiner refiner(PoseRefinementConfig{}, camera_);
  core::SE3d T = Perturbed(0.02, 0.05);  // tens of pixels off
  const PoseRefinementResult result = refiner.Refine(observations_, &T);
  ASSERT_TRUE(result.converged);
  ExpectNearTruth(T, 0.01, 0.1);
  for (size_t i = 0; i < observations_.size(); i += 5) EXPECT_FALSE(result.inliers[i]) << i;
  EXPECT_GE(result.num_inliers, 115);
  EXPECT_LE(result.num_inliers, 120);
  EXPECT_LT(result.rms_inlier_sigmas, 1.5);
}

TEST_F(PoseRefinerTest, ConvergesUnderHuber) {
  PoseRefinementConfig config;
  config.robust = {RobustLoss::kHuber, 1.345};
  const PoseRefiner refiner(config, camera_);
  core::SE3d T = Perturbed(0.01, 0.03);
  ASSERT_TRUE(refiner.Refine(observations_, &T).converged);
  ExpectNearTruth(T, 0.015, 0.15);
}

TEST_F(PoseRefinerTest, EdgeletsConstrainOnlyAlongTheirGradient) {
  // Moving an edgelet's pixel along its edge leaves the solution unchanged.
  std::vector<PoseObservation> edgelets;
  for (size_t i = 1; i < observations_.size(); ++i) {
    if (i % 5 == 0) continue;
    PoseObservation observation = observations_[i];
    observation.is_edgelet = true;
    observation.grad_dir = Eigen::Vector2d(std::cos(0.7 * i), std::sin(0.7 * i));
    const Eigen::Vector2d along(-observation.grad_dir.y(), observation.grad_dir.x());
    observation.uv_px += 5.0 * along;
    edgelets.push_back(observation);
  }
  const PoseRefiner refiner(PoseRefinementConfig{}, camera_);
  core::SE3d T = Perturbed(0.005, 0.01);
  ASSERT_TRUE(refiner.Refine(edgelets, &T).converged);
  ExpectNearTruth(T, 0.01, 0.1);
}

TEST_F(PoseRefinerTest, TooFewObservationsLeaveThePose) {
  const PoseRefiner refiner(PoseRefinementConfig{}, camera_);
  const std::vector<PoseObservation> two(observations_.begin() + 1, observations_.begin() + 3);
  core::SE3d T = Perturbed(0.01, 0.01);
  const core::SE3d before = T;
  EXPECT_FALSE(refiner.Refine(two, &T).converged);
  EXPECT_TRUE(T.matrix().isApprox(before.matrix()));
}

}  // namespace
}  // namespace perch::frontend
