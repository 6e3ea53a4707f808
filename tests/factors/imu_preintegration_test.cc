#include "factors/imu_preintegration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/error.h"
#include "core/lie.h"
#include "core/time.h"
#include "tests/support/synthetic_motion.h"

namespace perch::factors {
namespace {

using test::ImuBiases;
using test::SyntheticMotion;
using Vector9d = Eigen::Matrix<double, 9, 1>;
using Vector15d = Eigen::Matrix<double, 15, 1>;

constexpr int64_t kT0Ns = 300'000'000;    // 0.3 s into the motion
constexpr int64_t kT1Ns = 1'300'000'000;  // 1 s later

ImuPreintegrationConfig SyntheticConfig() {
  ImuPreintegrationConfig config;
  config.gravity_m_s2 = test::kSyntheticGravity;
  return config;
}

const ImuBiases kBiases{Eigen::Vector3d(0.012, -0.021, 0.017), Eigen::Vector3d(0.15, -0.08, 0.22)};

// A rotation and a lever arm of about 14 cm.
const core::SE3d kTBodyImu(core::ExpSO3(Eigen::Vector3d(0.4, -0.3, 1.2)),
                           Eigen::Vector3d(0.1, -0.08, 0.06));

core::ImuSegment Segment(const SyntheticMotion& motion, int64_t t0_ns, int64_t t1_ns,
                         double rate_hz, const core::SE3d& T_body_imu = core::SE3d(),
                         const ImuBiases& biases = ImuBiases()) {
  return {t0_ns, t1_ns, motion.ImuSamples(t0_ns, t1_ns, rate_hz, T_body_imu, biases)};
}

BodyState TrueState(const SyntheticMotion& motion, int64_t t_ns) {
  const test::MotionState s = motion.StateAt(core::NsToSeconds(t_ns));
  return {s.T_world_body(), s.v_world};
}

struct PredictionError {
  double rotation_rad;
  double velocity_m_s;
  double position_m;
};

PredictionError Compare(const BodyState& predicted, const BodyState& truth) {
  return {core::AngleBetween(predicted.T_world_body.quaternion(), truth.T_world_body.quaternion()),
          (predicted.v_world - truth.v_world).norm(),
          (predicted.T_world_body.translation() - truth.T_world_body.translation()).norm()};
}

// Midpoint integration at 1 kHz of the synthetic motions over 1 s. The observed errors are
// below 5e-7 rad, 3e-6 m/s and 2e-6 m (figure-8 and accelerating; constant rotation is exact
// to rounding); the bounds leave a margin of 2 to 5 above those.
constexpr double kMaxRotationError = 1e-6;
constexpr double kMaxVelocityError = 1e-5;
constexpr double kMaxPositionError = 1e-5;

void ExpectExactPrediction(const SyntheticMotion& motion, const core::SE3d& T_body_imu,
                           const ImuBiases& biases, const std::string& name) {
  core::ImuCalibration imu = test::EurocImuCalibration(1000.0);
  imu.T_body_imu = T_body_imu;
  const ImuPreintegration preintegration(Segment(motion, kT0Ns, kT1Ns, 1000.0, T_body_imu, biases),
                                         imu, SyntheticConfig(), biases.gyro, biases.accel);
  EXPECT_DOUBLE_EQ(preintegration.preintegrated().dt_s, 1.0);
  const PredictionError error =
      Compare(preintegration.Predict(TrueState(motion, kT0Ns), biases.gyro, biases.accel),
              TrueState(motion, kT1Ns));
  EXPECT_LT(error.rotation_rad, kMaxRotationError) << name;
  EXPECT_LT(error.velocity_m_s, kMaxVelocityError) << name;
  EXPECT_LT(error.position_m, kMaxPositionError) << name;
}

TEST(ImuPreintegrationTest, ExactOnNoiseFreeMotionWithZeroBiases) {
  ExpectExactPrediction(SyntheticMotion::ConstantRotation(), core::SE3d(), {}, "constant");
  ExpectExactPrediction(SyntheticMotion::Figure8(), core::SE3d(), {}, "figure-8");
  ExpectExactPrediction(SyntheticMotion::Accelerating(), core::SE3d(), {}, "accelerating");
}

TEST(ImuPreintegrationTest, ExactOnNoiseFreeMotionWithKnownBiases) {
  ExpectExactPrediction(SyntheticMotion::ConstantRotation(), core::SE3d(), kBiases, "constant");
  ExpectExactPrediction(SyntheticMotion::Figure8(), core::SE3d(), kBiases, "figure-8");
  ExpectExactPrediction(SyntheticMotion::Accelerating(), core::SE3d(), kBiases, "accelerating");
}

TEST(ImuPreintegrationTest, ExactWithBodyToImuExtrinsic) {
  ExpectExactPrediction(SyntheticMotion::ConstantRotation(), kTBodyImu, kBiases, "constant");
  ExpectExactPrediction(SyntheticMotion::Figure8(), kTBodyImu, kBiases, "figure-8");
  ExpectExactPrediction(SyntheticMotion::Accelerating(), kTBodyImu, kBiases, "accelerating");
}

TEST(ImuPreintegrationTest, PredictStartInvertsPredict) {
  const SyntheticMotion motion = SyntheticMotion::Figure8();
  core::ImuCalibration imu = test::EurocImuCalibration(200.0);
  imu.T_body_imu = kTBodyImu;
  const ImuPreintegration preintegration(Segment(motion, kT0Ns, kT1Ns, 200.0, kTBodyImu, kBiases),
                                         imu, SyntheticConfig(), kBiases.gyro, kBiases.accel);
  const BodyState start = TrueState(motion, kT0Ns);
  const Eigen::Vector3d bg = kBiases.gyro + Eigen::Vector3d(0.002, -0.001, 0.003);
  const BodyState back = preintegration.PredictStart(
      preintegration.Predict(start, bg, kBiases.accel), bg, kBiases.accel);
  const PredictionError error = Compare(back, start);
  EXPECT_LT(error.rotation_rad, 1e-12);
  EXPECT_LT(error.velocity_m_s, 1e-12);
  EXPECT_LT(error.position_m, 1e-12);
}

TEST(ImuPreintegrationTest, ConstantRotationIsExactAtLowRate) {
  // Constant rate and velocity: the midpoint rule is exact up to rounding, even at 200 Hz
  // and with a segment end between two samples.
  const SyntheticMotion motion = SyntheticMotion::ConstantRotation();
  const int64_t t1_ns = kT1Ns + 2'345'678;
  const ImuPreintegration preintegration(Segment(motion, kT0Ns, t1_ns, 200.0, {}, kBiases),
                                         test::EurocImuCalibration(200.0), SyntheticConfig(),
                                         kBiases.gyro, kBiases.accel);
  const PredictionError error =
      Compare(preintegration.Predict(TrueState(motion, kT0Ns), kBiases.gyro, kBiases.accel),
              TrueState(motion, t1_ns));
  EXPECT_LT(error.rotation_rad, 1e-12);
  EXPECT_LT(error.velocity_m_s, 1e-11);
  EXPECT_LT(error.position_m, 1e-11);
}

// [Log(dR_ref^T dR), dv - dv_ref, dp - dp_ref], the preintegration's error convention.
Vector9d DeltaError(const PreintegratedImu& reference, const PreintegratedImu& other) {
  Vector9d error;
  error.segment<3>(0) = core::LogSO3(reference.delta_q.conjugate() * other.delta_q);
  error.segment<3>(3) = other.delta_v - reference.delta_v;
  error.segment<3>(6) = other.delta_p - reference.delta_p;
  return error;
}

// The factor's residual at the truth, [Log(dR_measured^T dR_true), dv_true - dv_measured,
// dp_true - dp_measured, b_g,j - b_g,i, b_a,j - b_a,i]: the error convention of the
// covariance (true = measured + error), in which the bias change enters with the bias
// Jacobians' sign.
Vector15d FactorError(const PreintegratedImu& truth, const PreintegratedImu& measured,
                      const ImuBiases& start, const ImuBiases& end) {
  Vector15d error;
  error.head<9>() = DeltaError(measured, truth);
  error.segment<3>(9) = end.gyro - start.gyro;
  error.segment<3>(12) = end.accel - start.accel;
  return error;
}

TEST(ImuPreintegrationTest, CovarianceMatchesMonteCarlo) {
  // White noise and a bias random walk in every sample, preintegrated with the biases of
  // t0 as the estimator must: the propagated 15x15 covariance matches the spread of the
  // deltas and of the bias change, correlations included. 4000 runs put the relative
  // standard error of each sample variance at sqrt(2 / 4000) = 2.2 %, so the 10 % bound is
  // 4.5 sigma; correlations have standard errors below 0.016, so 0.08 is 5 sigma. The random
  // walk is 30x EuRoC's so that its share of the deltas' spread is large (about 40 % of dv).
  constexpr int kRuns = 4000;
  constexpr double rate_hz = 200.0;
  const SyntheticMotion motion = SyntheticMotion::Figure8();
  core::ImuCalibration imu = test::EurocImuCalibration(rate_hz);
  imu.gyro_random_walk *= 30.0;
  imu.accel_random_walk *= 30.0;
  const core::ImuSegment clean = Segment(motion, kT0Ns, kT1Ns, rate_hz, {}, kBiases);
  const ImuPreintegration reference(clean, imu, SyntheticConfig(), kBiases.gyro, kBiases.accel);
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  const auto gaussian3 = [&] { return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)); };
  const double h = 1.0 / rate_hz;
  std::vector<Vector15d> errors;
  errors.reserve(kRuns);
  for (int run = 0; run < kRuns; ++run) {
    core::ImuSegment noisy = clean;
    ImuBiases drift;  // the biases' change since t0
    for (size_t k = 0; k < noisy.samples.size(); ++k) {
      core::ImuSample& sample = noisy.samples[k];
      if (k > 0) {
        drift.gyro += imu.gyro_random_walk * std::sqrt(h) * gaussian3();
        drift.accel += imu.accel_random_walk * std::sqrt(h) * gaussian3();
      }
      sample.gyro += drift.gyro + imu.gyro_noise_density * std::sqrt(rate_hz) * gaussian3();
      sample.accel += drift.accel + imu.accel_noise_density * std::sqrt(rate_hz) * gaussian3();
    }
    const ImuPreintegration run_preintegration(noisy, imu, SyntheticConfig(), kBiases.gyro,
                                               kBiases.accel);
    errors.push_back(
        FactorError(reference.preintegrated(), run_preintegration.preintegrated(), {}, drift));
  }
  Vector15d mean = Vector15d::Zero();
  for (const Vector15d& e : errors) mean += e / kRuns;
  Matrix15d sample_covariance = Matrix15d::Zero();
  for (const Vector15d& e : errors) sample_covariance += (e - mean) * (e - mean).transpose();
  sample_covariance /= kRuns - 1;

