#include "factors/imu_factor.h"

#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <array>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include "core/lie.h"
#include "core/time.h"
#include "factors/imu_preintegration.h"
#include "tests/support/synthetic_motion.h"

namespace perch::factors {
namespace {

using test::ImuBiases;
using test::SyntheticMotion;
using Vector15d = Eigen::Matrix<double, 15, 1>;
using PoseManifold =
    ceres::ProductManifold<ceres::EuclideanManifold<3>, ceres::EigenQuaternionManifold>;

constexpr int64_t kT0Ns = 200'000'000;
constexpr int64_t kT1Ns = 700'000'000;  // keyframes 0.5 s apart

const ImuBiases kBiases{Eigen::Vector3d(0.012, -0.021, 0.017), Eigen::Vector3d(0.15, -0.08, 0.22)};
const core::SE3d kTBodyImu(core::ExpSO3(Eigen::Vector3d(0.4, -0.3, 1.2)),
                           Eigen::Vector3d(0.1, -0.08, 0.06));

// Parameter blocks of one keyframe in the project-wide layout.
struct KeyframeBlocks {
  std::array<double, 7> pose;  // p_world_body, q_world_body (x y z w)
  std::array<double, 3> v;
  std::array<double, 3> bg;
  std::array<double, 3> ba;
};

KeyframeBlocks Blocks(const BodyState& state, const ImuBiases& biases) {
  KeyframeBlocks blocks;
  const Eigen::Vector3d& p = state.T_world_body.translation();
  const Eigen::Quaterniond& q = state.T_world_body.quaternion();
  blocks.pose = {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
  blocks.v = {state.v_world.x(), state.v_world.y(), state.v_world.z()};
  blocks.bg = {biases.gyro.x(), biases.gyro.y(), biases.gyro.z()};
  blocks.ba = {biases.accel.x(), biases.accel.y(), biases.accel.z()};
  return blocks;
}

std::vector<const double*> Pointers(const KeyframeBlocks& i, const KeyframeBlocks& j) {
  return {i.pose.data(), i.v.data(), i.bg.data(), i.ba.data(),
          j.pose.data(), j.v.data(), j.bg.data(), j.ba.data()};
}

Vector15d RawResidual(const ImuFactor& factor, const KeyframeBlocks& i, const KeyframeBlocks& j) {
  Vector15d raw;
  EXPECT_TRUE(factor.RawResidual(i.pose.data(), i.v.data(), i.bg.data(), i.ba.data(), j.pose.data(),
                                 j.v.data(), j.bg.data(), j.ba.data(), &raw));
  return raw;
}

BodyState TrueState(const SyntheticMotion& motion, int64_t t_ns) {
  const test::MotionState s = motion.StateAt(core::NsToSeconds(t_ns));
  return {s.T_world_body(), s.v_world};
}

// The segment [kT0Ns, kT1Ns] shifted by shift_ns (a camera stamped late, see the time-offset
// tests).
ImuPreintegration Preintegrate(const SyntheticMotion& motion, double rate_hz,
                               int64_t shift_ns = 0) {
  core::ImuCalibration imu = test::EurocImuCalibration(rate_hz);
  imu.T_body_imu = kTBodyImu;
  ImuPreintegrationConfig config;
  config.gravity_m_s2 = test::kSyntheticGravity;
  const int64_t t0 = kT0Ns + shift_ns;
  const int64_t t1 = kT1Ns + shift_ns;
  const core::ImuSegment segment{t0, t1, motion.ImuSamples(t0, t1, rate_hz, kTBodyImu, kBiases)};
  return ImuPreintegration(segment, imu, config, kBiases.gyro, kBiases.accel);
}

TEST(ImuFactorTest, ZeroResidualAtTheTruth) {
  const SyntheticMotion motion = SyntheticMotion::Figure8();
  const ImuPreintegration preintegration = Preintegrate(motion, 1000.0);
  const ImuFactor factor = ImuFactor::FromPreintegration(preintegration);
  const KeyframeBlocks i = Blocks(TrueState(motion, kT0Ns), kBiases);
  const KeyframeBlocks j = Blocks(TrueState(motion, kT1Ns), kBiases);
  // Integration error of the midpoint rule at 1 kHz over 0.5 s.
  const Vector15d raw = RawResidual(factor, i, j);
  EXPECT_LT(raw.head<3>().norm(), 1e-6);
  EXPECT_LT(raw.segment<3>(3).norm(), 1e-5);
  EXPECT_LT(raw.segment<3>(6).norm(), 1e-5);
  EXPECT_TRUE(raw.tail<6>().isZero(0.0));

  // At the preintegration's own prediction the residual vanishes up to rounding.
  const KeyframeBlocks predicted = Blocks(
      preintegration.Predict(TrueState(motion, kT0Ns), kBiases.gyro, kBiases.accel), kBiases);
  EXPECT_LT(RawResidual(factor, i, predicted).norm(), 1e-12);

  std::unique_ptr<ceres::CostFunction> cost(ImuFactor::Create(preintegration));
  ASSERT_EQ(cost->num_residuals(), 15);
  EXPECT_EQ(cost->parameter_block_sizes(), (std::vector<int32_t>{7, 3, 3, 3, 7, 3, 3, 3}));
  Vector15d whitened;
  ASSERT_TRUE(cost->Evaluate(Pointers(i, predicted).data(), whitened.data(), nullptr));
  EXPECT_LT(whitened.norm(), 1e-6);
}

TEST(ImuFactorTest, WhitensWithTheSqrtInformation) {
  const SyntheticMotion motion = SyntheticMotion::Accelerating();
  const ImuPreintegration preintegration = Preintegrate(motion, 200.0);
  const ImuFactor from_preintegration = ImuFactor::FromPreintegration(preintegration);
  const Matrix15d& S = from_preintegration.sqrt_information();
  EXPECT_TRUE(((S.transpose() * S) * preintegration.FactorCovariance())
                  .isApprox(Matrix15d::Identity(), 1e-8));

  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Matrix15d sqrt_information = Matrix15d::NullaryExpr([&] { return unit(rng); });
  const ImuFactor factor(preintegration.preintegrated(), sqrt_information, kTBodyImu,
                         SyntheticMotion::GravityWorld());
  const KeyframeBlocks i = Blocks(TrueState(motion, kT0Ns), {});
  const KeyframeBlocks j = Blocks(TrueState(motion, kT1Ns + 50'000'000), kBiases);
  const Vector15d raw = RawResidual(factor, i, j);
  ASSERT_GT(raw.norm(), 0.1);
  std::unique_ptr<ceres::CostFunction> cost(ImuFactor::CreateCostFunction(factor));
  Vector15d whitened;
  ASSERT_TRUE(cost->Evaluate(Pointers(i, j).data(), whitened.data(), nullptr));
  EXPECT_LT((whitened - sqrt_information * raw).norm(), 1e-12 * whitened.norm());
}

// A random state near `state`: rotation up to ~0.5 rad, position and velocity up to ~0.5.
BodyState Perturb(const BodyState& state, std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(-0.3, 0.3);
  auto random_vector = [&] { return Eigen::Vector3d(unit(rng), unit(rng), unit(rng)); };
  BodyState out;
  out.T_world_body = core::SE3d(core::ExpSO3(random_vector()) * state.T_world_body.quaternion(),
                                state.T_world_body.translation() + random_vector());
  out.v_world = state.v_world + random_vector();
  return out;
}

ImuBiases PerturbBiases(std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  ImuBiases biases = kBiases;
  for (int axis = 0; axis < 3; ++axis) {
    biases.gyro(axis) += 0.01 * unit(rng);
    biases.accel(axis) += 0.1 * unit(rng);
  }
  return biases;
}

TEST(ImuFactorTest, GradientCheckOnTheManifolds) {
  const SyntheticMotion motion = SyntheticMotion::Figure8();
  const ImuPreintegration preintegration = Preintegrate(motion, 200.0);
  std::unique_ptr<ceres::CostFunction> cost(ImuFactor::Create(preintegration));
  const PoseManifold pose_manifold;
  const std::vector<const ceres::Manifold*> manifolds = {&pose_manifold, nullptr, nullptr, nullptr,
                                                         &pose_manifold, nullptr, nullptr, nullptr};
  // Ridders' default first step (1e-2 of the parameter) is so large for the quaternion
  // coordinates that its extrapolation stays ~1e-5 off at some points; from 1e-3 the
  // numeric Jacobians agree with autodiff to ~1e-9.
  ceres::NumericDiffOptions numeric_options;
  numeric_options.ridders_relative_initial_step_size = 1e-3;
  const ceres::GradientChecker checker(cost.get(), &manifolds, numeric_options);

  std::mt19937 rng(11);
  for (int point = 0; point < 12; ++point) {
    const KeyframeBlocks i = Blocks(Perturb(TrueState(motion, kT0Ns), rng), PerturbBiases(rng));
    const KeyframeBlocks j = Blocks(Perturb(TrueState(motion, kT1Ns), rng), PerturbBiases(rng));
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(Pointers(i, j).data(), 1e-7, &results))
        << "point " << point << ": " << results.error_log;
  }
}

// ImuCostFunction against autodiff of ImuFactor::operator(), in the solver tangent (J P)
// where the ambient Jacobians legitimately differ.
TEST(ImuFactorTest, AnalyticJacobiansEqualAutodiff) {
  const SyntheticMotion motion = SyntheticMotion::Figure8();
  const ImuFactor factor = ImuFactor::FromPreintegration(Preintegrate(motion, 200.0));
  const ImuCostFunction analytic(factor);
  const ceres::AutoDiffCostFunction<ImuFactor, 15, 7, 3, 3, 3, 7, 3, 3, 3> autodiff(
      new ImuFactor(factor));
  const PoseManifold pose_manifold;
  std::mt19937 rng(5);
  for (int point = 0; point < 8; ++point) {
    const KeyframeBlocks i = Blocks(Perturb(TrueState(motion, kT0Ns), rng), PerturbBiases(rng));
    const KeyframeBlocks j = Blocks(Perturb(TrueState(motion, kT1Ns), rng), PerturbBiases(rng));
    const std::vector<const double*> parameters = Pointers(i, j);
    const std::array<int, 8> sizes = {7, 3, 3, 3, 7, 3, 3, 3};
    std::array<std::vector<double>, 8> J_analytic;
    std::array<std::vector<double>, 8> J_autodiff;
    std::array<double*, 8> analytic_pointers;
    std::array<double*, 8> autodiff_pointers;
    for (int b = 0; b < 8; ++b) {
      J_analytic[b].resize(15 * sizes[b]);
      J_autodiff[b].resize(15 * sizes[b]);
      analytic_pointers[b] = J_analytic[b].data();
      autodiff_pointers[b] = J_autodiff[b].data();
    }
    Vector15d r_analytic;
    Vector15d r_autodiff;
    ASSERT_TRUE(analytic.Evaluate(parameters.data(), r_analytic.data(), analytic_pointers.data()));
    ASSERT_TRUE(autodiff.Evaluate(parameters.data(), r_autodiff.data(), autodiff_pointers.data()));
    EXPECT_LT((r_analytic - r_autodiff).cwiseAbs().maxCoeff(),
              1e-12 * std::max(1.0, r_autodiff.cwiseAbs().maxCoeff()));
    for (int b = 0; b < 8; ++b) {
      using RowMajor = Eigen::Matrix<double, 15, Eigen::Dynamic, Eigen::RowMajor>;
      Eigen::MatrixXd tangent_analytic = Eigen::Map<RowMajor>(J_analytic[b].data(), 15, sizes[b]);
      Eigen::MatrixXd tangent_autodiff = Eigen::Map<RowMajor>(J_autodiff[b].data(), 15, sizes[b]);
      if (sizes[b] == 7) {
        Eigen::Matrix<double, 7, 6, Eigen::RowMajor> P;
        ASSERT_TRUE(pose_manifold.PlusJacobian(parameters[b], P.data()));
        tangent_analytic = tangent_analytic * P;
        tangent_autodiff = tangent_autodiff * P;
      }
      const double scale = std::max(1.0, tangent_autodiff.cwiseAbs().maxCoeff());
      EXPECT_LT((tangent_analytic - tangent_autodiff).cwiseAbs().maxCoeff(), 1e-9 * scale)
          << "point " << point << ", block " << b;
    }
  }
}

// Keyframe states at the true IMU times kT0Ns, kT1Ns, camera stamps kTrueOffsetS later, the
// segment cut at the stamps minus a wrong offset of 0: the time-offset factor at the true
// offset explains the shift (to second order), without it the residual is large.
constexpr double kTrueOffsetS = 0.004;

TEST(ImuFactorTest, TimeOffsetExplainsAShiftedSegment) {
  const SyntheticMotion motion = SyntheticMotion::Figure8();
  const ImuPreintegration shifted =
      Preintegrate(motion, 1000.0, static_cast<int64_t>(kTrueOffsetS * 1e9));
  const ImuFactor factor(shifted.preintegrated(), Matrix15d::Identity(), kTBodyImu,
                         SyntheticMotion::GravityWorld(), /*time_offset_linearization_s=*/0.0);
  const KeyframeBlocks i = Blocks(TrueState(motion, kT0Ns), kBiases);
  const KeyframeBlocks j = Blocks(TrueState(motion, kT1Ns), kBiases);
  const auto residual = [&](double td) {
    Vector15d raw;
    EXPECT_TRUE(factor.RawResidualWithTimeOffset(i.pose.data(), i.v.data(), i.bg.data(),
                                                 i.ba.data(), j.pose.data(), j.v.data(),
                                                 j.bg.data(), j.ba.data(), &td, &raw));
    return raw;
  };
  const Vector15d uncorrected = residual(0.0);
  const Vector15d corrected = residual(kTrueOffsetS);
  EXPECT_TRUE(uncorrected.isApprox(RawResidual(factor, i, j), 1e-12));
  for (int block = 0; block < 3; ++block) {
    EXPECT_GT(uncorrected.segment<3>(3 * block).norm(), 1e-3) << "block " << block;
    EXPECT_LT(corrected.segment<3>(3 * block).norm(),
              0.05 * uncorrected.segment<3>(3 * block).norm())
        << "block " << block;
  }
}

TEST(ImuFactorTest, TimeOffsetGradientCheckOnTheManifolds) {
  const SyntheticMotion motion = SyntheticMotion::Figure8();
  const ImuPreintegration shifted = Preintegrate(motion, 1000.0, 2'000'000);
  std::unique_ptr<ceres::CostFunction> cost(ImuFactor::CreateWithTimeOffset(shifted, 0.001));
  EXPECT_EQ(cost->parameter_block_sizes(), (std::vector<int32_t>{7, 3, 3, 3, 7, 3, 3, 3, 1}));
  const PoseManifold pose_manifold;
  const std::vector<const ceres::Manifold*> manifolds = {&pose_manifold, nullptr,        nullptr,
                                                         nullptr,        &pose_manifold, nullptr,
                                                         nullptr,        nullptr,        nullptr};
  ceres::NumericDiffOptions numeric_options;
  numeric_options.ridders_relative_initial_step_size = 1e-3;
  const ceres::GradientChecker checker(cost.get(), &manifolds, numeric_options);
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> offset(-0.01, 0.01);
  for (int point = 0; point < 12; ++point) {
    const KeyframeBlocks i = Blocks(Perturb(TrueState(motion, kT0Ns), rng), PerturbBiases(rng));
    const KeyframeBlocks j = Blocks(Perturb(TrueState(motion, kT1Ns), rng), PerturbBiases(rng));
    const double td = offset(rng);
    std::vector<const double*> parameters = Pointers(i, j);
    parameters.push_back(&td);
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(parameters.data(), 1e-7, &results))
        << "point " << point << ": " << results.error_log;
  }
}

TEST(ImuFactorTest, RecoversTheEndStateInASolve) {
  const SyntheticMotion motion = SyntheticMotion::Figure8();
  const ImuPreintegration preintegration = Preintegrate(motion, 1000.0);
  KeyframeBlocks i = Blocks(TrueState(motion, kT0Ns), kBiases);
  const BodyState truth_j = TrueState(motion, kT1Ns);
  std::mt19937 rng(3);
  KeyframeBlocks j = Blocks(Perturb(truth_j, rng), kBiases);

  ceres::Problem problem;
  problem.AddResidualBlock(ImuFactor::Create(preintegration), nullptr, i.pose.data(), i.v.data(),
                           i.bg.data(), i.ba.data(), j.pose.data(), j.v.data(), j.bg.data(),
                           j.ba.data());
  for (double* block : {i.pose.data(), j.pose.data()}) {
    problem.SetManifold(block, new PoseManifold);
  }
  for (double* block : {i.pose.data(), i.v.data(), i.bg.data(), i.ba.data()}) {
    problem.SetParameterBlockConstant(block);
  }
  ceres::Solver::Options options;
  options.max_num_iterations = 20;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();

  const Eigen::Quaterniond q_j(j.pose[6], j.pose[3], j.pose[4], j.pose[5]);
  EXPECT_LT(core::AngleBetween(q_j, truth_j.T_world_body.quaternion()), 1e-6);
  EXPECT_LT((Eigen::Vector3d(j.pose[0], j.pose[1], j.pose[2]) - truth_j.T_world_body.translation())
                .norm(),
            1e-5);
  EXPECT_LT((Eigen::Vector3d(j.v[0], j.v[1], j.v[2]) - truth_j.v_world).norm(), 1e-5);
}

TEST(ImuFactorTest, ReturnsFalseWhenTheResidualCannotBeEvaluated) {
  const SyntheticMotion motion = SyntheticMotion::ConstantRotation();
  const ImuPreintegration preintegration = Preintegrate(motion, 200.0);
  const KeyframeBlocks i = Blocks(TrueState(motion, kT0Ns), kBiases);
  const KeyframeBlocks j = Blocks(TrueState(motion, kT1Ns), kBiases);
  Vector15d residual;
  std::array<double, 15 * 7> jacobian_pose;
  std::vector<double*> jacobians(8, nullptr);
  jacobians[0] = jacobian_pose.data();

  PreintegratedImu zero_dt = preintegration.preintegrated();
  zero_dt.dt_s = 0.0;
  const Matrix15d identity = Matrix15d::Identity();
  std::unique_ptr<ceres::CostFunction> zero_dt_cost(ImuFactor::CreateCostFunction(
      ImuFactor(zero_dt, identity, kTBodyImu, SyntheticMotion::GravityWorld())));
  EXPECT_FALSE(zero_dt_cost->Evaluate(Pointers(i, j).data(), residual.data(), nullptr));
  EXPECT_FALSE(zero_dt_cost->Evaluate(Pointers(i, j).data(), residual.data(), jacobians.data()));
  PreintegratedImu negative_dt = zero_dt;
  negative_dt.dt_s = -0.5;
  const ImuFactor negative(negative_dt, identity, kTBodyImu, SyntheticMotion::GravityWorld());
  EXPECT_FALSE(negative.RawResidual(i.pose.data(), i.v.data(), i.bg.data(), i.ba.data(),
                                    j.pose.data(), j.v.data(), j.bg.data(), j.ba.data(),
                                    &residual));

  std::unique_ptr<ceres::CostFunction> cost(ImuFactor::Create(preintegration));
  ASSERT_TRUE(cost->Evaluate(Pointers(i, j).data(), residual.data(), jacobians.data()));
  KeyframeBlocks bad_velocity = j;
  bad_velocity.v[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(cost->Evaluate(Pointers(i, bad_velocity).data(), residual.data(), nullptr));
  EXPECT_FALSE(cost->Evaluate(Pointers(i, bad_velocity).data(), residual.data(), jacobians.data()));
  KeyframeBlocks bad_bias = i;
  bad_bias.ba[0] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(cost->Evaluate(Pointers(bad_bias, j).data(), residual.data(), nullptr));
}

}  // namespace
}  // namespace perch::factors
