#include "factors/prior_factors.h"

#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <array>
#include <memory>
#include <random>
#include <vector>

#include "core/lie.h"
#include "factors/pose_manifold.h"
#include "tests/support/factor_checks.h"

namespace perch::factors {
namespace {

using test::CheckerOptions;
using test::RandomPose;
using test::RandomVector;

// Upper-triangular with a positive diagonal, like a Cholesky factor.
template <int N>
Eigen::Matrix<double, N, N> RandomSqrtInformation(std::mt19937* rng) {
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  Eigen::Matrix<double, N, N> S = Eigen::Matrix<double, N, N>::Zero();
  for (int r = 0; r < N; ++r) {
    S(r, r) = 2.0 + uniform(*rng);
    for (int c = r + 1; c < N; ++c) S(r, c) = uniform(*rng);
  }
  return S;
}

// Ceres' EigenQuaternionManifold rotates by twice its tangent: q <- Exp(2 d) q. The pose
// tangent of PoseMinus is the plain rotation vector, and both are left perturbations.
TEST(PoseManifoldTest, SolverTangentIsHalfThePoseTangent) {
  std::mt19937 rng(7);
  const PoseManifold manifold;
  for (int trial = 0; trial < 5; ++trial) {
    const std::array<double, kPoseSize> x0 = PoseToArray(RandomPose(&rng));
    const Eigen::Vector3d dp = RandomVector(0.5, &rng);
    const Eigen::Vector3d d = RandomVector(0.3, &rng);
    double solver_delta[kPoseTangentSize] = {dp.x(), dp.y(), dp.z(), d.x(), d.y(), d.z()};
    std::array<double, kPoseSize> x;
    ASSERT_TRUE(manifold.Plus(x0.data(), solver_delta, x.data()));
    const core::SE3d expected(
        core::ExpSO3(Eigen::Vector3d(2.0 * d)) * PoseFromArray(x0.data()).quaternion(),
        PoseFromArray(x0.data()).translation() + dp);
    const Eigen::Matrix<double, 6, 1> pose_delta = PoseMinus(x.data(), x0.data());
    EXPECT_TRUE(pose_delta.head<3>().isApprox(dp, 1e-12));
    EXPECT_TRUE(pose_delta.tail<3>().isApprox(2.0 * d, 1e-12));
    EXPECT_LT(core::AngleBetween(PoseFromArray(x.data()).quaternion(), expected.quaternion()),
              1e-12);
  }
}

TEST(PoseManifoldTest, ArrayRoundTrip) {
  std::mt19937 rng(3);
  const core::SE3d T = RandomPose(&rng);
  const std::array<double, kPoseSize> x = PoseToArray(T);
  EXPECT_EQ(x[6], T.quaternion().w());  // Eigen memory order x y z w
  EXPECT_TRUE(PoseFromArray(x.data()).matrix().isApprox(T.matrix(), 1e-15));
}

TEST(PosePriorFactorTest, ZeroAtThePriorAndWhitenedPoseTangentAway) {
  std::mt19937 rng(11);
  const core::SE3d prior = RandomPose(&rng);
  core::Vector6d sigmas;
  sigmas << 0.1, 0.2, 0.3, 0.01, 0.02, 0.03;
  const core::Matrix6d S = sigmas.cwiseInverse().asDiagonal();
  const std::unique_ptr<ceres::CostFunction> cost(PosePriorFactor::Create(prior, S));

  std::array<double, kPoseSize> x = PoseToArray(prior);
  const double* parameters[] = {x.data()};
  core::Vector6d residual;
  ASSERT_TRUE(cost->Evaluate(parameters, residual.data(), nullptr));
  EXPECT_LT(residual.norm(), 1e-15);

  // x = (p0 + dp, Exp(dtheta) q0) is [dp; dtheta] away in the pose tangent.
  core::Vector6d delta;
  delta << 0.05, -0.1, 0.2, 0.02, -0.01, 0.03;
  x = PoseToArray(core::SE3d(core::ExpSO3(core::Vector6d(delta).tail<3>()) * prior.quaternion(),
                             prior.translation() + delta.head<3>()));
  ASSERT_TRUE(cost->Evaluate(parameters, residual.data(), nullptr));
  EXPECT_TRUE(residual.isApprox(delta.cwiseQuotient(sigmas), 1e-12)) << residual.transpose();
}

TEST(PosePriorFactorTest, SameRotationFromTheOtherQuaternionHemisphereIsZero) {
  std::mt19937 rng(5);
  const core::SE3d prior = RandomPose(&rng);
  const std::unique_ptr<ceres::CostFunction> cost(
      PosePriorFactor::Create(prior, core::Matrix6d::Identity()));
  std::array<double, kPoseSize> x = PoseToArray(prior);
  for (int i = 3; i < kPoseSize; ++i) x[i] = -x[i];
  const double* parameters[] = {x.data()};
  core::Vector6d residual;
  ASSERT_TRUE(cost->Evaluate(parameters, residual.data(), nullptr));
  EXPECT_LT(residual.norm(), 1e-12);
}

TEST(PosePriorFactorTest, JacobiansMatchNumericOnTheManifold) {
  std::mt19937 rng(13);
  const PoseManifold manifold;
  const std::vector<const ceres::Manifold*> manifolds = {&manifold};
  for (int trial = 0; trial < 12; ++trial) {
    const core::SE3d prior = RandomPose(&rng);
    const Eigen::Matrix<double, 6, 6> S = RandomSqrtInformation<6>(&rng);
    const std::unique_ptr<ceres::CostFunction> cost(PosePriorFactor::Create(prior, S));
    const std::array<double, kPoseSize> x = PoseToArray(RandomPose(&rng));
    const double* parameters[] = {x.data()};
    const ceres::GradientChecker checker(cost.get(), &manifolds, CheckerOptions());
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(parameters, 1e-7, &results)) << results.error_log;
  }
}

TEST(Vector3PriorFactorTest, ZeroAtThePriorWhitenedAwayAndJacobianIsS) {
  std::mt19937 rng(17);
  const Eigen::Vector3d prior = RandomVector(2.0, &rng);
  const Eigen::Matrix3d S = RandomSqrtInformation<3>(&rng);
  const std::unique_ptr<ceres::CostFunction> cost(Vector3PriorFactor::Create(prior, S));

  Eigen::Vector3d x = prior;
  const double* parameters[] = {x.data()};
  Eigen::Vector3d residual;
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> jacobian;
  double* jacobians[] = {jacobian.data()};
  ASSERT_TRUE(cost->Evaluate(parameters, residual.data(), jacobians));
  EXPECT_LT(residual.norm(), 1e-15);
  EXPECT_TRUE(jacobian.isApprox(S, 1e-15));

  const Eigen::Vector3d delta(0.1, -0.2, 0.3);
  x = prior + delta;
  ASSERT_TRUE(cost->Evaluate(parameters, residual.data(), nullptr));
  EXPECT_TRUE(residual.isApprox(S * delta, 1e-12));
}

TEST(Vector3PriorFactorTest, JacobiansMatchNumeric) {
  std::mt19937 rng(19);
  const std::vector<const ceres::Manifold*> euclidean = {nullptr};
  for (int trial = 0; trial < 10; ++trial) {
    const std::unique_ptr<ceres::CostFunction> cost(
        Vector3PriorFactor::Create(RandomVector(1.0, &rng), RandomSqrtInformation<3>(&rng)));
    const Eigen::Vector3d x = RandomVector(1.0, &rng);
    const double* parameters[] = {x.data()};
    const ceres::GradientChecker checker(cost.get(), &euclidean, CheckerOptions());
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(parameters, 1e-8, &results)) << results.error_log;
  }
}

}  // namespace
}  // namespace perch::factors
