#pragma once
// Rigid transform T_a_b (maps b coordinates into a: p_a = T_a_b * p_b), stored as a unit
// quaternion and a translation. Tangent-space maps (Exp, Log, Jacobians) are in lie.h.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace perch::core {

class SE3d {
 public:
  SE3d() : q_(Eigen::Quaterniond::Identity()), t_(Eigen::Vector3d::Zero()) {}
  SE3d(const Eigen::Quaterniond& q, const Eigen::Vector3d& t) : q_(q.normalized()), t_(t) {}
  SE3d(const Eigen::Matrix3d& R, const Eigen::Vector3d& t)
      : q_(Eigen::Quaterniond(R).normalized()), t_(t) {}

  // From a 4x4 (or top 3x4) matrix; the rotation block is projected onto SO(3).
  static SE3d FromMatrix(const Eigen::Matrix4d& T) {
    return SE3d(ProjectToSO3(T.topLeftCorner<3, 3>()), T.topRightCorner<3, 1>());
  }
  static SE3d FromMatrix3x4(const Eigen::Matrix<double, 3, 4>& T) {
    return SE3d(ProjectToSO3(T.leftCols<3>()), T.col(3));
  }

  const Eigen::Quaterniond& quaternion() const { return q_; }
  Eigen::Matrix3d rotationMatrix() const { return q_.toRotationMatrix(); }
  const Eigen::Vector3d& translation() const { return t_; }
  Eigen::Vector3d& translation() { return t_; }
  void setQuaternion(const Eigen::Quaterniond& q) { q_ = q.normalized(); }
  bool allFinite() const { return q_.coeffs().allFinite() && t_.allFinite(); }

  Eigen::Matrix4d matrix() const {
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topLeftCorner<3, 3>() = rotationMatrix();
    T.topRightCorner<3, 1>() = t_;
    return T;
  }
  Eigen::Matrix<double, 3, 4> matrix3x4() const { return matrix().topRows<3>(); }

  SE3d inverse() const {
    const Eigen::Quaterniond q_inv = q_.conjugate();
    return SE3d(q_inv, -(q_inv * t_));
  }
  SE3d operator*(const SE3d& other) const { return SE3d(q_ * other.q_, t_ + q_ * other.t_); }
  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return q_ * p + t_; }

 private:
  static Eigen::Matrix3d ProjectToSO3(const Eigen::Matrix3d& M) {
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
    return svd.matrixU() * D * svd.matrixV().transpose();
  }

  Eigen::Quaterniond q_;
  Eigen::Vector3d t_;
};

}  // namespace perch::core
