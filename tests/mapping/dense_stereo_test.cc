#include "mapping/dense_stereo.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "core/config.h"
#include "core/error.h"
#include "mapping/mapping_config.h"

namespace perch::mapping {
namespace {

constexpr int kWidth = 752;
constexpr int kHeight = 480;
const RectifiedStereoCamera kCamera{450.0, 450.0, 375.5, 239.5, 0.11};

// Smooth random texture (blurred uniform noise, fixed seed).
cv::Mat Texture() {
  cv::Mat noise(kHeight, kWidth, CV_8U);
  cv::RNG rng(7);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  cv::Mat texture;
  cv::GaussianBlur(noise, texture, cv::Size(0, 0), 1.2);
  cv::normalize(texture, texture, 0, 255, cv::NORM_MINMAX);
  return texture;
}

// The right image of a scene whose left-image disparity at row v is disparity(v):
// right(u, v) = left(u + disparity(v), v).
template <class Disparity>
cv::Mat RightImage(const cv::Mat& left, Disparity disparity) {
  cv::Mat map_x(left.size(), CV_32F), map_y(left.size(), CV_32F);
  for (int v = 0; v < left.rows; ++v) {
    for (int u = 0; u < left.cols; ++u) {
      map_x.at<float>(v, u) = static_cast<float>(u + disparity(v));
      map_y.at<float>(v, u) = static_cast<float>(v);
    }
  }
  cv::Mat right;
  cv::remap(left, right, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return right;
}

DenseStereoConfig Config(int downsample, double voxel_size_m) {
  DenseStereoConfig config;
  config.downsample = downsample;
  config.voxel_size_m = voxel_size_m;
  config.Validate();
  return config;
}

// Each point's gray level is the blurred left image at the pixel it projects to, at the
// resolution the points come from (1/downsample).
void ExpectIntensitiesOfTheBlurredLeftImage(const cv::Mat& left, const DenseStereoResult& result,
                                            int downsample, const DenseStereoConfig& config) {
  ASSERT_EQ(result.intensity_rect0.size(), result.cloud_rect0.size());
  cv::Mat image = left;
  if (downsample > 1) {
    cv::resize(left, image, cv::Size(left.cols / downsample, left.rows / downsample), 0, 0,
               cv::INTER_AREA);
  }
  cv::Mat blurred;
  image.convertTo(blurred, CV_32F);
  cv::GaussianBlur(blurred, blurred, cv::Size(), config.intensity_blur_px);
  const double s = downsample, fx = kCamera.fx / s, fy = kCamera.fy / s;
  const double cx = (kCamera.cx - 0.5 * (s - 1)) / s, cy = (kCamera.cy - 0.5 * (s - 1)) / s;
  for (size_t i = 0; i < result.cloud_rect0.size(); i += 97) {
    const Eigen::Vector3f& p = result.cloud_rect0[i];
    const int u = static_cast<int>(std::lround(fx * p.x() / p.z() + cx));
    const int v = static_cast<int>(std::lround(fy * p.y() / p.z() + cy));
    EXPECT_NEAR(result.intensity_rect0[i], blurred.at<float>(v, u), 1e-3) << u << ", " << v;
  }
}

TEST(DenseStereoTest, FrontoParallelPlaneAtTheDepthOfItsDisparity) {
  const cv::Mat left = Texture();
  const double disparity = 20.0;  // full-resolution pixels
  const cv::Mat right = RightImage(left, [&](int) { return disparity; });
  const double depth_m = kCamera.fx * kCamera.baseline_m / disparity;
  for (const int downsample : {1, 2}) {
    const DenseStereo stereo(Config(downsample, 0.0), kCamera);
    const DenseStereoResult result = stereo.Compute(left, right);
    ASSERT_EQ(result.disparity_px.cols, kWidth / downsample);
    ASSERT_EQ(result.disparity_px.rows, kHeight / downsample);
    // Everything but the left border (no match there) gets a disparity.
    const int pixels = result.disparity_px.cols * result.disparity_px.rows;
    EXPECT_GT(result.num_valid_disparities, 0.85 * pixels) << "downsample " << downsample;
    ASSERT_EQ(result.cloud_rect0.size(), static_cast<size_t>(result.num_points_in_range));
    ExpectIntensitiesOfTheBlurredLeftImage(left, result, downsample, stereo.config());
    int near = 0;
    for (const Eigen::Vector3f& p : result.cloud_rect0) near += std::abs(p.z() - depth_m) < 0.02;
    EXPECT_GT(near, 0.95 * result.cloud_rect0.size()) << "downsample " << downsample;
    // The points at the right depth span the field of view (the right border, which has
    // no true match in the right image, gives some wrong depths).
    float min_x = 1e9f, max_x = -1e9f, min_y = 1e9f, max_y = -1e9f;
    for (const Eigen::Vector3f& p : result.cloud_rect0) {
      if (std::abs(p.z() - depth_m) >= 0.02) continue;
      min_x = std::min(min_x, p.x()), max_x = std::max(max_x, p.x());
      min_y = std::min(min_y, p.y()), max_y = std::max(max_y, p.y());
    }
    EXPECT_NEAR(max_x, (kWidth - 1 - kCamera.cx) * depth_m / kCamera.fx, 0.05);
    EXPECT_NEAR(min_y, -kCamera.cy * depth_m / kCamera.fy, 0.05);
    EXPECT_NEAR(max_y, (kHeight - 1 - kCamera.cy) * depth_m / kCamera.fy, 0.05);
    EXPECT_LT(min_x, 0.0f);
  }
}

// Fronto-parallel planes at fractional disparities: block matching's parabola pulls the
// estimates towards preferred fractions; the refinement (at full resolution, also when
// matching at half) recovers each disparity.
TEST(DenseStereoTest, RefinementRemovesPixelLocking) {
  const cv::Mat left = Texture();
  const double fb = kCamera.fx * kCamera.baseline_m;
  for (const int downsample : {1, 2}) {
    DenseStereoConfig config = GroundStereoDefaults();
    config.downsample = downsample;
    for (const double disparity : {10.0, 10.25, 10.5, 10.75}) {
      const cv::Mat right = RightImage(left, [&](int) { return disparity; });
      double error[2] = {0.0, 0.0};  // mean |disparity error| without and with refinement
      for (const int refined : {0, 1}) {
        config.refine_half_px = refined ? 6 : 0;
        const DenseStereoResult result = DenseStereo(config, kCamera).Compute(left, right);
        ASSERT_GT(result.cloud_rect0.size(), 5000u);
        // Refined points come from the full-resolution pixels, and so do their gray levels.
        ExpectIntensitiesOfTheBlurredLeftImage(left, result, refined ? 1 : downsample, config);
        for (const Eigen::Vector3f& p : result.cloud_rect0) {
          error[refined] += std::abs(fb / p.z() - disparity);
        }
        error[refined] /= static_cast<double>(result.cloud_rect0.size());
      }
      std::printf("downsample %d, d %.2f: matcher %.3f px, refined %.3f px\n", downsample,
                  disparity, error[0], error[1]);
      EXPECT_LT(error[1], 0.04) << downsample << " " << disparity;
      EXPECT_LT(error[1], error[0]) << downsample << " " << disparity;
    }
  }
}

// A camera tilted towards a ground plane sees the disparity grow linearly down the image;
// the points must lie on that plane.
TEST(DenseStereoTest, TiltedPlanePointsLieOnThePlane) {
  const cv::Mat left = Texture();
  // Disparity d(v) = a + b (v - cy) is the plane n . p = c with n = (0, b, a) / |.|
  // (camera frame), since 1/z = d / (fx B) and (v - cy) / fy = y / z.
  const double a = 16.0, b = 0.03;
  const cv::Mat right = RightImage(left, [&](int v) { return a + b * (v - kCamera.cy); });
  const DenseStereo stereo(Config(2, 0.0), kCamera);
  const DenseStereoResult result = stereo.Compute(left, right);
  ASSERT_GT(result.cloud_rect0.size(), 20000u);
  const double fb = kCamera.fx * kCamera.baseline_m;
  int on_plane = 0;
  for (const Eigen::Vector3f& p : result.cloud_rect0) {
    // Expected disparity from the point's own y/z, against the one its depth implies.
    const double d_expected = a + b * kCamera.fy * p.y() / p.z();
    on_plane += std::abs(fb / p.z() - d_expected) < 1.0;  // half a matching pixel
  }
  EXPECT_GT(on_plane, 0.95 * result.cloud_rect0.size());
}

TEST(DenseStereoTest, RangeLimitsAndVoxelsThinTheCloud) {
  const cv::Mat left = Texture();
  const cv::Mat right = RightImage(left, [](int) { return 20.0; });  // depth 2.475 m
  DenseStereoConfig config = Config(2, 0.0);
  config.max_range_m = 2.0;
  EXPECT_TRUE(DenseStereo(config, kCamera).Compute(left, right).cloud_rect0.empty());
  config.max_range_m = 20.0;
  config.min_range_m = 3.0;
  EXPECT_TRUE(DenseStereo(config, kCamera).Compute(left, right).cloud_rect0.empty());
  config.min_range_m = 0.3;
  const size_t all = DenseStereo(config, kCamera).Compute(left, right).cloud_rect0.size();
  config.pixel_stride = 2;
  const DenseStereoResult strided = DenseStereo(config, kCamera).Compute(left, right);
  EXPECT_NEAR(strided.cloud_rect0.size(), all / 4.0, all * 0.02);
  config.pixel_stride = 1;
  config.voxel_size_m = 0.1;
  const DenseStereoResult voxels = DenseStereo(config, kCamera).Compute(left, right);
  // The view at 2.475 m spans about 4.1 x 2.6 m: some 1100 voxels of 0.1 m.
  EXPECT_GT(voxels.cloud_rect0.size(), 800u);
  EXPECT_LT(voxels.cloud_rect0.size(), 1600u);
}

// A plane at 20 px of disparity whose disparity ripples by +-0.5 px with a 5 px period
// inside the image box [u0, u1) x [v0, v1) (relief finer than the refinement window),
// both images with photometric noise of 2 grey levels.
struct RipplePair {
  cv::Mat left, right;
  int u0, u1, v0, v1;
  // Whether the point's pixel lies in the box grown by `margin` pixels.
  bool InRipple(const Eigen::Vector3f& p, int margin = 0) const {
    const double u = kCamera.fx * p.x() / p.z() + kCamera.cx;
    const double v = kCamera.fy * p.y() / p.z() + kCamera.cy;
    return u >= u0 - margin && u < u1 + margin && v >= v0 - margin && v < v1 + margin;
  }
};

RipplePair Ripple(int u0, int u1, int v0, int v1) {
  RipplePair pair{Texture(), cv::Mat(), u0, u1, v0, v1};
  cv::Mat map_x(pair.left.size(), CV_32F), map_y(pair.left.size(), CV_32F);
  for (int v = 0; v < pair.left.rows; ++v) {
    for (int u = 0; u < pair.left.cols; ++u) {
      const bool ripple = u >= u0 && u < u1 && v >= v0 && v < v1;
      const double d = 20.0 + (ripple ? 0.5 * std::sin(1.2566 * u) * std::sin(1.2566 * v) : 0.0);
      map_x.at<float>(v, u) = static_cast<float>(u + d);
      map_y.at<float>(v, u) = static_cast<float>(v);
    }
  }
  cv::remap(pair.left, pair.right, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REFLECT);
  cv::RNG rng(3);
  for (cv::Mat* image : {&pair.left, &pair.right}) {
    cv::Mat noise(image->size(), CV_16S);
    rng.fill(noise, cv::RNG::NORMAL, 0, 2);
    cv::Mat noisy;
    cv::add(*image, noise, noisy, cv::noArray(), CV_8U);
    *image = noisy;
  }
  return pair;
}

// Points inside the ripple, and farther from it than the gate's reach (its neighbourhood
// of 6 samples, 36 px, plus half a window).
std::pair<int, int> Split(const RipplePair& pair, const PointCloud& cloud) {
  int inside = 0, far = 0;
  for (const Eigen::Vector3f& p : cloud) {
    inside += pair.InRipple(p);
    far += !pair.InRipple(p, 50);
  }
  return {inside, far};
}

TEST(DenseStereoTest, ResidualGateDropsReliefFinerThanTheWindow) {
  const RipplePair pair = Ripple(200, 400, 100, 300);
  DenseStereoConfig config = GroundStereoDefaults();
  ASSERT_GT(config.max_residual_ratio, 0.0);
  const DenseStereoResult gated = DenseStereo(config, kCamera).Compute(pair.left, pair.right);
  config.max_residual_ratio = 0.0;
  const DenseStereoResult all = DenseStereo(config, kCamera).Compute(pair.left, pair.right);
  EXPECT_EQ(all.num_points_gated, -1);
  const auto [all_in, all_far] = Split(pair, all.cloud_rect0);
  const auto [gated_in, gated_far] = Split(pair, gated.cloud_rect0);
  ASSERT_GT(all_in, 500);
  EXPECT_LT(gated_in, 0.1 * all_in);     // the ripple is gone
  EXPECT_GT(gated_far, 0.99 * all_far);  // the flat plane away from it stays
  EXPECT_EQ(gated.num_points_gated,
            static_cast<int>(all.cloud_rect0.size() - gated.cloud_rect0.size()));
  EXPECT_EQ(gated.gated_rect0.size(), static_cast<size_t>(gated.num_points_gated));
  EXPECT_GT(Split(pair, gated.gated_rect0).first, 0.9 * all_in);  // the dropped ripple
  EXPECT_EQ(gated.num_points_in_range, all.num_points_in_range);
}

TEST(DenseStereoTest, ResidualGateNeedsMostWindowsToFit) {
  // The ripple covers most of the image: the first quartile is no noise floor.
  const RipplePair pair = Ripple(0, kWidth, 0, 300);
  const DenseStereoResult result =
      DenseStereo(GroundStereoDefaults(), kCamera).Compute(pair.left, pair.right);
  EXPECT_EQ(result.num_points_gated, -1);
  EXPECT_EQ(result.cloud_rect0.size(), static_cast<size_t>(result.num_points_in_range));
}

TEST(DenseStereoTest, RejectsUnusableImages) {
  const DenseStereo stereo(Config(2, 0.05), kCamera);
  const cv::Mat gray(kHeight, kWidth, CV_8U, cv::Scalar(0));
  EXPECT_THROW(stereo.Compute(cv::Mat(), gray), core::InputError);
  EXPECT_THROW(stereo.Compute(gray, cv::Mat(kHeight, kWidth, CV_8UC3)), core::InputError);
  EXPECT_THROW(stereo.Compute(gray, cv::Mat(kHeight, kWidth - 2, CV_8U)), core::InputError);
  // A textureless pair is valid input without matches.
  EXPECT_TRUE(stereo.Compute(gray, gray).cloud_rect0.empty());
  EXPECT_THROW(DenseStereo(Config(2, 0.05), {450.0, 450.0, 375.5, 239.5, 0.0}), core::InputError);
}

TEST(DenseStereoTest, ConfigValidationNamesTheKey) {
  DenseStereoConfig config;
  config.num_disparities = 40;
  try {
    config.Validate();
    FAIL() << "expected a ConfigValueError";
  } catch (const core::ConfigValueError& e) {
    EXPECT_EQ(e.key(), "num_disparities");
  }
  config = DenseStereoConfig();
  config.method = StereoMethod::kBlockMatching;
  config.block_size = 3;
  EXPECT_THROW(config.Validate(), core::ConfigValueError);
  config = DenseStereoConfig();
  config.max_range_m = config.min_range_m;
  EXPECT_THROW(config.Validate(), core::ConfigValueError);
  config = DenseStereoConfig();
  config.max_residual_ratio = 1.4;  // the gate needs the refinement's residuals
  EXPECT_THROW(config.Validate(), core::ConfigValueError);
  config.refine_half_px = 11;
  EXPECT_THROW(config.Validate(), core::ConfigValueError);
}

}  // namespace
}  // namespace perch::mapping
