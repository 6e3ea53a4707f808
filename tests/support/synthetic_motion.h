#pragma once
// Parametric rigid-body motions with analytic derivatives, and the ideal IMU readings they
// produce, for tests of IMU preintegration and of estimators that use it.
//
// A motion is R_world_body(t) = R0 Exp(angle_1(t) axis_1) Exp(angle_2(t) axis_2) ... and
// p_world_body(t) = (x(t), y(t), z(t)), each scalar a polynomial of degree 3 plus sines, so
// velocity, acceleration, angular velocity and angular acceleration are exact. The world
// has z up and gravity g_world = (0, 0, -9.81). An IMU mounted at T_body_imu reads
//   omega_imu = R_b_i^T omega_body,
//   f_imu = R_w_i^T (a_w_imu - g_world),
//   a_w_imu = a_world + R_w_b (alpha_body x p_b_i + omega_body x (omega_body x p_b_i)),
// plus constant biases when given.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "core/calibration.h"
#include "core/se3.h"
#include "core/sensor_types.h"

namespace perch::test {

constexpr double kSyntheticGravity = 9.81;

// EuRoC's ADIS16448 noise (V1_01_easy imu0/sensor.yaml) at `rate_hz`, T_body_imu identity.
inline core::ImuCalibration EurocImuCalibration(double rate_hz = 200.0) {
  core::ImuCalibration imu;
  imu.rate_hz = rate_hz;
  imu.gyro_noise_density = 1.6968e-4;
  imu.gyro_random_walk = 1.9393e-5;
  imu.accel_noise_density = 2.0e-3;
  imu.accel_random_walk = 3.0e-3;
  return imu;
}

// f(t) = c0 + c1 t + c2 t^2 + c3 t^3 + sum_k amplitude_k sin(frequency_k t + phase_k).
struct ScalarProfile {
  struct Wave {
    double amplitude = 0.0;
    double frequency_rad_s = 0.0;
    double phase = 0.0;
  };
  double c0 = 0.0, c1 = 0.0, c2 = 0.0, c3 = 0.0;
  std::vector<Wave> waves;

  // (f, df/dt, d^2f/dt^2) at t [s].
  Eigen::Vector3d Derivatives(double t_s) const;
};

struct MotionState {
  Eigen::Matrix3d R_world_body = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_world_body = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d omega_body = Eigen::Vector3d::Zero();  // angular velocity [rad/s]
  Eigen::Vector3d alpha_body = Eigen::Vector3d::Zero();  // angular acceleration [rad/s^2]

  core::SE3d T_world_body() const { return core::SE3d(R_world_body, p_world_body); }
};

struct ImuBiases {
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();
};

class SyntheticMotion {
 public:
  using RotationFactor = std::pair<Eigen::Vector3d, ScalarProfile>;  // unit axis, angle(t)

  SyntheticMotion(const Eigen::Matrix3d& R0, std::vector<RotationFactor> rotation,
                  std::array<ScalarProfile, 3> position);

  // Constant angular velocity (1.2 rad/s about a tilted axis) and constant velocity.
  static SyntheticMotion ConstantRotation();
  // Horizontal figure-8 (4 m x 2 m, 5 s period, up to 6 m/s^2) with oscillating yaw, pitch
  // and roll.
  static SyntheticMotion Figure8();
  // Angular rate and acceleration growing in time (angular acceleration and jerk nonzero).
  static SyntheticMotion Accelerating();

  static Eigen::Vector3d GravityWorld() { return {0.0, 0.0, -kSyntheticGravity}; }

  MotionState StateAt(double t_s) const;
  // The ideal reading at t_ns (time 0 is the motion's t = 0) of an IMU at T_body_imu.
  core::ImuSample ImuAt(int64_t t_ns, const core::SE3d& T_body_imu = core::SE3d(),
                        const ImuBiases& biases = ImuBiases()) const;
  // Readings every 1 / rate_hz from t0_ns, plus one at t1_ns when the period does not
  // divide t1_ns - t0_ns, so they span [t0_ns, t1_ns] exactly.
  std::vector<core::ImuSample> ImuSamples(int64_t t0_ns, int64_t t1_ns, double rate_hz,
                                          const core::SE3d& T_body_imu = core::SE3d(),
                                          const ImuBiases& biases = ImuBiases()) const;

 private:
  Eigen::Matrix3d R0_;
  std::vector<RotationFactor> rotation_;
  std::array<ScalarProfile, 3> position_;
};

}  // namespace perch::test
