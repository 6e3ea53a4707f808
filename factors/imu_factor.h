#pragma once
// IMU factor between keyframes i and j (Forster et al., T-RO 2017, eq. 45 and the bias
// random walk), built from a preintegrated segment (factors/imu_preintegration.h).
//
// Parameter blocks, in this order (project-wide layout):
//   pose_i [7]  p_world_body (x y z), q_world_body (x y z w), manifold
//               ProductManifold<EuclideanManifold<3>, EigenQuaternionManifold> (left
//               perturbation q <- Exp(dtheta) q, world frame)
//   v_i [3]     v_world of the body
//   bg_i [3]    gyro bias, IMU frame [rad/s]
//   ba_i [3]    accel bias, IMU frame [m/s^2]
//   pose_j [7], v_j [3], bg_j [3], ba_j [3]   the same at keyframe j
//
// Residual (15), whitened: S * [r_rot, r_v, r_p, r_bg, r_ba] with S^T S the inverse of
// ImuPreintegration::FactorCovariance(). With the IMU states (R_k, p_k, v_k) of the
// keyframes (body states through T_body_imu, see ImuStateFromBody), g = g_world, dt = t_j - t_i
// and the deltas bias-corrected to first order at (bg_i, ba_i):
//   r_rot = Log(dR(bg_i)^T R_i^T R_j)                               [rad, IMU frame at j]
//   r_v   = R_i^T (v_j - v_i - g dt) - dv(bg_i, ba_i)               [m/s, IMU frame at i]
//   r_p   = R_i^T (p_j - p_i - v_i dt - g dt^2 / 2) - dp(bg_i, ba_i)  [m, IMU frame at i]
//   r_bg  = bg_j - bg_i,   r_ba = ba_j - ba_i
// r_rot is the right-perturbation error of the preintegration covariance (true
// dR = dR_hat Exp(dtheta)), so the 9x9 block whitens it consistently.
//
// Camera-IMU time offset (optional 9th block, td [1] in seconds, t_imu = t_camera - td; Li
// and Mourikis, IJRR 2014; VINS-Fusion's td): the keyframe states are the body at the IMU
// times t_k - td, and the segment was cut at t_k - td0 (time_offset_linearization_s). When td
// moves by d = td - td0 both ends move by -d, which changes the deltas to first order in d
// (omega, f the bias-corrected rates and specific forces at the ends, at bg_i and ba_i):
//   dR' = Exp(omega_0 d) dR Exp(-omega_1 d),
//   dv' = dv + d (omega_0 x dv + f_0 - dR f_1),
//   dp' = dp + d (omega_0 x dp - dv + f_0 dt),
// the covariance unchanged. CreateWithTimeOffset gives the autodiff cost with that block.
//
// The first-order bias correction holds near the preintegration's linearization point;
// the caller re-integrates (ImuPreintegration::NeedsReintegration / Reintegrate) and
// rebuilds the factor when the estimate moves farther. Evaluation returns false when
// dt <= 0 or the residual is not finite (e.g. non-finite parameters).

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

#include "core/lie.h"
#include "core/se3.h"
#include "factors/imu_preintegration.h"
#include "factors/noise_model.h"

namespace perch::factors {

class ImuFactor {
 public:
  static constexpr int kResidualSize = 15;

  ImuFactor(const PreintegratedImu& preintegrated, const Matrix15d& sqrt_information,
            const core::SE3d& T_body_imu, const Eigen::Vector3d& g_world,
            double time_offset_linearization_s = 0.0)
      : preintegrated_(preintegrated),
        sqrt_information_(sqrt_information),
        T_body_imu_(T_body_imu),
        g_world_(g_world),
        time_offset_linearization_s_(time_offset_linearization_s) {}

  // The factor of a preintegration, whitened by FactorCovariance(). Throws
  // DegenerateInputError when that covariance is not positive definite.
  static ImuFactor FromPreintegration(const ImuPreintegration& preintegration);

  // Cost function with analytic Jacobians (ImuCostFunction) owning a copy of `factor`.
  static ceres::CostFunction* CreateCostFunction(const ImuFactor& factor);
  static ceres::CostFunction* Create(const ImuPreintegration& preintegration) {
    return CreateCostFunction(FromPreintegration(preintegration));
  }
  // The autodiff cost with the time-offset block (header comment), the segment having been
  // cut at the keyframe times minus time_offset_s.
  static ceres::CostFunction* CreateWithTimeOffset(const ImuPreintegration& preintegration,
                                                   double time_offset_s);

  // The residual before whitening; false when it cannot be evaluated.
  template <typename T>
  bool RawResidual(const T* pose_i, const T* v_i, const T* bg_i, const T* ba_i, const T* pose_j,
                   const T* v_j, const T* bg_j, const T* ba_j, Eigen::Matrix<T, 15, 1>* raw) const;

