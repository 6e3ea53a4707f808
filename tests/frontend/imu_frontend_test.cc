#include "frontend/imu/imu_frontend.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/lie.h"
#include "core/time.h"

namespace perch::frontend {
namespace {

constexpr int64_t kMs = 1'000'000;
constexpr int64_t kStart = 1'000 * kMs;  // first IMU sample
constexpr int64_t kEnd = 1'100 * kMs;    // last IMU sample

// IMU samples every 10 ms in [kStart, kEnd] whose gyro and accel are linear in time, so the
// interpolated end samples of a segment are known exactly: at t ms after kStart the gyro
// is (t, -2 t, 0.5) and the accel (1, t, 3 t).
core::ImuSample LinearSample(int64_t t_ns) {
  const double t_ms = static_cast<double>(t_ns - kStart) / kMs;
  core::ImuSample sample;
  sample.t_ns = t_ns;
  sample.gyro = Eigen::Vector3d(t_ms, -2.0 * t_ms, 0.5);
  sample.accel = Eigen::Vector3d(1.0, t_ms, 3.0 * t_ms);
  return sample;
}

std::vector<core::ImuSample> LinearSamples() {
  std::vector<core::ImuSample> samples;
  for (int64_t t_ns = kStart; t_ns <= kEnd; t_ns += 10 * kMs) samples.push_back(LinearSample(t_ns));
  return samples;
}

std::vector<int64_t> Times(const core::ImuSegment& segment) {
  std::vector<int64_t> times;
  for (const core::ImuSample& sample : segment.samples) times.push_back(sample.t_ns);
  return times;
}

// The sample times [ms after kStart, IMU clock] of the segment between camera stamps t0_ms
// and t1_ms after kStart; empty when not covered.
std::vector<int64_t> CutTimesMs(const ImuFrontend& imu, int64_t t0_ms, int64_t t1_ms) {
  const std::optional<core::ImuSegment> segment =
      imu.CutCameraInterval(kStart + t0_ms * kMs, kStart + t1_ms * kMs);
  std::vector<int64_t> times_ms;
  if (segment) {
    for (const int64_t t_ns : Times(*segment)) times_ms.push_back((t_ns - kStart) / kMs);
  }
  return times_ms;
}

void ExpectSampleAt(const core::ImuSample& sample, int64_t t_ns) {
  const core::ImuSample expected = LinearSample(t_ns);
  EXPECT_EQ(sample.t_ns, t_ns);
  EXPECT_TRUE(sample.gyro.isApprox(expected.gyro, 1e-12)) << sample.gyro.transpose();
  EXPECT_TRUE(sample.accel.isApprox(expected.accel, 1e-12)) << sample.accel.transpose();
}

// The IMU-clock segment [13, 47] ms after kStart: both ends interpolated.
void ExpectSegment13To47(const std::optional<core::ImuSegment>& segment) {
  ASSERT_TRUE(segment);
  EXPECT_EQ(segment->t0_ns, kStart + 13 * kMs);
  EXPECT_EQ(segment->t1_ns, kStart + 47 * kMs);
  EXPECT_EQ(Times(*segment),
            (std::vector<int64_t>{kStart + 13 * kMs, kStart + 20 * kMs, kStart + 30 * kMs,
                                  kStart + 40 * kMs, kStart + 47 * kMs}));
  ExpectSampleAt(segment->samples.front(), kStart + 13 * kMs);
  ExpectSampleAt(segment->samples.back(), kStart + 47 * kMs);
}

TEST(ImuFrontendTest, CutsBetweenCameraStampsWithInterpolatedEnds) {
  const ImuFrontend imu(LinearSamples(), core::ImuCalibration{});
  EXPECT_EQ(imu.time_offset_ns(), 0);
  ExpectSegment13To47(imu.CutCameraInterval(kStart + 13 * kMs, kStart + 47 * kMs));
  // Stamps on samples are kept, not duplicated.
  EXPECT_EQ(CutTimesMs(imu, 20, 40), (std::vector<int64_t>{20, 30, 40}));
}

TEST(ImuFrontendTest, CutsInTheImuClockWithTheTimeOffset) {
  ImuFrontend imu(LinearSamples(), core::ImuCalibration{});
  // Camera stamps 5 ms late: t_imu = t_cam - 5 ms.
  imu.SetTimeOffset(5 * kMs);
  EXPECT_EQ(imu.time_offset_ns(), 5 * kMs);
  ExpectSegment13To47(imu.CutCameraInterval(kStart + 18 * kMs, kStart + 52 * kMs));
  // A negative offset shifts the other way.
  imu.SetTimeOffset(-3 * kMs);
  EXPECT_EQ(CutTimesMs(imu, 10, 27), (std::vector<int64_t>{13, 20, 30}));
}

TEST(ImuFrontendTest, UncoveredIntervalsGiveNothing) {
  ImuFrontend imu(LinearSamples(), core::ImuCalibration{});
  EXPECT_TRUE(imu.CutCameraInterval(kStart, kEnd));
  EXPECT_FALSE(imu.CutCameraInterval(kStart - 1, kStart + 20 * kMs));  // starts before the IMU
  EXPECT_FALSE(imu.CutCameraInterval(kStart + 20 * kMs, kEnd + 1));    // ends after it
  EXPECT_FALSE(imu.CutCameraInterval(kStart + 20 * kMs, kStart + 20 * kMs));  // t1 == t0
  EXPECT_FALSE(imu.CutCameraInterval(kStart + 30 * kMs, kStart + 20 * kMs));  // t1 < t0
  // Covered in the camera clock but not in the IMU clock.
  imu.SetTimeOffset(1 * kMs);
  EXPECT_FALSE(imu.CutCameraInterval(kStart, kStart + 20 * kMs));
  EXPECT_TRUE(imu.CutCameraInterval(kStart + 1 * kMs, kStart + 20 * kMs));
  EXPECT_FALSE(imu.GyroRotation(kStart, kStart + 20 * kMs, Eigen::Vector3d::Zero()).has_value());
  imu.SetTimeOffset(-1 * kMs);
  EXPECT_FALSE(imu.CutCameraInterval(kEnd - 20 * kMs, kEnd));

  const ImuFrontend empty({}, core::ImuCalibration{});
  EXPECT_TRUE(empty.samples().empty());
  EXPECT_FALSE(empty.CutCameraInterval(kStart, kEnd));
  EXPECT_FALSE(empty.GyroRotation(kStart, kEnd, Eigen::Vector3d::Zero()).has_value());
}

// The IMU turns at a constant omega_imu and its gyro reads omega_imu + bias; the IMU is
// mounted turned and offset in the body frame.
struct ConstantRate {
  Eigen::Vector3d omega_imu{0.3, -0.8, 1.1};  // rad/s
  Eigen::Vector3d gyro_bias{0.02, -0.01, 0.015};
  core::ImuCalibration calibration;

