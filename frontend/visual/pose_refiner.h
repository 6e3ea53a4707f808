#pragma once
// Pose refinement (SVO, ICRA 2014, sec. IV-C, "motion-only bundle adjustment"): the camera
// pose minimizing the robust reprojection error of landmarks at their aligned pixels.
//
// Residual per corner e = (pi(T_cam_world p_world) - uv) / sigma (2D), per edgelet
// e = n^T (pi(T_cam_world p_world) - uv) / sigma along its unit gradient n (1D). Gauss-Newton
// with IRLS weights w(|e| / s) of the robust loss, where the scale s = max(1, 1.4826 median
// |e|) shrinks to 1 as the pose converges, so that a start several pixels off still has
// inliers under a redescending (Tukey) loss; left perturbation T <- Exp(dxi) T with
// de/dxi = (1/sigma) dpi/dp [I, -Hat(p_cam)] (twist [rho; phi], core/lie.h); a step that
// raises the robust cost is undone and ends the iterations.

#include <Eigen/Core>
#include <vector>

#include "core/se3.h"
#include "frontend/visual/stereo_camera.h"
#include "frontend/visual/visual_frontend_config.h"

namespace perch::frontend {

struct PoseObservation {
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  Eigen::Vector2d uv_px = Eigen::Vector2d::Zero();
  double sigma_px = 1.0;
  bool is_edgelet = false;
  Eigen::Vector2d grad_dir = Eigen::Vector2d::UnitX();  // edgelets only, unit
};

struct PoseRefinementResult {
  bool converged = false;  // false: too few usable observations or a singular system
  int iterations = 0;
  int num_inliers = 0;
  std::vector<bool> inliers;  // |e| below inlier_threshold_sigmas at the final pose
  double rms_inlier_sigmas = 0.0;
};

class PoseRefiner {
 public:
  PoseRefiner(const PoseRefinementConfig& config, const StereoCamera& camera);

  // T_cam_world: initial guess in, refined pose out (unchanged when not converged).
  PoseRefinementResult Refine(const std::vector<PoseObservation>& observations,
                              core::SE3d* T_cam_world) const;

 private:
  // Whitened residual (1 or 2 rows used) and its Jacobian; false behind the camera.
  bool Residual(const PoseObservation& observation, const core::SE3d& T_cam_world,
                Eigen::Vector2d* e, Eigen::Matrix<double, 2, 6>* J) const;
  double Cost(const std::vector<PoseObservation>& observations, const core::SE3d& T_cam_world,
              double scale) const;
  // Robust scale in sigmas: 1.4826 x the median |e|, at least 1.
  double Scale(const std::vector<PoseObservation>& observations,
               const core::SE3d& T_cam_world) const;

  PoseRefinementConfig config_;
  StereoCamera camera_;
};

}  // namespace perch::frontend
