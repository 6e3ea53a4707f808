#pragma once
// Every threshold of the semi-direct stereo frontend (core/config.h Visit/Validate style).
// Pixel quantities are at full resolution (pyramid level 0) unless the name says otherwise;
// intensities are 8-bit grey levels.

#include <string>

#include "core/config.h"

namespace perch::frontend {

enum class RobustLoss { kHuber, kTukey };

// Robust weights on residuals normalized by their scale (sigmas).
struct RobustLossConfig {
  RobustLoss loss = RobustLoss::kHuber;
  double threshold_sigmas = 1.345;  // Huber k (95 % efficiency) or Tukey c (4.685 for 95 %)

  template <class V>
  void Visit(V& v) {
    v.Choice("loss", loss, {{"huber", RobustLoss::kHuber}, {"tukey", RobustLoss::kTukey}});
    v("threshold_sigmas", threshold_sigmas);
  }
  void Validate() const;
};

// Direct alignment of the new frame to the previous one on small patches around the points
// both see (SVO's sparse image alignment), coarse to fine.
struct SparseAlignmentConfig {
  int coarsest_level = 4;
  int finest_level = 1;  // the feature alignment refines below this level
  int patch_size_px = 4;
  int max_iterations = 30;          // per level
  double min_update_norm = 1e-5;    // |dxi| below which a level has converged
  double min_residual_scale = 2.0;  // floor of the robust scale [grey levels]
  int min_points = 10;
  // Tracked features spread evenly beyond this many are not used (0: all): the alignment
  // only seeds feature alignment, and its cost grows with the points.
  int max_points = 120;
  RobustLossConfig robust{RobustLoss::kTukey, 4.685};

  template <class V>
  void Visit(V& v) {
    v("coarsest_level", coarsest_level);
    v("finest_level", finest_level);
    v("patch_size_px", patch_size_px);
    v("max_iterations", max_iterations);
    v("min_update_norm", min_update_norm);
    v("min_residual_scale", min_residual_scale);
    v("min_points", min_points);
    v("max_points", max_points);
    v("robust", robust);
  }
  void Validate() const;
};

// Per-feature 2D (corners) or 1D (edgelets, along the gradient) patch alignment against the
// reference keyframe, with an affine warp and an intensity gain and bias.
struct FeatureAlignmentConfig {
  int patch_size_px = 8;  // plus a 1 px border for the gradients
  int max_iterations = 10;
  double min_update_px = 0.03;
  double max_displacement_px = 4.0;  // from the predicted pixel
  double max_mean_residual = 25.0;   // grey levels, after the gain and bias
  double max_view_angle_deg = 60.0;  // between the reference and the current ray

  template <class V>
  void Visit(V& v) {
    v("patch_size_px", patch_size_px);
    v("max_iterations", max_iterations);
    v("min_update_px", min_update_px);
    v("max_displacement_px", max_displacement_px);
    v("max_mean_residual", max_mean_residual);
    v("max_view_angle_deg", max_view_angle_deg);
  }
  void Validate() const;
};

// Gauss-Newton on SE(3) over the reprojection errors of the aligned features.
struct PoseRefinementConfig {
  int max_iterations = 10;
  double min_update_norm = 1e-7;
  double corner_sigma_px = 1.0;   // at level 0; features aligned at level L get 2^L of it
  double edgelet_sigma_px = 1.0;  // along the gradient
  double inlier_threshold_sigmas = 3.0;
  RobustLossConfig robust{RobustLoss::kTukey, 4.685};

  template <class V>
  void Visit(V& v) {
    v("max_iterations", max_iterations);
    v("min_update_norm", min_update_norm);
    v("corner_sigma_px", corner_sigma_px);
    v("edgelet_sigma_px", edgelet_sigma_px);
    v("inlier_threshold_sigmas", inlier_threshold_sigmas);
    v("robust", robust);
  }
  void Validate() const;
};

// New features on keyframes: one per grid cell, FAST corners over the pyramid, edgelets
// (strongest gradient) in cells without a corner.
struct DetectorConfig {
  int grid_cell_px = 32;
  int max_features = 200;
  int fast_threshold = 20;
  int levels = 3;  // pyramid levels searched for corners
  int border_px = 12;
  bool edgelets = true;
  double edgelet_min_gradient = 12.0;  // grey levels per pixel at level 1

  template <class V>
  void Visit(V& v) {
    v("grid_cell_px", grid_cell_px);
    v("max_features", max_features);
    v("fast_threshold", fast_threshold);
    v("levels", levels);
    v("border_px", border_px);
    v("edgelets", edgelets);
    v("edgelet_min_gradient", edgelet_min_gradient);
  }
  void Validate() const;
};

// Depth of a left feature by ZNCC patch matching along the row of the rectified right image,
// coarse (level 1) to fine, with subpixel refinement (parabola, then 1D patch alignment with
// gain and bias) and a left-right consistency check.
struct StereoMatchingConfig {
  int patch_half_px = 4;  // (2 h + 1)^2 patch
  double min_depth_m = 0.4;
  double max_depth_m = 40.0;
  double min_zncc = 0.9;
  double uniqueness_margin = 0.05;  // best ZNCC minus the best one further than 2 px away
  double max_left_right_px = 1.0;
  double disparity_sigma_px = 0.5;  // 1-sigma disparity error, for covariances and the filter
  double prior_search_px = 3.0;     // +- window around a predicted disparity