  const Matrix15d& propagated = reference.preintegrated().covariance;
  const Vector15d sigma = propagated.diagonal().cwiseSqrt();
  for (int i = 0; i < 15; ++i) {
    EXPECT_NEAR(sample_covariance(i, i) / propagated(i, i), 1.0, 0.1) << "entry " << i;
    for (int j = 0; j < i; ++j) {
      EXPECT_NEAR(sample_covariance(i, j) / (sigma(i) * sigma(j)),
                  propagated(i, j) / (sigma(i) * sigma(j)), 0.08)
          << "entry " << i << ", " << j;
    }
  }
  // The random walk's share of dv is large enough that Forster's decoupled model (white
  // noise alone in the deltas) would fail the check above.
  core::ImuCalibration white_only = imu;
  white_only.gyro_random_walk = 1e-12;
  white_only.accel_random_walk = 1e-12;
  const ImuPreintegration decoupled(clean, white_only, SyntheticConfig(), kBiases.gyro,
                                    kBiases.accel);
  EXPECT_GT(propagated(3, 3), 1.3 * decoupled.preintegrated().covariance(3, 3));
}

TEST(ImuPreintegrationTest, BiasJacobiansMatchNumericDerivatives) {
  const SyntheticMotion motion = SyntheticMotion::Accelerating();
  core::ImuCalibration imu = test::EurocImuCalibration(200.0);
  imu.T_body_imu = kTBodyImu;
  const core::ImuSegment segment = Segment(motion, kT0Ns, kT1Ns, 200.0, kTBodyImu, kBiases);
  const ImuPreintegration base(segment, imu, SyntheticConfig(), kBiases.gyro, kBiases.accel);
  const PreintegratedImu& m = base.preintegrated();

  constexpr double eps = 1e-6;
  Eigen::Matrix<double, 9, 6> numeric;  // d[dtheta, dv, dp] / d[bg, ba]
  for (int k = 0; k < 6; ++k) {
    Eigen::Matrix<double, 6, 1> delta = Eigen::Matrix<double, 6, 1>::Zero();
    delta(k) = eps;
    ImuPreintegration plus(segment, imu, SyntheticConfig(), kBiases.gyro + delta.head<3>(),
                           kBiases.accel + delta.tail<3>());
    ImuPreintegration minus(segment, imu, SyntheticConfig(), kBiases.gyro - delta.head<3>(),
                            kBiases.accel - delta.tail<3>());
    numeric.col(k) =
        (DeltaError(m, plus.preintegrated()) - DeltaError(m, minus.preintegrated())) / (2 * eps);
  }
  Eigen::Matrix<double, 9, 6> analytic = Eigen::Matrix<double, 9, 6>::Zero();
  analytic.block<3, 3>(0, 0) = m.d_rot_d_bg;
  analytic.block<3, 3>(3, 0) = m.d_vel_d_bg;
  analytic.block<3, 3>(3, 3) = m.d_vel_d_ba;
  analytic.block<3, 3>(6, 0) = m.d_pos_d_bg;
  analytic.block<3, 3>(6, 3) = m.d_pos_d_ba;
  ASSERT_GT(analytic.cwiseAbs().maxCoeff(), 0.1);
  EXPECT_LT((numeric - analytic).cwiseAbs().maxCoeff(), 1e-7 * analytic.cwiseAbs().maxCoeff())
      << "numeric\n"
      << numeric << "\nanalytic\n"
      << analytic;
}

