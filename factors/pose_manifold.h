#pragma once
// The keyframe pose block shared by all factors and the backend.
//
// Layout: one 7-double block [p_world_body (x y z), q_world_body (x y z w, Eigen memory
// order)], manifold ProductManifold<EuclideanManifold<3>, EigenQuaternionManifold>.
//
// Two tangents appear in perch, and they differ by a factor 2 in the rotation part:
// - The solver tangent of the manifold, [dp (world), d]: p <- p + dp and
//   q <- [cos|d|, sin|d| d/|d|] * q, i.e. q <- Exp(2 d) * q. Ceres' quaternion Plus rotates
//   by TWICE the tangent (tested in prior_factors_test). It only shapes solver steps.
// - The pose tangent [dp, dtheta] (world frame, left perturbation): p = p0 + dp,
//   q = Exp(dtheta) * q0, computed by PoseMinus. Pose priors, the marginalization prior and
//   every covariance or information matrix of a pose use this one, so their units are
//   metres and radians.

#include <ceres/manifold.h>
#include <ceres/product_manifold.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <memory>

#include "core/lie.h"
#include "core/se3.h"

namespace perch::factors {

constexpr int kPoseSize = 7;
constexpr int kPoseTangentSize = 6;

using PoseManifold =
    ceres::ProductManifold<ceres::EuclideanManifold<3>, ceres::EigenQuaternionManifold>;

// For ceres::Problem::AddParameterBlock (the problem takes ownership after release()).
inline std::unique_ptr<ceres::Manifold> MakePoseManifold() {
  return std::make_unique<PoseManifold>();
}

template <typename T>
Eigen::Map<const Eigen::Matrix<T, 3, 1>> PosePosition(const T* pose) {
  return Eigen::Map<const Eigen::Matrix<T, 3, 1>>(pose);
}

template <typename T>
Eigen::Map<const Eigen::Quaternion<T>> PoseQuaternion(const T* pose) {
  return Eigen::Map<const Eigen::Quaternion<T>>(pose + 3);
}

inline std::array<double, kPoseSize> PoseToArray(const core::SE3d& T_world_body) {
  const Eigen::Vector3d& p = T_world_body.translation();
  const Eigen::Quaterniond& q = T_world_body.quaternion();
  return {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
}

inline core::SE3d PoseFromArray(const double* pose) {
  return core::SE3d(Eigen::Quaterniond(PoseQuaternion(pose)), Eigen::Vector3d(PosePosition(pose)));
}

// Pose tangent of x relative to x0: [p - p0; Log(q * q0^-1)], the inverse of
// x = (p0 + dp, Exp(dtheta) * q0). Templated for Jets.
template <typename T>
Eigen::Matrix<T, 6, 1> PoseMinus(const T* x, const T* x0) {
  Eigen::Matrix<T, 6, 1> delta;
  delta.template head<3>() = PosePosition(x) - PosePosition(x0);
  delta.template tail<3>() = core::LogSO3(PoseQuaternion(x) * PoseQuaternion(x0).conjugate());
  return delta;
}

}  // namespace perch::factors