  // The same with the time offset `td` [1] (seconds).
  template <typename T>
  bool RawResidualWithTimeOffset(const T* pose_i, const T* v_i, const T* bg_i, const T* ba_i,
                                 const T* pose_j, const T* v_j, const T* bg_j, const T* ba_j,
                                 const T* td, Eigen::Matrix<T, 15, 1>* raw) const;

  template <typename T>
  bool operator()(const T* pose_i, const T* v_i, const T* bg_i, const T* ba_i, const T* pose_j,
                  const T* v_j, const T* bg_j, const T* ba_j, T* residuals) const {
    Eigen::Matrix<T, 15, 1> raw;
    if (!RawResidual(pose_i, v_i, bg_i, ba_i, pose_j, v_j, bg_j, ba_j, &raw)) return false;
    Eigen::Map<Eigen::Matrix<T, 15, 1>> whitened(residuals);
    whitened = Whiten(sqrt_information_, raw);
    return true;
  }
  template <typename T>
  bool operator()(const T* pose_i, const T* v_i, const T* bg_i, const T* ba_i, const T* pose_j,
                  const T* v_j, const T* bg_j, const T* ba_j, const T* td, T* residuals) const {
    Eigen::Matrix<T, 15, 1> raw;
    if (!RawResidualWithTimeOffset(pose_i, v_i, bg_i, ba_i, pose_j, v_j, bg_j, ba_j, td, &raw)) {
      return false;
    }
    Eigen::Map<Eigen::Matrix<T, 15, 1>> whitened(residuals);
    whitened = Whiten(sqrt_information_, raw);
    return true;
  }

  const PreintegratedImu& preintegrated() const { return preintegrated_; }
  const Matrix15d& sqrt_information() const { return sqrt_information_; }
  const core::SE3d& T_body_imu() const { return T_body_imu_; }
  const Eigen::Vector3d& g_world() const { return g_world_; }
  double time_offset_linearization_s() const { return time_offset_linearization_s_; }

 private:
  // The residual for given (bias-corrected, time-shifted) deltas.
  template <typename T>
  bool Residual(const T* pose_i, const T* v_i, const T* bg_i, const T* ba_i, const T* pose_j,
                const T* v_j, const T* bg_j, const T* ba_j, const Eigen::Quaternion<T>& dR,
                const Eigen::Matrix<T, 3, 1>& dv, const Eigen::Matrix<T, 3, 1>& dp,
                Eigen::Matrix<T, 15, 1>* raw) const;

