// FactorGraph: source tags and counts, ablation, removal, and first-estimate Jacobians.

#include <gtest/gtest.h>

#include <ceres/manifold.h>

#include <Eigen/Core>
#include <array>
#include <memory>

#include "backend/factor_graph.h"
#include "core/lie.h"
#include "factors/pose_manifold.h"
#include "factors/prior_factors.h"
#include "factors/relative_pose_factor.h"

namespace perch::backend {
namespace {

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

core::SE3d Pose(double x, double yaw) {
  return core::SE3d(core::ExpSO3(Eigen::Vector3d(0.1, -0.05, yaw)), Eigen::Vector3d(x, 0.3, 1.0));
}

std::unique_ptr<ceres::CostFunction> Relative(const core::SE3d& T_i_j) {
  return std::unique_ptr<ceres::CostFunction>(
      factors::RelativePoseFactor::Create(T_i_j, core::Matrix6d::Identity() * 100.0));
}

std::unique_ptr<ceres::CostFunction> Prior(const core::SE3d& T) {
  return std::unique_ptr<ceres::CostFunction>(
      factors::PosePriorFactor::Create(T, core::Matrix6d::Identity()));
}

class FactorGraphTest : public ::testing::Test {
 protected:
  void SetUp() override {
    graph_.AddPoseBlock(a_.data());
    graph_.AddPoseBlock(b_.data());
  }

