#pragma once
// Subpixel alignment of a reference patch in an image, with an intensity gain and bias
// (SVO's align2D/align1D, extended by the gain), and the affine warp that maps a keyframe's
// patch into the current view (SVO, T-RO 2017, sec. V-B).
//
// Alignment model for an n x n template T (the interior of an (n+2)^2 patch whose 1 px
// border only serves the gradients) at offsets o around the estimate u:
//   I(u + o) = alpha (T(o) - mean T) + beta.
// Gauss-Newton with J = [alpha dT/do, T - mean T, 1], the geometric part inverse
// compositional (u <- u - du, gradients of the template), the photometric part additive.
// 1D alignment moves u only along a unit direction (edgelets).

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "core/se3.h"
#include "frontend/visual/stereo_camera.h"

namespace perch::frontend {

struct PatchAlignmentOptions {
  int max_iterations = 10;
  double min_update_px = 0.03;
};

struct PatchAlignmentResult {
  bool converged = false;
  int iterations = 0;
  double mean_abs_residual = 0.0;  // after the gain and bias [grey levels]
  double gain = 1.0;
  double bias = 0.0;
};

// `patch` holds (n+2)^2 values, row-major; `uv` (pixel of `image`) is refined in place.
// Fails when the patch leaves the image, the system is singular, or it does not converge.
PatchAlignmentResult AlignPatch2D(const cv::Mat& image, const std::vector<float>& patch, int n,
                                  const PatchAlignmentOptions& options, Eigen::Vector2d* uv);
// As AlignPatch2D, moving uv only along the unit vector `direction`.
PatchAlignmentResult AlignPatch1D(const cv::Mat& image, const std::vector<float>& patch, int n,
                                  const Eigen::Vector2d& direction,
                                  const PatchAlignmentOptions& options, Eigen::Vector2d* uv);

// A_cur_ref: level-0 pixel offsets in the current image per level-`level_ref` pixel offset
// around uv_ref_px in the reference, for a fronto-parallel patch through p_ref (the point in
// the reference camera frame) moved by T_cur_ref.
Eigen::Matrix2d AffineWarp(const StereoCamera& camera, const Eigen::Vector2d& uv_ref_px,
                           int level_ref, const Eigen::Vector3d& p_ref, const core::SE3d& T_cur_ref,
                           int half_patch_px);

// Pyramid level of the current image whose scale best matches the warped patch: the area
// ratio det(A) falls by 4 per level, and SVO stops once it is at most 3.
int SearchLevel(const Eigen::Matrix2d& A_cur_ref, int max_level);

// Samples the (size x size) patch of the current image at `search_level` around the warped
// point from `ref_image` (the reference at level_ref, centre uv_ref_level in its pixels).
// False when a sample falls outside ref_image or A is singular.
bool WarpPatch(const Eigen::Matrix2d& A_cur_ref, const cv::Mat& ref_image,
               const Eigen::Vector2d& uv_ref_level, int search_level, int size,
               std::vector<float>* patch);

}  // namespace perch::frontend
