#include "core/lie.h"

#include <string>

#include "core/error.h"

namespace perch::core {
namespace {

// Q(rho, phi), the block of the SE(3) left Jacobian that maps the rotation perturbation into
// translation (Barfoot 2017, eq. 7.86b).
Eigen::Matrix3d TranslationRotationBlock(const Eigen::Vector3d& rho, const Eigen::Vector3d& phi) {
  const double theta_sq = phi.squaredNorm();
  // c1 = (theta - sin)/theta^3, c2 = (theta^2 + 2 cos - 2)/(2 theta^4),
  // c3 = (2 theta - 3 sin + theta cos)/(2 theta^5).
  double c1;
  double c2;
  double c3;
  if (theta_sq < lie_internal::kSe3SmallAngleSq) {
    const double t2 = theta_sq;
    const double t4 = t2 * t2;
    const double t6 = t4 * t2;
    c1 = 1.0 / 6.0 - t2 / 120.0 + t4 / 5040.0 - t6 / 362880.0;
    c2 = 1.0 / 24.0 - t2 / 720.0 + t4 / 40320.0 - t6 / 3628800.0;
    c3 = 1.0 / 120.0 - t2 / 2520.0 + t4 / 120960.0 - t6 / 9979200.0;
  } else {
    const double theta = std::sqrt(theta_sq);
    const double sin_theta = std::sin(theta);
    const double sin_half = std::sin(0.5 * theta);
    c1 = (theta - sin_theta) / (theta_sq * theta);
    // 2 - 2 cos = 4 sin^2(theta/2) avoids losing the theta^4 term to cancellation.
    c2 = (theta_sq - 4.0 * sin_half * sin_half) / (2.0 * theta_sq * theta_sq);
    c3 = (2.0 * theta - 3.0 * sin_theta + theta * std::cos(theta)) /
         (2.0 * theta_sq * theta_sq * theta);
  }
  const Eigen::Matrix3d P = Hat(phi);
  const Eigen::Matrix3d Rho = Hat(rho);
  const Eigen::Matrix3d P_Rho = P * Rho;
  const Eigen::Matrix3d Rho_P = Rho * P;
  const Eigen::Matrix3d P_Rho_P = P_Rho * P;
  return 0.5 * Rho + c1 * (P_Rho + Rho_P + P_Rho_P) + c2 * (P * P_Rho + Rho_P * P - 3.0 * P_Rho_P) +
         c3 * (P_Rho_P * P + P * P_Rho_P);
}

}  // namespace

SE3d ExpSE3(const Vector6d& xi) {
  const Eigen::Vector3d rho = xi.head<3>();
  const Eigen::Vector3d phi = xi.tail<3>();
  return SE3d(ExpSO3(phi), LeftJacobianSO3(phi) * rho);
}

Vector6d LogSE3(const SE3d& T) {
  const Eigen::Vector3d phi = LogSO3(T.quaternion());
  Vector6d xi;
  xi << LeftJacobianInverseSO3(phi) * T.translation(), phi;
  return xi;
}

Matrix6d AdjointSE3(const SE3d& T) {
  const Eigen::Matrix3d R = T.rotationMatrix();
  Matrix6d Ad;
  Ad << R, Hat(T.translation()) * R,  //
      Eigen::Matrix3d::Zero(), R;
  return Ad;
}

Matrix6d LeftJacobianSE3(const Vector6d& xi) {
  const Eigen::Vector3d rho = xi.head<3>();
  const Eigen::Vector3d phi = xi.tail<3>();
  const Eigen::Matrix3d J = LeftJacobianSO3(phi);
  Matrix6d Jl;
  Jl << J, TranslationRotationBlock(rho, phi),  //
      Eigen::Matrix3d::Zero(), J;
  return Jl;
}

Matrix6d RightJacobianSE3(const Vector6d& xi) { return LeftJacobianSE3(-xi); }

// Block upper-triangular inverse: [J, Q; 0, J]^-1 = [J^-1, -J^-1 Q J^-1; 0, J^-1].
Matrix6d LeftJacobianInverseSE3(const Vector6d& xi) {
  const Eigen::Vector3d rho = xi.head<3>();
  const Eigen::Vector3d phi = xi.tail<3>();
  const Eigen::Matrix3d J_inv = LeftJacobianInverseSO3(phi);
  Matrix6d Jl_inv;
  Jl_inv << J_inv, -J_inv * TranslationRotationBlock(rho, phi) * J_inv,  //
      Eigen::Matrix3d::Zero(), J_inv;
  return Jl_inv;
}

Matrix6d RightJacobianInverseSE3(const Vector6d& xi) { return LeftJacobianInverseSE3(-xi); }

Eigen::Quaterniond SlerpSO3(const Eigen::Quaterniond& q0, const Eigen::Quaterniond& q1,
                            double alpha) {
  const Eigen::Vector3d phi = LogSO3(q0.conjugate() * q1);
  return (q0 * ExpSO3(Eigen::Vector3d(alpha * phi))).normalized();
}

SE3d InterpolateSE3(const SE3d& T0, const SE3d& T1, double alpha) {
  return SE3d(SlerpSO3(T0.quaternion(), T1.quaternion(), alpha),
              (1.0 - alpha) * T0.translation() + alpha * T1.translation());
}

SE3d InterpolatePose(int64_t t0_ns, const SE3d& T0, int64_t t1_ns, const SE3d& T1, int64_t t_ns) {
  if (t0_ns == t1_ns) {
    throw DegenerateInputError("InterpolatePose: both poses have the timestamp " +
                               std::to_string(t0_ns) + " ns, so no interpolation is defined");
  }
  // Differences first: absolute EuRoC timestamps (~1.4e18 ns) do not fit a double exactly.
  const double alpha = static_cast<double>(t_ns - t0_ns) / static_cast<double>(t1_ns - t0_ns);
  return InterpolateSE3(T0, T1, alpha);
}

double AngleBetween(const Eigen::Quaterniond& q0, const Eigen::Quaterniond& q1) {
  const Eigen::Quaterniond q = q0.conjugate() * q1;
  // |w| picks the shorter of the two arcs that q and -q describe.
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));
}

}  // namespace perch::core