  template <class V>
  void Visit(V& v) {
    v("patch_half_px", patch_half_px);
    v("min_depth_m", min_depth_m);
    v("max_depth_m", max_depth_m);
    v("min_zncc", min_zncc);
    v("uniqueness_margin", uniqueness_margin);
    v("max_left_right_px", max_left_right_px);
    v("disparity_sigma_px", disparity_sigma_px);
    v("prior_search_px", prior_search_px);
  }
  void Validate() const;
};

// Gaussian x Beta inverse-depth filter of Vogiatzis & Hernandez as SVO uses it, fed by
// triangulations of tracked features against their anchor keyframe.
struct DepthFilterConfig {
  double prior_inlier_a = 5.0;  // SVO starts at 10, 10; 5, 5 reacts to outliers twice as fast
  double prior_outlier_b = 5.0;
  double pixel_error_px = 1.0;    // 1-sigma feature position error behind each triangulation
  double min_inlier_ratio = 0.3;  // a / (a + b) below this culls the landmark ...
  int min_updates_to_cull = 5;    // ... once this many measurements have been fused
  double min_parallax_deg = 1.0;  // smaller triangulation angles carry no depth information

  template <class V>
  void Visit(V& v) {
    v("prior_inlier_a", prior_inlier_a);
    v("prior_outlier_b", prior_outlier_b);
    v("pixel_error_px", pixel_error_px);
    v("min_inlier_ratio", min_inlier_ratio);
    v("min_updates_to_cull", min_updates_to_cull);
    v("min_parallax_deg", min_parallax_deg);
  }
  void Validate() const;
};

// A frame becomes a keyframe when any criterion fires (and min_interval_s has passed).
struct KeyframeConfig {
  double min_tracked_fraction = 0.6;         // of the features tracked at the last keyframe
  double max_translation_over_depth = 0.12;  // |t from last keyframe| / median scene depth
  double max_parallax_px = 40.0;             // median feature displacement, rotation removed
  double max_interval_s = 2.0;
  double min_interval_s = 0.0;
  int min_features = 50;  // fewer tracked features than this always asks for a keyframe
  int window = 8;         // keyframes kept in the local map
  // Isotropic pixel sigma reported to the backend for edgelet observations, whose position
  // along the edge is not measured (corners report pose_refinement.corner_sigma_px); both
  // scale with 2^level of the alignment.
  double edgelet_observation_sigma_px = 3.0;

  template <class V>
  void Visit(V& v) {
    v("min_tracked_fraction", min_tracked_fraction);
    v("max_translation_over_depth", max_translation_over_depth);
    v("max_parallax_px", max_parallax_px);
    v("max_interval_s", max_interval_s);
    v("min_interval_s", min_interval_s);
    v("min_features", min_features);
    v("window", window);
    v("edgelet_observation_sigma_px", edgelet_observation_sigma_px);
  }
  void Validate() const;
};

// When tracking counts as lost, and when a landmark is dropped.
struct TrackingConfig {
  int min_inliers = 20;
  double max_alignment_residual = 40.0;  // mean |intensity error| of the sparse alignment
  int max_failed_alignments = 8;         // a landmark is culled after this many more failed
                                         // than successful alignments
  int max_reprojected_features = 250;    // map points tried per frame (one per grid cell)
  bool constant_velocity = true;         // translation prior from the last motion

  template <class V>
  void Visit(V& v) {
    v("min_inliers", min_inliers);
    v("max_alignment_residual", max_alignment_residual);
    v("max_failed_alignments", max_failed_alignments);
    v("max_reprojected_features", max_reprojected_features);
    v("constant_velocity", constant_velocity);
  }
  void Validate() const;
};

enum class AbsolutePoseAlgorithm { kKneip, kEpnp };

// Relocalization against recent keyframes: ORB matches of the keyframe's landmark features,
// absolute pose by P3P/EPnP + RANSAC (OpenGV), then pose refinement on the inliers.
struct RelocalizationConfig {
  AbsolutePoseAlgorithm algorithm = AbsolutePoseAlgorithm::kKneip;
  int keyframes = 3;  // most recent keyframes tried, newest first
  int max_iterations = 200;
  double threshold_px = 2.0;
  int min_inliers = 20;
  int orb_features = 600;
  int max_descriptor_distance = 64;
  double ratio = 0.8;  // Lowe's ratio test on the two nearest descriptors

  template <class V>
  void Visit(V& v) {
    v.Choice("algorithm", algorithm,
             {{"kneip", AbsolutePoseAlgorithm::kKneip}, {"epnp", AbsolutePoseAlgorithm::kEpnp}});
    v("keyframes", keyframes);
    v("max_iterations", max_iterations);
    v("threshold_px", threshold_px);
    v("min_inliers", min_inliers);
    v("orb_features", orb_features);
    v("max_descriptor_distance", max_descriptor_distance);
    v("ratio", ratio);
  }
  void Validate() const;
};

struct VisualFrontendConfig {
  int pyramid_levels = 5;  // level 0 (full resolution) to pyramid_levels - 1
  SparseAlignmentConfig sparse_alignment;
  FeatureAlignmentConfig feature_alignment;
  PoseRefinementConfig pose_refinement;
  DetectorConfig detector;
  StereoMatchingConfig stereo;
  DepthFilterConfig depth_filter;
  KeyframeConfig keyframe;
  TrackingConfig tracking;
  RelocalizationConfig relocalization;

  template <class V>
  void Visit(V& v) {
    v("pyramid_levels", pyramid_levels);
    v("sparse_alignment", sparse_alignment);
    v("feature_alignment", feature_alignment);
    v("pose_refinement", pose_refinement);
    v("detector", detector);
    v("stereo", stereo);
    v("depth_filter", depth_filter);
    v("keyframe", keyframe);
    v("tracking", tracking);
    v("relocalization", relocalization);
  }
  void Validate() const;
};

}  // namespace perch::frontend
