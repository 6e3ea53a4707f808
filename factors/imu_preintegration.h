#pragma once
// IMU preintegration on the manifold (Forster, Carlone, Dellaert, Scaramuzza, "On-Manifold
// Preintegration for Real-Time Visual-Inertial Odometry", T-RO 2017).
//
// Frames: world w (gravity g_w = (0, 0, -gravity_m_s2)), body b (the keyframe states),
// IMU i (the sensor, rigidly mounted: T_body_imu = (R_b_i, p_b_i), identity on EuRoC). The
// samples of an ImuSegment are in the IMU frame, and so are the preintegrated deltas and the
// biases: between t0 and t1 (dt = t1 - t0), with the IMU pose (R_k, p_k, v_k) at t_k,
//   dR = R_0^T R_1,
//   dv = R_0^T (v_1 - v_0 - g_w dt),
//   dp = R_0^T (p_1 - p_0 - v_0 dt - g_w dt^2 / 2).
// They depend only on the measurements and the bias estimate (b_g, b_a), not on the states.
//
// Integration: midpoint rule between consecutive samples (gyro and specific force averaged
// over the step, each rotated by its own dR), so rotation and velocity errors on smooth
// motion are O(step^2) instead of Euler's O(step); the segment's end samples sit exactly on
// t0 and t1 (core/imu_segment.h).
//
// Covariance: 15x15 on the error state [dtheta, dv, dp, beta_g, beta_a] (this order, the
// IMU factor's residual order), with the rotation error on the right: true
// dR = dR_hat Exp(dtheta), and beta the change of the true biases since t0 (the bias
// residual b_j - b_i). Propagated per step with the linearized midpoint recursion, the bias
// changes entering as the bias Jacobians' increments of the step do (so the deltas and the
// bias residual are correlated, as in VINS-Mono's and OpenVINS' propagation); each step of
// length h adds white noise of discrete density sigma_d^2 = sigma_c^2 * rate_hz (from the
// continuous-time densities of core::ImuCalibration): Jr h sigma_gd to dtheta, h sigma_ad to
// dv and h^2 / 2 sigma_ad to dp (Forster eq. 62; the midpoint's tiny gyro-noise term in dv,
// of order h^2 |f| sigma_gd, is left out), and the random walk sigma_w^2 h to beta.
// Forster's factor instead treats the bias as constant within the segment and adds the
// random walk to the bias residual alone: when the white noise is small against the random
// walk (a good IMU), the deltas then claim a precision the drifting bias does not allow
// (docs/vio.md, section 2: measurements).
//
// Bias correction (Forster eq. 44): to first order around the linearization point b_lin,
//   dR(b_g) = dR Exp(d_rot_d_bg (b_g - b_g_lin)),
//   dv(b) = dv + d_vel_d_bg (b_g - b_g_lin) + d_vel_d_ba (b_a - b_a_lin), dp likewise.
// When the estimate moves farther than the configured thresholds, the caller calls
// Reintegrate with the new estimate (NeedsReintegration tells when).
//
// Body states: the factor and Predict map body states to IMU states with the rigid-body
// relations R_w_i = R_w_b R_b_i, p_w_i = p_w_b + R_w_b p_b_i and
// v_w_i = v_w_b + R_w_b (omega_b x p_b_i), omega_b = R_b_i (gyro - b_g), where gyro is the
// segment's first or last measured rate (the lever arm needs the rate at the keyframe
// time). The noise of those two rates is not in the covariance; it is zero when p_b_i = 0.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/calibration.h"
#include "core/config.h"
#include "core/imu_segment.h"
#include "core/lie.h"
#include "core/se3.h"

namespace perch::factors {

using Matrix9d = Eigen::Matrix<double, 9, 9>;
using Matrix15d = Eigen::Matrix<double, 15, 15>;

struct ImuPreintegrationConfig {
  double gravity_m_s2 = 9.81;
  // Re-integrate when |b_g - b_g_lin| or |b_a - b_a_lin| exceeds these; the first-order
  // correction's error grows with the square of the bias change.
  double reintegration_gyro_bias_rad_s = 0.01;
  double reintegration_accel_bias_m_s2 = 0.1;

  template <class V>
  void Visit(V& v) {
    v("gravity_m_s2", gravity_m_s2);
    v("reintegration_gyro_bias_rad_s", reintegration_gyro_bias_rad_s);
    v("reintegration_accel_bias_m_s2", reintegration_accel_bias_m_s2);
  }
  void Validate() const;
};

// The preintegrated measurement of one segment (see the header comment for the math).
struct PreintegratedImu {
  double dt_s = 0.0;
  Eigen::Quaterniond delta_q = Eigen::Quaterniond::Identity();  // dR = R_i0_i1
  Eigen::Vector3d delta_v = Eigen::Vector3d::Zero();            // in the IMU frame at t0
  Eigen::Vector3d delta_p = Eigen::Vector3d::Zero();            // in the IMU frame at t0
  // Linearization point of the bias correction, IMU frame.
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();
  Eigen::Matrix3d d_rot_d_bg = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d d_vel_d_bg = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d d_vel_d_ba = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d d_pos_d_bg = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d d_pos_d_ba = Eigen::Matrix3d::Zero();
  Matrix15d covariance = Matrix15d::Zero();  // [dtheta, dv, dp, beta_g, beta_a]
  // Measured rates and specific forces (bias not removed) at t0 and t1, for the lever arm of
  // T_body_imu and the time-offset correction (factors/imu_factor.h).
  Eigen::Vector3d gyro_start = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_end = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_start = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_end = Eigen::Vector3d::Zero();

