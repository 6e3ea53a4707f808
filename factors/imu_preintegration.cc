#include "factors/imu_preintegration.h"

#include <cmath>
#include <sstream>
#include <string>
#include <utility>

#include "core/error.h"
#include "core/time.h"

namespace perch::factors {
namespace {

bool IsPositive(double value) { return std::isfinite(value) && value > 0.0; }

std::string Format(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

void RequireUsableSegment(const core::ImuSegment& segment) {
  const auto& samples = segment.samples;
  if (samples.size() < 2) {
    throw core::DegenerateInputError("IMU segment needs at least 2 samples (got " +
                                     std::to_string(samples.size()) + ")");
  }
  if (samples.front().t_ns != segment.t0_ns || samples.back().t_ns != segment.t1_ns) {
    throw core::DegenerateInputError("IMU segment samples must start at t0 and end at t1");
  }
  for (size_t k = 0; k < samples.size(); ++k) {
    if (k > 0 && samples[k].t_ns <= samples[k - 1].t_ns) {
      throw core::DegenerateInputError("IMU segment sample times must increase (sample " +
                                       std::to_string(k) + " at " +
                                       std::to_string(samples[k].t_ns) + " ns)");
    }
    if (!samples[k].gyro.allFinite() || !samples[k].accel.allFinite()) {
      throw core::DegenerateInputError("IMU segment sample " + std::to_string(k) +
                                       " is not finite");
    }
  }
}

void RequireUsableNoise(const core::ImuCalibration& imu) {
  const std::pair<const char*, double> values[] = {{"rate_hz", imu.rate_hz},
                                                   {"gyro_noise_density", imu.gyro_noise_density},
                                                   {"gyro_random_walk", imu.gyro_random_walk},
                                                   {"accel_noise_density", imu.accel_noise_density},
                                                   {"accel_random_walk", imu.accel_random_walk}};
  for (const auto& [name, value] : values) {
    if (!IsPositive(value)) {
      throw core::DegenerateInputError(std::string("IMU calibration ") + name +
                                       " must be finite and > 0 for preintegration (got " +
                                       Format(value) + ")");
    }
  }
}

// Sigma^+ = A Sigma A^T for one step of the error state [dtheta, dv, dp, beta_g, beta_a]
// (header comment), with A = [E^T 0 0 B_r 0; G h I 0 B_vg B_va; G h^2/2 h I I B_pg B_pa;
// 0 0 0 I 0; 0 0 0 0 I]. Only the first nine rows of A differ from the identity.
void PropagateCovariance(const Eigen::Matrix<double, 9, 15>& A_top, Matrix15d* covariance) {
  const Matrix15d& S = *covariance;
  Eigen::Matrix<double, 9, 15> X;  // A_top Sigma
  X.noalias() = A_top.lazyProduct(S);
  Matrix15d out;
  out.topLeftCorner<9, 9>().noalias() = X.lazyProduct(A_top.transpose());
  out.topRightCorner<9, 6>() = X.rightCols<6>();
  out.bottomLeftCorner<6, 9>() = X.rightCols<6>().transpose();
  out.bottomRightCorner<6, 6>() = S.bottomRightCorner<6, 6>();
  *covariance = out;
}

}  // namespace

void ImuPreintegrationConfig::Validate() const {
  const std::pair<const char*, double> values[] = {
      {"gravity_m_s2", gravity_m_s2},
      {"reintegration_gyro_bias_rad_s", reintegration_gyro_bias_rad_s},
      {"reintegration_accel_bias_m_s2", reintegration_accel_bias_m_s2}};
  for (const auto& [key, value] : values) {
    core::RequireConfig(IsPositive(value), key, "must be > 0 (got " + Format(value) + ")");
  }
}

ImuPreintegration::ImuPreintegration(core::ImuSegment segment, const core::ImuCalibration& imu,
                                     const ImuPreintegrationConfig& config,
                                     const Eigen::Vector3d& gyro_bias,
                                     const Eigen::Vector3d& accel_bias)
    : segment_(std::move(segment)), imu_(imu), config_(config) {
  RequireUsableSegment(segment_);
  RequireUsableNoise(imu_);
  Integrate(gyro_bias, accel_bias);
}

bool ImuPreintegration::NeedsReintegration(const Eigen::Vector3d& gyro_bias,
                                           const Eigen::Vector3d& accel_bias) const {
  return (gyro_bias - preintegrated_.gyro_bias).norm() > config_.reintegration_gyro_bias_rad_s ||
         (accel_bias - preintegrated_.accel_bias).norm() > config_.reintegration_accel_bias_m_s2;
}

void ImuPreintegration::Reintegrate(const Eigen::Vector3d& gyro_bias,
                                    const Eigen::Vector3d& accel_bias) {
  Integrate(gyro_bias, accel_bias);
}

void ImuPreintegration::Integrate(const Eigen::Vector3d& gyro_bias,
                                  const Eigen::Vector3d& accel_bias) {
  const auto& samples = segment_.samples;
  const double gyro_var = imu_.gyro_noise_density * imu_.gyro_noise_density * imu_.rate_hz;
  const double accel_var = imu_.accel_noise_density * imu_.accel_noise_density * imu_.rate_hz;
  const double gyro_walk_var = imu_.gyro_random_walk * imu_.gyro_random_walk;
  const double accel_walk_var = imu_.accel_random_walk * imu_.accel_random_walk;

  PreintegratedImu out;
  out.dt_s = core::NsToSeconds(segment_.t1_ns - segment_.t0_ns);
  out.gyro_bias = gyro_bias;
  out.accel_bias = accel_bias;
  out.gyro_start = samples.front().gyro;
  out.gyro_end = samples.back().gyro;
  out.accel_start = samples.front().accel;
  out.accel_end = samples.back().accel;

  Eigen::Matrix3d dR = Eigen::Matrix3d::Identity();
  Eigen::Vector3d dv = Eigen::Vector3d::Zero();
  Eigen::Vector3d dp = Eigen::Vector3d::Zero();
  for (size_t k = 0; k + 1 < samples.size(); ++k) {
    const double h = core::NsToSeconds(samples[k + 1].t_ns - samples[k].t_ns);
    const Eigen::Vector3d phi = (0.5 * (samples[k].gyro + samples[k + 1].gyro) - gyro_bias) * h;
    const Eigen::Matrix3d E = core::ExpSO3Matrix(phi);
    const Eigen::Matrix3d Jr = core::RightJacobianSO3(phi);
    const Eigen::Matrix3d dR_next = dR * E;
    const Eigen::Vector3d f0 = samples[k].accel - accel_bias;
    const Eigen::Vector3d f1 = samples[k + 1].accel - accel_bias;
    const Eigen::Vector3d accel = 0.5 * (dR * f0 + dR_next * f1);
    // d(dR_k f)/d(theta_k) for the two ends of the step.
    const Eigen::Matrix3d M0 = dR * core::Hat(f0);
    const Eigen::Matrix3d M1 = dR_next * core::Hat(f1);

    // The error-state step (header comment): the bias deviations enter as the bias
    // Jacobians' increments of this step do.
    const Eigen::Matrix3d G = -0.5 * (M0 + M1 * E.transpose());
    const Eigen::Matrix3d accel_by_bg = (0.5 * h) * M1 * Jr;  // d accel / d beta_g
    const Eigen::Matrix3d accel_by_ba = -0.5 * (dR + dR_next);
    Eigen::Matrix<double, 9, 15> A_top = Eigen::Matrix<double, 9, 15>::Zero();
    A_top.block<3, 3>(0, 0) = E.transpose();
    A_top.block<3, 3>(0, 9) = -Jr * h;
    A_top.block<3, 3>(3, 0) = G * h;
    A_top.block<3, 3>(3, 3).setIdentity();
    A_top.block<3, 3>(3, 9) = accel_by_bg * h;
    A_top.block<3, 3>(3, 12) = accel_by_ba * h;
    A_top.block<3, 3>(6, 0) = G * (0.5 * h * h);
    A_top.block<3, 3>(6, 3).diagonal().setConstant(h);
    A_top.block<3, 3>(6, 6).setIdentity();
    A_top.block<3, 3>(6, 9) = accel_by_bg * (0.5 * h * h);
    A_top.block<3, 3>(6, 12) = accel_by_ba * (0.5 * h * h);
    PropagateCovariance(A_top, &out.covariance);
    out.covariance.topLeftCorner<3, 3>().noalias() += (gyro_var * h * h) * Jr * Jr.transpose();
    out.covariance.block<3, 3>(3, 3).diagonal().array() += accel_var * h * h;
    out.covariance.block<3, 3>(3, 6).diagonal().array() += 0.5 * accel_var * h * h * h;
    out.covariance.block<3, 3>(6, 3).diagonal().array() += 0.5 * accel_var * h * h * h;
    out.covariance.block<3, 3>(6, 6).diagonal().array() += 0.25 * accel_var * h * h * h * h;
    out.covariance.block<3, 3>(9, 9).diagonal().array() += gyro_walk_var * h;
    out.covariance.block<3, 3>(12, 12).diagonal().array() += accel_walk_var * h;

    const Eigen::Matrix3d d_rot_d_bg_next = E.transpose() * out.d_rot_d_bg - Jr * h;
    const Eigen::Matrix3d d_accel_d_bg = -0.5 * (M0 * out.d_rot_d_bg + M1 * d_rot_d_bg_next);
    const Eigen::Matrix3d d_accel_d_ba = -0.5 * (dR + dR_next);
    out.d_pos_d_bg += out.d_vel_d_bg * h + (0.5 * h * h) * d_accel_d_bg;
    out.d_pos_d_ba += out.d_vel_d_ba * h + (0.5 * h * h) * d_accel_d_ba;
    out.d_vel_d_bg += d_accel_d_bg * h;
    out.d_vel_d_ba += d_accel_d_ba * h;
    out.d_rot_d_bg = d_rot_d_bg_next;

    dp += dv * h + (0.5 * h * h) * accel;
    dv += accel * h;
    dR = dR_next;
  }
  out.delta_q = Eigen::Quaterniond(dR).normalized();
  out.delta_v = dv;
  out.delta_p = dp;
  preintegrated_ = out;
}

namespace {

// The body state of an IMU state (the inverse of ImuStateFromBody); `gyro` is the measured
// rate at that time.
BodyState BodyFromImuState(const core::SE3d& T_body_imu, const Eigen::Quaterniond& q_world_imu,
                           const Eigen::Vector3d& p_world_imu, const Eigen::Vector3d& v_world_imu,
                           const Eigen::Vector3d& gyro, const Eigen::Vector3d& gyro_bias) {
  const Eigen::Quaterniond q_world_body = q_world_imu * T_body_imu.quaternion().conjugate();
  const Eigen::Vector3d& p_body_imu = T_body_imu.translation();
  const Eigen::Vector3d omega_body = T_body_imu.quaternion() * (gyro - gyro_bias);
  BodyState state;
  state.T_world_body = core::SE3d(q_world_body, p_world_imu - q_world_body * p_body_imu);
  state.v_world = v_world_imu - q_world_body * omega_body.cross(p_body_imu);
  return state;
}

}  // namespace

BodyState ImuPreintegration::Predict(const BodyState& state_t0, const Eigen::Vector3d& gyro_bias,
                                     const Eigen::Vector3d& accel_bias) const {
  const PreintegratedImu& m = preintegrated_;
  const core::SE3d& T_body_imu = imu_.T_body_imu;
  Eigen::Quaterniond q_world_imu0;
  Eigen::Vector3d p_world_imu0;
  Eigen::Vector3d v_world_imu0;
  ImuStateFromBody(T_body_imu, state_t0.T_world_body.quaternion(),
                   state_t0.T_world_body.translation(), state_t0.v_world, m.gyro_start, gyro_bias,
                   &q_world_imu0, &p_world_imu0, &v_world_imu0);
  const Eigen::Vector3d g_world = gravity_world();
  const double dt = m.dt_s;
  const Eigen::Quaterniond q_world_imu1 =
      (q_world_imu0 * m.CorrectedDeltaRotation(gyro_bias)).normalized();
  const Eigen::Vector3d v_world_imu1 =
      v_world_imu0 + g_world * dt + q_world_imu0 * m.CorrectedDeltaVelocity(gyro_bias, accel_bias);
  const Eigen::Vector3d p_world_imu1 =
      p_world_imu0 + v_world_imu0 * dt + 0.5 * dt * dt * g_world +
      q_world_imu0 * m.CorrectedDeltaPosition(gyro_bias, accel_bias);

  return BodyFromImuState(T_body_imu, q_world_imu1, p_world_imu1, v_world_imu1, m.gyro_end,
                          gyro_bias);
}

BodyState ImuPreintegration::PredictStart(const BodyState& state_t1,
                                          const Eigen::Vector3d& gyro_bias,
                                          const Eigen::Vector3d& accel_bias) const {
  const PreintegratedImu& m = preintegrated_;
  const core::SE3d& T_body_imu = imu_.T_body_imu;
  Eigen::Quaterniond q_world_imu1;
  Eigen::Vector3d p_world_imu1;
  Eigen::Vector3d v_world_imu1;
  ImuStateFromBody(T_body_imu, state_t1.T_world_body.quaternion(),
                   state_t1.T_world_body.translation(), state_t1.v_world, m.gyro_end, gyro_bias,
                   &q_world_imu1, &p_world_imu1, &v_world_imu1);
  const Eigen::Vector3d g_world = gravity_world();
  const double dt = m.dt_s;
  // Predict's relations solved for the start.
  const Eigen::Quaterniond q_world_imu0 =
      (q_world_imu1 * m.CorrectedDeltaRotation(gyro_bias).conjugate()).normalized();
  const Eigen::Vector3d v_world_imu0 =
      v_world_imu1 - g_world * dt - q_world_imu0 * m.CorrectedDeltaVelocity(gyro_bias, accel_bias);
  const Eigen::Vector3d p_world_imu0 =
      p_world_imu1 - v_world_imu0 * dt - 0.5 * dt * dt * g_world -
      q_world_imu0 * m.CorrectedDeltaPosition(gyro_bias, accel_bias);
  return BodyFromImuState(T_body_imu, q_world_imu0, p_world_imu0, v_world_imu0, m.gyro_start,
                          gyro_bias);
}

Matrix15d ImuPreintegration::FactorCovariance() const { return preintegrated_.covariance; }

}  // namespace perch::factors