TEST(ImuPreintegrationTest, FirstOrderCorrectionApproximatesReintegration) {
  const SyntheticMotion motion = SyntheticMotion::Figure8();
  const core::ImuSegment segment = Segment(motion, kT0Ns, kT1Ns, 200.0, {}, kBiases);
  const core::ImuCalibration imu = test::EurocImuCalibration(200.0);
  ImuPreintegration preintegration(segment, imu, SyntheticConfig(), kBiases.gyro, kBiases.accel);
  const Eigen::Vector3d bg = kBiases.gyro + Eigen::Vector3d(0.004, -0.003, 0.005);
  const Eigen::Vector3d ba = kBiases.accel + Eigen::Vector3d(0.05, 0.04, -0.06);
  const PreintegratedImu linearized = preintegration.preintegrated();
  const ImuPreintegration exact(segment, imu, SyntheticConfig(), bg, ba);
  PreintegratedImu corrected = linearized;
  corrected.delta_q = linearized.CorrectedDeltaRotation(bg);
  corrected.delta_v = linearized.CorrectedDeltaVelocity(bg, ba);
  corrected.delta_p = linearized.CorrectedDeltaPosition(bg, ba);
  // The correction removes the first-order change: what is left is second order, far
  // below the change itself.
  const Vector9d change = DeltaError(linearized, exact.preintegrated());
  const Vector9d residual = DeltaError(corrected, exact.preintegrated());
  for (int block = 0; block < 3; ++block) {
    EXPECT_LT(residual.segment<3>(3 * block).norm(), 1e-2 * change.segment<3>(3 * block).norm())
        << "block " << block;
  }

  EXPECT_FALSE(preintegration.NeedsReintegration(bg, ba));
  // Thresholds (0.01 rad/s, 0.1 m/s^2) count from the linearization point.
  EXPECT_TRUE(preintegration.NeedsReintegration(kBiases.gyro + Eigen::Vector3d(0, 0.011, 0),
                                                kBiases.accel));
  EXPECT_TRUE(
      preintegration.NeedsReintegration(kBiases.gyro, kBiases.accel + Eigen::Vector3d(0, 0, 0.11)));
  preintegration.Reintegrate(bg, ba);
  EXPECT_EQ(preintegration.preintegrated().gyro_bias, bg);
  EXPECT_EQ(preintegration.preintegrated().accel_bias, ba);
  EXPECT_TRUE(DeltaError(exact.preintegrated(), preintegration.preintegrated()).isZero(0.0));
  EXPECT_FALSE(preintegration.NeedsReintegration(bg, ba));
}

