#include "tests/support/synthetic_motion.h"

#include <cmath>
#include <stdexcept>

#include "core/lie.h"
#include "core/time.h"

namespace perch::test {
namespace {

constexpr double kTwoPi = 6.283185307179586;

ScalarProfile Polynomial(double c0, double c1, double c2 = 0.0, double c3 = 0.0) {
  ScalarProfile profile;
  profile.c0 = c0;
  profile.c1 = c1;
  profile.c2 = c2;
  profile.c3 = c3;
  return profile;
}

ScalarProfile Sine(double offset, double amplitude, double frequency_rad_s, double phase = 0.0) {
  ScalarProfile profile = Polynomial(offset, 0.0);
  profile.waves.push_back({amplitude, frequency_rad_s, phase});
  return profile;
}

}  // namespace

Eigen::Vector3d ScalarProfile::Derivatives(double t_s) const {
  const double t = t_s;
  Eigen::Vector3d f(c0 + t * (c1 + t * (c2 + t * c3)), c1 + t * (2.0 * c2 + 3.0 * t * c3),
                    2.0 * c2 + 6.0 * c3 * t);
  for (const Wave& wave : waves) {
    const double w = wave.frequency_rad_s;
    const double s = std::sin(w * t + wave.phase);
    const double c = std::cos(w * t + wave.phase);
    f += wave.amplitude * Eigen::Vector3d(s, w * c, -w * w * s);
  }
  return f;
}

SyntheticMotion::SyntheticMotion(const Eigen::Matrix3d& R0, std::vector<RotationFactor> rotation,
                                 std::array<ScalarProfile, 3> position)
    : R0_(R0), rotation_(std::move(rotation)), position_(std::move(position)) {
  for (auto& factor : rotation_) factor.first.normalize();
}

SyntheticMotion SyntheticMotion::ConstantRotation() {
  const Eigen::Matrix3d R0 = core::ExpSO3Matrix(Eigen::Vector3d(0.2, -0.1, 0.4));
  return SyntheticMotion(R0, {{Eigen::Vector3d(0.3, -0.5, 0.8), Polynomial(0.0, 1.2)}},
                         {Polynomial(1.0, 0.5), Polynomial(-2.0, 0.2), Polynomial(3.0, -0.1)});
}

SyntheticMotion SyntheticMotion::Figure8() {
  const double w = kTwoPi / 5.0;
  // Z-Y-X Euler angles: yaw, pitch, roll.
  std::vector<RotationFactor> rotation = {{Eigen::Vector3d::UnitZ(), Sine(0.3, 0.8, w)},
                                          {Eigen::Vector3d::UnitY(), Sine(0.0, 0.2, w, 0.5)},
                                          {Eigen::Vector3d::UnitX(), Sine(0.0, 0.3, 2.0 * w)}};
  return SyntheticMotion(Eigen::Matrix3d::Identity(), std::move(rotation),
                         {Sine(0.0, 2.0, w), Sine(0.0, 1.0, 2.0 * w), Sine(1.5, 0.2, w)});
}

SyntheticMotion SyntheticMotion::Accelerating() {
  const Eigen::Matrix3d R0 = core::ExpSO3Matrix(Eigen::Vector3d(-0.3, 0.2, 1.0));
  std::vector<RotationFactor> rotation = {
      {Eigen::Vector3d(0.1, 0.2, 1.0), Polynomial(0.0, 0.1, 0.5, 0.1)},
      {Eigen::Vector3d(1.0, -0.4, 0.2), Sine(0.0, 0.4, 3.0)}};
  return SyntheticMotion(R0, std::move(rotation),
                         {Polynomial(0.0, 0.5, 1.0, 0.3), Polynomial(1.0, -0.2, -0.5, 0.2),
                          Polynomial(2.0, 0.1, 0.3, -0.1)});
}

MotionState SyntheticMotion::StateAt(double t_s) const {
  MotionState state;
  // Composing R <- R F with F = Exp(angle axis), whose body rate is axis angle' and
  // acceleration axis angle'':
  //   omega <- F^T omega + omega_F,  alpha <- F^T alpha - omega_F x (F^T omega) + alpha_F.
  Eigen::Matrix3d R = R0_;
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();
  Eigen::Vector3d alpha = Eigen::Vector3d::Zero();
  for (const auto& [axis, angle] : rotation_) {
    const Eigen::Vector3d d = angle.Derivatives(t_s);
    const Eigen::Matrix3d F = core::ExpSO3Matrix(Eigen::Vector3d(d(0) * axis));
    const Eigen::Vector3d omega_f = d(1) * axis;
    const Eigen::Vector3d omega_rotated = F.transpose() * omega;
    alpha = F.transpose() * alpha - omega_f.cross(omega_rotated) + d(2) * axis;
    omega = omega_rotated + omega_f;
    R = R * F;
  }
  state.R_world_body = R;
  state.omega_body = omega;
  state.alpha_body = alpha;
  for (int axis = 0; axis < 3; ++axis) {
    const Eigen::Vector3d d = position_[axis].Derivatives(t_s);
    state.p_world_body(axis) = d(0);
    state.v_world(axis) = d(1);
    state.a_world(axis) = d(2);
  }
  return state;
}

core::ImuSample SyntheticMotion::ImuAt(int64_t t_ns, const core::SE3d& T_body_imu,
                                       const ImuBiases& biases) const {
  const MotionState s = StateAt(core::NsToSeconds(t_ns));
  const Eigen::Matrix3d R_body_imu = T_body_imu.rotationMatrix();
  const Eigen::Vector3d& p_body_imu = T_body_imu.translation();
  const Eigen::Vector3d a_world_imu =
      s.a_world + s.R_world_body * (s.alpha_body.cross(p_body_imu) +
                                    s.omega_body.cross(s.omega_body.cross(p_body_imu)));
  const Eigen::Matrix3d R_world_imu = s.R_world_body * R_body_imu;
  core::ImuSample sample;
  sample.t_ns = t_ns;
  sample.gyro = R_body_imu.transpose() * s.omega_body + biases.gyro;
  sample.accel = R_world_imu.transpose() * (a_world_imu - GravityWorld()) + biases.accel;
  return sample;
}

std::vector<core::ImuSample> SyntheticMotion::ImuSamples(int64_t t0_ns, int64_t t1_ns,
                                                         double rate_hz,
                                                         const core::SE3d& T_body_imu,
                                                         const ImuBiases& biases) const {
  if (!(rate_hz > 0.0) || t1_ns < t0_ns) {
    throw std::invalid_argument("ImuSamples needs rate_hz > 0 and t1_ns >= t0_ns");
  }
  const int64_t period_ns = core::SecondsToNs(1.0 / rate_hz);
  std::vector<core::ImuSample> samples;
  for (int64_t t_ns = t0_ns; t_ns <= t1_ns; t_ns += period_ns) {
    samples.push_back(ImuAt(t_ns, T_body_imu, biases));
  }
  if (samples.back().t_ns != t1_ns) samples.push_back(ImuAt(t1_ns, T_body_imu, biases));
  return samples;
}

}  // namespace perch::test
