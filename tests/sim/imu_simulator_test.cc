#include "sim/imu_simulator.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/lie.h"

namespace perch::sim {
namespace {

// A 10 s flight with a take-off, a lawn-mower turn and yaw changes.
FlightTrajectory ShortFlight() {
  FlightConfig config;
  config.duration_s = 10.0;
  config.start_altitude = 8.0;
  config.vertical_speed = 2.0;
  config.initial_hover_s = 0.5;
  config.final_hover_s = 0.5;
  config.descent_altitude = 8.0;
  config.knot_spacing_s = 0.5;
  config.speed = 3.0;
  config.lawnmower.lane_length = 6.0;
  config.lawnmower.lane_spacing = 4.0;
  config.lawnmower.lanes = 2;
  config.start = {-3.0, -2.0};  // the first lane start
  return PlanFlight(config);
}

FlightTrajectory Hover(double duration_s) {
  const Eigen::Vector3d p(0, 0, 5);
  return FlightTrajectory({{0.0, p}}, {{0.0, 0.3}}, 1.0, duration_s);
}

ImuSimulatorOptions Options(double rate_hz) {
  ImuSimulatorOptions options;
  options.calibration.rate_hz = rate_hz;
  options.calibration.gyro_noise_density = 1.7e-4;
  options.calibration.gyro_random_walk = 2e-5;
  options.calibration.accel_noise_density = 2e-3;
  options.calibration.accel_random_walk = 3e-3;
  return options;
}

struct NavState {
  Eigen::Quaterniond q_world_body;
  Eigen::Vector3d p_world;
  Eigen::Vector3d v_world;
};

struct NavDerivative {
  Eigen::Vector4d dq;  // quaternion coefficients (x y z w)
  Eigen::Vector3d dp;
  Eigen::Vector3d dv;
};

NavDerivative Derivative(const NavState& x, const core::ImuSample& imu) {
  const Eigen::Quaterniond omega(0.0, imu.gyro.x(), imu.gyro.y(), imu.gyro.z());
  NavDerivative d;
  d.dq = 0.5 * (x.q_world_body * omega).coeffs();
  d.dp = x.v_world;
  d.dv = x.q_world_body.normalized() * imu.accel - Eigen::Vector3d(0, 0, kGravity);
  return d;
}

NavState Step(const NavState& x, const NavDerivative& d, double h) {
  NavState out;
  out.q_world_body.coeffs() = x.q_world_body.coeffs() + h * d.dq;
  out.p_world = x.p_world + h * d.dp;
  out.v_world = x.v_world + h * d.dv;
  return out;
}

TEST(ImuSimulatorTest, NoiseFreeReadingsIntegrateToTheTrajectory) {
  // Readings at 2 kHz; RK4 with 1 ms steps takes its midpoint from the sample in between.
  const FlightTrajectory trajectory = ShortFlight();
  ImuSimulatorOptions options = Options(2000.0);
  options.noise = false;
  Random random(1);
  const SimulatedImu imu = SimulateImu(trajectory, options, &random);
  ASSERT_EQ(imu.samples.size(), 20001u);

  const auto initial = trajectory.At(0);
  NavState x{Eigen::Quaterniond(initial.R_world_body), initial.p_world, initial.v_world};
  constexpr double kH = 1e-3;
  for (size_t k = 0; k + 2 < imu.samples.size(); k += 2) {
    const NavDerivative k1 = Derivative(x, imu.samples[k]);
    const NavDerivative k2 = Derivative(Step(x, k1, kH / 2), imu.samples[k + 1]);
    const NavDerivative k3 = Derivative(Step(x, k2, kH / 2), imu.samples[k + 1]);
    const NavDerivative k4 = Derivative(Step(x, k3, kH), imu.samples[k + 2]);
    x.q_world_body.coeffs() += kH / 6 * (k1.dq + 2 * k2.dq + 2 * k3.dq + k4.dq);
    x.q_world_body.normalize();
    x.p_world += kH / 6 * (k1.dp + 2 * k2.dp + 2 * k3.dp + k4.dp);
    x.v_world += kH / 6 * (k1.dv + 2 * k2.dv + 2 * k3.dv + k4.dv);
  }
  const auto final_state = trajectory.At(trajectory.duration_ns());
  EXPECT_LT((x.p_world - final_state.p_world).norm(), 1e-3);
  EXPECT_LT((x.v_world - final_state.v_world).norm(), 1e-4);
  EXPECT_LT(core::AngleBetween(x.q_world_body, Eigen::Quaterniond(final_state.R_world_body)), 1e-6);
  // The flight moves and turns: dead reckoning off by less than 1 mm is a real check.
  double farthest = 0.0, fastest_turn = 0.0;
  for (const core::ImuSample& sample : imu.samples) {
    farthest = std::max(farthest, (trajectory.At(sample.t_ns).p_world - initial.p_world).norm());
    fastest_turn = std::max(fastest_turn, sample.gyro.norm());
  }
  EXPECT_GT(farthest, 5.0);
  EXPECT_GT(fastest_turn, 0.5);
}

TEST(ImuSimulatorTest, NoiseFreeReadingsAreTheTrueMotionPlusTheInitialBiases) {
  const FlightTrajectory trajectory = ShortFlight();
  ImuSimulatorOptions options = Options(200.0);
  options.noise = false;
  options.initial_gyro_bias = Eigen::Vector3d(0.01, -0.02, 0.03);
  options.initial_accel_bias = Eigen::Vector3d(-0.1, 0.2, 0.05);
  Random random(1);
  const SimulatedImu imu = SimulateImu(trajectory, options, &random);
  ASSERT_EQ(imu.samples.size(), 2001u);
  for (size_t k = 0; k < imu.samples.size(); k += 97) {
    const core::ImuSample& sample = imu.samples[k];
    EXPECT_EQ(sample.t_ns, static_cast<int64_t>(k) * 5'000'000);
    const auto state = trajectory.At(sample.t_ns);
    EXPECT_NEAR((sample.gyro - state.omega_body - options.initial_gyro_bias).norm(), 0.0, 1e-15);
    EXPECT_NEAR((sample.accel - state.SpecificForceBody() - options.initial_accel_bias).norm(), 0.0,
                1e-14);
    EXPECT_EQ(imu.gyro_bias[k], options.initial_gyro_bias);
    EXPECT_EQ(imu.accel_bias[k], options.initial_accel_bias);
  }
}

TEST(ImuSimulatorTest, WhiteNoiseMatchesTheDiscretizedDensity) {
  const FlightTrajectory trajectory = Hover(100.0);
  ImuSimulatorOptions options = Options(200.0);
  options.calibration.gyro_random_walk = 0.0;
  options.calibration.accel_random_walk = 0.0;
  Random random(7);
  const SimulatedImu imu = SimulateImu(trajectory, options, &random);
  const Eigen::Vector3d ideal_accel(0, 0, kGravity);
  Eigen::Vector3d gyro_sum = Eigen::Vector3d::Zero(), gyro_sq = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_sum = Eigen::Vector3d::Zero(), accel_sq = Eigen::Vector3d::Zero();
  for (const core::ImuSample& sample : imu.samples) {
    const Eigen::Vector3d accel_error = sample.accel - ideal_accel;
    gyro_sum += sample.gyro;
    gyro_sq += sample.gyro.cwiseAbs2();
    accel_sum += accel_error;
    accel_sq += accel_error.cwiseAbs2();
  }
  const double n = static_cast<double>(imu.samples.size());  // 20001 per axis
  const double gyro_sigma = 1.7e-4 * std::sqrt(200.0);
  const double accel_sigma = 2e-3 * std::sqrt(200.0);
  for (int axis = 0; axis < 3; ++axis) {
    EXPECT_NEAR(std::sqrt(gyro_sq[axis] / n) / gyro_sigma, 1.0, 0.05) << axis;
    EXPECT_NEAR(std::sqrt(accel_sq[axis] / n) / accel_sigma, 1.0, 0.05) << axis;
    EXPECT_NEAR(gyro_sum[axis] / n, 0.0, 4.0 * gyro_sigma / std::sqrt(n));
    EXPECT_NEAR(accel_sum[axis] / n, 0.0, 4.0 * accel_sigma / std::sqrt(n));
  }
}

TEST(ImuSimulatorTest, BiasRandomWalkIncrementsMatchTheDensity) {
  const FlightTrajectory trajectory = Hover(100.0);
  const ImuSimulatorOptions options = Options(200.0);
  Random random(11);
  const SimulatedImu imu = SimulateImu(trajectory, options, &random);
  Eigen::Vector3d gyro_sq = Eigen::Vector3d::Zero(), accel_sq = Eigen::Vector3d::Zero();
  for (size_t k = 1; k < imu.samples.size(); ++k) {
    gyro_sq += (imu.gyro_bias[k] - imu.gyro_bias[k - 1]).cwiseAbs2();
    accel_sq += (imu.accel_bias[k] - imu.accel_bias[k - 1]).cwiseAbs2();
  }
  const double n = static_cast<double>(imu.samples.size() - 1);
  const double dt = 1.0 / 200.0;
  for (int axis = 0; axis < 3; ++axis) {
    // Increment variance sigma_b^2 dt; its sample estimate has a relative std of sqrt(2 / n).
    EXPECT_NEAR(gyro_sq[axis] / n / (2e-5 * 2e-5 * dt), 1.0, 0.05) << axis;
    EXPECT_NEAR(accel_sq[axis] / n / (3e-3 * 3e-3 * dt), 1.0, 0.05) << axis;
  }
  // The readings carry the biases of their own sample.
  const auto state = trajectory.At(imu.samples.back().t_ns);
  const Eigen::Vector3d gyro_noise =
      imu.samples.back().gyro - state.omega_body - imu.gyro_bias.back();
  EXPECT_LT(gyro_noise.norm(), 5.0 * 1.7e-4 * std::sqrt(200.0) * std::sqrt(3.0));
}

TEST(ImuSimulatorTest, SameSeedSameReadingsOtherSeedOtherReadings) {
  const FlightTrajectory trajectory = Hover(2.0);
  const ImuSimulatorOptions options = Options(200.0);
  Random a(5), b(5), c(6);
  const SimulatedImu first = SimulateImu(trajectory, options, &a);
  const SimulatedImu again = SimulateImu(trajectory, options, &b);
  const SimulatedImu other = SimulateImu(trajectory, options, &c);
  ASSERT_EQ(first.samples.size(), again.samples.size());
  for (size_t k = 0; k < first.samples.size(); ++k) {
    EXPECT_EQ(first.samples[k].gyro, again.samples[k].gyro);
    EXPECT_EQ(first.samples[k].accel, again.samples[k].accel);
    EXPECT_EQ(first.accel_bias[k], again.accel_bias[k]);
  }
  EXPECT_NE(first.samples[10].gyro, other.samples[10].gyro);
}

TEST(RandomTest, DerivedSeedsDifferPerStreamAndUniformStaysInRange) {
  EXPECT_NE(DeriveSeed(1, 0), DeriveSeed(1, 1));
  EXPECT_NE(DeriveSeed(1, 0), DeriveSeed(2, 0));
  EXPECT_EQ(DeriveSeed(3, 4), DeriveSeed(3, 4));
  Random random(3);
  double sum = 0.0;
  for (int i = 0; i < 10000; ++i) {
    const double u = random.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
  }
  EXPECT_NEAR(sum / 10000, 0.5, 0.02);
}

}  // namespace
}  // namespace perch::sim