TEST(ImuPreintegrationTest, FactorCovarianceCarriesTheBiasRandomWalk) {
  const core::ImuCalibration imu = test::EurocImuCalibration(200.0);
  const ImuPreintegration preintegration(
      Segment(SyntheticMotion::Figure8(), kT0Ns, kT0Ns + 500'000'000, 200.0), imu,
      SyntheticConfig(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  const Matrix15d covariance = preintegration.FactorCovariance();
  EXPECT_EQ(covariance, preintegration.preintegrated().covariance);
  // The bias residual is the random walk over dt; the deltas correlate with it.
  const double gyro_walk = imu.gyro_random_walk * imu.gyro_random_walk * 0.5;
  const double accel_walk = imu.accel_random_walk * imu.accel_random_walk * 0.5;
  Eigen::Matrix<double, 6, 6> bias_block = Eigen::Matrix<double, 6, 6>::Zero();
  bias_block.diagonal() << gyro_walk, gyro_walk, gyro_walk, accel_walk, accel_walk, accel_walk;
  EXPECT_LT((covariance.bottomRightCorner<6, 6>() - bias_block).cwiseAbs().maxCoeff(),
            1e-12 * accel_walk);
  EXPECT_GT((covariance.block<3, 3>(3, 12).cwiseAbs().maxCoeff()), 0.0);
  EXPECT_TRUE(covariance.isApprox(covariance.transpose(), 1e-12));
}

std::string ConstructionError(const core::ImuSegment& segment, const core::ImuCalibration& imu) {
  try {
    ImuPreintegration(segment, imu, SyntheticConfig(), Eigen::Vector3d::Zero(),
                      Eigen::Vector3d::Zero());
  } catch (const core::DegenerateInputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(ImuPreintegrationTest, RejectsUnusableSegmentsAndNoise) {
  const core::ImuCalibration imu = test::EurocImuCalibration(200.0);
  const core::ImuSegment good = Segment(SyntheticMotion::Figure8(), 0, 20'000'000, 200.0);
  ASSERT_EQ(ConstructionError(good, imu), "no error");

  core::ImuSegment short_segment = good;
  short_segment.samples.resize(1);
  EXPECT_EQ(ConstructionError(short_segment, imu), "IMU segment needs at least 2 samples (got 1)");
  core::ImuSegment late_end = good;
  late_end.t1_ns += 1;
  EXPECT_EQ(ConstructionError(late_end, imu), "IMU segment samples must start at t0 and end at t1");
  core::ImuSegment repeated = good;
  repeated.samples[2].t_ns = repeated.samples[1].t_ns;
  EXPECT_EQ(ConstructionError(repeated, imu),
            "IMU segment sample times must increase (sample 2 at 5000000 ns)");
  core::ImuSegment not_finite = good;
  not_finite.samples[3].accel.y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(ConstructionError(not_finite, imu), "IMU segment sample 3 is not finite");

  core::ImuCalibration no_noise = imu;
  no_noise.accel_noise_density = 0.0;
  EXPECT_EQ(ConstructionError(good, no_noise),
            "IMU calibration accel_noise_density must be finite and > 0 for preintegration "
            "(got 0)");
}

TEST(ImuPreintegrationConfigTest, ReadsAndValidates) {
  ImuPreintegrationConfig config;
  core::ApplyConfigYaml("gravity_m_s2: 9.80665\nreintegration_gyro_bias_rad_s: 0.02\n", "imu.yaml",
                        &config);
  EXPECT_EQ(config.gravity_m_s2, 9.80665);
  EXPECT_EQ(config.reintegration_gyro_bias_rad_s, 0.02);
  EXPECT_EQ(config.reintegration_accel_bias_m_s2, 0.1);

  ImuPreintegrationConfig bad;
  try {
    core::ApplyConfigYaml("reintegration_accel_bias_m_s2: -0.5\n", "imu.yaml", &bad);
    FAIL() << "no error";
  } catch (const core::ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "imu.yaml:1:32: reintegration_accel_bias_m_s2: must be > 0 (got -0.5)");
  }
}

}  // namespace
}  // namespace perch::factors
