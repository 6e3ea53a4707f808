// Static start (gravity from a still IMU) and moving start (visual-inertial alignment),
// and the reasons reported while initialization is not possible yet.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "backend/initialization.h"
#include "core/lie.h"
#include "core/time.h"
#include "tests/backend/synthetic_vio.h"
#include "tests/support/synthetic_motion.h"

namespace perch::backend {
namespace {

constexpr double kGravity = 9.81;
constexpr double kDegToRad = M_PI / 180.0;

// Still IMU at R_world_body with white noise of EuRoC's densities at 200 Hz.
std::vector<core::ImuSample> StillImu(const Eigen::Matrix3d& R_world_body,
                                      const Eigen::Vector3d& gyro_bias, double duration_s,
                                      uint32_t seed) {
  const core::ImuCalibration imu = test::EurocImuCalibration();
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const auto noise = [&](double density) -> Eigen::Vector3d {
    return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)) * density *
           std::sqrt(imu.rate_hz);
  };
  std::vector<core::ImuSample> samples;
  for (int k = 0; k <= static_cast<int>(duration_s * imu.rate_hz); ++k) {
    core::ImuSample sample;
    sample.t_ns = core::SecondsToNs(k / imu.rate_hz);
    sample.gyro = gyro_bias + noise(imu.gyro_noise_density);
    sample.accel =
        R_world_body.transpose() * Eigen::Vector3d(0, 0, kGravity) + noise(imu.accel_noise_density);
    samples.push_back(sample);
  }
  return samples;
}

TEST(StaticInitializationTest, RecoversGravityDirectionAndGyroBias) {
  const Eigen::Matrix3d R_world_body =
      core::ExpSO3Matrix(Eigen::Vector3d(0.15, -0.25, 1.1));  // tilted and yawed
  const Eigen::Vector3d gyro_bias(0.01, -0.02, 0.005);
  const StaticInitialization init =
      InitializeStatic(StillImu(R_world_body, gyro_bias, 1.5, 1), test::EurocImuCalibration(),
                       StaticInitConfig(), kGravity);
  ASSERT_TRUE(init.ok) << init.reason;
  // Gravity ("up") in the body frame, estimated against true.
  const Eigen::Vector3d up_true = R_world_body.transpose() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_estimated =
      init.state.T_world_body().rotationMatrix().transpose() * Eigen::Vector3d::UnitZ();
  const double error_deg = std::acos(std::min(1.0, up_true.dot(up_estimated))) / kDegToRad;
  std::printf("static start: gravity direction error %.4f deg\n", error_deg);
  EXPECT_LT(error_deg, 0.5);
  EXPECT_LT((init.state.gyro_bias_vector() - gyro_bias).norm(), 1e-3);
  EXPECT_EQ(init.state.v_world(), Eigen::Vector3d::Zero());
}

TEST(StaticInitializationTest, ReportsWhyItCannotInitializeYet) {
  const core::ImuCalibration imu = test::EurocImuCalibration();
  const StaticInitConfig config;
  EXPECT_EQ(InitializeStatic({}, imu, config, kGravity).reason, "need 2 IMU samples, have 0");

  const std::vector<core::ImuSample> short_still =
      StillImu(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), 0.4, 2);
  EXPECT_EQ(InitializeStatic(short_still, imu, config, kGravity).reason,
            "need 1.00 s of IMU samples, have 0.40 s");

  // Shaking: the specific force alternates by +-0.8 m/s^2 along x (std exactly 0.8).
  std::vector<core::ImuSample> shaking;
  for (int k = 0; k <= 300; ++k) {
    core::ImuSample sample;
    sample.t_ns = core::SecondsToNs(k / 200.0);
    sample.accel = Eigen::Vector3d((k % 2 == 0 ? 0.8 : -0.8), 0.0, kGravity);
    shaking.push_back(sample);
  }
  shaking.pop_back();  // an even count, so the window holds equal halves
  EXPECT_EQ(InitializeStatic(shaking, imu, config, kGravity).reason,
            "not static: accel std 0.80 m/s^2 > 0.30");

  std::vector<core::ImuSample> rotating =
      StillImu(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), 1.5, 3);
  for (size_t k = 0; k < rotating.size(); ++k) rotating[k].gyro.z() = k % 2 == 0 ? 0.1 : -0.1;
  EXPECT_EQ(InitializeStatic(rotating, imu, config, kGravity).reason,
            "not static: gyro std 0.100 rad/s > 0.050");

  std::vector<core::ImuSample> free_fall =
      StillImu(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), 1.5, 4);
  for (core::ImuSample& sample : free_fall) sample.accel.z() -= 2.0;
  EXPECT_EQ(InitializeStatic(free_fall, imu, config, kGravity).reason,
            "mean specific force 7.81 m/s^2 is not gravity (9.81 +- 0.50)");
}

// Visual poses of the Figure-8 motion in a visual frame tilted and shifted against the
// world, with the IMU segments between them.
struct AlignmentCase {
  std::vector<AlignmentFrame> frames;
  std::vector<core::ImuSegment> segments;
  std::vector<test::MotionState> truth;
  Eigen::Matrix3d R_visual_world;
};

