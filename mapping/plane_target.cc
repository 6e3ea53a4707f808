#include "mapping/plane_target.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <utility>

namespace perch::mapping {

void ResidualSums::Add(const core::Vector6d& J, double r, double w, double direction_sq) {
  hessian.noalias() += (w * J) * J.transpose();
  gradient.noalias() += (w * r) * J;
  weight_sum += w;
  weighted_residual_sq_sum += w * r * r;
  residual_sq_sum += r * r;
  direction_sum += w * direction_sq;
  ++count;
}

PlaneTarget::PlaneTarget(const PointCloud& points, int normal_neighbors, double normal_radius_m,
                         Intensities intensities)
    : points_(points),
      tree_(points_),
      normal_neighbors_(normal_neighbors),
      normal_radius_sq_(static_cast<float>(normal_radius_m * normal_radius_m)),
      normal_state_(points_.size(), kNotComputed),
      normals_(points_.size(), Eigen::Vector3f::Zero()),
      intensities_(std::move(intensities)),
      has_gradient_(intensities_.empty() ? 0 : points_.size(), 0),
      gradients_(intensities_.empty() ? 0 : points_.size(), Eigen::Vector3f::Zero()) {
  CheckIntensityCount(intensities_, points_.size(), "plane target");
}

void PlaneTarget::Describe(int i) {
  normal_state_[i] = kNotPlanar;
  tree_.KNearest(points_[i], normal_neighbors_, normal_radius_sq_, &neighbours_);
  if (neighbours_.size() < 3) return;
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
  if (!(lambda[1] >= kMinPlanarity * lambda[2] && lambda[2] > 0.0)) return;
  normal_state_[i] = kPlanar;
  const Eigen::Vector3d normal = solver.eigenvectors().col(0).normalized();
  normals_[i] = normal.cast<float>();
  if (!intensities_.empty()) FitGradient(i, normal);
}

void PlaneTarget::FitGradient(int i, const Eigen::Vector3d& normal) {
  // Plane axes e1, e2; the neighbours' offsets in them against their intensity steps.
  const Eigen::Vector3d e1 = normal.unitOrthogonal();
  const Eigen::Vector3d e2 = normal.cross(e1);
  Eigen::Matrix2d AtA = Eigen::Matrix2d::Zero();
  Eigen::Vector2d Atb = Eigen::Vector2d::Zero();
  const Eigen::Vector3d m = points_[i].cast<double>();
  for (const int k : neighbours_) {
    const Eigen::Vector3d d = points_[k].cast<double>() - m;
    const Eigen::Vector2d a(d.dot(e1), d.dot(e2));
    AtA += a * a.transpose();
    Atb += a * static_cast<double>(intensities_[k] - intensities_[i]);
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> spread(AtA);
  if (!(spread.eigenvalues()[0] > kMinPlanarity * spread.eigenvalues()[1])) return;
  const Eigen::Vector2d gamma = AtA.ldlt().solve(Atb);
  gradients_[i] = (gamma[0] * e1 + gamma[1] * e2).cast<float>();
  has_gradient_[i] = 1;
}

bool PlaneTarget::Normal(int i, Eigen::Vector3f* normal) {
  if (normal_state_[i] == kNotComputed) Describe(i);
  *normal = normals_[i];
  return normal_state_[i] == kPlanar;
}

bool PlaneTarget::Gradient(int i, Eigen::Vector3f* gradient) {
  if (intensities_.empty()) return false;
  if (normal_state_[i] == kNotComputed) Describe(i);
  *gradient = gradients_[i];
  return has_gradient_[i] != 0;
}

PointToPlaneSystem PlaneTarget::Linearize(const PointCloud& source,
                                          const Intensities& source_intensities,
                                          const core::SE3d& T_target_source,
                                          const PointToPlaneOptions& options,
                                          std::vector<int>* matches) {
  CheckIntensityCount(source_intensities, source.size(), "plane target source");
  const bool photometric =
      options.intensity_weight_m > 0.0 && !intensities_.empty() && !source_intensities.empty();
  const double k = options.intensity_weight_m;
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
    system.geometric.Add(J, r, 1.0 / (1.0 + r * r * inv_scale_sq), 1.0);
    system.lever_arm_sq_sum += p_s.squaredNorm();
    ++system.num_inliers;
    Eigen::Vector3f g;
    if (!photometric || !Gradient(match, &g)) continue;
    const double r_i =
        k * (intensities_[match] + g.dot(q - points_[match]) - source_intensities[i]);
    const Eigen::Vector3d g_s = k * (R.transpose() * g).cast<double>();
    J.head<3>() = g_s;
    J.tail<3>() = p_s.cross(g_s);
    system.photometric.Add(J, r_i, 1.0 / (1.0 + r_i * r_i * inv_scale_sq), g_s.squaredNorm());
  }
  return system;
}

}  // namespace perch::mapping
