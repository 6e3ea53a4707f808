#pragma once
// Dense stereo: a rectified 8-bit stereo pair -> disparity image and point cloud in the
// rectified left camera frame (rect0 of core/stereo_rectifier.h: x right, y down, z
// forward).
//
// The pair is optionally downsampled by `downsample` (2 = half resolution, an exact 2x2
// average) before OpenCV's semi-global (SGBM, 5-direction or 3-way) or block matcher
// runs; at half resolution SGBM costs a quarter and keeps most of the structure a landing
// map needs. The disparity image has the matching resolution; its values are in pixels of
// that resolution, 0 where there is no valid match. Matching pixel (u, v) is the centre of
// input pixels (s u + (s - 1) / 2, s v + (s - 1) / 2) for s = downsample, so its camera is
// fx / s, fy / s, (cx - (s - 1) / 2) / s, (cy - (s - 1) / 2) / s with the same baseline.
//
// Points: z = fx_s * baseline / d, x = (u - cx_s) z / fx_s, y = (v - cy_s) z / fy_s, for
// every pixel_stride-th pixel in both directions with a valid disparity and
// min_range_m <= z <= max_range_m, then voxel-downsampled (voxel_size_m, 0 = off).
//
// Sub-pixel refinement (refine_half_px = h > 0): OpenCV's matchers take the sub-pixel
// disparity from a parabola through the block costs, which pulls it towards preferred
// fractions ("pixel locking"; docs/mapping.md: sub-pixel refinement). Each point's
// disparity is then re-estimated by Gauss-Newton on the zero-mean SSD between the
// (2h + 1)^2 window of the left image and the right image shifted by d (linear
// interpolation along the row), two steps from the matcher's value; points whose fit has
// no gradient or moves more than one pixel are dropped. The disparity image keeps the
// matcher's values.
//
// Residual gate (max_residual_ratio = k > 0, with the refinement): a window on locally
// flat ground leaves only the photometric noise as residual, while relief finer than the
// window (plants) leaves parallax inside it that one disparity cannot fit. The residual
// floor of a pair is the first quartile of its points' refinement residuals (mean squared
// zero-mean residual per window pixel); a point is dropped when the mean residual of the
// points in its neighbourhood ((2 residual_half_window + 1)^2 sampled pixels) exceeds k
// times that floor (into gated_rect0), so ground whose windows misfit is not mapped as
// flat, and the landing evaluation can count it against its cells. The gate needs a
// floor: it applies only when the median is within k of the first quartile, i.e. when
// most windows fit as flat ground does (a nadir view of ground). On views where residuals
// spread widely (e.g. EuRoC's forward-looking room; docs/mapping.md: residual gate) it
// drops nothing, and num_points_gated is -1.
//
// Intensities: each point's gray level is the left image, blurred by a Gaussian of
// intensity_blur_px (at the resolution the point comes from; 0 = none), at its pixel. The
// blur makes the gray level a smooth function of position at the scale of the ICP voxels,
// which photometric registration (mapping/plane_target.h) needs to take gradients.

#include <opencv2/core.hpp>

#include <memory>

#include "mapping/point_cloud.h"

namespace perch::mapping {

enum class StereoMethod { kSgbm, kSgbm3Way, kBlockMatching };

struct DenseStereoConfig {
  StereoMethod method = StereoMethod::kSgbm3Way;
  int downsample = 2;         // 1 or 2
  int num_disparities = 32;   // at the matching resolution; a multiple of 16
  int block_size = 5;         // odd; SGBM 1..11, block matching 5..51
  int uniqueness_ratio = 10;  // percent margin of the best match over the second
  int speckle_window = 50;    // largest speckle region removed, in pixels; 0 = off
  int speckle_range = 2;      // disparity variation within a speckle region
  int lr_max_diff = 1;        // left-right check tolerance in pixels; -1 = off
  double min_range_m = 0.3;
  double max_range_m = 20.0;
  double voxel_size_m = 0.0;  // 0 = every point (consumers downsample as they need)
  int pixel_stride = 1;
  int refine_half_px = 0;           // sub-pixel refinement window half size (above); 0 = off
  double max_residual_ratio = 0.0;  // residual gate of refined points (above); 0 = off
  int residual_half_window = 3;     // the gate's neighbourhood, in sampled pixels
  double intensity_blur_px = 3.0;   // sigma of the blur before points take their gray level

  template <class V>
  void Visit(V& v) {
    v.Choice("method", method,
             {{"sgbm", StereoMethod::kSgbm},
              {"sgbm_3way", StereoMethod::kSgbm3Way},
              {"bm", StereoMethod::kBlockMatching}});
    v("downsample", downsample);
    v("num_disparities", num_disparities);
    v("block_size", block_size);
    v("uniqueness_ratio", uniqueness_ratio);
    v("speckle_window", speckle_window);
    v("speckle_range", speckle_range);
    v("lr_max_diff", lr_max_diff);
    v("min_range_m", min_range_m);
    v("max_range_m", max_range_m);
    v("voxel_size_m", voxel_size_m);
    v("pixel_stride", pixel_stride);
    v("refine_half_px", refine_half_px);
    v("max_residual_ratio", max_residual_ratio);
    v("residual_half_window", residual_half_window);
    v("intensity_blur_px", intensity_blur_px);
  }
  void Validate() const;
};

// The rectified pinhole camera pair (core::StereoRectifier gives these values).
struct RectifiedStereoCamera {
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  double baseline_m = 0.0;
};

struct DenseStereoResult {
  cv::Mat disparity_px;  // CV_32F at the matching resolution, 0 = invalid
  PointCloud cloud_rect0;
  Intensities intensity_rect0;    // one gray level per point of cloud_rect0
  int num_valid_disparities = 0;  // pixels with a valid disparity
  int num_points_in_range = 0;    // sampled points within the range limits, before voxels
  int num_points_gated = -1;      // of those, dropped by the residual gate; -1: gate not applied
  // The dropped points (not voxelized): where the stereo saw ground it could not vouch
  // for, which ElevationGrid::InsertRejected counts.
  PointCloud gated_rect0;
};

class DenseStereo {
 public:
  // `config` must be Validate()d; throws core::InputError for a camera with
  // non-positive focal lengths or baseline.
  DenseStereo(const DenseStereoConfig& config, const RectifiedStereoCamera& camera);
  ~DenseStereo();
  DenseStereo(const DenseStereo&) = delete;
  DenseStereo& operator=(const DenseStereo&) = delete;

  // `left` and `right`: rectified CV_8UC1 images of one size. Throws core::InputError for
  // empty images, other types or different sizes.
  DenseStereoResult Compute(const cv::Mat& left, const cv::Mat& right) const;

  const DenseStereoConfig& config() const { return config_; }

 private:
  struct Matcher;
  DenseStereoConfig config_;
  RectifiedStereoCamera camera_;
  std::unique_ptr<Matcher> matcher_;
};

}  // namespace perch::mapping
