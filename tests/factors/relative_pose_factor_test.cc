#include "factors/relative_pose_factor.h"

#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <Eigen/QR>
#include <array>
#include <memory>
#include <random>
#include <vector>

#include "core/error.h"
#include "core/lie.h"
#include "core/measurements.h"
#include "factors/pose_manifold.h"
#include "tests/support/factor_checks.h"

namespace perch::factors {
namespace {

using test::CheckerOptions;
using test::RandomPose;
using test::RandomVector;

using RowMajor76 = Eigen::Matrix<double, 6, kPoseSize, Eigen::RowMajor>;

core::Matrix6d RandomInformation(std::mt19937* rng) {
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  core::Matrix6d A;
  for (int i = 0; i < 36; ++i) A(i) = uniform(*rng);
  return A.transpose() * A + 0.5 * core::Matrix6d::Identity();
}

// Information of ICP on flat ground seen from frame j: only dp_z, dtheta_x, dtheta_y
// (tangent indices 2, 3, 4), with correlations among them.
core::Matrix6d FlatGroundInformation(std::mt19937* rng) {
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  Eigen::Matrix<double, 3, 6> A = Eigen::Matrix<double, 3, 6>::Zero();
  for (int r = 0; r < 3; ++r) {
    for (int c = 2; c < 5; ++c) A(r, c) = uniform(*rng) + (r + 2 == c ? 3.0 : 0.0);
  }
  return 100.0 * A.transpose() * A;
}

// T * (Exp(dtheta), dp): the right perturbation of the measurement convention.
core::SE3d PerturbRight(const core::SE3d& T, const core::Vector6d& delta) {
  return T * core::SE3d(core::ExpSO3(core::Vector6d(delta).tail<3>()), delta.head<3>());
}

struct Evaluation {
  core::Vector6d residual;
  RowMajor76 d_r_d_pose_i;
  RowMajor76 d_r_d_pose_j;
};

Evaluation Evaluate(const ceres::CostFunction& cost, const core::SE3d& T_world_i,
                    const core::SE3d& T_world_j) {
  const std::array<double, kPoseSize> pose_i = PoseToArray(T_world_i);
  const std::array<double, kPoseSize> pose_j = PoseToArray(T_world_j);
  const double* parameters[] = {pose_i.data(), pose_j.data()};
  Evaluation evaluation;
  double* jacobians[] = {evaluation.d_r_d_pose_i.data(), evaluation.d_r_d_pose_j.data()};
  EXPECT_TRUE(cost.Evaluate(parameters, evaluation.residual.data(), jacobians));
  return evaluation;
}

// d r / d(solver tangent of pose j), 6x6.
Eigen::Matrix<double, 6, 6> SolverTangentJacobian(const RowMajor76& d_r_d_pose,
                                                  const core::SE3d& T_world) {
  const std::array<double, kPoseSize> pose = PoseToArray(T_world);
  Eigen::Matrix<double, kPoseSize, 6, Eigen::RowMajor> plus_jacobian;
  PoseManifold().PlusJacobian(pose.data(), plus_jacobian.data());
  return d_r_d_pose * plus_jacobian;
}

// The solver tangent (world dp, half-angle left rotation) of T -> T * (Exp(n_theta), n_p)
// to first order: p moves by R n_p, the world rotation vector is R n_theta.
core::Vector6d SolverTangentOfRightPerturbation(const core::SE3d& T, const core::Vector6d& n) {
  const Eigen::Matrix3d R = T.rotationMatrix();
  core::Vector6d tangent;
  tangent << R * n.head<3>(), 0.5 * R * n.tail<3>();
  return tangent;
}

TEST(RelativePoseFactorTest, ZeroAtTheTruth) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 5; ++trial) {
    const core::SE3d T_world_i = RandomPose(&rng);
    const core::SE3d T_world_j = RandomPose(&rng);
    core::RelativePoseMeasurement measurement;
    measurement.T_from_to = T_world_i.inverse() * T_world_j;
    measurement.information = RandomInformation(&rng);
    const std::unique_ptr<ceres::CostFunction> cost(RelativePoseFactor::Create(measurement));
    EXPECT_LT(Evaluate(*cost, T_world_i, T_world_j).residual.norm(), 1e-12);
  }
}

// The residual is the whitened right perturbation of the measurement, exactly.
TEST(RelativePoseFactorTest, WhitensTheRightPerturbationInFrameJ) {
  std::mt19937 rng(2);
  const core::SE3d T_world_i = RandomPose(&rng);
  const core::SE3d T_world_j = RandomPose(&rng);
  core::Vector6d sigmas;
  sigmas << 0.1, 0.2, 0.05, 0.01, 0.02, 0.03;
  const core::Matrix6d information = sigmas.cwiseAbs2().cwiseInverse().asDiagonal();
  const std::unique_ptr<ceres::CostFunction> cost(
      RelativePoseFactor::Create(T_world_i.inverse() * T_world_j, information));
  core::Vector6d delta;
  delta << 0.03, -0.05, 0.02, 0.01, -0.02, 0.015;
  const core::Vector6d residual =
      Evaluate(*cost, T_world_i, PerturbRight(T_world_j, delta)).residual;
  EXPECT_TRUE(residual.isApprox(delta.cwiseQuotient(sigmas), 1e-10)) << residual.transpose();
}

