#include "mapping/dense_stereo.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <string>

#include "core/config.h"
#include "core/error.h"

namespace perch::mapping {

void DenseStereoConfig::Validate() const {
  using core::RequireConfig;
  RequireConfig(downsample == 1 || downsample == 2, "downsample",
                "must be 1 or 2 (got " + std::to_string(downsample) + ")");
  RequireConfig(num_disparities >= 16 && num_disparities % 16 == 0, "num_disparities",
                "must be a positive multiple of 16 (got " + std::to_string(num_disparities) + ")");
  const bool bm = method == StereoMethod::kBlockMatching;
  RequireConfig(block_size % 2 == 1 && block_size >= (bm ? 5 : 1) && block_size <= (bm ? 51 : 11),
                "block_size",
                std::string("must be odd and in ") + (bm ? "[5, 51]" : "[1, 11]") + " (got " +
                    std::to_string(block_size) + ")");
  RequireConfig(uniqueness_ratio >= 0 && uniqueness_ratio <= 100, "uniqueness_ratio",
                "must be in [0, 100] (got " + std::to_string(uniqueness_ratio) + ")");
  RequireConfig(speckle_window >= 0, "speckle_window", "must be non-negative");
  RequireConfig(speckle_range >= 0, "speckle_range", "must be non-negative");
  RequireConfig(lr_max_diff >= -1, "lr_max_diff", "must be -1 (off) or non-negative");
  RequireConfig(min_range_m > 0.0, "min_range_m",
                "must be positive (got " + std::to_string(min_range_m) + ")");
  RequireConfig(max_range_m > min_range_m, "max_range_m",
                "must exceed min_range_m (got " + std::to_string(max_range_m) + ")");
  RequireConfig(voxel_size_m >= 0.0, "voxel_size_m", "must be non-negative");
  RequireConfig(pixel_stride >= 1, "pixel_stride",
                "must be at least 1 (got " + std::to_string(pixel_stride) + ")");
}

struct DenseStereo::Matcher {
  cv::Ptr<cv::StereoMatcher> matcher;
};

DenseStereo::DenseStereo(const DenseStereoConfig& config, const RectifiedStereoCamera& camera)
    : config_(config), camera_(camera), matcher_(std::make_unique<Matcher>()) {
  if (!(camera.fx > 0.0 && camera.fy > 0.0 && camera.baseline_m > 0.0)) {
    throw core::InputError(
        "dense stereo: the rectified camera needs positive fx, fy and "
        "baseline (got fx " +
        std::to_string(camera.fx) + ", fy " + std::to_string(camera.fy) + ", baseline " +
        std::to_string(camera.baseline_m) + " m)");
  }
  if (config.method == StereoMethod::kBlockMatching) {
    cv::Ptr<cv::StereoBM> bm = cv::StereoBM::create(config.num_disparities, config.block_size);
    bm->setUniquenessRatio(config.uniqueness_ratio);
    bm->setSpeckleWindowSize(config.speckle_window);
    bm->setSpeckleRange(config.speckle_range);
    bm->setDisp12MaxDiff(config.lr_max_diff);
    bm->setTextureThreshold(10);
    matcher_->matcher = bm;
    return;
  }
  // P1, P2: the usual smoothness penalties for one channel (OpenCV's documentation).
  const int area = config.block_size * config.block_size;
  matcher_->matcher = cv::StereoSGBM::create(
      0, config.num_disparities, config.block_size, 8 * area, 32 * area, config.lr_max_diff, 0,
      config.uniqueness_ratio, config.speckle_window, config.speckle_range,
      config.method == StereoMethod::kSgbm3Way ? cv::StereoSGBM::MODE_SGBM_3WAY
                                               : cv::StereoSGBM::MODE_SGBM);
}

DenseStereo::~DenseStereo() = default;

DenseStereoResult DenseStereo::Compute(const cv::Mat& left, const cv::Mat& right) const {
  if (left.empty() || right.empty()) throw core::InputError("dense stereo: empty image");
  if (left.type() != CV_8UC1 || right.type() != CV_8UC1) {
    throw core::InputError("dense stereo: expected 8-bit single-channel images (got types " +
                           std::to_string(left.type()) + " and " + std::to_string(right.type()) +
                           ")");
  }
  if (left.size() != right.size()) {
    throw core::InputError("dense stereo: the images differ in size (" + std::to_string(left.cols) +
                           "x" + std::to_string(left.rows) + " and " + std::to_string(right.cols) +
                           "x" + std::to_string(right.rows) + ")");
  }
  const int s = config_.downsample;
  cv::Mat left_s = left, right_s = right;
  if (s > 1) {
    cv::resize(left, left_s, cv::Size(left.cols / s, left.rows / s), 0, 0, cv::INTER_AREA);
    cv::resize(right, right_s, cv::Size(right.cols / s, right.rows / s), 0, 0, cv::INTER_AREA);
  }
  cv::Mat raw;  // CV_16S, 4 fractional bits, negative = invalid
  matcher_->matcher->compute(left_s, right_s, raw);

  DenseStereoResult result;
  result.disparity_px.create(raw.size(), CV_32F);
  const double fx = camera_.fx / s, fy = camera_.fy / s;
  const double cx = (camera_.cx - 0.5 * (s - 1)) / s, cy = (camera_.cy - 0.5 * (s - 1)) / s;
  const double fx_baseline = fx * camera_.baseline_m;
  // Range limits as disparity limits, so that out-of-range pixels cost no division.
  const float min_disparity = static_cast<float>(fx_baseline / config_.max_range_m);
  const float max_disparity = static_cast<float>(fx_baseline / config_.min_range_m);
  PointCloud points;
  points.reserve(static_cast<size_t>(raw.total()) / (config_.pixel_stride * config_.pixel_stride));
  for (int v = 0; v < raw.rows; ++v) {
    const int16_t* in = raw.ptr<int16_t>(v);
    float* out = result.disparity_px.ptr<float>(v);
    const bool sampled_row = v % config_.pixel_stride == 0;
    for (int u = 0; u < raw.cols; ++u) {
      const float d = in[u] > 0 ? in[u] / 16.0f : 0.0f;
      out[u] = d;
      if (d <= 0.0f) continue;
      ++result.num_valid_disparities;
      if (!sampled_row || u % config_.pixel_stride != 0) continue;
      if (d < min_disparity || d > max_disparity) continue;
      const double z = fx_baseline / d;
      points.emplace_back(static_cast<float>((u - cx) * z / fx),
                          static_cast<float>((v - cy) * z / fy), static_cast<float>(z));
    }
  }
  result.num_points_in_range = static_cast<int>(points.size());
  result.cloud_rect0 = VoxelDownsample(points, config_.voxel_size_m);
  return result;
}

}  // namespace perch::mapping
