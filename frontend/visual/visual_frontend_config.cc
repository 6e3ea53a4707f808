#include "frontend/visual/visual_frontend_config.h"

#include <sstream>

namespace perch::frontend {
namespace {

template <class T>
void Require(bool ok, const std::string& key, const std::string& bound, const T& value) {
  if (ok) return;
  std::ostringstream message;
  message << "must be " << bound << " (got " << value << ")";
  core::RequireConfig(false, key, message.str());
}

void RequirePositive(const std::string& key, double value) {
  Require(value > 0.0, key, "positive", value);
}

void RequireFraction(const std::string& key, double value) {
  Require(value >= 0.0 && value <= 1.0, key, "in [0, 1]", value);
}

}  // namespace

void RobustLossConfig::Validate() const { RequirePositive("threshold_sigmas", threshold_sigmas); }

void SparseAlignmentConfig::Validate() const {
  Require(finest_level >= 0, "finest_level", "at least 0", finest_level);
  Require(coarsest_level >= finest_level, "coarsest_level", "at least finest_level",
          coarsest_level);
  Require(patch_size_px >= 2 && patch_size_px % 2 == 0, "patch_size_px", "even and at least 2",
          patch_size_px);
  Require(max_iterations >= 1, "max_iterations", "at least 1", max_iterations);
  RequirePositive("min_update_norm", min_update_norm);
  RequirePositive("min_residual_scale", min_residual_scale);
  Require(min_points >= 6, "min_points", "at least 6 (the pose has 6 unknowns)", min_points);
  Require(max_points == 0 || max_points >= min_points, "max_points", "0 or at least min_points",
          max_points);
  core::ValidateSection("robust", robust);
}

void FeatureAlignmentConfig::Validate() const {
  Require(patch_size_px >= 4 && patch_size_px % 2 == 0, "patch_size_px", "even and at least 4",
          patch_size_px);
  Require(max_iterations >= 1, "max_iterations", "at least 1", max_iterations);
  RequirePositive("min_update_px", min_update_px);
  RequirePositive("max_displacement_px", max_displacement_px);
  RequirePositive("max_mean_residual", max_mean_residual);
  Require(max_view_angle_deg > 0.0 && max_view_angle_deg < 90.0, "max_view_angle_deg", "in (0, 90)",
          max_view_angle_deg);
}

void PoseRefinementConfig::Validate() const {
  Require(max_iterations >= 1, "max_iterations", "at least 1", max_iterations);
  RequirePositive("min_update_norm", min_update_norm);
  RequirePositive("corner_sigma_px", corner_sigma_px);
  RequirePositive("edgelet_sigma_px", edgelet_sigma_px);
  RequirePositive("inlier_threshold_sigmas", inlier_threshold_sigmas);
  core::ValidateSection("robust", robust);
}

void DetectorConfig::Validate() const {
  Require(grid_cell_px >= 8, "grid_cell_px", "at least 8", grid_cell_px);
  Require(max_features >= 1, "max_features", "at least 1", max_features);
  Require(fast_threshold >= 1 && fast_threshold <= 255, "fast_threshold", "in [1, 255]",
          fast_threshold);
  Require(levels >= 1, "levels", "at least 1", levels);
  Require(border_px >= 8, "border_px", "at least 8 (the alignment patches need room)", border_px);
  RequirePositive("edgelet_min_gradient", edgelet_min_gradient);
}

void StereoMatchingConfig::Validate() const {
  Require(patch_half_px >= 1 && patch_half_px <= 7, "patch_half_px", "in [1, 7]", patch_half_px);
  RequirePositive("min_depth_m", min_depth_m);
  Require(max_depth_m > min_depth_m, "max_depth_m", "greater than min_depth_m", max_depth_m);
  Require(min_zncc > -1.0 && min_zncc < 1.0, "min_zncc", "in (-1, 1)", min_zncc);
  Require(uniqueness_margin >= 0.0, "uniqueness_margin", "non-negative", uniqueness_margin);
  RequirePositive("max_left_right_px", max_left_right_px);
  RequirePositive("disparity_sigma_px", disparity_sigma_px);
  RequirePositive("prior_search_px", prior_search_px);
}

void DepthFilterConfig::Validate() const {
  RequirePositive("prior_inlier_a", prior_inlier_a);
  RequirePositive("prior_outlier_b", prior_outlier_b);
  RequirePositive("pixel_error_px", pixel_error_px);
  RequireFraction("min_inlier_ratio", min_inlier_ratio);
  Require(min_updates_to_cull >= 0, "min_updates_to_cull", "non-negative", min_updates_to_cull);
  Require(min_parallax_deg >= 0.0 && min_parallax_deg < 90.0, "min_parallax_deg", "in [0, 90)",
          min_parallax_deg);
}

void KeyframeConfig::Validate() const {
  RequireFraction("min_tracked_fraction", min_tracked_fraction);
  RequirePositive("max_translation_over_depth", max_translation_over_depth);
  RequirePositive("max_parallax_px", max_parallax_px);
  RequirePositive("max_interval_s", max_interval_s);
  Require(min_interval_s >= 0.0 && min_interval_s <= max_interval_s, "min_interval_s",
          "in [0, max_interval_s]", min_interval_s);
  Require(min_features >= 0, "min_features", "non-negative", min_features);
  Require(window >= 2, "window", "at least 2", window);
  RequirePositive("edgelet_observation_sigma_px", edgelet_observation_sigma_px);
}

void TrackingConfig::Validate() const {
  Require(min_inliers >= 6, "min_inliers", "at least 6 (the pose has 6 unknowns)", min_inliers);
  RequirePositive("max_alignment_residual", max_alignment_residual);
  Require(max_failed_alignments >= 1, "max_failed_alignments", "at least 1", max_failed_alignments);
  Require(max_reprojected_features >= 6, "max_reprojected_features", "at least 6",
          max_reprojected_features);
}

void RelocalizationConfig::Validate() const {
  Require(keyframes >= 1, "keyframes", "at least 1", keyframes);
  Require(max_iterations >= 1, "max_iterations", "at least 1", max_iterations);
  RequirePositive("threshold_px", threshold_px);
  Require(min_inliers >= 6, "min_inliers", "at least 6", min_inliers);
  Require(orb_features >= 10, "orb_features", "at least 10", orb_features);
  Require(max_descriptor_distance >= 1 && max_descriptor_distance <= 256, "max_descriptor_distance",
          "in [1, 256]", max_descriptor_distance);
  Require(ratio > 0.0 && ratio <= 1.0, "ratio", "in (0, 1]", ratio);
}

void VisualFrontendConfig::Validate() const {
  Require(pyramid_levels >= 2 && pyramid_levels <= 8, "pyramid_levels", "in [2, 8]",
          pyramid_levels);
  core::ValidateSection("sparse_alignment", sparse_alignment);
  Require(sparse_alignment.coarsest_level < pyramid_levels, "sparse_alignment.coarsest_level",
          "below pyramid_levels", sparse_alignment.coarsest_level);
  Require(detector.levels <= pyramid_levels, "detector.levels", "at most pyramid_levels",
          detector.levels);
  core::ValidateSection("feature_alignment", feature_alignment);
  core::ValidateSection("pose_refinement", pose_refinement);
  core::ValidateSection("detector", detector);
  core::ValidateSection("stereo", stereo);
  core::ValidateSection("depth_filter", depth_filter);
  core::ValidateSection("keyframe", keyframe);
  core::ValidateSection("tracking", tracking);
  core::ValidateSection("relocalization", relocalization);
}

}  // namespace perch::frontend
