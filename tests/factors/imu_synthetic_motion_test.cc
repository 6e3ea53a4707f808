// Checks the analytic derivatives of tests/support/synthetic_motion against central
// differences, since the IMU tests take its readings as ground truth.

#include "tests/support/synthetic_motion.h"

#include <gtest/gtest.h>

#include <vector>

#include "core/lie.h"
#include "core/time.h"

namespace perch::test {
namespace {

std::vector<SyntheticMotion> AllMotions() {
  return {SyntheticMotion::ConstantRotation(), SyntheticMotion::Figure8(),
          SyntheticMotion::Accelerating()};
}

const core::SE3d kTBodyImu(core::ExpSO3(Eigen::Vector3d(0.3, -0.2, 0.5)),
                           Eigen::Vector3d(0.1, -0.05, 0.08));

TEST(SyntheticMotionTest, DerivativesMatchCentralDifferences) {
  constexpr double h = 1e-5;
  for (const SyntheticMotion& motion : AllMotions()) {
    for (double t : {0.0, 0.37, 1.1, 2.9}) {
      const MotionState s = motion.StateAt(t);
      const MotionState before = motion.StateAt(t - h);
      const MotionState after = motion.StateAt(t + h);
      EXPECT_LT((s.v_world - (after.p_world_body - before.p_world_body) / (2 * h)).norm(), 1e-8);
      EXPECT_LT((s.a_world - (after.v_world - before.v_world) / (2 * h)).norm(), 1e-8);
      const Eigen::Vector3d omega_numeric =
          core::LogSO3(Eigen::Matrix3d(before.R_world_body.transpose() * after.R_world_body)) /
          (2 * h);
      EXPECT_LT((s.omega_body - omega_numeric).norm(), 1e-8) << "t = " << t;
      EXPECT_LT((s.alpha_body - (after.omega_body - before.omega_body) / (2 * h)).norm(), 1e-8);
    }
  }
}

TEST(SyntheticMotionTest, ImuReadingsMatchDifferentiatedImuPose) {
  constexpr double h = 1e-4;
  const ImuBiases biases{Eigen::Vector3d(0.01, -0.02, 0.03), Eigen::Vector3d(0.1, 0.2, -0.3)};
  for (const SyntheticMotion& motion : AllMotions()) {
    for (double t : {0.2, 0.9, 1.7}) {
      auto imu_pose = [&](double time) { return motion.StateAt(time).T_world_body() * kTBodyImu; };
      const core::SE3d T = imu_pose(t);
      const core::SE3d T_before = imu_pose(t - h);
      const core::SE3d T_after = imu_pose(t + h);
      const Eigen::Vector3d a_world_imu =
          (T_after.translation() - 2.0 * T.translation() + T_before.translation()) / (h * h);
      const Eigen::Vector3d omega_imu =
          core::LogSO3(T_before.quaternion().conjugate() * T_after.quaternion()) / (2 * h);

      const core::ImuSample sample = motion.ImuAt(core::SecondsToNs(t), kTBodyImu, biases);
      EXPECT_EQ(sample.t_ns, core::SecondsToNs(t));
      EXPECT_LT((sample.gyro - biases.gyro - omega_imu).norm(), 1e-7);
      const Eigen::Vector3d a_from_reading =
          T.quaternion() * (sample.accel - biases.accel) + SyntheticMotion::GravityWorld();
      EXPECT_LT((a_from_reading - a_world_imu).norm(), 1e-5) << "t = " << t;
    }
  }
}

TEST(SyntheticMotionTest, AStaticImuReadsMinusGravity) {
  const SyntheticMotion still(Eigen::Matrix3d::Identity(), {}, {});
  const core::ImuSample sample = still.ImuAt(0);
  EXPECT_TRUE(sample.gyro.isZero(0.0));
  EXPECT_EQ(sample.accel, Eigen::Vector3d(0.0, 0.0, kSyntheticGravity));
}

TEST(SyntheticMotionTest, SamplesSpanTheInterval) {
  const SyntheticMotion motion = SyntheticMotion::Figure8();
  const std::vector<core::ImuSample> samples = motion.ImuSamples(1'000'000, 11'500'000, 200.0);
  ASSERT_EQ(samples.size(), 4u);  // 1, 6, 11 ms, then the end at 11.5 ms
  EXPECT_EQ(samples[1].t_ns, 6'000'000);
  EXPECT_EQ(samples.back().t_ns, 11'500'000);
  EXPECT_EQ(motion.ImuSamples(0, 10'000'000, 200.0).size(), 3u);
}

}  // namespace
}  // namespace perch::test
