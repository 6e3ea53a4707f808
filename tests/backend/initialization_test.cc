// Static start (gravity from a still IMU) and moving start (visual-inertial alignment),
// and the reasons reported while initialization is not possible yet.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "backend/initialization.h"
#include "core/config.h"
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

// Visual poses of a motion in a visual frame tilted and shifted against the world, with
// the IMU segments between them (white noise of EuRoC's densities, constant biases).
struct AlignmentCase {
  std::vector<AlignmentFrame> frames;
  std::vector<core::ImuSegment> segments;
  std::vector<test::MotionState> truth;
  Eigen::Matrix3d R_visual_world;
};

const Eigen::Vector3d kGyroBias(0.003, -0.002, 0.004);

AlignmentCase MakeAlignmentCase(
    int num_frames, double position_scale,
    const Eigen::Vector3d& accel_bias = Eigen::Vector3d::Zero(),
    const test::SyntheticMotion& motion = test::SyntheticMotion::Figure8(), uint32_t seed = 5) {
  const core::ImuCalibration imu = test::EurocImuCalibration();
  AlignmentCase c;
  c.R_visual_world = core::ExpSO3Matrix(Eigen::Vector3d(0.3, -0.2, 0.8));
  const core::SE3d T_visual_world(c.R_visual_world, Eigen::Vector3d(1.0, -2.0, 0.5));
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const auto noise = [&](double density) -> Eigen::Vector3d {
    return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)) * density *
           std::sqrt(imu.rate_hz);
  };
  const int64_t step_ns = core::SecondsToNs(0.1);
  const int64_t end_ns = step_ns * (num_frames - 1);
  test::ImuBiases biases;
  biases.gyro = kGyroBias;
  biases.accel = accel_bias;
  std::vector<core::ImuSample> samples =
      motion.ImuSamples(0, end_ns, imu.rate_hz, core::SE3d(), biases);
  for (core::ImuSample& sample : samples) {
    sample.gyro += noise(imu.gyro_noise_density);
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

// Angle between the estimated world z and the true one.
double GravityError(const VisualInertialAlignment& alignment, const AlignmentCase& c) {
  const Eigen::Matrix3d R_world_true_world =
      alignment.q_world_visual.toRotationMatrix() * c.R_visual_world;
  return std::acos(std::min(1.0, (R_world_true_world * Eigen::Vector3d::UnitZ()).z()));
}

// The estimated world differs from the true one by a yaw only; returns that rotation.
Eigen::Matrix3d CheckGravityAligned(const VisualInertialAlignment& alignment,
                                    const AlignmentCase& c) {
  const double tilt = GravityError(alignment, c);
  std::printf("alignment: gravity direction error %.4f deg (posterior sigma %.4f)\n",
              tilt / kDegToRad, alignment.gravity_sigma_rad / kDegToRad);
  EXPECT_LT(tilt, 0.5 * kDegToRad);
  EXPECT_LT(tilt, 3.0 * alignment.gravity_sigma_rad);
  return alignment.q_world_visual.toRotationMatrix() * c.R_visual_world;
}

TEST(VisualInertialAlignmentTest, RecoversVelocityAndGravityFromStereoPoses) {
  const AlignmentCase c = MakeAlignmentCase(10, 1.0);
  const VisualInertialAlignment alignment =
      AlignVisualInertial(c.frames, c.segments, test::EurocImuCalibration(), AlignmentConfig(),
                          factors::ImuPreintegrationConfig());
  ASSERT_TRUE(alignment.ok) << alignment.reason;
  const Eigen::Matrix3d R = CheckGravityAligned(alignment, c);
  EXPECT_NEAR(alignment.gravity_visual.norm(), kGravity, 0.3);
  EXPECT_LT((alignment.gyro_bias - kGyroBias).norm(), 2e-3);
  // No accel bias: the estimate is noise, within its posterior sigma.
  std::printf("alignment: accel bias %.4f m/s^2 (posterior sigma %.4f)\n",
              alignment.accel_bias.norm(), alignment.accel_bias_sigma_m_s2);
  EXPECT_LT(alignment.accel_bias.norm(), 3.0 * alignment.accel_bias_sigma_m_s2);
  ASSERT_EQ(alignment.states.size(), c.frames.size());
  double worst_velocity_error = 0.0;
  for (size_t k = 0; k < c.frames.size(); ++k) {
    worst_velocity_error = std::max(
        worst_velocity_error, (alignment.states[k].v_world() - R * c.truth[k].v_world).norm());
  }
  std::printf("alignment: worst velocity error %.4f m/s\n", worst_velocity_error);
  EXPECT_LT(worst_velocity_error, 0.05);
}

// 2 s of the Figure-8 (its attitude swings by up to 0.8 rad in yaw and 0.3 rad in roll) with
// an accel bias as large as EuRoC's: the refinement recovers it, and without the refinement
// the bias tilts gravity by about |b_a across g| / g. The simulated noise is the datasheet's,
// so with imu_sigma_scale 1 the posterior sigmas are honest and 3 sigma is a real bound.
TEST(VisualInertialAlignmentTest, RecoversAccelBias) {
  const Eigen::Vector3d accel_bias(0.12, -0.15, 0.08);
  const AlignmentCase c = MakeAlignmentCase(21, 1.0, accel_bias);
  const core::ImuCalibration imu = test::EurocImuCalibration();
  AlignmentConfig config;
  config.imu_sigma_scale = 1.0;
  const VisualInertialAlignment alignment =
      AlignVisualInertial(c.frames, c.segments, imu, config, factors::ImuPreintegrationConfig());
  ASSERT_TRUE(alignment.ok) << alignment.reason;
  CheckGravityAligned(alignment, c);
  const double accel_error = (alignment.accel_bias - accel_bias).norm();
  std::printf(
      "alignment: accel bias error %.4f m/s^2 (posterior sigma %.4f), gyro bias error "
      "%.5f rad/s\n",
      accel_error, alignment.accel_bias_sigma_m_s2, (alignment.gyro_bias - kGyroBias).norm());
  EXPECT_LT(accel_error, 0.02);
  EXPECT_LT(accel_error, 3.0 * alignment.accel_bias_sigma_m_s2);
  EXPECT_LT(alignment.accel_bias_sigma_m_s2, 0.05 * config.accel_bias_prior_sigma_m_s2);
  EXPECT_LT((alignment.gyro_bias - kGyroBias).norm(), 1e-3);
  for (const KeyframeState& state : alignment.states) {
    EXPECT_EQ(state.accel_bias_vector(), alignment.accel_bias);
    EXPECT_EQ(state.gyro_bias_vector(), alignment.gyro_bias);
  }

  AlignmentConfig linear;
  linear.refinement_iterations = 0;
  const VisualInertialAlignment unrefined =
      AlignVisualInertial(c.frames, c.segments, imu, linear, factors::ImuPreintegrationConfig());
  ASSERT_TRUE(unrefined.ok) << unrefined.reason;
  std::printf("alignment without refinement: gravity direction error %.4f deg\n",
              GravityError(unrefined, c) / kDegToRad);
  EXPECT_GT(GravityError(unrefined, c), 0.5 * kDegToRad);
  EXPECT_EQ(unrefined.accel_bias, Eigen::Vector3d::Zero());
}

// Translation without rotation: an accel bias across gravity is a tilt of gravity, so the
// prior holds that part of the bias at 0, gravity absorbs it, and the posterior sigmas say
// so. The part along gravity changes |g| and is still recovered.
TEST(VisualInertialAlignmentTest, ReportsAnUnobservedAccelBias) {
  test::ScalarProfile x;
  x.waves = {{1.0, 2.0, 0.0}};
  test::ScalarProfile y;
  y.waves = {{0.5, 3.0, 1.0}};
  test::ScalarProfile z;
  z.c0 = 1.5;
  z.waves = {{0.3, 2.5, 0.5}};
  const test::SyntheticMotion translating(core::ExpSO3Matrix(Eigen::Vector3d(0.1, -0.1, 0.5)), {},
                                          {x, y, z});
  const Eigen::Matrix3d R_world_body = translating.StateAt(0.0).R_world_body;
  const Eigen::Vector3d across_body = R_world_body.transpose() * Eigen::Vector3d(0.1, 0.0, 0.0);
  const Eigen::Vector3d along_body = R_world_body.transpose() * Eigen::Vector3d(0.0, 0.0, 0.1);
  const AlignmentCase c = MakeAlignmentCase(21, 1.0, across_body + along_body, translating);
  const AlignmentConfig config;
  const VisualInertialAlignment alignment =
      AlignVisualInertial(c.frames, c.segments, test::EurocImuCalibration(), config,
                          factors::ImuPreintegrationConfig());
  ASSERT_TRUE(alignment.ok) << alignment.reason;
  const double tilt = GravityError(alignment, c);
  std::printf("no rotation: gravity error %.4f deg (sigma %.4f), accel bias sigma %.4f\n",
              tilt / kDegToRad, alignment.gravity_sigma_rad / kDegToRad,
              alignment.accel_bias_sigma_m_s2);
  EXPECT_GT(alignment.accel_bias_sigma_m_s2, 0.9 * config.accel_bias_prior_sigma_m_s2);
  EXPECT_NEAR(tilt, std::atan(0.1 / kGravity), 0.05 * kDegToRad);
  EXPECT_LT(std::abs(alignment.accel_bias.dot(across_body.normalized())), 0.01);
  EXPECT_NEAR(alignment.accel_bias.dot(along_body.normalized()), 0.1, 0.01);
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

TEST(VisualInertialAlignmentTest, EstimatesScaleAndAccelBiasTogether) {
  const Eigen::Vector3d accel_bias(0.12, -0.15, 0.08);
  const AlignmentCase c = MakeAlignmentCase(21, 0.5, accel_bias);
  AlignmentConfig config;
  config.estimate_scale = true;
  config.imu_sigma_scale = 1.0;  // the simulated noise is the datasheet's
  const VisualInertialAlignment alignment =
      AlignVisualInertial(c.frames, c.segments, test::EurocImuCalibration(), config,
                          factors::ImuPreintegrationConfig());
  ASSERT_TRUE(alignment.ok) << alignment.reason;
  CheckGravityAligned(alignment, c);
  std::printf("alignment with scale: scale %.5f, accel bias error %.4f m/s^2\n", alignment.scale,
              (alignment.accel_bias - accel_bias).norm());
  EXPECT_NEAR(alignment.scale, 2.0, 0.005);
  EXPECT_LT((alignment.accel_bias - accel_bias).norm(), 0.02);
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

TEST(VisualInertialAlignmentTest, ConfigRejectsBadRefinementKeys) {
  const auto error = [](const std::string& yaml) -> std::string {
    AlignmentConfig config;
    try {
      core::ApplyConfigYaml(yaml, "test.yaml", &config);
    } catch (const core::ConfigError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_EQ(error("refinement_iterations: 0\n"), "no error");
  EXPECT_EQ(error("refinement_iterations: -1\n"),
            "test.yaml:1:24: refinement_iterations: must be at least 0 (got -1)");
  EXPECT_EQ(error("accel_bias_prior_sigma_m_s2: 0\n"),
            "test.yaml:1:30: accel_bias_prior_sigma_m_s2: must be finite and > 0 (got 0)");
  EXPECT_EQ(error("gyro_bias_prior_sigma_rad_s: -0.1\n"),
            "test.yaml:1:30: gyro_bias_prior_sigma_rad_s: must be finite and > 0 (got -0.1)");
  EXPECT_EQ(error("imu_sigma_scale: 0\n"),
            "test.yaml:1:18: imu_sigma_scale: must be finite and > 0 (got 0)");
}

}  // namespace
}  // namespace perch::backend
