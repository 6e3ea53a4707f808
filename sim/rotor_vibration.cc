#include "sim/rotor_vibration.h"

#include <cmath>

#include "core/time.h"

namespace perch::sim {
namespace {

constexpr double kTwoPi = 6.28318530717958647692;

// One sensor's harmonics: peak amplitude and phase per harmonic and axis.
struct Harmonics {
  std::vector<Eigen::Vector3d> amplitude;
  std::vector<Eigen::Vector3d> phase;

  Harmonics(const std::vector<double>& amplitudes, Random* random) {
    for (size_t i = 0; i + 2 < amplitudes.size(); i += 3) {
      amplitude.emplace_back(amplitudes[i], amplitudes[i + 1], amplitudes[i + 2]);
      phase.push_back(kTwoPi *
                      Eigen::Vector3d(random->Uniform(), random->Uniform(), random->Uniform()));
    }
  }

  Eigen::Vector3d At(double rotor_phase) const {
    Eigen::Vector3d value = Eigen::Vector3d::Zero();
    for (size_t n = 0; n < amplitude.size(); ++n) {
      const double harmonic_phase = static_cast<double>(n + 1) * rotor_phase;
      for (int axis = 0; axis < 3; ++axis) {
        value[axis] += amplitude[n][axis] * std::sin(harmonic_phase + phase[n][axis]);
      }
    }
    return value;
  }
};

// Ornstein-Uhlenbeck drift of the rotor speed, started from its stationary distribution.
class RotorWander {
 public:
  RotorWander(const VibrationConfig& config, Random* random)
      : sigma_hz_(config.rotor_wander_hz), time_s_(config.rotor_wander_time_s), random_(random) {
    if (sigma_hz_ > 0.0) value_hz_ = sigma_hz_ * random_->Gaussian();
  }

  double Step(double dt_s) {
    if (sigma_hz_ > 0.0 && dt_s > 0.0) {
      const double decay = std::exp(-dt_s / time_s_);
      value_hz_ =
          decay * value_hz_ + sigma_hz_ * std::sqrt(1.0 - decay * decay) * random_->Gaussian();
    }
    return value_hz_;
  }

 private:
  double sigma_hz_;
  double time_s_;
  Random* random_;
  double value_hz_ = 0.0;
};

}  // namespace

void AddRotorVibration(const VibrationConfig& config, const FlightTrajectory& trajectory,
                       Random* random, std::vector<core::ImuSample>* samples) {
  const Harmonics accel(config.accel_amplitudes, random);
  const Harmonics gyro(config.gyro_amplitudes, random);
  RotorWander wander(config, random);
  double rotor_phase = 0.0;
  int64_t last_t_ns = samples->empty() ? 0 : samples->front().t_ns;
  for (core::ImuSample& sample : *samples) {
    const double dt_s = core::NsToSeconds(sample.t_ns - last_t_ns);
    last_t_ns = sample.t_ns;
    const double speed =
        config.follow_thrust
            ? std::sqrt(trajectory.At(sample.t_ns).SpecificForceBody().norm() / kGravity)
            : 1.0;
    // Rectangle rule over the sample period; the drift is slow, the thrust smooth.
    rotor_phase += kTwoPi * (config.rotor_hz * speed + wander.Step(dt_s)) * dt_s;
    rotor_phase = std::fmod(rotor_phase, kTwoPi);  // keeps n * phase precise on long flights
    const double force_scale = speed * speed;
    sample.accel += force_scale * accel.At(rotor_phase);
    sample.gyro += force_scale * gyro.At(rotor_phase);
  }
}

}  // namespace perch::sim
