#pragma once
// IMU readings along a FlightTrajectory, with the continuous-time noise model of
// EuRoC/Kalibr sensor.yaml files discretized for the sample period dt:
//   gyro_k  = omega_body(t_k) + b_g,k + n_g,    n_g ~ N(0, sigma_g^2 / dt)
//   accel_k = R^T (a_world - g_world) + b_a,k + n_a,    n_a ~ N(0, sigma_a^2 / dt)
//   b_k+1   = b_k + w_k,    w_k ~ N(0, sigma_b^2 dt)   (random walk of each bias)
// with sigma_g = gyro_noise_density, sigma_a = accel_noise_density and sigma_b the
// *_random_walk densities, per axis and independent. The IMU frame is the body frame.
//
// Randomness: std::mt19937_64 turned into numbers with our own arithmetic (no
// std::*_distribution, whose output differs between standard libraries), so a seed gives
// the same readings everywhere.

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <vector>

#include "core/calibration.h"
#include "core/sensor_types.h"
#include "sim/trajectory.h"

namespace perch::sim {

class Random {
 public:
  explicit Random(uint64_t seed) : engine_(seed) {}
  // Uniform in [0, 1), 53 random bits.
  double Uniform();
  // Standard normal (Box-Muller).
  double Gaussian();
  Eigen::Vector3d Gaussian3() { return {Gaussian(), Gaussian(), Gaussian()}; }

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

// An independent seed for one consumer (`stream`) of a master seed (SplitMix64 mixing), so
// that e.g. switching images off does not change the IMU noise.
uint64_t DeriveSeed(uint64_t seed, uint64_t stream);

struct ImuSimulatorOptions {
  core::ImuCalibration calibration;  // rate and noise densities; T_body_imu is ignored
  bool noise = true;                 // false: exact readings plus the constant initial biases
  Eigen::Vector3d initial_gyro_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d initial_accel_bias = Eigen::Vector3d::Zero();
};

struct SimulatedImu {
  std::vector<core::ImuSample> samples;  // t_ns relative to the start of the flight
  // True biases at each sample (what the reading above contains).
  std::vector<Eigen::Vector3d> gyro_bias;
  std::vector<Eigen::Vector3d> accel_bias;
};

// Samples at t_k = round(k * 1e9 / rate) ns for every t_k within [0, duration].
SimulatedImu SimulateImu(const FlightTrajectory& trajectory, const ImuSimulatorOptions& options,
                         Random* random);

}  // namespace perch::sim