  // The first-order bias-corrected deltas; T is double or ceres::Jet (the double matrices
  // multiply Jets directly, which is half the work of converting them to Jets).
  template <typename T>
  Eigen::Quaternion<T> CorrectedDeltaRotation(const Eigen::Matrix<T, 3, 1>& b_g) const {
    const Eigen::Matrix<T, 3, 1> d_bg = b_g - gyro_bias.cast<T>();
    return delta_q.cast<T>() * core::ExpSO3(Eigen::Matrix<T, 3, 1>(d_rot_d_bg * d_bg));
  }
  template <typename T>
  Eigen::Matrix<T, 3, 1> CorrectedDeltaVelocity(const Eigen::Matrix<T, 3, 1>& b_g,
                                                const Eigen::Matrix<T, 3, 1>& b_a) const {
    return delta_v.cast<T>() + d_vel_d_bg * (b_g - gyro_bias.cast<T>()) +
           d_vel_d_ba * (b_a - accel_bias.cast<T>());
  }
  template <typename T>
  Eigen::Matrix<T, 3, 1> CorrectedDeltaPosition(const Eigen::Matrix<T, 3, 1>& b_g,
                                                const Eigen::Matrix<T, 3, 1>& b_a) const {
    return delta_p.cast<T>() + d_pos_d_bg * (b_g - gyro_bias.cast<T>()) +
           d_pos_d_ba * (b_a - accel_bias.cast<T>());
  }
};

// A keyframe's body pose and world-frame velocity.
struct BodyState {
  core::SE3d T_world_body;
  Eigen::Vector3d v_world = Eigen::Vector3d::Zero();
};

// IMU pose and velocity from the body's (header comment), for any scalar. `gyro` is the
// measured IMU rate and b_g the gyro bias.
template <typename T>
void ImuStateFromBody(const core::SE3d& T_body_imu, const Eigen::Quaternion<T>& q_world_body,
                      const Eigen::Matrix<T, 3, 1>& p_world_body,
                      const Eigen::Matrix<T, 3, 1>& v_world_body, const Eigen::Vector3d& gyro,
                      const Eigen::Matrix<T, 3, 1>& b_g, Eigen::Quaternion<T>* q_world_imu,
                      Eigen::Matrix<T, 3, 1>* p_world_imu, Eigen::Matrix<T, 3, 1>* v_world_imu) {
  // EuRoC mounts the IMU at the body origin; skipping the identity saves autodiff work.
  const Eigen::Quaterniond& q_body_imu = T_body_imu.quaternion();
  *q_world_imu = q_world_body;
  if (!q_body_imu.vec().isZero(0.0)) *q_world_imu = q_world_body * q_body_imu.cast<T>();
  *v_world_imu = v_world_body;
  if (T_body_imu.translation().isZero(0.0)) {
    *p_world_imu = p_world_body;
    return;
  }
  const Eigen::Vector3d& p_body_imu = T_body_imu.translation();
  const Eigen::Matrix<T, 3, 1> omega_body = q_body_imu.toRotationMatrix() * (gyro.cast<T>() - b_g);
  *p_world_imu = p_world_body + q_world_body * p_body_imu.cast<T>();
  *v_world_imu += q_world_body * omega_body.cross(p_body_imu.cast<T>());
}

// Preintegrates one segment and re-integrates it when the bias estimate moves.
class ImuPreintegration {
 public:
  // Throws DegenerateInputError when the segment has fewer than 2 samples, times that do not
  // increase strictly from t0_ns to t1_ns, or non-finite samples, and when imu.rate_hz or a
  // noise density is not finite and > 0 (a zero density would make the information
  // infinite).
  ImuPreintegration(core::ImuSegment segment, const core::ImuCalibration& imu,
                    const ImuPreintegrationConfig& config, const Eigen::Vector3d& gyro_bias,
                    const Eigen::Vector3d& accel_bias);

  const PreintegratedImu& preintegrated() const { return preintegrated_; }
  const core::ImuSegment& segment() const { return segment_; }
  const core::ImuCalibration& calibration() const { return imu_; }
  Eigen::Vector3d gravity_world() const { return {0.0, 0.0, -config_.gravity_m_s2}; }

  // True when the bias estimate is beyond the configured thresholds from the
  // linearization point.
  bool NeedsReintegration(const Eigen::Vector3d& gyro_bias,
                          const Eigen::Vector3d& accel_bias) const;
  // Integrates the segment again around the given biases.
  void Reintegrate(const Eigen::Vector3d& gyro_bias, const Eigen::Vector3d& accel_bias);

  // Body state at t1 from the body state at t0 with the bias-corrected deltas.
  BodyState Predict(const BodyState& state_t0, const Eigen::Vector3d& gyro_bias,
                    const Eigen::Vector3d& accel_bias) const;
  // The inverse: the body state at t0 that Predict takes to `state_t1` (dead reckoning
  // backwards in time, e.g. to frames before the first estimated keyframe).
  BodyState PredictStart(const BodyState& state_t1, const Eigen::Vector3d& gyro_bias,
                         const Eigen::Vector3d& accel_bias) const;

  // Covariance of the IMU factor's residual [r_rot, r_v, r_p, r_bg, r_ba]: the propagated
  // 15x15 covariance (header comment).
  Matrix15d FactorCovariance() const;

 private:
  void Integrate(const Eigen::Vector3d& gyro_bias, const Eigen::Vector3d& accel_bias);

  core::ImuSegment segment_;
  core::ImuCalibration imu_;
  ImuPreintegrationConfig config_;
  PreintegratedImu preintegrated_;
};

}  // namespace perch::factors
