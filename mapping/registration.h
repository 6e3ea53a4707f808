#pragma once
// Rigid registration of two point clouds, with interchangeable methods chosen by config:
//  - point_to_plane: own Gauss-Newton point-to-plane ICP (plane_target.h) with a Cauchy
//    kernel whose scale starts at max_correspondence_distance_m and halves every
//    iteration down to robust_scale_m (large steps first, outliers suppressed at the end);
//    each step moves only along the directions the current correspondences constrain
//    (degeneracy.h), so a degenerate direction keeps the initial guess. It aligns at most
//    max_source_points source points, an even subsample of the downsampled source: their
//    number sets the cost per iteration, while accuracy depends on the voxel size (voxel
//    centroids of a coarse grid are biased on sparse scans) far more than on their count;
//  - pcl_nl_icp: PCL IterativeClosestPointNonLinear (LM-ICP, the seed system's method);
//  - pcl_gicp: PCL GeneralizedIterativeClosestPoint.
// Whatever the method, the result's residuals, inliers and information are evaluated the
// same way, with the point-to-plane cost at the final pose, so methods compare directly.
//
// Photometric term (intensity_weight_m > 0 and intensities given for both clouds; see
// plane_target.h): point_to_plane then also aligns the clouds' texture, which constrains
// the directions flat ground leaves free (x, y, yaw). Its residuals enter the information
// with their own noise level, sigma_intensity (in the same metres per gray level, with
// the same floor), next to the geometric one. The PCL methods do not use intensities, so
// their result is evaluated with geometry alone.
//
// Conventions: T_target_source maps source points into the target frame. The information
// is in the tangent [dp, dtheta] of a right perturbation of that pose,
//   T_target_source_true = T_target_source * (Exp(dtheta), dp),
// i.e. dp and dtheta in the source frame, as core::RelativePoseMeasurement uses (target =
// `from`, source = `to`). It is the Gauss-Newton Hessian of the final alignment,
//   information = sum_i w_i J_i^T J_i / sigma^2,   sigma^2 = max(sum w r^2 / sum w, min_sigma_m^2),
// which treats the residuals as independent; consumers usually inflate it. With the
// photometric term, the sum over its residuals with sigma_intensity is added. Since both
// r_I and its Jacobian scale with intensity_weight_m, that sum depends on the weight only
// through the floor (min_sigma_m / intensity_weight_m gray levels): the weight sets the
// balance of the two terms while iterating, the kernel scale in gray levels and the floor.
//
// Bad clouds never throw: clouds with too few finite points, too few correspondences or
// no convergence give converged = false and a reason in `failure`. Non-finite points are
// dropped before anything else, so they never reach a KD-tree. Intensities whose count
// differs from the cloud's are a caller's error (core::InputError).

#include <memory>
#include <string>

#include "core/lie.h"
#include "core/se3.h"
#include "mapping/degeneracy.h"
#include "mapping/point_cloud.h"

namespace perch::mapping {

enum class RegistrationMethod { kPointToPlane, kPclNonLinearIcp, kPclGicp };

struct RegistrationConfig {
  RegistrationMethod method = RegistrationMethod::kPointToPlane;
  double voxel_size_m = 0.1;  // both clouds are voxel-downsampled first; 0 = as given
  double max_correspondence_distance_m = 0.5;
  int max_iterations = 30;
  // Converged when one step moves less than both.
  double translation_epsilon_m = 5e-4;
  double rotation_epsilon_deg = 0.01;
  int normal_neighbors = 10;
  double normal_radius_m = 1.0;
  double robust_scale_m = 0.03;  // final Cauchy kernel scale of point_to_plane; 0 = none
  int max_source_points = 3000;  // point_to_plane; 0 = all
  int min_points = 50;           // finite points per cloud after downsampling
  int min_inliers = 50;
  double min_inlier_fraction = 0.2;  // of the source points, at the final pose
  double min_sigma_m = 0.01;         // floor of sigma in the information
  double intensity_weight_m = 0.0;   // photometric term: metres per gray level; 0 = off
  DegeneracyConfig degeneracy;

  template <class V>
  void Visit(V& v) {
    v.Choice("method", method,
             {{"point_to_plane", RegistrationMethod::kPointToPlane},
              {"pcl_nl_icp", RegistrationMethod::kPclNonLinearIcp},
              {"pcl_gicp", RegistrationMethod::kPclGicp}});
    v("voxel_size_m", voxel_size_m);
    v("max_correspondence_distance_m", max_correspondence_distance_m);
    v("max_iterations", max_iterations);
    v("translation_epsilon_m", translation_epsilon_m);
    v("rotation_epsilon_deg", rotation_epsilon_deg);
    v("normal_neighbors", normal_neighbors);
    v("normal_radius_m", normal_radius_m);
    v("robust_scale_m", robust_scale_m);
    v("max_source_points", max_source_points);
    v("min_points", min_points);
    v("min_inliers", min_inliers);
    v("min_inlier_fraction", min_inlier_fraction);
    v("min_sigma_m", min_sigma_m);
    v("intensity_weight_m", intensity_weight_m);
    v("degeneracy", degeneracy);
  }
  void Validate() const;
};

const char* RegistrationMethodName(RegistrationMethod method);

struct RegistrationResult {
  // The final estimate; when converged is false, the last estimate reached (or the guess).
  core::SE3d T_target_source;
  bool converged = false;
  std::string failure;  // why converged is false; empty when it is true
  int iterations = 0;
  int num_source_points = 0;  // after filtering, downsampling and subsampling
  int num_target_points = 0;  // after filtering and downsampling
  // Point-to-plane evaluation at the final pose (all methods).
  int num_inliers = 0;  // source points with a correspondence
  double inlier_fraction = 0.0;
  double rms_residual_m = 0.0;     // over the inliers, unweighted
  double sigma_m = 0.0;            // the sigma of the information
  int num_photometric = 0;         // inliers with a photometric residual
  double rms_intensity = 0.0;      // their RMS, unweighted, in gray levels
  double sigma_intensity_m = 0.0;  // its sigma in the information (metres, as weighted)
  core::Matrix6d information = core::Matrix6d::Zero();
  DegeneracyAnalysis degeneracy;  // of `information`; projected_information is the usable one
};

// Holds a prepared target (filtered, downsampled, normals, KD-tree), so several sources can
// be aligned to one target.
class CloudRegistration {
 public:
  // `config` must be Validate()d.
  explicit CloudRegistration(const RegistrationConfig& config);
  ~CloudRegistration();
  CloudRegistration(const CloudRegistration&) = delete;
  CloudRegistration& operator=(const CloudRegistration&) = delete;

  // `intensities`: empty or one per point (else core::InputError), as for Align.
  void SetTarget(const PointCloud& target, const Intensities& intensities = {});
  // Aligns `source` to the last target set (an empty target if none). Not const: target
  // normals are computed on first use and kept.
  RegistrationResult Align(const PointCloud& source, const core::SE3d& T_target_source_guess,
                           const Intensities& intensities = {});

 private:
  struct Target;
  RegistrationConfig config_;
  std::unique_ptr<Target> target_;
};

// One-shot form of CloudRegistration.
RegistrationResult RegisterClouds(const PointCloud& target, const PointCloud& source,
                                  const core::SE3d& T_target_source_guess,
                                  const RegistrationConfig& config,
                                  const Intensities& target_intensities = {},
                                  const Intensities& source_intensities = {});

}  // namespace perch::mapping
