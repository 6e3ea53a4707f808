#pragma once
// Target side of point-to-plane registration: the target points, a KD-tree over them,
// their normals, and the linearization of the point-to-plane cost at a pose.
//
// Normals come from local covariances: the smallest eigenvector of the covariance of a
// point's `normal_neighbors` nearest target points within normal_radius_m. A point whose
// neighbourhood is not a plane has no normal and matches nothing: fewer than 3
// neighbours, or a line (second eigenvalue below kMinPlanarity of the largest, as the
// rings of a LiDAR scan give far from the sensor). Normals are computed when a point is
// first matched, since an alignment touches only part of a large target.
//
// Cost, for each source point p_s whose nearest target point m (with normal n) is closer
// than max_correspondence_distance_m after transformation by T = T_target_source = (R, t):
//   r = n . (R p_s + t - m),
// weighted by the Cauchy kernel w = 1 / (1 + (r / robust_scale_m)^2). Its Jacobian for the
// right perturbation T * (Exp(dtheta), dp), tangent [dp, dtheta] (core/measurements.h):
//   d r / d[dp, dtheta] = [n_s^T, (p_s x n_s)^T],   n_s = R^T n.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/lie.h"
#include "core/se3.h"
#include "mapping/kd_tree.h"
#include "mapping/point_cloud.h"

namespace perch::mapping {

struct PointToPlaneOptions {
  double max_correspondence_distance_m = 1.0;
  double robust_scale_m = 0.1;  // <= 0: no robust weighting
};

// Sums over the source points that found a correspondence (the inliers).
struct PointToPlaneSystem {
  core::Matrix6d hessian = core::Matrix6d::Zero();   // sum w J^T J
  core::Vector6d gradient = core::Vector6d::Zero();  // sum w J^T r
  double weight_sum = 0.0;                           // sum w
  double weighted_residual_sq_sum = 0.0;             // sum w r^2
  double residual_sq_sum = 0.0;                      // sum r^2
  double lever_arm_sq_sum = 0.0;                     // sum |p_s|^2
  int num_inliers = 0;
};

class PlaneTarget {
 public:
  static constexpr double kMinPlanarity = 0.05;

  // `points` must be finite.
  PlaneTarget(const PointCloud& points, int normal_neighbors, double normal_radius_m);

  size_t size() const { return points_.size(); }
  const PointCloud& points() const { return points_; }

  // The normal of point i, or false if its neighbourhood is not a plane.
  bool Normal(int i, Eigen::Vector3f* normal);

  // `source` must be finite. `matches`, if given, holds each source point's target match
  // (-1: none) from a previous call at a nearby pose, which bounds the new search, and
  // receives the new matches.
  PointToPlaneSystem Linearize(const PointCloud& source, const core::SE3d& T_target_source,
                               const PointToPlaneOptions& options,
                               std::vector<int>* matches = nullptr);

 private:
  enum NormalState : uint8_t { kNotComputed, kPlanar, kNotPlanar };

  PointCloud points_;
  KdTree tree_;
  int normal_neighbors_;
  float normal_radius_sq_;
  std::vector<NormalState> normal_state_;
  PointCloud normals_;
  std::vector<int> neighbours_;  // scratch
};

}  // namespace perch::mapping
