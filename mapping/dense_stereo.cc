#include "mapping/dense_stereo.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/error.h"

namespace perch::mapping {
namespace {

constexpr int kMaxRefineHalfPx = 10;
constexpr int kMaxWidth = 2 * kMaxRefineHalfPx + 1;  // of a refinement window

}  // namespace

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
  RequireConfig(refine_half_px >= 0 && refine_half_px <= kMaxRefineHalfPx, "refine_half_px",
                "must be in [0, " + std::to_string(kMaxRefineHalfPx) + "] (got " +
                    std::to_string(refine_half_px) + ")");
  RequireConfig(max_residual_ratio == 0.0 || (max_residual_ratio >= 1.0 && refine_half_px > 0),
                "max_residual_ratio",
                "must be 0 (off) or at least 1 with refine_half_px > 0 (got " +
                    std::to_string(max_residual_ratio) + ")");
  RequireConfig(residual_half_window >= 0, "residual_half_window",
                "must be non-negative (got " + std::to_string(residual_half_window) + ")");
  RequireConfig(intensity_blur_px >= 0.0, "intensity_blur_px",
                "must be non-negative (got " + std::to_string(intensity_blur_px) + ")");
}

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

struct Refined {
  float disparity_px = kNaN;
  float residual = kNaN;  // mean squared zero-mean residual per window pixel, grey levels^2
};

// The refined disparity of left pixel (u, v) from the matcher's d (see the header); NaN
// when the fit fails. left, right and right_dx (d right / du) are CV_32F.
Refined RefineDisparity(const cv::Mat& left, const cv::Mat& right, const cv::Mat& right_dx, int u,
                        int v, float d, int h) {
  constexpr int kSteps = 2;
  constexpr float kMinGradientEnergy = 1e-3f;  // per window pixel, grey levels^2 per px^2
  if (v < h || v + h >= left.rows || u < h || u + h >= left.cols) return {};
  const int width = 2 * h + 1;
  const float n = static_cast<float>(width * width);
  const float d_matcher = d;
  float residual = kNaN;
  for (int step = 0; step < kSteps; ++step) {
    const float x = static_cast<float>(u) - d;  // the window centre in the right image
    const int x0 = static_cast<int>(std::floor(x));
    const float a = x - static_cast<float>(x0);
    if (x0 - h < 0 || x0 + h + 1 >= right.cols) return {};
    // Sums per window column first: the column loop has no dependence between its
    // iterations, so it vectorizes (a float reduction would not, without -ffast-math).
    float col_e[kMaxWidth] = {}, col_g[kMaxWidth] = {}, col_ee[kMaxWidth] = {};
    float col_eg[kMaxWidth] = {}, col_gg[kMaxWidth] = {};
    for (int dv = -h; dv <= h; ++dv) {
      const float* l = left.ptr<float>(v + dv) + u - h;
      const float* r = right.ptr<float>(v + dv) + x0 - h;
      const float* g = right_dx.ptr<float>(v + dv) + x0 - h;
      for (int k = 0; k < width; ++k) {
        // e = L(u) - R(u - d); de/dd = +R'(u - d).
        const float e = l[k] - ((1.0f - a) * r[k] + a * r[k + 1]);
        const float grad = (1.0f - a) * g[k] + a * g[k + 1];
        col_e[k] += e;
        col_g[k] += grad;
        col_ee[k] += e * e;
        col_eg[k] += e * grad;
        col_gg[k] += grad * grad;
      }
    }
    float sum_e = 0.0f, sum_g = 0.0f, sum_ee = 0.0f, sum_eg = 0.0f, sum_gg = 0.0f;
    for (int k = 0; k < width; ++k) {
      sum_e += col_e[k];
      sum_g += col_g[k];
      sum_ee += col_ee[k];
      sum_eg += col_eg[k];
      sum_gg += col_gg[k];
    }
    // Zero-mean residuals: a gain-free brightness offset between the cameras drops out.
    const float eg = sum_eg - sum_e * sum_g / n;
    const float gg = sum_gg - sum_g * sum_g / n;
    if (!(gg > kMinGradientEnergy * n)) return {};
    d -= eg / gg;
    // The residual after the step, as the linearization predicts it.
    residual = (sum_ee - sum_e * sum_e / n - eg * eg / gg) / n;
  }
  if (!(std::abs(d - d_matcher) <= 1.0f)) return {};
  return {d, residual};
}

