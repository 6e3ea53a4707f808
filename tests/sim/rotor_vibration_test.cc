#include "sim/rotor_vibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace perch::sim {
namespace {

// A hover (at hover thrust the rotor speed is rotor_hz exactly) or, with `climb`, a flight
// that accelerates upwards and back.
FlightTrajectory Flight(bool climb) {
  const Eigen::Vector3d p(0, 0, 5);
  std::vector<PositionKey> keys = {{0.0, p}};
  if (climb) keys = {{0.0, p}, {10.0, p}, {20.0, p + Eigen::Vector3d(0, 0, 40)}};
  return FlightTrajectory(keys, {{0.0, 0.0}}, 0.5, 30.0);
}

// Zero readings every 5 ms over the flight.
std::vector<core::ImuSample> Samples(const FlightTrajectory& trajectory) {
  std::vector<core::ImuSample> samples;
  for (int64_t t_ns = 0; t_ns <= trajectory.duration_ns(); t_ns += 5'000'000) {
    samples.emplace_back();
    samples.back().t_ns = t_ns;
  }
  return samples;
}

Eigen::Vector3d Std(const std::vector<core::ImuSample>& samples, bool accel, size_t begin,
                    size_t end) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sq = Eigen::Vector3d::Zero();
  for (size_t k = begin; k < end; ++k) {
    const Eigen::Vector3d& v = accel ? samples[k].accel : samples[k].gyro;
    sum += v;
    sq += v.cwiseAbs2();
  }
  const double n = static_cast<double>(end - begin);
  return (sq / n - (sum / n).cwiseAbs2()).cwiseSqrt();
}

TEST(RotorVibrationTest, EachAxisHasTheStdOfItsHarmonics) {
  VibrationConfig config;
  config.rotor_hz = 88.0;
  config.rotor_wander_hz = 3.0;
  config.accel_amplitudes = {1.5, 0.5, 1.2, 0.2, 0.4, 0.1};
  config.gyro_amplitudes = {0.01, 0.06, 0.012};
  const FlightTrajectory hover = Flight(false);
  std::vector<core::ImuSample> samples = Samples(hover);
  Random random(5);
  AddRotorVibration(config, hover, &random, &samples);
  const Eigen::Vector3d accel_std = Std(samples, true, 0, samples.size());
  const Eigen::Vector3d gyro_std = Std(samples, false, 0, samples.size());
  const Eigen::Vector3d expected_accel =
      Eigen::Vector3d(std::hypot(1.5, 0.2), std::hypot(0.5, 0.4), std::hypot(1.2, 0.1)) /
      std::sqrt(2.0);
  for (int axis = 0; axis < 3; ++axis) {
    EXPECT_NEAR(accel_std[axis], expected_accel[axis], 0.03 * expected_accel[axis]) << axis;
  }
  EXPECT_NEAR(gyro_std.y(), 0.06 / std::sqrt(2.0), 0.03 * 0.06 / std::sqrt(2.0));
}

TEST(RotorVibrationTest, HarmonicsAboveHalfTheRateAlias) {
  // 150 Hz sampled at 200 Hz reads as 50 Hz: period 4 samples, sign flip after 2.
  VibrationConfig config;
  config.rotor_hz = 150.0;
  config.follow_thrust = false;
  config.accel_amplitudes = {1.0, 0.0, 0.0};
  const FlightTrajectory hover = Flight(false);
  std::vector<core::ImuSample> samples = Samples(hover);
  Random random(2);
  AddRotorVibration(config, hover, &random, &samples);
  double peak = 0.0;
  for (size_t k = 0; k + 4 < samples.size(); ++k) {
    EXPECT_NEAR(samples[k + 4].accel.x(), samples[k].accel.x(), 1e-9) << k;
    EXPECT_NEAR(samples[k + 2].accel.x(), -samples[k].accel.x(), 1e-9) << k;
    peak = std::max(peak, std::abs(samples[k].accel.x()));
  }
  EXPECT_GT(peak, 0.7);  // at least cos(45 deg) of the amplitude at one of four phases
  EXPECT_EQ(samples[7].accel.y(), 0.0);
  EXPECT_EQ(samples[7].gyro, Eigen::Vector3d::Zero());
}

TEST(RotorVibrationTest, FollowsTheThrust) {
  // Climbing: the thrust and so the amplitude (speed squared) rise while accelerating up.
  VibrationConfig config;
  config.accel_amplitudes = {1.0, 1.0, 1.0};
  const FlightTrajectory climb = Flight(true);
  std::vector<core::ImuSample> samples = Samples(climb);
  Random random(4);
  AddRotorVibration(config, climb, &random, &samples);
  const double hover_std = Std(samples, true, 0, 1800).norm();     // 0-9 s
  const double climb_std = Std(samples, true, 1980, 2020).norm();  // 9.9-10.1 s
  const double thrust = climb.At(10'000'000'000).SpecificForceBody().norm() / kGravity;
  EXPECT_GT(thrust, 1.1);
  EXPECT_NEAR(climb_std / hover_std, thrust, 0.1 * thrust);
}

TEST(RotorVibrationTest, SameSeedSameVibration) {
  VibrationConfig config;
  config.rotor_wander_hz = 2.0;
  config.gyro_amplitudes = {0.01, 0.02, 0.03};
  const FlightTrajectory hover = Flight(false);
  std::vector<core::ImuSample> a = Samples(hover), b = a, c = a;
  Random random_a(9), random_b(9), random_c(10);
  AddRotorVibration(config, hover, &random_a, &a);
  AddRotorVibration(config, hover, &random_b, &b);
  AddRotorVibration(config, hover, &random_c, &c);
  EXPECT_EQ(a[100].gyro, b[100].gyro);
  EXPECT_NE(a[100].gyro, c[100].gyro);
}

}  // namespace
}  // namespace perch::sim