// With pose i held fixed, the factor is the two-pose one: same residual, and the same
// Jacobian for pose j.
TEST(RelativePoseFactorTest, FixedFromIsTheTwoPoseFactorWithPoseIHeld) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 3; ++trial) {
    const core::SE3d T_world_i = RandomPose(&rng);
    const core::SE3d T_world_j = RandomPose(&rng);
    const core::SE3d T_i_j = T_world_i.inverse() * RandomPose(&rng);
    const core::Matrix6d information = RandomInformation(&rng);
    const std::unique_ptr<ceres::CostFunction> both(RelativePoseFactor::Create(T_i_j, information));
    const std::unique_ptr<ceres::CostFunction> fixed(
        RelativePoseFactor::CreateFromFixed(T_world_i, T_i_j, information));
    ASSERT_EQ(fixed->parameter_block_sizes().size(), 1u);
    const Evaluation expected = Evaluate(*both, T_world_i, T_world_j);
    const std::array<double, kPoseSize> pose_j = PoseToArray(T_world_j);
    const double* parameters[] = {pose_j.data()};
    core::Vector6d residual;
    RowMajor76 d_r_d_pose_j;
    double* jacobians[] = {d_r_d_pose_j.data()};
    ASSERT_TRUE(fixed->Evaluate(parameters, residual.data(), jacobians));
    EXPECT_TRUE(residual.isApprox(expected.residual, 1e-12));
    EXPECT_TRUE(d_r_d_pose_j.isApprox(expected.d_r_d_pose_j, 1e-12));
  }
}

TEST(RelativePoseFactorTest, JacobiansMatchNumericOnTheManifold) {
  std::mt19937 rng(3);
  const PoseManifold manifold;
  const std::vector<const ceres::Manifold*> manifolds = {&manifold, &manifold};
  for (int trial = 0; trial < 12; ++trial) {
    const core::SE3d T_world_i = RandomPose(&rng);
    const core::SE3d T_world_j = RandomPose(&rng);
    const core::Matrix6d information =
        trial % 2 == 0 ? RandomInformation(&rng) : FlatGroundInformation(&rng);
    // A measurement unrelated to the current relative pose: large residuals.
    const std::unique_ptr<ceres::CostFunction> cost(
        RelativePoseFactor::Create(RandomPose(&rng), information));
    const std::array<double, kPoseSize> pose_i = PoseToArray(T_world_i);
    const std::array<double, kPoseSize> pose_j = PoseToArray(T_world_j);
    const double* parameters[] = {pose_i.data(), pose_j.data()};
    const ceres::GradientChecker checker(cost.get(), &manifolds, CheckerOptions());
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(parameters, 1e-6, &results)) << results.error_log;
  }
}

TEST(RelativePoseFactorTest, RankDeficientInformationConstrainsNothingAlongItsNullDirections) {
  std::mt19937 rng(4);
  for (int trial = 0; trial < 5; ++trial) {
    const core::SE3d T_world_i = RandomPose(&rng);
    const core::SE3d T_world_j = RandomPose(&rng);
    const core::Matrix6d information = FlatGroundInformation(&rng);
    const RelativePoseFactor factor(T_world_i.inverse() * T_world_j, information);
    EXPECT_TRUE((factor.sqrt_information().transpose() * factor.sqrt_information())
                    .isApprox(information, 1e-10));
    const std::unique_ptr<ceres::CostFunction> cost(
        RelativePoseFactor::Create(T_world_i.inverse() * T_world_j, information));
    const Evaluation at_truth = Evaluate(*cost, T_world_i, T_world_j);
    const Eigen::Matrix<double, 6, 6> d_r_d_j =
        SolverTangentJacobian(at_truth.d_r_d_pose_j, T_world_j);
    const double scale = d_r_d_j.norm();
    for (int axis = 0; axis < 6; ++axis) {
      const core::Vector6d n = core::Vector6d::Unit(axis);
      const double response = (d_r_d_j * SolverTangentOfRightPerturbation(T_world_j, n)).norm();
      const bool observed = axis >= 2 && axis <= 4;  // dp_z, dtheta_x, dtheta_y
      if (observed) {
        EXPECT_GT(response, 1e-3 * scale) << "axis " << axis;
      } else {
        EXPECT_LT(response, 1e-12 * scale) << "axis " << axis;
      }
    }
    // Away from the truth the Jacobian still has only rank 3: the zero rows stay zero.
    const core::SE3d T_world_i_away = RandomPose(&rng);
    const core::SE3d T_world_j_away = RandomPose(&rng);
    const Evaluation away = Evaluate(*cost, T_world_i_away, T_world_j_away);
    Eigen::Matrix<double, 6, 12> stacked;
    stacked << SolverTangentJacobian(away.d_r_d_pose_i, T_world_i_away),
        SolverTangentJacobian(away.d_r_d_pose_j, T_world_j_away);
    Eigen::FullPivHouseholderQR<Eigen::MatrixXd> qr(stacked);
    qr.setThreshold(1e-10);
    EXPECT_EQ(qr.rank(), 3);
  }
}

TEST(RelativePoseFactorTest, RejectsAnIndefiniteInformation) {
  core::Matrix6d information = core::Matrix6d::Identity();
  information(5, 5) = -1.0;
  EXPECT_THROW(RelativePoseFactor(core::SE3d(), information), core::DegenerateInputError);
}

}  // namespace
}  // namespace perch::factors
