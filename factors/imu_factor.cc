#include "factors/imu_factor.h"

namespace perch::factors {
namespace {

using Matrix3d = Eigen::Matrix3d;
using Vector3d = Eigen::Vector3d;
using RawJacobian = Eigen::Matrix<double, 15, 6>;

// A keyframe's IMU state from its body state (ImuStateFromBody), with the lever-arm terms
// the Jacobians need: the IMU frame at p = p_body + R_body p_bi moves with
// v = v_body + R_body (omega x p_bi), omega = R_bi (gyro - b_g).
struct ImuState {
  Matrix3d R;        // R_world_imu
  Vector3d p;        // p_world_imu
  Vector3d v;        // v_world_imu
  Vector3d lever_p;  // R_body p_bi
  Vector3d lever_v;  // R_body (omega x p_bi)
  Matrix3d dv_dbg;   // d v / d b_g = R_body Hat(p_bi) R_bi
};

ImuState StateOf(const double* pose, const double* v_body, const double* b_g, const Vector3d& gyro,
                 const core::SE3d& T_body_imu) {
  const Matrix3d R_body = Eigen::Map<const Eigen::Quaterniond>(pose + 3).toRotationMatrix();
  const Matrix3d R_bi = T_body_imu.rotationMatrix();
  const Vector3d& p_bi = T_body_imu.translation();
  const Vector3d omega = R_bi * (gyro - Eigen::Map<const Vector3d>(b_g));
  ImuState state;
  state.R = R_body * R_bi;
  state.lever_p = R_body * p_bi;
  state.lever_v = R_body * omega.cross(p_bi);
  state.p = Eigen::Map<const Vector3d>(pose) + state.lever_p;
  state.v = Eigen::Map<const Vector3d>(v_body) + state.lever_v;
  state.dv_dbg = R_body * core::Hat(p_bi) * R_bi;
  return state;
}

// Writes S * [J_dp, J_theta] of a pose block in Ceres' ambient layout: the solver tangent
// rotates by 2 d (factors/pose_manifold.h), so J_d = 2 J_theta, returned as J_d Q^T.
void WritePoseJacobian(const Matrix15d& S, const RawJacobian& raw, const double* pose,
                       double* jacobian) {
  if (jacobian == nullptr) return;
  Eigen::Matrix<double, 4, 3, Eigen::RowMajor> Q;
  ceres::EigenQuaternionManifold().PlusJacobian(pose + 3, Q.data());
  Eigen::Map<Eigen::Matrix<double, 15, 7, Eigen::RowMajor>> J(jacobian);
  // lazyProduct: Eigen would run these 15x15 by 15x3 products through its blocked GEMM.
  J.leftCols<3>() = S.lazyProduct(raw.leftCols<3>());
  const Eigen::Matrix<double, 15, 3> J_d = 2.0 * S.lazyProduct(raw.rightCols<3>());
  J.rightCols<4>() = J_d.lazyProduct(Q.transpose());
}

void WriteJacobian(const Matrix15d& S, const Eigen::Matrix<double, 15, 3>& raw, double* jacobian) {
  if (jacobian == nullptr) return;
  Eigen::Map<Eigen::Matrix<double, 15, 3, Eigen::RowMajor>> J(jacobian);
  J = S.lazyProduct(raw);
}

}  // namespace

ImuFactor ImuFactor::FromPreintegration(const ImuPreintegration& preintegration) {
  const Matrix15d sqrt_information =
      SqrtInformationFromCovariance(preintegration.FactorCovariance());
  return ImuFactor(preintegration.preintegrated(), sqrt_information,
                   preintegration.calibration().T_body_imu, preintegration.gravity_world());
}

ceres::CostFunction* ImuFactor::CreateCostFunction(const ImuFactor& factor) {
  return new ImuCostFunction(factor);
}

ceres::CostFunction* ImuFactor::CreateWithTimeOffset(const ImuPreintegration& preintegration,
                                                     double time_offset_s) {
  const ImuFactor plain = FromPreintegration(preintegration);
  return new ceres::AutoDiffCostFunction<ImuFactor, kResidualSize, 7, 3, 3, 3, 7, 3, 3, 3, 1>(
      new ImuFactor(plain.preintegrated(), plain.sqrt_information(), plain.T_body_imu(),
                    plain.g_world(), time_offset_s));
}

// Jacobians of the raw residual (imu_factor.h) with the world-frame left rotation
// perturbation theta (R <- Exp(theta) R, carried over to the IMU frame unchanged), with
// A = R_i^T of the IMU frames, u_v = v_j - v_i - g dt, u_p = p_j - p_i - v_i dt - g dt^2/2,
// E = Exp(r_rot) and phi_b = d_rot_d_bg (b_g,i - linearization point):
//   r_rot: theta_j Jr^-1(r_rot) R_j^T,  theta_i -Jr^-1(r_rot) R_j^T,
//          b_g,i -Jr^-1(r_rot) E^T Jr(phi_b) d_rot_d_bg
//   r_v:   theta_i A Hat(u_v + lever_v,i),  theta_j -A Hat(lever_v,j),  v_i -A,  v_j A,
//          b_g,i -d_vel_d_bg - A dv_dbg,i,  b_g,j A dv_dbg,j,  b_a,i -d_vel_d_ba
//   r_p:   p_i -A,  p_j A,  theta_i A Hat(u_p + lever_p,i + dt lever_v,i),
//          theta_j -A Hat(lever_p,j),  v_i -A dt,  b_g,i -d_pos_d_bg - dt A dv_dbg,i,
//          b_a,i -d_pos_d_ba
//   r_bg, r_ba: -I at i, I at j
// (a world-frame vector R w moves by -Hat(R w) theta; ImuState for the lever arms).
bool ImuCostFunction::Evaluate(double const* const* parameters, double* residuals,
                               double** jacobians) const {
  Eigen::Matrix<double, 15, 1> raw;
  if (!factor_.RawResidual(parameters[0], parameters[1], parameters[2], parameters[3],
                           parameters[4], parameters[5], parameters[6], parameters[7], &raw)) {
    return false;
  }
  const Matrix15d& S = factor_.sqrt_information();
  Eigen::Map<Eigen::Matrix<double, 15, 1>> whitened(residuals);
  whitened = S * raw;
  if (jacobians == nullptr) return true;

  const PreintegratedImu& pre = factor_.preintegrated();
  const double dt = pre.dt_s;
  const Vector3d& g = factor_.g_world();
  const ImuState i =
      StateOf(parameters[0], parameters[1], parameters[2], pre.gyro_start, factor_.T_body_imu());
  const ImuState j =
      StateOf(parameters[4], parameters[5], parameters[6], pre.gyro_end, factor_.T_body_imu());
  const Matrix3d A = i.R.transpose();
  const Vector3d r_rot = raw.head<3>();
  const Matrix3d Jr_inv = core::RightJacobianInverseSO3(r_rot);
  const Matrix3d rot_theta_j = Jr_inv * j.R.transpose();
  const Vector3d u_v = j.v - i.v - g * dt;
  const Vector3d u_p = j.p - i.p - i.v * dt - 0.5 * g * dt * dt;
  const Vector3d phi_b =
      pre.d_rot_d_bg * (Eigen::Map<const Vector3d>(parameters[2]) - pre.gyro_bias);
  const Matrix3d I = Matrix3d::Identity();

  RawJacobian pose_i = RawJacobian::Zero();
  pose_i.block<3, 3>(0, 3) = -rot_theta_j;
  pose_i.block<3, 3>(3, 3) = A * core::Hat(Vector3d(u_v + i.lever_v));
  pose_i.block<3, 3>(6, 0) = -A;
  pose_i.block<3, 3>(6, 3) = A * core::Hat(Vector3d(u_p + i.lever_p + dt * i.lever_v));
  RawJacobian pose_j = RawJacobian::Zero();
  pose_j.block<3, 3>(0, 3) = rot_theta_j;
  pose_j.block<3, 3>(3, 3) = -A * core::Hat(j.lever_v);
  pose_j.block<3, 3>(6, 0) = A;
  pose_j.block<3, 3>(6, 3) = -A * core::Hat(j.lever_p);
  WritePoseJacobian(S, pose_i, parameters[0], jacobians[0]);
  WritePoseJacobian(S, pose_j, parameters[4], jacobians[4]);

  Eigen::Matrix<double, 15, 3> block = Eigen::Matrix<double, 15, 3>::Zero();
  if (jacobians[1] != nullptr) {  // v_i
    block.middleRows<3>(3) = -A;
    block.middleRows<3>(6) = -A * dt;
    WriteJacobian(S, block, jacobians[1]);
  }
  if (jacobians[2] != nullptr) {  // b_g,i
    block.setZero();
    block.topRows<3>() = -Jr_inv * core::ExpSO3Matrix(r_rot).transpose() *
                         core::RightJacobianSO3(phi_b) * pre.d_rot_d_bg;
    block.middleRows<3>(3) = -pre.d_vel_d_bg - A * i.dv_dbg;
    block.middleRows<3>(6) = -pre.d_pos_d_bg - dt * A * i.dv_dbg;
    block.middleRows<3>(9) = -I;
    WriteJacobian(S, block, jacobians[2]);
  }
  if (jacobians[3] != nullptr) {  // b_a,i
    block.setZero();
    block.middleRows<3>(3) = -pre.d_vel_d_ba;
    block.middleRows<3>(6) = -pre.d_pos_d_ba;
    block.middleRows<3>(12) = -I;
    WriteJacobian(S, block, jacobians[3]);
  }
  if (jacobians[5] != nullptr) {  // v_j
    block.setZero();
    block.middleRows<3>(3) = A;
    WriteJacobian(S, block, jacobians[5]);
  }
  if (jacobians[6] != nullptr) {  // b_g,j
    block.setZero();
    block.middleRows<3>(3) = A * j.dv_dbg;
    block.middleRows<3>(9) = I;
    WriteJacobian(S, block, jacobians[6]);
  }
  if (jacobians[7] != nullptr) {  // b_a,j
    block.setZero();
    block.middleRows<3>(12) = I;
    WriteJacobian(S, block, jacobians[7]);
  }
  return true;
}

}  // namespace perch::factors
