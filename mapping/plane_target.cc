#include "mapping/plane_target.h"

#include <Eigen/Eigenvalues>
#include <algorithm>

namespace perch::mapping {

PlaneTarget::PlaneTarget(const PointCloud& points, int normal_neighbors, double normal_radius_m)
    : points_(points),
      tree_(points_),
      normal_neighbors_(normal_neighbors),
      normal_radius_sq_(static_cast<float>(normal_radius_m * normal_radius_m)),
      normal_state_(points_.size(), kNotComputed),
      normals_(points_.size(), Eigen::Vector3f::Zero()) {}

bool PlaneTarget::Normal(int i, Eigen::Vector3f* normal) {
  if (normal_state_[i] == kNotComputed) {
    normal_state_[i] = kNotPlanar;
    tree_.KNearest(points_[i], normal_neighbors_, normal_radius_sq_, &neighbours_);
    if (neighbours_.size() >= 3) {
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (const int k : neighbours_) mean += points_[k].cast<double>();
      mean /= static_cast<double>(neighbours_.size());
      Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
      for (const int k : neighbours_) {
        const Eigen::Vector3d d = points_[k].cast<double>() - mean;
        covariance += d * d.transpose();
      }
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
      solver.computeDirect(covariance);
      const Eigen::Vector3d& lambda = solver.eigenvalues();
      if (lambda[1] >= kMinPlanarity * lambda[2] && lambda[2] > 0.0) {
        normal_state_[i] = kPlanar;
        normals_[i] = solver.eigenvectors().col(0).normalized().cast<float>();
      }
    }
  }
  *normal = normals_[i];
  return normal_state_[i] == kPlanar;
}

PointToPlaneSystem PlaneTarget::Linearize(const PointCloud& source,
                                          const core::SE3d& T_target_source,
                                          const PointToPlaneOptions& options,
                                          std::vector<int>* matches) {
  PointToPlaneSystem system;
  if (matches != nullptr) matches->resize(source.size(), -1);
  const Eigen::Matrix3f R = T_target_source.rotationMatrix().cast<float>();
  const Eigen::Vector3f t = T_target_source.translation().cast<float>();
  const float max_distance_sq = static_cast<float>(options.max_correspondence_distance_m *
                                                   options.max_correspondence_distance_m);
  const double inv_scale_sq =
      options.robust_scale_m > 0.0 ? 1.0 / (options.robust_scale_m * options.robust_scale_m) : 0.0;
  Eigen::Matrix<double, 6, 1> J;
  for (size_t i = 0; i < source.size(); ++i) {
    const Eigen::Vector3f& p = source[i];
    const Eigen::Vector3f q = R * p + t;
    float bound_sq = max_distance_sq;
    if (matches != nullptr && (*matches)[i] >= 0) {
      // Slightly above the previous match's distance, so that it is found again unless a
      // nearer point exists.
      const float previous_sq = (q - points_[(*matches)[i]]).squaredNorm();
      bound_sq = std::min(bound_sq, previous_sq * 1.0001f + 1e-12f);
    }
    float distance_sq;
    const int match = tree_.Nearest(q, bound_sq, &distance_sq);
    if (matches != nullptr) (*matches)[i] = match;
    Eigen::Vector3f n;
    if (match < 0 || !Normal(match, &n)) continue;
    const double r = n.dot(q - points_[match]);
    const Eigen::Vector3d n_s = (R.transpose() * n).cast<double>();
    const Eigen::Vector3d p_s = p.cast<double>();
    J.head<3>() = n_s;
    J.tail<3>() = p_s.cross(n_s);
    const double w = 1.0 / (1.0 + r * r * inv_scale_sq);
    system.hessian.noalias() += (w * J) * J.transpose();
    system.gradient.noalias() += (w * r) * J;
    system.weight_sum += w;
    system.weighted_residual_sq_sum += w * r * r;
    system.residual_sq_sum += r * r;
    system.lever_arm_sq_sum += p_s.squaredNorm();
    ++system.num_inliers;
  }
  return system;
}

}  // namespace perch::mapping