  PreintegratedImu preintegrated_;
  Matrix15d sqrt_information_;
  core::SE3d T_body_imu_;
  Eigen::Vector3d g_world_;
  double time_offset_linearization_s_ = 0.0;
};

// ImuFactor's residual with analytic Jacobians: the same values as autodiff of
// ImuFactor::operator() in the solver tangent, at a fraction of its cost (docs/backend.md:
// measurements). The derivation is in imu_factor.cc. As for ReprojectionCostFunction
// (factors/reprojection_factor.h), a pose block's ambient Jacobian is returned as
// J_tangent P^T (P the manifold's PlusJacobian, orthonormal columns), so J P = J_tangent.
class ImuCostFunction final
    : public ceres::SizedCostFunction<ImuFactor::kResidualSize, 7, 3, 3, 3, 7, 3, 3, 3> {
 public:
  explicit ImuCostFunction(const ImuFactor& factor) : factor_(factor) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

  const ImuFactor& factor() const { return factor_; }

 private:
  ImuFactor factor_;
};

template <typename T>
bool ImuFactor::RawResidual(const T* pose_i, const T* v_i, const T* bg_i, const T* ba_i,
                            const T* pose_j, const T* v_j, const T* bg_j, const T* ba_j,
                            Eigen::Matrix<T, 15, 1>* raw) const {
  using Vector3T = Eigen::Matrix<T, 3, 1>;
  const Eigen::Map<const Vector3T> b_g_i(bg_i);
  const Eigen::Map<const Vector3T> b_a_i(ba_i);
  return Residual(pose_i, v_i, bg_i, ba_i, pose_j, v_j, bg_j, ba_j,
                  preintegrated_.CorrectedDeltaRotation(Vector3T(b_g_i)),
                  preintegrated_.CorrectedDeltaVelocity(Vector3T(b_g_i), Vector3T(b_a_i)),
                  preintegrated_.CorrectedDeltaPosition(Vector3T(b_g_i), Vector3T(b_a_i)), raw);
}

template <typename T>
bool ImuFactor::RawResidualWithTimeOffset(const T* pose_i, const T* v_i, const T* bg_i,
                                          const T* ba_i, const T* pose_j, const T* v_j,
                                          const T* bg_j, const T* ba_j, const T* td,
                                          Eigen::Matrix<T, 15, 1>* raw) const {
  using Vector3T = Eigen::Matrix<T, 3, 1>;
  const PreintegratedImu& m = preintegrated_;
  const Vector3T b_g = Eigen::Map<const Vector3T>(bg_i);
  const Vector3T b_a = Eigen::Map<const Vector3T>(ba_i);
  const T d = td[0] - T(time_offset_linearization_s_);
  const Vector3T omega_0 = m.gyro_start.cast<T>() - b_g;
  const Vector3T omega_1 = m.gyro_end.cast<T>() - b_g;
  const Vector3T f_0 = m.accel_start.cast<T>() - b_a;
  const Vector3T f_1 = m.accel_end.cast<T>() - b_a;
  const Eigen::Quaternion<T> dR = m.CorrectedDeltaRotation(b_g);
  const Vector3T dv = m.CorrectedDeltaVelocity(b_g, b_a);
  const Vector3T dp = m.CorrectedDeltaPosition(b_g, b_a);
  const Eigen::Quaternion<T> dR_shifted =
      core::ExpSO3(Vector3T(omega_0 * d)) * dR * core::ExpSO3(Vector3T(-omega_1 * d));
  const Vector3T dv_shifted = dv + d * Vector3T(omega_0.cross(dv) + f_0 - dR * f_1);
  const Vector3T dp_shifted = dp + d * Vector3T(omega_0.cross(dp) - dv + f_0 * T(m.dt_s));
  return Residual(pose_i, v_i, bg_i, ba_i, pose_j, v_j, bg_j, ba_j, dR_shifted, dv_shifted,
                  dp_shifted, raw);
}

template <typename T>
bool ImuFactor::Residual(const T* pose_i, const T* v_i, const T* bg_i, const T* ba_i,
                         const T* pose_j, const T* v_j, const T* bg_j, const T* ba_j,
                         const Eigen::Quaternion<T>& dR, const Eigen::Matrix<T, 3, 1>& dv,
                         const Eigen::Matrix<T, 3, 1>& dp, Eigen::Matrix<T, 15, 1>* raw) const {
  using Vector3T = Eigen::Matrix<T, 3, 1>;
  using QuaternionT = Eigen::Quaternion<T>;
  const double dt = preintegrated_.dt_s;
  if (!(dt > 0.0)) return false;

  const Eigen::Map<const Vector3T> b_g_i(bg_i);
  const Eigen::Map<const Vector3T> b_a_i(ba_i);
  const Eigen::Map<const Vector3T> b_g_j(bg_j);
  QuaternionT q_i;
  QuaternionT q_j;
  Vector3T p_i;
  Vector3T p_j;
  Vector3T vel_i;
  Vector3T vel_j;
  ImuStateFromBody(T_body_imu_, QuaternionT(Eigen::Map<const QuaternionT>(pose_i + 3)),
                   Vector3T(Eigen::Map<const Vector3T>(pose_i)),
                   Vector3T(Eigen::Map<const Vector3T>(v_i)), preintegrated_.gyro_start,
                   Vector3T(b_g_i), &q_i, &p_i, &vel_i);
  ImuStateFromBody(T_body_imu_, QuaternionT(Eigen::Map<const QuaternionT>(pose_j + 3)),
                   Vector3T(Eigen::Map<const Vector3T>(pose_j)),
                   Vector3T(Eigen::Map<const Vector3T>(v_j)), preintegrated_.gyro_end,
                   Vector3T(b_g_j), &q_j, &p_j, &vel_j);

  const QuaternionT q_i_inv = q_i.conjugate();
  const Eigen::Vector3d g_dt = g_world_ * dt;
  const Eigen::Vector3d g_dt2_half = g_world_ * (0.5 * dt * dt);
  raw->template segment<3>(0) = core::LogSO3(QuaternionT(dR.conjugate() * q_i_inv * q_j));
  raw->template segment<3>(3) = q_i_inv * Vector3T(vel_j - vel_i - g_dt.cast<T>()) - dv;
  raw->template segment<3>(6) =
      q_i_inv * Vector3T(p_j - p_i - vel_i * dt - g_dt2_half.cast<T>()) - dp;
  raw->template segment<3>(9) = b_g_j - b_g_i;
  raw->template segment<3>(12) = Eigen::Map<const Vector3T>(ba_j) - b_a_i;

  using std::isfinite;
  for (int k = 0; k < 15; ++k) {
    if (!isfinite((*raw)(k))) return false;
  }
  return true;
}

}  // namespace perch::factors