AlignmentCase MakeAlignmentCase(int num_frames, double position_scale) {
  const test::SyntheticMotion motion = test::SyntheticMotion::Figure8();
  const core::ImuCalibration imu = test::EurocImuCalibration();
  AlignmentCase c;
  c.R_visual_world = core::ExpSO3Matrix(Eigen::Vector3d(0.3, -0.2, 0.8));
  const core::SE3d T_visual_world(c.R_visual_world, Eigen::Vector3d(1.0, -2.0, 0.5));
  std::mt19937 rng(5);
  std::normal_distribution<double> normal(0.0, 1.0);
  const auto noise = [&](double density) -> Eigen::Vector3d {
    return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)) * density *
           std::sqrt(imu.rate_hz);
  };
  const int64_t step_ns = core::SecondsToNs(0.1);
  const int64_t end_ns = step_ns * (num_frames - 1);
  std::vector<core::ImuSample> samples = motion.ImuSamples(0, end_ns, imu.rate_hz);
  for (core::ImuSample& sample : samples) {
    sample.gyro += noise(imu.gyro_noise_density) + Eigen::Vector3d(0.003, -0.002, 0.004);
    sample.accel += noise(imu.accel_noise_density);
  }
  for (int k = 0; k < num_frames; ++k) {
    const int64_t t_ns = k * step_ns;
    const test::MotionState state = motion.StateAt(core::NsToSeconds(t_ns));
    core::SE3d T_visual_body = T_visual_world * state.T_world_body();
    T_visual_body.translation() *= position_scale;
    c.frames.push_back({t_ns, T_visual_body});
    c.truth.push_back(state);
    if (k > 0) c.segments.push_back(core::CutImuSegment(samples, t_ns - step_ns, t_ns));
  }
  return c;
}

// The estimated world differs from the true one by a yaw only; returns that rotation.
Eigen::Matrix3d CheckGravityAligned(const VisualInertialAlignment& alignment,
                                    const AlignmentCase& c) {
  const Eigen::Matrix3d R_world_true_world =
      alignment.q_world_visual.toRotationMatrix() * c.R_visual_world;
  const double tilt = std::acos(
      std::min(1.0, (R_world_true_world * Eigen::Vector3d::UnitZ()).dot(Eigen::Vector3d::UnitZ())));
  std::printf("alignment: gravity direction error %.4f deg\n", tilt / kDegToRad);
  EXPECT_LT(tilt, 0.5 * kDegToRad);
  return R_world_true_world;
}

TEST(VisualInertialAlignmentTest, RecoversVelocityAndGravityFromStereoPoses) {
  const AlignmentCase c = MakeAlignmentCase(10, 1.0);
  const VisualInertialAlignment alignment =
      AlignVisualInertial(c.frames, c.segments, test::EurocImuCalibration(), AlignmentConfig(),
                          factors::ImuPreintegrationConfig());
  ASSERT_TRUE(alignment.ok) << alignment.reason;
  const Eigen::Matrix3d R = CheckGravityAligned(alignment, c);
  EXPECT_NEAR(alignment.gravity_visual.norm(), kGravity, 0.3);
  EXPECT_LT((alignment.gyro_bias - Eigen::Vector3d(0.003, -0.002, 0.004)).norm(), 2e-3);
  ASSERT_EQ(alignment.states.size(), c.frames.size());
  double worst_velocity_error = 0.0;
  for (size_t k = 0; k < c.frames.size(); ++k) {
    worst_velocity_error = std::max(
        worst_velocity_error, (alignment.states[k].v_world() - R * c.truth[k].v_world).norm());
  }
  std::printf("alignment: worst velocity error %.4f m/s\n", worst_velocity_error);
  EXPECT_LT(worst_velocity_error, 0.05);
}

TEST(VisualInertialAlignmentTest, EstimatesScaleOfMonocularPoses) {
  const AlignmentCase c = MakeAlignmentCase(12, 0.5);
  AlignmentConfig config;
  config.estimate_scale = true;
  const VisualInertialAlignment alignment =
      AlignVisualInertial(c.frames, c.segments, test::EurocImuCalibration(), config,
                          factors::ImuPreintegrationConfig());
  ASSERT_TRUE(alignment.ok) << alignment.reason;
  CheckGravityAligned(alignment, c);
  EXPECT_NEAR(alignment.scale, 2.0, 0.02);
}

TEST(VisualInertialAlignmentTest, ReportsWhyItCannotInitializeYet) {
  const AlignmentCase c = MakeAlignmentCase(10, 1.0);
  const core::ImuCalibration imu = test::EurocImuCalibration();
  const factors::ImuPreintegrationConfig preintegration;
  const std::vector<AlignmentFrame> two(c.frames.begin(), c.frames.begin() + 2);
  const std::vector<core::ImuSegment> one(c.segments.begin(), c.segments.begin() + 1);
  EXPECT_EQ(AlignVisualInertial(two, one, imu, AlignmentConfig(), preintegration).reason,
            "need 5 keyframes, have 2");

  // Constant velocity, no rotation: the IMU sees only gravity, scale is unobservable.
  AlignmentCase still = c;
  for (size_t k = 0; k < still.frames.size(); ++k) {
    still.frames[k].T_visual_body = core::SE3d();
    if (k + 1 < still.frames.size()) {
      for (core::ImuSample& sample : still.segments[k].samples) {
        sample.gyro.setZero();
        sample.accel = Eigen::Vector3d(0, 0, kGravity);
      }
    }
  }
  AlignmentConfig mono;
  mono.estimate_scale = true;
  EXPECT_EQ(AlignVisualInertial(still.frames, still.segments, imu, mono, preintegration).reason,
            "not enough motion: accel excitation 0.00 m/s^2 < 0.20");

  // Visual poses that disagree with the IMU (positions scaled by 3 without estimating
  // scale) give a gravity far from 9.81.
  AlignmentCase wrong = MakeAlignmentCase(10, 3.0);
  const std::string reason =
      AlignVisualInertial(wrong.frames, wrong.segments, imu, AlignmentConfig(), preintegration)
          .reason;
  EXPECT_EQ(reason.substr(0, 18), "gravity magnitude ") << reason;
  EXPECT_NE(reason.find(" m/s^2 differs from 9.81 by more than 1.00"), std::string::npos) << reason;
}

}  // namespace
}  // namespace perch::backend
