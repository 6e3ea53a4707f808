#include "sim/imu_simulator.h"

#include <cmath>

namespace perch::sim {

double Random::Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

double Random::Gaussian() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  constexpr double kTwoPi = 6.28318530717958647692;
  const double radius = std::sqrt(-2.0 * std::log(1.0 - Uniform()));  // 1 - u is in (0, 1]
  const double angle = kTwoPi * Uniform();
  spare_ = radius * std::sin(angle);
  has_spare_ = true;
  return radius * std::cos(angle);
}

uint64_t DeriveSeed(uint64_t seed, uint64_t stream) {
  uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

SimulatedImu SimulateImu(const FlightTrajectory& trajectory, const ImuSimulatorOptions& options,
                         Random* random) {
  const core::ImuCalibration& imu = options.calibration;
  const double dt = 1.0 / imu.rate_hz;
  const double gyro_sigma = imu.gyro_noise_density / std::sqrt(dt);
  const double accel_sigma = imu.accel_noise_density / std::sqrt(dt);
  const double gyro_walk_sigma = imu.gyro_random_walk * std::sqrt(dt);
  const double accel_walk_sigma = imu.accel_random_walk * std::sqrt(dt);

  SimulatedImu out;
  Eigen::Vector3d gyro_bias = options.initial_gyro_bias;
  Eigen::Vector3d accel_bias = options.initial_accel_bias;
  for (int64_t k = 0;; ++k) {
    const int64_t t_ns = std::llround(static_cast<double>(k) * 1e9 / imu.rate_hz);
    if (t_ns > trajectory.duration_ns()) break;
    const FlightTrajectory::State state = trajectory.At(t_ns);
    core::ImuSample sample;
    sample.t_ns = t_ns;
    sample.gyro = state.omega_body + gyro_bias;
    sample.accel = state.SpecificForceBody() + accel_bias;
    if (options.noise) {
      sample.gyro += gyro_sigma * random->Gaussian3();
      sample.accel += accel_sigma * random->Gaussian3();
    }
    out.samples.push_back(sample);
    out.gyro_bias.push_back(gyro_bias);
    out.accel_bias.push_back(accel_bias);
    if (options.noise) {
      gyro_bias += gyro_walk_sigma * random->Gaussian3();
      accel_bias += accel_walk_sigma * random->Gaussian3();
    }
  }
  return out;
}

}  // namespace perch::sim
