#pragma once
// Camera pose from 2D-3D correspondences with RANSAC over a minimal solver, through OpenGV
// (opengv::sac_problems::absolute_pose::AbsolutePoseSacProblem): Kneip's P3P or EPnP.
// Deterministic: OpenGV's generator runs with its fixed seed.

#include <Eigen/Core>
#include <vector>

#include "core/se3.h"
#include "frontend/visual/visual_frontend_config.h"

namespace perch::frontend {

struct AbsolutePoseResult {
  bool ok = false;  // a model with at least the minimal sample's support was found
  core::SE3d T_world_cam;
  std::vector<int> inliers;  // indices into the correspondences
  int iterations = 0;
};

// bearings: unit rays in the camera frame; p_world: the matching world points. A
// correspondence is an inlier when its ray is within atan(threshold_px / focal_px) of the
// point's. Fewer correspondences than the minimal sample give ok = false.
AbsolutePoseResult SolveAbsolutePoseRansac(const std::vector<Eigen::Vector3d>& bearings,
                                           const std::vector<Eigen::Vector3d>& p_world,
                                           AbsolutePoseAlgorithm algorithm, double threshold_px,
                                           double focal_px, int max_iterations);

}  // namespace perch::frontend