// The residual gate (see the header) on the grid of samples (NaN disparity = none): negates
// the disparities it drops and returns their number, or -1 when the pair gives it no floor.
int GateOnResidual(double ratio, int half_window, const cv::Mat& residual, cv::Mat* disparity) {
  std::vector<float> values;
  cv::Mat sum(residual.size(), CV_32F, 0.0f), count(residual.size(), CV_32F, 0.0f);
  for (int r = 0; r < residual.rows; ++r) {
    for (int c = 0; c < residual.cols; ++c) {
      if (std::isnan(disparity->at<float>(r, c))) continue;
      values.push_back(residual.at<float>(r, c));
      sum.at<float>(r, c) = residual.at<float>(r, c);
      count.at<float>(r, c) = 1.0f;
    }
  }
  if (values.empty()) return -1;
  const auto q1 = values.begin() + values.size() / 4, q2 = values.begin() + values.size() / 2;
  std::nth_element(values.begin(), q1, values.end());
  const float floor = *q1;
  std::nth_element(q1, q2, values.end());
  const float max_mean = static_cast<float>(ratio) * floor;
  if (!(*q2 <= max_mean)) return -1;
  const cv::Size window(2 * half_window + 1, 2 * half_window + 1);
  cv::boxFilter(sum, sum, -1, window, cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
  cv::boxFilter(count, count, -1, window, cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
  int dropped = 0;
  for (int r = 0; r < residual.rows; ++r) {
    for (int c = 0; c < residual.cols; ++c) {
      float& d = disparity->at<float>(r, c);
      if (!std::isnan(d) && sum.at<float>(r, c) > max_mean * count.at<float>(r, c)) {
        d = -d;
        ++dropped;
      }
    }
  }
  return dropped;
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

namespace {

// The gray levels points take (CV_32F): `image` blurred by a Gaussian of sigma_px.
cv::Mat Shading(const cv::Mat& image, double sigma_px) {
  cv::Mat shade;
  image.convertTo(shade, CV_32F);
  if (sigma_px > 0.0) cv::GaussianBlur(shade, shade, cv::Size(), sigma_px, sigma_px);
  return shade;
}

}  // namespace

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

  // The sampled pixels' disparities (NaN: none) and refinement residuals, so that the
  // residual gate can see each sample's neighbourhood before points are made.
  const int stride = config_.pixel_stride;
  cv::Mat sample_disparity((raw.rows + stride - 1) / stride, (raw.cols + stride - 1) / stride,
                           CV_32F, cv::Scalar(kNaN));
  cv::Mat sample_residual(sample_disparity.size(), CV_32F, cv::Scalar(0.0f));
  DenseStereoResult result;
  result.disparity_px.create(raw.size(), CV_32F);
  for (int v = 0; v < raw.rows; ++v) {
    const int16_t* in = raw.ptr<int16_t>(v);
    float* out = result.disparity_px.ptr<float>(v);
    const bool sampled_row = v % stride == 0;
    for (int u = 0; u < raw.cols; ++u) {
      const float d = in[u] > 0 ? in[u] / 16.0f : 0.0f;
      out[u] = d;
      if (d <= 0.0f) continue;
      ++result.num_valid_disparities;
      if (!sampled_row || u % stride != 0) continue;
      const Refined fit = refine
                              ? RefineDisparity(left_f, right_f, right_dx, u * s, v * s,
                                                d * static_cast<float>(s), config_.refine_half_px)
                              : Refined{d, 0.0f};
      // Also false for NaN.
      if (fit.disparity_px >= min_disparity && fit.disparity_px <= max_disparity) {
        sample_disparity.at<float>(v / stride, u / stride) = fit.disparity_px;
        sample_residual.at<float>(v / stride, u / stride) = fit.residual;
        ++result.num_points_in_range;
      }
    }
  }
  if (config_.max_residual_ratio > 0.0) {
    result.num_points_gated =
        GateOnResidual(config_.max_residual_ratio, config_.residual_half_window, sample_residual,
                       &sample_disparity);
  }
  // Sample (r, c) is matching pixel (stride c, stride r), at the input resolution when
  // refined.
  const int pixel_step = stride * s / point_scale;
  const cv::Mat shade = Shading(point_scale == 1 ? left : left_s, config_.intensity_blur_px);
  PointCloud points;
  Intensities intensities;
  points.reserve(static_cast<size_t>(result.num_points_in_range));
  intensities.reserve(static_cast<size_t>(result.num_points_in_range));
  for (int r = 0; r < sample_disparity.rows; ++r) {
    for (int c = 0; c < sample_disparity.cols; ++c) {
      const float disparity = sample_disparity.at<float>(r, c);
      if (std::isnan(disparity)) continue;
      const double z = fx_baseline / std::abs(disparity);
      const Eigen::Vector3f p(static_cast<float>((c * pixel_step - cx) * z / fx),
                              static_cast<float>((r * pixel_step - cy) * z / fy),
                              static_cast<float>(z));
      if (disparity < 0.0f) {
        result.gated_rect0.push_back(p);
        continue;
      }
      points.push_back(p);
      intensities.push_back(shade.at<float>(r * pixel_step, c * pixel_step));
    }
  }
  result.cloud_rect0 =
      VoxelDownsample(points, intensities, config_.voxel_size_m, &result.intensity_rect0);
  return result;
}

}  // namespace perch::mapping
