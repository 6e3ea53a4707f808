#include "mapping/dense_stereo.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <limits>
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
  RequireConfig(refine_half_px >= 0 && refine_half_px <= 10, "refine_half_px",
                "must be in [0, 10] (got " + std::to_string(refine_half_px) + ")");
}

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// The refined disparity of left pixel (u, v) from the matcher's d (see the header), or
// NaN. left, right and right_dx (d right / du) are CV_32F.
float RefineDisparity(const cv::Mat& left, const cv::Mat& right, const cv::Mat& right_dx, int u,
                      int v, float d, int h) {
  constexpr int kSteps = 2;
  constexpr float kMinGradientEnergy = 1e-3f;  // per window pixel, grey levels^2 per px^2
  if (v < h || v + h >= left.rows || u < h || u + h >= left.cols) return kNaN;
  const float n = static_cast<float>((2 * h + 1) * (2 * h + 1));
  const float d_matcher = d;
  for (int step = 0; step < kSteps; ++step) {
    const float x = static_cast<float>(u) - d;  // the window centre in the right image
    const int x0 = static_cast<int>(std::floor(x));
    const float a = x - static_cast<float>(x0);
    if (x0 - h < 0 || x0 + h + 1 >= right.cols) return kNaN;
    float sum_e = 0.0f, sum_g = 0.0f, sum_eg = 0.0f, sum_gg = 0.0f;
    for (int dv = -h; dv <= h; ++dv) {
      const float* l = left.ptr<float>(v + dv) + u;
      const float* r = right.ptr<float>(v + dv) + x0;
      const float* g = right_dx.ptr<float>(v + dv) + x0;
      for (int du = -h; du <= h; ++du) {
        // e = L(u) - R(u - d); de/dd = +R'(u - d).
        const float e = l[du] - ((1.0f - a) * r[du] + a * r[du + 1]);
        const float grad = (1.0f - a) * g[du] + a * g[du + 1];
        sum_e += e;
        sum_g += grad;
        sum_eg += e * grad;
        sum_gg += grad * grad;
      }
    }
    // Zero-mean residuals: a gain-free brightness offset between the cameras drops out.
    const float eg = sum_eg - sum_e * sum_g / n;
    const float gg = sum_gg - sum_g * sum_g / n;
    if (!(gg > kMinGradientEnergy * n)) return kNaN;
    d -= eg / gg;
  }
  return std::abs(d - d_matcher) <= 1.0f ? d : kNaN;
}

}  // namespace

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

  // The refinement runs at the input resolution: matching pixel (u, v) seeds input pixel
  // (s u, s v) with disparity s d.
  const bool refine = config_.refine_half_px > 0;
  cv::Mat left_f, right_f, right_dx;
  if (refine) {
    left.convertTo(left_f, CV_32F);
    right.convertTo(right_f, CV_32F);
    cv::Sobel(right_f, right_dx, CV_32F, 1, 0, 1, 0.5);  // central difference
  }
  // The camera of the pixels the points come from.
  const int point_scale = refine ? 1 : s;
  const double fx = camera_.fx / point_scale, fy = camera_.fy / point_scale;
  const double cx = (camera_.cx - 0.5 * (point_scale - 1)) / point_scale;
  const double cy = (camera_.cy - 0.5 * (point_scale - 1)) / point_scale;
  const double fx_baseline = fx * camera_.baseline_m;
  // Range limits as disparity limits, so that out-of-range pixels cost no division.
  const float min_disparity = static_cast<float>(fx_baseline / config_.max_range_m);
  const float max_disparity = static_cast<float>(fx_baseline / config_.min_range_m);

  DenseStereoResult result;
  result.disparity_px.create(raw.size(), CV_32F);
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
      const int pu = u * s / point_scale, pv = v * s / point_scale;
      const float disparity =
          refine ? RefineDisparity(left_f, right_f, right_dx, pu, pv, d * static_cast<float>(s),
                                   config_.refine_half_px)
                 : d;
      // Also false for NaN.
      if (!(disparity >= min_disparity && disparity <= max_disparity)) continue;
      const double z = fx_baseline / disparity;
      points.emplace_back(static_cast<float>((pu - cx) * z / fx),
                          static_cast<float>((pv - cy) * z / fy), static_cast<float>(z));
    }
  }
  result.num_points_in_range = static_cast<int>(points.size());
  result.cloud_rect0 = VoxelDownsample(points, config_.voxel_size_m);
  return result;
}

}  // namespace perch::mapping
