#pragma once
// Tangent-space maps of SO(3) and SE(3): Hat/Vee, Exp/Log, Jacobians, adjoint, interpolation.
//
// Conventions (angles in rad):
// - Hat(w) * v = w x v, Vee(Hat(w)) = w.
// - A rotation vector phi has angle |phi| and axis phi / |phi|. LogSO3 returns |phi| in [0, pi],
//   taking the quaternion hemisphere w >= 0 (q and -q are the same rotation); ExpSO3 returns w >= 0
//   for |phi| <= pi.
// - SO(3) Jacobians follow Forster et al., "On-Manifold Preintegration" (T-RO 2017), eqs. 7-9:
//     Exp(phi + d) ~= Exp(phi) Exp(Jr(phi) d) ~= Exp(Jl(phi) d) Exp(phi),
//     Log(Exp(phi) Exp(d)) ~= phi + Jr^-1(phi) d,  and  Jl(phi) = Jr(-phi).
//   The inverses are defined for |phi| < 2 pi.
// - SE(3) twist xi = [rho; phi]: translation part FIRST (rows 0-2), rotation part (rows 3-5).
//     ExpSE3(xi) = (Exp(phi), Jl(phi) rho),  T * ExpSE3(xi) * T^-1 = ExpSE3(AdjointSE3(T) xi),
//     ExpSE3(xi + d) ~= ExpSE3(xi) ExpSE3(Jr(xi) d) ~= ExpSE3(Jl(xi) d) ExpSE3(xi).
//   Note that the translation of ExpSE3(xi) is Jl(phi) rho, not rho.
//
// The SO(3) functions are templates on the scalar so that Ceres autodiff (ceres::Jet) can use
// them: math goes through ADL (`using std::sin`), and near zero the closed forms are replaced by
// Taylor series in theta^2, which also keeps sqrt(0) (infinite derivative) out of the Jets.
// The SE(3) and interpolation functions work on SE3d and are double only.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>

#include "core/se3.h"

namespace perch::core {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

namespace lie_internal {

// Below this squared angle (theta < 1e-2) the closed forms are 0/0 or lose digits to
// cancellation; the series below keep terms through theta^4, whose truncation error there is
// under 1e-16.
constexpr double kSmallAngleSq = 1e-4;
// The SE(3) Jacobian block Q(rho, phi) has coefficients like (theta - sin theta) / theta^3 that
// multiply terms of size theta |rho|, so their cancellation error grows as 1e-16 / theta; its
// series (through theta^6) is used up to theta < 0.1 to keep that error near 1e-15 |rho|.
constexpr double kSe3SmallAngleSq = 1e-2;

template <typename Derived>
constexpr void StaticAssertVector3() {
  static_assert(Derived::RowsAtCompileTime == 3 && Derived::ColsAtCompileTime == 1,
                "expected a 3-vector");
}

// (1 - cos theta) / theta^2 and (theta - sin theta) / theta^3, the coefficients of Hat(phi) and
// Hat(phi)^2 in the SO(3) Jacobians.
template <typename T>
void JacobianCoefficients(const T& theta_sq, T* a, T* b) {
  using std::sin;
  using std::sqrt;
  if (theta_sq < T(kSmallAngleSq)) {
    *a = T(1.0 / 2.0) - theta_sq / T(24.0) + theta_sq * theta_sq / T(720.0);
    *b = T(1.0 / 6.0) - theta_sq / T(120.0) + theta_sq * theta_sq / T(5040.0);
    return;
  }
  const T theta = sqrt(theta_sq);
  const T sin_half = sin(T(0.5) * theta);
  *a = T(2.0) * sin_half * sin_half / theta_sq;  // 1 - cos = 2 sin^2(theta/2), no cancellation
  *b = (theta - sin(theta)) / (theta_sq * theta);
}

// (1 - (theta/2) cot(theta/2)) / theta^2, the coefficient of Hat(phi)^2 in the inverse
// Jacobians. The cot form stays accurate near pi, where (1 + cos) / sin is 0/0.
template <typename T>
T InverseJacobianCoefficient(const T& theta_sq) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  if (theta_sq < T(kSmallAngleSq)) {
    return T(1.0 / 12.0) + theta_sq / T(720.0) + theta_sq * theta_sq / T(30240.0);
  }
  const T half = T(0.5) * sqrt(theta_sq);
  return (T(1.0) - half * cos(half) / sin(half)) / theta_sq;
}

}  // namespace lie_internal

