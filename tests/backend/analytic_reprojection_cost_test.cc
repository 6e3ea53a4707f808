// The analytic reprojection cost agrees with the autodiff factor of factors/ (residual and
// Jacobians in the solver tangent) and fails where it fails; its first-estimate copy agrees
// with the generic FejCostFunction.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <memory>
#include <random>

#include "backend/analytic_reprojection_cost.h"
#include "backend/fej_cost_function.h"
#include "core/lie.h"
#include "factors/pose_manifold.h"
#include "factors/reprojection_factor.h"
#include "tests/backend/synthetic_vio.h"

namespace perch::backend {
namespace {

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

core::StereoRigCalibration DistortedRig() {
  core::StereoRigCalibration rig = test::DownwardStereoRig();
  for (core::CameraCalibration* camera : {&rig.left, &rig.right}) {
    camera->distortion_model = core::DistortionModel::kRadialTangential;
    camera->distortion = {-0.28, 0.07, 2e-4, -1e-4};
  }
  return rig;
}

struct Evaluation {
  bool ok = false;
  Eigen::VectorXd residual;
  RowMajorMatrix pose_tangent;  // residual x 6
  RowMajorMatrix landmark;      // residual x 3
};

Evaluation Evaluate(const ceres::CostFunction& cost, const std::array<double, 7>& pose,
                    const Eigen::Vector3d& p_world) {
  const int rows = cost.num_residuals();
  Evaluation e;
  e.residual.resize(rows);
  RowMajorMatrix pose_ambient(rows, 7);
  e.landmark.resize(rows, 3);
  const double* parameters[] = {pose.data(), p_world.data()};
  double* jacobians[] = {pose_ambient.data(), e.landmark.data()};
  e.ok = cost.Evaluate(parameters, e.residual.data(), jacobians);
  RowMajorMatrix P(7, 6);
  factors::PoseManifold().PlusJacobian(pose.data(), P.data());
  e.pose_tangent = pose_ambient * P;
  return e;
}

template <int N>
void CompareAtRandomPoints(const std::array<const RigCamera*, N>& cameras,
                           const std::array<factors::ReprojectionCamera, N>& autodiff_cameras) {
  std::mt19937 rng(4);
  std::normal_distribution<double> normal(0.0, 1.0);
  int compared = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const core::SE3d T_world_body(
        core::ExpSO3(Eigen::Vector3d(0.2 * normal(rng), 0.2 * normal(rng), normal(rng))),
        Eigen::Vector3d(normal(rng), normal(rng), 1.5 + 0.2 * normal(rng)));
    const Eigen::Vector3d p_world =
        T_world_body.translation() + Eigen::Vector3d(0.4 * normal(rng), 0.4 * normal(rng), -1.5);
    Eigen::Matrix<double, 2 * N, 1> uv;
    for (int i = 0; i < 2 * N; ++i) uv(i) = 320.0 + 50.0 * normal(rng);
    Eigen::Matrix<double, 2 * N, 2 * N> S = Eigen::Matrix<double, 2 * N, 2 * N>::Identity();
    S(0, 1) = 0.3;  // a non-diagonal whitening
    const AnalyticReprojectionCost<N> analytic(cameras, uv, S);
    const std::unique_ptr<ceres::CostFunction> autodiff(
        factors::ReprojectionFactor<N>::Create(autodiff_cameras, uv, S));
    const std::array<double, 7> pose = factors::PoseToArray(T_world_body);
    const Evaluation a = Evaluate(analytic, pose, p_world);
    const Evaluation b = Evaluate(*autodiff, pose, p_world);
    ASSERT_EQ(a.ok, b.ok) << trial;
    if (!a.ok) continue;
    ++compared;
    EXPECT_LT((a.residual - b.residual).norm(), 1e-9 * (1.0 + b.residual.norm())) << trial;
    EXPECT_LT((a.pose_tangent - b.pose_tangent).norm(), 1e-8 * b.pose_tangent.norm()) << trial;
    EXPECT_LT((a.landmark - b.landmark).norm(), 1e-8 * b.landmark.norm()) << trial;
  }
  EXPECT_GE(compared, 30);
}

TEST(AnalyticReprojectionCostTest, MatchesTheAutodiffFactor) {
  const core::StereoRigCalibration rig = DistortedRig();
  const RigCamera left(rig.left);
  const RigCamera right(rig.right);
  const factors::ReprojectionCamera left_autodiff(core::CameraModel(rig.left), rig.left.T_body_cam);
  const factors::ReprojectionCamera right_autodiff(core::CameraModel(rig.right),
                                                   rig.right.T_body_cam);
  CompareAtRandomPoints<1>({&right}, {right_autodiff});
  CompareAtRandomPoints<2>({&left, &right}, {left_autodiff, right_autodiff});
}

// Frozen pose, frozen landmark or both, each at a perturbed copy of the current value.
TEST(AnalyticReprojectionCostTest, FrozenCopyMatchesTheGenericDecorator) {
  const core::StereoRigCalibration rig = DistortedRig();
  const RigCamera left(rig.left);
  const RigCamera right(rig.right);
  const factors::PoseManifold pose_manifold;
  std::mt19937 rng(5);
  std::normal_distribution<double> normal(0.0, 1.0);
  int compared = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const core::SE3d T_world_body(
        core::ExpSO3(Eigen::Vector3d(0.2 * normal(rng), 0.2 * normal(rng), normal(rng))),
        Eigen::Vector3d(normal(rng), normal(rng), 1.5 + 0.2 * normal(rng)));
    const core::SE3d T_frozen =
        T_world_body * core::SE3d(core::ExpSO3(Eigen::Vector3d(0.02 * normal(rng), 0.0, 0.05)),
                                  Eigen::Vector3d(0.03 * normal(rng), 0.02, 0.0));
    const Eigen::Vector3d p_world =
        T_world_body.translation() + Eigen::Vector3d(0.4 * normal(rng), 0.4 * normal(rng), -1.5);
    const Eigen::Vector3d p_world_frozen = p_world + Eigen::Vector3d(0.02, -0.01, 0.03);
    const std::array<double, 7> pose = factors::PoseToArray(T_world_body);
    const std::array<double, 7> pose_frozen = factors::PoseToArray(T_frozen);
    const Eigen::Vector4d uv(300.0 + 20.0 * normal(rng), 250.0, 280.0, 250.0);
    const AnalyticReprojectionCost<2> cost({&left, &right}, uv, Eigen::Matrix4d::Identity());
    const std::vector<std::vector<const double*>> frozen_sets = {
        {pose_frozen.data(), nullptr},
        {nullptr, p_world_frozen.data()},
        {pose_frozen.data(), p_world_frozen.data()}};
    for (const std::vector<const double*>& frozen : frozen_sets) {
      const std::unique_ptr<ceres::CostFunction> native = cost.WithFrozenValues(frozen);
      const FejCostFunction generic(&cost, frozen, {&pose_manifold, nullptr});
      const Evaluation a = Evaluate(*native, pose, p_world);
      const Evaluation b = Evaluate(generic, pose, p_world);
      ASSERT_EQ(a.ok, b.ok) << trial;
      if (!a.ok) continue;
      ++compared;
      EXPECT_EQ(a.residual, b.residual) << trial;
      EXPECT_LT((a.pose_tangent - b.pose_tangent).norm(), 1e-10 * b.pose_tangent.norm()) << trial;
      EXPECT_LT((a.landmark - b.landmark).norm(), 1e-10 * b.landmark.norm()) << trial;
    }
  }
  EXPECT_GE(compared, 60);
}

TEST(AnalyticReprojectionCostTest, FailsBehindTheCamera) {
  const core::StereoRigCalibration rig = test::DownwardStereoRig();
  const RigCamera left(rig.left);
  const AnalyticReprojectionCost<1> cost({&left}, Eigen::Vector2d(320, 240),
                                         Eigen::Matrix2d::Identity());
  const std::array<double, 7> pose = factors::PoseToArray(core::SE3d());
  const Eigen::Vector3d above(0.0, 0.0, 1.0);  // the camera looks down
  EXPECT_FALSE(Evaluate(cost, pose, above).ok);
  EXPECT_TRUE(Evaluate(cost, pose, Eigen::Vector3d(0.0, 0.0, -1.0)).ok);
}

}  // namespace
}  // namespace perch::backend
