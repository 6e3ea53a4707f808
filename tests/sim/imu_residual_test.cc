#include "sim/imu_residual.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/time.h"
#include "sim/imu_simulator.h"
#include "tests/support/synthetic_motion.h"
#include "tests/support/test_data.h"

namespace perch::sim {
namespace {

constexpr double kTwoPi = 6.28318530717958647692;
constexpr int64_t kStartNs = 1'000'000'000;

// Ground truth at 20 Hz over [0, duration_s] with biases ramping linearly.
std::vector<core::GroundTruthState> Truth(const test::SyntheticMotion& motion, double duration_s) {
  std::vector<core::GroundTruthState> truth;
  for (int64_t t_ns = 0; t_ns <= core::SecondsToNs(duration_s); t_ns += 50'000'000) {
    const double t_s = core::NsToSeconds(t_ns);
    const test::MotionState state = motion.StateAt(t_s);
    core::GroundTruthState gt;
    gt.t_ns = kStartNs + t_ns;
    gt.T_world_body = state.T_world_body();
    gt.v_world = state.v_world;
    gt.gyro_bias = Eigen::Vector3d(0.002, -0.001, 0.003) + 1e-4 * t_s * Eigen::Vector3d::Ones();
    gt.accel_bias = Eigen::Vector3d(0.05, 0.02, -0.04) - 2e-4 * t_s * Eigen::Vector3d::Ones();
    truth.push_back(gt);
  }
  return truth;
}

// The residual added to the ideal readings: two aliased rotor tones and white noise.
core::ImuSample KnownResidual(int64_t t_ns, Random* random) {
  const double t_s = core::NsToSeconds(t_ns);
  core::ImuSample r;
  r.t_ns = t_ns;
  const Eigen::Vector3d tone(std::sin(kTwoPi * 87.0 * t_s), std::sin(kTwoPi * 173.0 * t_s + 1.0),
                             std::cos(kTwoPi * 37.0 * t_s));
  r.gyro = 0.02 * tone + 0.003 * random->Gaussian3();
  r.accel = 0.8 * tone + 0.05 * random->Gaussian3();
  return r;
}

// Measured IMU at 200 Hz: ideal + biases (as in Truth) + residual; the residual goes to *known.
std::vector<core::ImuSample> Measured(const test::SyntheticMotion& motion, double duration_s,
                                      std::vector<core::ImuSample>* known) {
  Random random(7);
  std::vector<core::ImuSample> imu;
  for (int64_t t_ns = 0; t_ns <= core::SecondsToNs(duration_s); t_ns += 5'000'000) {
    const double t_s = core::NsToSeconds(t_ns);
    test::ImuBiases biases;
    biases.gyro = Eigen::Vector3d(0.002, -0.001, 0.003) + 1e-4 * t_s * Eigen::Vector3d::Ones();
    biases.accel = Eigen::Vector3d(0.05, 0.02, -0.04) - 2e-4 * t_s * Eigen::Vector3d::Ones();
    core::ImuSample sample = motion.ImuAt(t_ns, core::SE3d(), biases);
    const core::ImuSample r = KnownResidual(t_ns, &random);
    sample.t_ns += kStartNs;
    sample.gyro += r.gyro;
    sample.accel += r.accel;
    imu.push_back(sample);
    known->push_back(r);
    known->back().t_ns = sample.t_ns;
  }
  return imu;
}

// Largest per-axis RMS of recovered - known over the recovered samples.
std::pair<double, double> RecoveryError(const std::vector<core::ImuSample>& recovered,
                                        const std::vector<core::ImuSample>& known) {
  Eigen::Vector3d gyro_sq = Eigen::Vector3d::Zero(), accel_sq = Eigen::Vector3d::Zero();
  size_t k = 0;
  for (const core::ImuSample& r : recovered) {
    while (known[k].t_ns < r.t_ns) ++k;
    EXPECT_EQ(known[k].t_ns, r.t_ns);
    gyro_sq += (r.gyro - known[k].gyro).cwiseAbs2();
    accel_sq += (r.accel - known[k].accel).cwiseAbs2();
  }
  const double n = static_cast<double>(recovered.size());
  return {std::sqrt(gyro_sq.maxCoeff() / n), std::sqrt(accel_sq.maxCoeff() / n)};
}

TEST(ImuResidualTest, RecoversAKnownResidualOnAFigure8) {
  const test::SyntheticMotion motion = test::SyntheticMotion::Figure8();
  std::vector<core::ImuSample> known;
  const std::vector<core::ImuSample> imu = Measured(motion, 20.0, &known);
  const std::vector<core::ImuSample> residual = ComputeImuResidual(imu, Truth(motion, 20.0));
  // All samples but 0.3 s (3 knot spacings) at either end.
  EXPECT_EQ(residual.size(), imu.size() - 2 * 60);
  EXPECT_EQ(residual.front().t_ns, kStartNs + 300'000'000);
  const auto [gyro_error, accel_error] = RecoveryError(residual, known);
  // The residual has std about 0.014 rad/s and 0.57 m/s^2 per axis; the fit's error is far
  // below it (measured 1.5e-6 rad/s and 1.1e-4 m/s^2).
  EXPECT_LT(gyro_error, 1e-5);
  EXPECT_LT(accel_error, 1e-3);
}

TEST(ImuResidualTest, FollowsRotationsThroughManyTurns) {
  // 1.2 rad/s for 20 s: nearly four turns, so the quaternions change sign along the way.
  const test::SyntheticMotion motion = test::SyntheticMotion::ConstantRotation();
  std::vector<core::ImuSample> known;
  const std::vector<core::ImuSample> imu = Measured(motion, 20.0, &known);
  const auto [gyro_error, accel_error] =
      RecoveryError(ComputeImuResidual(imu, Truth(motion, 20.0)), known);
  EXPECT_LT(gyro_error, 1e-5);
  EXPECT_LT(accel_error, 1e-3);
}

TEST(ImuResidualTest, RefusesGroundTruthWithoutBiasesOrTooShort) {
  const test::SyntheticMotion motion = test::SyntheticMotion::Figure8();
  std::vector<core::ImuSample> known;
  const std::vector<core::ImuSample> imu = Measured(motion, 2.0, &known);
  std::vector<core::GroundTruthState> truth = Truth(motion, 2.0);
  truth[3].has_velocity_and_biases = false;
  try {
    ComputeImuResidual(imu, truth);
    FAIL() << "expected DegenerateInputError";
  } catch (const core::DegenerateInputError& e) {
    EXPECT_STREQ(e.what(),
                 "IMU residual: the ground truth needs rotations and biases "
                 "(EuRoC's state_groundtruth_estimate0)");
  }
  truth = Truth(motion, 0.7);
  try {
    ComputeImuResidual(imu, truth);
    FAIL() << "expected DegenerateInputError";
  } catch (const core::DegenerateInputError& e) {
    EXPECT_STREQ(e.what(),
                 "IMU residual: the ground truth spans 0.70 s, less than 0.80 s (8 knot "
                 "spacings)");
  }
}

TEST(ImuResidualTest, CsvRoundTripIsExact) {
  const std::filesystem::path csv = test::MakeTempDir() / "residual.csv";
  Random random(3);
  std::vector<core::ImuSample> residual;
  for (int k = 0; k < 50; ++k) residual.push_back(KnownResidual(kStartNs + k * 5'000'000, &random));
  WriteImuResidual(csv, residual);
  const std::vector<core::ImuSample> read = ReadImuResidual(csv);
  ASSERT_EQ(read.size(), residual.size());
  for (size_t k = 0; k < read.size(); ++k) {
    EXPECT_EQ(read[k].t_ns, residual[k].t_ns);
    EXPECT_EQ(read[k].gyro, residual[k].gyro);
    EXPECT_EQ(read[k].accel, residual[k].accel);
  }
  EXPECT_EQ(LoadImuResidual(csv).size(), residual.size());
}

TEST(ImuResidualTest, BadFilesAreInputErrors) {
  const std::filesystem::path dir = test::MakeTempDir();
  std::ofstream(dir / "bad.csv") << "#t,gx,gy,gz,ax,ay,az\n1000,0,0,0,0,0,0\n2000,0,0,x,0,0,0\n";
  EXPECT_THROW(ReadImuResidual(dir / "bad.csv"), core::InputError);
  std::ofstream(dir / "one.csv") << "1000,0,0,0,0,0,0\n";
  try {
    ReadImuResidual(dir / "one.csv");
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              (dir / "one.csv").string() + ": an IMU residual needs at least 2 rows (got 1)");
  }
  try {
    LoadImuResidual(dir / "missing");
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              (dir / "missing").string() +
                  ": no such file or folder (an IMU residual CSV or an EuRoC dataset)");
  }
  // A folder without ground truth is not an EuRoC dataset with a residual.
  try {
    LoadImuResidual(dir);
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("state_groundtruth_estimate0/data.csv: missing"),
              std::string::npos)
        << e.what();
  }
}

TEST(ImuResidualTest, ReplayCyclesFromTheStartIndex) {
  std::vector<core::ImuSample> residual(3);
  for (int k = 0; k < 3; ++k) {
    residual[k].gyro = Eigen::Vector3d::Constant(k);
    residual[k].accel = Eigen::Vector3d::Constant(10 * k);
  }
  std::vector<core::ImuSample> samples(5);
  for (core::ImuSample& s : samples) s.accel = Eigen::Vector3d(0, 0, 9.75);
  AddImuResidual(residual, 2, &samples);
  const int expected[] = {2, 0, 1, 2, 0};
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(samples[k].gyro, Eigen::Vector3d::Constant(expected[k])) << k;
    EXPECT_EQ(samples[k].accel, Eigen::Vector3d(0, 0, 9.75) + residual[expected[k]].accel) << k;
  }
}

}  // namespace
}  // namespace perch::sim