  ConstantRate() {
    calibration.T_body_imu = core::SE3d(core::ExpSO3(Eigen::Vector3d(1.5, 0.3, -0.7)),
                                        Eigen::Vector3d(0.05, -0.02, 0.1));
  }

  // Samples every 5 ms in [kStart, kEnd].
  std::vector<core::ImuSample> Samples() const {
    std::vector<core::ImuSample> samples;
    for (int64_t t_ns = kStart; t_ns <= kEnd; t_ns += 5 * kMs) {
      core::ImuSample sample;
      sample.t_ns = t_ns;
      sample.gyro = omega_imu + gyro_bias;
      sample.accel = Eigen::Vector3d(0.0, 0.0, 9.81);
      samples.push_back(sample);
    }
    return samples;
  }

  // R_prev_cur of the body over dt: the body turns at R_body_imu omega_imu.
  Eigen::Quaterniond BodyRotation(int64_t dt_ns) const {
    const Eigen::Vector3d omega_body = calibration.T_body_imu.quaternion() * omega_imu;
    return core::ExpSO3(Eigen::Vector3d(omega_body * core::NsToSeconds(dt_ns)));
  }
};

double AngleDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return core::AngleBetween(a, b) * 180.0 / M_PI;
}

TEST(ImuFrontendTest, GyroRotationRemovesTheBiasAndTurnsIntoTheBody) {
  const ConstantRate motion;
  ImuFrontend imu(motion.Samples(), motion.calibration);
  // Camera stamps between the samples, so both ends are interpolated.
  const int64_t t0 = kStart + 12 * kMs + 345;
  const int64_t t1 = kStart + 79 * kMs + 6'789;
  const std::optional<Eigen::Quaterniond> q = imu.GyroRotation(t0, t1, motion.gyro_bias);
  ASSERT_TRUE(q);
  const Eigen::Quaterniond expected = motion.BodyRotation(t1 - t0);
  EXPECT_LT(AngleDeg(*q, expected), 1e-9);
  EXPECT_NEAR(q->norm(), 1.0, 1e-15);
  // The bias matters (it turns the result by |bias| dt, about 0.1 deg here), and so does
  // the mounting: the IMU-frame rotation is far from the body-frame one.
  const std::optional<Eigen::Quaterniond> unbiased =
      imu.GyroRotation(t0, t1, Eigen::Vector3d::Zero());
  ASSERT_TRUE(unbiased);
  EXPECT_GT(AngleDeg(*unbiased, expected), 0.05);
  const Eigen::Quaterniond in_imu_frame =
      core::ExpSO3(Eigen::Vector3d(motion.omega_imu * core::NsToSeconds(t1 - t0)));
  EXPECT_GT(AngleDeg(in_imu_frame, expected), 1.0);

  // With a time offset only the cut moves: the rate is constant, so the rotation over the
  // same duration is the same.
  imu.SetTimeOffset(-7 * kMs);
  const std::optional<Eigen::Quaterniond> shifted = imu.GyroRotation(t0, t1, motion.gyro_bias);
  ASSERT_TRUE(shifted);
  EXPECT_LT(AngleDeg(*shifted, expected), 1e-9);
}

TEST(ImuFrontendTest, GyroRotationAveragesConsecutiveSamples) {
  // A rate linear in time about a fixed axis: consecutive rotations commute, and averaging
  // the two samples of each step integrates a linear rate exactly, so the angle is the
  // integral of the rate (a rectangle rule would be off by half a step's change).
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, 2.0, -2.0) / 3.0;
  std::vector<core::ImuSample> samples;
  for (int64_t t_ns = kStart; t_ns <= kEnd; t_ns += 10 * kMs) {
    core::ImuSample sample;
    sample.t_ns = t_ns;
    sample.gyro = (0.5 + 20.0 * core::NsToSeconds(t_ns - kStart)) * axis;
    samples.push_back(sample);
  }
  const ImuFrontend imu(std::move(samples), core::ImuCalibration{});
  const std::optional<Eigen::Quaterniond> q =
      imu.GyroRotation(kStart, kEnd, Eigen::Vector3d::Zero());
  ASSERT_TRUE(q);
  // Over 0.1 s: 0.5 * 0.1 + 20 * 0.1^2 / 2 = 0.15 rad.
  const Eigen::Quaterniond expected = core::ExpSO3(Eigen::Vector3d(0.15 * axis));
  EXPECT_LT(AngleDeg(*q, expected), 1e-9);
}

}  // namespace
}  // namespace perch::frontend