template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 3> Hat(const Eigen::MatrixBase<Derived>& w) {
  lie_internal::StaticAssertVector3<Derived>();
  using T = typename Derived::Scalar;
  Eigen::Matrix<T, 3, 3> W;
  W << T(0), -w(2), w(1),  //
      w(2), T(0), -w(0),   //
      -w(1), w(0), T(0);
  return W;
}

// W must be skew-symmetric; only its lower triangle is read.
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 1> Vee(const Eigen::MatrixBase<Derived>& W) {
  static_assert(Derived::RowsAtCompileTime == 3 && Derived::ColsAtCompileTime == 3,
                "expected a 3x3 matrix");
  return Eigen::Matrix<typename Derived::Scalar, 3, 1>(W(2, 1), W(0, 2), W(1, 0));
}

// Unit quaternion [cos(theta/2), sin(theta/2) axis] of the rotation vector phi.
template <typename Derived>
Eigen::Quaternion<typename Derived::Scalar> ExpSO3(const Eigen::MatrixBase<Derived>& phi) {
  lie_internal::StaticAssertVector3<Derived>();
  using T = typename Derived::Scalar;
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T theta_sq = phi.squaredNorm();
  T real;
  T imag_scale;  // sin(theta/2) / theta
  if (theta_sq < T(lie_internal::kSmallAngleSq)) {
    real = T(1.0) - theta_sq / T(8.0) + theta_sq * theta_sq / T(384.0);
    imag_scale = T(0.5) - theta_sq / T(48.0) + theta_sq * theta_sq / T(3840.0);
  } else {
    const T theta = sqrt(theta_sq);
    real = cos(T(0.5) * theta);
    imag_scale = sin(T(0.5) * theta) / theta;
  }
  Eigen::Quaternion<T> q;
  q.w() = real;
  q.vec() = imag_scale * phi;
  return q;
}

template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 3> ExpSO3Matrix(const Eigen::MatrixBase<Derived>& phi) {
  return ExpSO3(phi).toRotationMatrix();
}

// Rotation vector of q, angle in [0, pi]. q must be unit up to rounding (the result only depends
// on the ratio of its parts, so a slightly denormalized q is harmless).
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 1> LogSO3(const Eigen::QuaternionBase<Derived>& q) {
  using T = typename Derived::Scalar;
  using std::atan2;
  using std::sqrt;
  const T sign = q.w() < T(0) ? T(-1.0) : T(1.0);
  const T w = sign * q.w();
  const Eigen::Matrix<T, 3, 1> v = sign * q.vec();
  const T v_sq = v.squaredNorm();
  // phi = (theta / |v|) v with theta = 2 atan2(|v|, w). For small x = |v| / w (theta < 1e-2),
  // atan(x) / x = 1 - x^2/3 + x^4/5 - x^6/7 to double precision.
  T scale;
  if (v_sq < T(0.25 * lie_internal::kSmallAngleSq) * w * w) {
    const T x_sq = v_sq / (w * w);
    scale =
        T(2.0) / w * (T(1.0) - x_sq / T(3.0) + x_sq * x_sq / T(5.0) - x_sq * x_sq * x_sq / T(7.0));
  } else {
    const T v_norm = sqrt(v_sq);
    scale = T(2.0) * atan2(v_norm, w) / v_norm;
  }
  return scale * v;
}

// Rotation vector of the rotation matrix R (orthonormal up to rounding), angle in [0, pi].
// Eigen's matrix-to-quaternion conversion (Shepperd's method) divides by the largest of
// |w|, |x|, |y|, |z|, picked from the trace and the diagonal, so it keeps full precision near 0
// and near pi, where acos((trace - 1) / 2) loses half the digits.
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 1> LogSO3(const Eigen::MatrixBase<Derived>& R) {
  static_assert(Derived::RowsAtCompileTime == 3 && Derived::ColsAtCompileTime == 3,
                "expected a 3x3 matrix");
  using T = typename Derived::Scalar;
  return LogSO3(Eigen::Quaternion<T>(Eigen::Matrix<T, 3, 3>(R)));
}

