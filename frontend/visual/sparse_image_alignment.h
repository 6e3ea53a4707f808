#pragma once
// Sparse image alignment (Forster et al., SVO, ICRA 2014, sec. IV-A): the SE(3) motion
// T_cur_ref that minimizes the intensity differences of small patches around the
// projections of known 3D points, between a reference frame and the current one.
//
// Inverse compositional Gauss-Newton: with r = I_cur(pi(T p) + o) - I_ref(pi(p) + o) for
// patch offsets o, and J = dI_ref/du * du/dp * [I, -Hat(p)] computed once per level at the
// reference (the patch moves rigidly with its centre, which holds for 4x4 patches), each
// step solves (J^T W J) dxi = J^T W r and updates T <- T * Exp(dxi)^-1 (twist [rho; phi],
// core/lie.h). Weights W are IRLS weights of the robust loss at a scale of 1.4826 x the
// median |r| of the current iteration (floored). Levels run coarse to fine; a step that
// raises the robust cost (at the scale it was taken with) is undone and ends the level.

#include <Eigen/Core>
#include <vector>

#include "core/lie.h"
#include "core/se3.h"
#include "frontend/visual/image_pyramid.h"
#include "frontend/visual/stereo_camera.h"
#include "frontend/visual/visual_frontend_config.h"

namespace perch::frontend {

struct SparseAlignmentResult {
  bool converged = false;          // every level ran with enough points
  int iterations = 0;              // Gauss-Newton steps over all levels
  int num_points = 0;              // points with a usable patch at the finest level
  double mean_abs_residual = 0.0;  // at the finest level, last evaluated pose [grey levels]
};

class SparseImageAlignment {
 public:
  SparseImageAlignment(const SparseAlignmentConfig& config, const StereoCamera& camera);

  // p_ref: points in the reference camera frame (Z > 0); their projections are the patch
  // centres in `ref`. T_cur_ref holds the initial guess and receives the estimate; it is
  // left at the last accepted step when the alignment does not converge.
  SparseAlignmentResult Align(const ImagePyramid& ref, const ImagePyramid& cur,
                              const std::vector<Eigen::Vector3d>& p_ref,
                              core::SE3d* T_cur_ref) const;

 private:
  using Jacobian = Eigen::Matrix<double, 6, 1>;
  struct LevelPatches {
    std::vector<bool> valid;          // per point
    std::vector<float> intensity;     // per point and patch pixel
    std::vector<Jacobian> jacobians;  // per point and patch pixel
  };
  // Residuals at one pose, with the patch pixel each belongs to.
  struct Evaluation {
    std::vector<float> residuals;
    std::vector<uint32_t> pixels;  // index into LevelPatches::jacobians
    int points = 0;
  };

  LevelPatches PrecomputeLevel(const cv::Mat& ref, int level,
                               const std::vector<Eigen::Vector3d>& p_ref) const;
  Evaluation Evaluate(const cv::Mat& cur, int level, const LevelPatches& patches,
                      const std::vector<Eigen::Vector3d>& p_ref, const core::SE3d& T_cur_ref) const;
  double MeanCost(const Evaluation& evaluation, double scale) const;
  // Gauss-Newton step from the IRLS normal equations.
  Jacobian Step(const Evaluation& evaluation, const LevelPatches& patches, double scale) const;
  // Gauss-Newton on one level; returns false when too few points are usable.
  bool AlignLevel(const ImagePyramid& ref, const ImagePyramid& cur, int level,
                  const std::vector<Eigen::Vector3d>& p_ref, core::SE3d* T_cur_ref,
                  SparseAlignmentResult* result) const;
  // Patch pixel offsets, symmetric around the centre.
  std::vector<Eigen::Vector2f> offsets_;
  SparseAlignmentConfig config_;
  StereoCamera camera_;
};

}  // namespace perch::frontend
