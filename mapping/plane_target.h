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
//
// Photometric term (both clouds with intensities, intensity_weight_m > 0), after Park,
// Zhou and Koltun's colored point cloud registration (ICCV 2017): flat ground constrains
// only height, roll and pitch geometrically, but its texture pins the rest. Each target
// point m with a normal gets an intensity gradient g in its tangent plane, the least-
// squares fit of I(m_k) - I(m) = g . (m_k - m) over its normal neighbours (projected onto
// the plane; none if they do not span it), so the target's intensity near m is
// I(m) + g . (x - m). A correspondence then adds a second residual, in metres,
//   r_I = intensity_weight_m * (I(m) + g . (R p_s + t - m) - I(p_s)),
// with Jacobian intensity_weight_m * [g_s^T, (p_s x g_s)^T], g_s = R^T g, and its own
// Cauchy weight at the same scale. The geometric and photometric sums are kept apart, so
// that each gets its own noise level in the information (registration.h).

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
  double robust_scale_m = 0.1;      // <= 0: no robust weighting
  double intensity_weight_m = 0.0;  // metres per gray level of r_I; 0 = geometric only
};

// Sums over the residuals of one kind.
struct ResidualSums {
  core::Matrix6d hessian = core::Matrix6d::Zero();   // sum w J^T J
  core::Vector6d gradient = core::Vector6d::Zero();  // sum w J^T r
  double weight_sum = 0.0;                           // sum w
  double weighted_residual_sq_sum = 0.0;             // sum w r^2
  double residual_sq_sum = 0.0;                      // sum r^2
  // sum w |d r / d dp|^2: the information the residuals give along their own directions,
  // before the noise (weight_sum for point-to-plane, whose normals are unit vectors).
  double direction_sum = 0.0;
  int count = 0;

  void Add(const core::Vector6d& J, double r, double w, double direction_sq);
};

// Sums over the source points that found a correspondence (the inliers).
struct PointToPlaneSystem {
  ResidualSums geometric;
  ResidualSums photometric;       // empty without intensities
  double lever_arm_sq_sum = 0.0;  // sum |p_s|^2
  int num_inliers = 0;

  core::Matrix6d hessian() const { return geometric.hessian + photometric.hessian; }
  core::Vector6d gradient() const { return geometric.gradient + photometric.gradient; }
};

class PlaneTarget {
 public:
  static constexpr double kMinPlanarity = 0.05;

  // `points` must be finite; `intensities` empty or one per point.
  PlaneTarget(const PointCloud& points, int normal_neighbors, double normal_radius_m,
              Intensities intensities = {});

  size_t size() const { return points_.size(); }
  const PointCloud& points() const { return points_; }

  // The normal of point i, or false if its neighbourhood is not a plane.
  bool Normal(int i, Eigen::Vector3f* normal);
  // The intensity gradient of point i in its tangent plane (gray levels per metre), or
  // false if it has none (no intensities, no normal, or neighbours not spanning the plane).
  bool Gradient(int i, Eigen::Vector3f* gradient);

  // `source` must be finite; `source_intensities` empty or one per source point (the
  // photometric term needs them, the target's and intensity_weight_m > 0). `matches`, if
  // given, holds each source point's target match (-1: none) from a previous call at a
  // nearby pose, which bounds the new search, and receives the new matches.
  PointToPlaneSystem Linearize(const PointCloud& source, const Intensities& source_intensities,
                               const core::SE3d& T_target_source,
                               const PointToPlaneOptions& options,
                               std::vector<int>* matches = nullptr);

 private:
  enum NormalState : uint8_t { kNotComputed, kPlanar, kNotPlanar };
  // Normal and, with intensities, gradient of point i from its neighbours.
  void Describe(int i);
  void FitGradient(int i, const Eigen::Vector3d& normal);

  PointCloud points_;
  KdTree tree_;
  int normal_neighbors_;
  float normal_radius_sq_;
  std::vector<NormalState> normal_state_;
  PointCloud normals_;
  Intensities intensities_;
  std::vector<uint8_t> has_gradient_;
  PointCloud gradients_;
  std::vector<int> neighbours_;  // scratch
};

}  // namespace perch::mapping