// Jr(phi) = I - (1 - cos theta)/theta^2 Hat(phi) + (theta - sin theta)/theta^3 Hat(phi)^2.
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 3> RightJacobianSO3(
    const Eigen::MatrixBase<Derived>& phi) {
  using T = typename Derived::Scalar;
  T a;
  T b;
  lie_internal::JacobianCoefficients(T(phi.squaredNorm()), &a, &b);
  const Eigen::Matrix<T, 3, 3> Phi = Hat(phi);
  return Eigen::Matrix<T, 3, 3>::Identity() - a * Phi + b * Phi * Phi;
}

template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 3> LeftJacobianSO3(
    const Eigen::MatrixBase<Derived>& phi) {
  using T = typename Derived::Scalar;
  T a;
  T b;
  lie_internal::JacobianCoefficients(T(phi.squaredNorm()), &a, &b);
  const Eigen::Matrix<T, 3, 3> Phi = Hat(phi);
  return Eigen::Matrix<T, 3, 3>::Identity() + a * Phi + b * Phi * Phi;
}

// Jr^-1(phi) = I + Hat(phi)/2 + (1/theta^2 - (1 + cos theta)/(2 theta sin theta)) Hat(phi)^2.
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 3> RightJacobianInverseSO3(
    const Eigen::MatrixBase<Derived>& phi) {
  using T = typename Derived::Scalar;
  const T c = lie_internal::InverseJacobianCoefficient(T(phi.squaredNorm()));
  const Eigen::Matrix<T, 3, 3> Phi = Hat(phi);
  return Eigen::Matrix<T, 3, 3>::Identity() + T(0.5) * Phi + c * Phi * Phi;
}

template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 3> LeftJacobianInverseSO3(
    const Eigen::MatrixBase<Derived>& phi) {
  using T = typename Derived::Scalar;
  const T c = lie_internal::InverseJacobianCoefficient(T(phi.squaredNorm()));
  const Eigen::Matrix<T, 3, 3> Phi = Hat(phi);
  return Eigen::Matrix<T, 3, 3>::Identity() - T(0.5) * Phi + c * Phi * Phi;
}

// SE(3), twist xi = [rho; phi] (translation first), see the conventions above.
SE3d ExpSE3(const Vector6d& xi);
Vector6d LogSE3(const SE3d& T);  // rotation part with angle in [0, pi]
// [R, Hat(t) R; 0, R] for T = (R, t).
Matrix6d AdjointSE3(const SE3d& T);
// Closed form of Barfoot, "State Estimation for Robotics" (2017), eqs. 7.85-7.86:
// Jl(xi) = [Jl(phi), Q(rho, phi); 0, Jl(phi)], Jr(xi) = Jl(-xi).
Matrix6d LeftJacobianSE3(const Vector6d& xi);
Matrix6d RightJacobianSE3(const Vector6d& xi);
Matrix6d LeftJacobianInverseSE3(const Vector6d& xi);
Matrix6d RightJacobianInverseSE3(const Vector6d& xi);

// Rotation by the fraction alpha along the shortest arc from q0 to q1:
// q0 * Exp(alpha * Log(q0^-1 q1)). alpha outside [0, 1] extrapolates along the same arc.
Eigen::Quaterniond SlerpSO3(const Eigen::Quaterniond& q0, const Eigen::Quaterniond& q1,
                            double alpha);

// Rotation and translation interpolated separately (shortest-arc slerp, linear translation),
// the usual choice for sampling trajectories: the position moves on the straight line between
// the two positions, unlike the screw motion of T0 * ExpSE3(alpha * LogSE3(T0^-1 T1)).
SE3d InterpolateSE3(const SE3d& T0, const SE3d& T1, double alpha);

// InterpolateSE3 at alpha = (t - t0) / (t1 - t0); t outside [t0, t1] extrapolates.
// Throws DegenerateInputError when t0_ns == t1_ns.
SE3d InterpolatePose(int64_t t0_ns, const SE3d& T0, int64_t t1_ns, const SE3d& T1, int64_t t_ns);

// Angle of the rotation q0^-1 q1, in [0, pi].
double AngleBetween(const Eigen::Quaterniond& q0, const Eigen::Quaterniond& q1);

}  // namespace perch::core