  FactorGraph graph_;
  std::array<double, 7> a_ = factors::PoseToArray(Pose(0.0, 0.2));
  std::array<double, 7> b_ = factors::PoseToArray(Pose(1.0, 0.5));
  core::SE3d measured_ = Pose(0.0, 0.2).inverse() * Pose(1.1, 0.45);
};

TEST_F(FactorGraphTest, CountsFactorsPerSource) {
  EXPECT_EQ(graph_.problem().GetManifold(a_.data())->TangentSize(), 6);
  ASSERT_TRUE(
      graph_.AddFactor(FactorSource::kIcp, Relative(measured_), nullptr, {a_.data(), b_.data()}));
  ASSERT_TRUE(graph_.AddFactor(FactorSource::kPrior, Prior(Pose(0, 0.2)), nullptr, {a_.data()}));
  const std::optional<FactorId> visual =
      graph_.AddFactor(FactorSource::kVisual, Relative(measured_), nullptr, {a_.data(), b_.data()});
  ASSERT_TRUE(visual);
  EXPECT_EQ(graph_.Source(*visual), FactorSource::kVisual);
  EXPECT_EQ(graph_.NumFactors(FactorSource::kIcp), 1);
  EXPECT_EQ(graph_.NumFactors(FactorSource::kPrior), 1);
  EXPECT_EQ(graph_.NumFactors(FactorSource::kVisual), 1);
  EXPECT_EQ(graph_.Counts().Total(), 3);
  EXPECT_EQ(graph_.problem().NumResidualBlocks(), 3);
  EXPECT_EQ(graph_.FactorsOfBlock(b_.data()).size(), 2u);
  EXPECT_STREQ(FactorSourceName(FactorSource::kMarginalization), "marginalization");

  graph_.RemoveFactor(*visual);
  EXPECT_EQ(graph_.NumFactors(FactorSource::kVisual), 0);
  graph_.RemoveBlock(b_.data());
  EXPECT_EQ(graph_.NumFactors(FactorSource::kIcp), 0);
  EXPECT_EQ(graph_.Counts().Total(), 1);
  EXPECT_FALSE(graph_.HasBlock(b_.data()));
  EXPECT_EQ(graph_.problem().NumResidualBlocks(), 1);
}

TEST_F(FactorGraphTest, SwitchingASourceOffRemovesAndBlocksItsFactors) {
  graph_.AddFactor(FactorSource::kIcp, Relative(measured_), nullptr, {a_.data(), b_.data()});
  graph_.AddFactor(FactorSource::kPrior, Prior(Pose(0, 0.2)), nullptr, {a_.data()});
  graph_.SetSourceEnabled(FactorSource::kIcp, false);
  EXPECT_FALSE(graph_.IsSourceEnabled(FactorSource::kIcp));
  EXPECT_EQ(graph_.NumFactors(FactorSource::kIcp), 0);
  EXPECT_EQ(graph_.problem().NumResidualBlocks(), 1);
  EXPECT_FALSE(
      graph_.AddFactor(FactorSource::kIcp, Relative(measured_), nullptr, {a_.data(), b_.data()}));
  graph_.SetSourceEnabled(FactorSource::kIcp, true);
  EXPECT_TRUE(
      graph_.AddFactor(FactorSource::kIcp, Relative(measured_), nullptr, {a_.data(), b_.data()}));
  EXPECT_EQ(graph_.NumFactors(FactorSource::kIcp), 1);
}

// Residual at the current values, tangent Jacobians at (frozen a, current b).
TEST_F(FactorGraphTest, FrozenBlocksGiveFirstEstimateJacobians) {
  const std::optional<FactorId> id =
      graph_.AddFactor(FactorSource::kIcp, Relative(measured_), nullptr, {a_.data(), b_.data()});
  const std::array<double, 7> a_frozen = a_;
  graph_.FreezeLinearizationPoints({a_.data()});
  EXPECT_TRUE(graph_.IsFrozen(a_.data()));
  EXPECT_FALSE(graph_.IsFrozen(b_.data()));
  // The estimates move on after freezing.
  a_ = factors::PoseToArray(Pose(0.05, 0.23));
  b_ = factors::PoseToArray(Pose(1.02, 0.52));

  const ceres::ResidualBlockId residual_block = [&] {
    std::vector<ceres::ResidualBlockId> ids;
    graph_.problem().GetResidualBlocks(&ids);
    return ids.front();
  }();
  EXPECT_EQ(graph_.FactorOfResidualBlock(residual_block), id);
  Eigen::Matrix<double, 6, 1> residual;
  RowMajorMatrix J_a(6, 6);
  RowMajorMatrix J_b(6, 6);
  double* jacobians[] = {J_a.data(), J_b.data()};
  ASSERT_TRUE(graph_.problem().EvaluateResidualBlock(residual_block, false, nullptr,
                                                     residual.data(), jacobians));

  const ceres::CostFunction& inner = graph_.CostFunctionOf(*id);
  const double* current[] = {a_.data(), b_.data()};
  Eigen::Matrix<double, 6, 1> expected_residual;
  ASSERT_TRUE(inner.Evaluate(current, expected_residual.data(), nullptr));
  EXPECT_LT((residual - expected_residual).norm(), 1e-12);

  const double* linearization[] = {a_frozen.data(), b_.data()};
  RowMajorMatrix ambient_a(6, 7);
  RowMajorMatrix ambient_b(6, 7);
  double* ambient[] = {ambient_a.data(), ambient_b.data()};
  Eigen::Matrix<double, 6, 1> unused;
  ASSERT_TRUE(inner.Evaluate(linearization, unused.data(), ambient));
  const factors::PoseManifold manifold;
  RowMajorMatrix P_a_frozen(7, 6);
  RowMajorMatrix P_b(7, 6);
  manifold.PlusJacobian(a_frozen.data(), P_a_frozen.data());
  manifold.PlusJacobian(b_.data(), P_b.data());
  EXPECT_LT((J_a - ambient_a * P_a_frozen).norm(), 1e-12);
  EXPECT_LT((J_b - ambient_b * P_b).norm(), 1e-12);
  // Not the Jacobian at the current a (the test would pass vacuously otherwise).
  RowMajorMatrix P_a(7, 6);
  manifold.PlusJacobian(a_.data(), P_a.data());
  const double* now[] = {a_.data(), b_.data()};
  ASSERT_TRUE(inner.Evaluate(now, unused.data(), ambient));
  EXPECT_GT((J_a - ambient_a * P_a).norm(), 1e-3);
}

TEST_F(FactorGraphTest, FactorsAddedAfterFreezingAreDecoratedToo) {
  graph_.FreezeLinearizationPoints({b_.data()});
  const std::array<double, 7> b_frozen = b_;
  b_ = factors::PoseToArray(Pose(1.2, 0.7));
  graph_.AddFactor(FactorSource::kPrior, Prior(Pose(1.0, 0.5)), nullptr, {b_.data()});
  std::vector<ceres::ResidualBlockId> ids;
  graph_.problem().GetResidualBlocks(&ids);
  RowMajorMatrix J(6, 6);
  double* jacobians[] = {J.data()};
  Eigen::Matrix<double, 6, 1> residual;
  ASSERT_TRUE(
      graph_.problem().EvaluateResidualBlock(ids[0], false, nullptr, residual.data(), jacobians));
  // PoseMinus at the frozen value, not at the current one.
  Eigen::Matrix<double, 6, 1> unused;
  RowMajorMatrix ambient(6, 7);
  double* ambient_pointer[] = {ambient.data()};
  const double* frozen[] = {b_frozen.data()};
  graph_.CostFunctionOf(graph_.FactorsOfBlock(b_.data()).front())
      .Evaluate(frozen, unused.data(), ambient_pointer);
  RowMajorMatrix P(7, 6);
  factors::PoseManifold().PlusJacobian(b_frozen.data(), P.data());
  EXPECT_LT((J - ambient * P).norm(), 1e-12);
  EXPECT_EQ(graph_.FrozenValue(b_.data())[0], b_frozen[0]);
  EXPECT_EQ(graph_.FrozenValue(a_.data()), nullptr);
}

}  // namespace
}  // namespace perch::backend
