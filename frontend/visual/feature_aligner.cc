#include "frontend/visual/feature_aligner.h"

#include "frontend/visual/patch_alignment.h"

namespace perch::frontend {

FeatureAligner::FeatureAligner(const FeatureAlignmentConfig& config, const StereoCamera& camera)
    : config_(config), camera_(camera) {}

bool FeatureAligner::Align(const ImagePyramid& ref, const Feature& feature,
                           const Eigen::Vector3d& p_ref, const core::SE3d& T_cur_ref,
                           const ImagePyramid& cur, const Eigen::Vector2d& uv_predicted_px,
                           AlignedFeature* aligned) const {
  const int n = config_.patch_size_px;
  const Eigen::Matrix2d A =
      AffineWarp(camera_, feature.uv_px, feature.level, p_ref, T_cur_ref, n / 2 + 1);
  const int level = SearchLevel(A, static_cast<int>(cur.size()) - 1);
  std::vector<float> patch;
  if (!WarpPatch(A, ref[feature.level], ToLevel(feature.uv_px, feature.level), level, n + 2,
                 &patch)) {
    return false;
  }
  const PatchAlignmentOptions options{config_.max_iterations, config_.min_update_px};
  Eigen::Vector2d uv = ToLevel(uv_predicted_px, level);
  PatchAlignmentResult result;
  Eigen::Vector2d grad_dir = Eigen::Vector2d::UnitX();
  if (feature.type == FeatureType::kEdgelet) {
    // Gradients transform with A^-T.
    grad_dir = (A.inverse().transpose() * feature.grad_dir).normalized();
    result = AlignPatch1D(cur[level], patch, n, grad_dir, options, &uv);
  } else {
    result = AlignPatch2D(cur[level], patch, n, options, &uv);
  }
  if (!result.converged || result.mean_abs_residual > config_.max_mean_residual) return false;
  const Eigen::Vector2d uv_px = FromLevel(uv, level);
  if ((uv_px - uv_predicted_px).norm() > config_.max_displacement_px) return false;
  aligned->uv_px = uv_px;
  aligned->level = level;
  aligned->grad_dir = grad_dir;
  return true;
}

}  // namespace perch::frontend
