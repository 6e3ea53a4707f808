#include "sim/renderer.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <cmath>
#include <random>

#include "core/camera_model.h"

namespace perch::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

core::CameraCalibration EurocCamera(bool distorted) {
  core::CameraCalibration c;
  c.name = "cam0";
  c.width = 752;
  c.height = 480;
  c.fx = 458.654;
  c.fy = 457.296;
  c.cx = 367.215;
  c.cy = 248.375;
  if (distorted) {
    c.distortion_model = core::DistortionModel::kRadialTangential;
    c.distortion = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  }
  return c;
}

SceneConfig SmallScene(double size_m) {
  SceneConfig config;
  config.terrain.size_x_m = size_m;
  config.terrain.size_y_m = size_m;
  ObstacleConfig& o = config.obstacles;
  o.num_boxes = o.num_tables = o.num_ramps = 0;
  o.num_rock_patches = o.num_vegetation_patches = o.num_pads = 0;
  return config;
}

// Camera at p_world looking down, tilted by tilt_deg about its x axis, turned by yaw_deg.
core::SE3d DownLookingPose(const Eigen::Vector3d& p_world, double tilt_deg, double yaw_deg) {
  const Eigen::Matrix3d R_world_nadir = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw_deg * kPi / 180.0, Eigen::Vector3d::UnitZ()) *
                            R_world_nadir *
                            Eigen::AngleAxisd(tilt_deg * kPi / 180.0, Eigen::Vector3d::UnitX());
  return core::SE3d(R, p_world);
}

// Smooth texture (periods 0.6 and 0.45 m), so an image position error of a tenth of a pixel
// shows as a gray-level error while interpolation errors stay below one level.
Texture SmoothTexture(const Heightfield& terrain) {
  const double texel = 0.01;
  const int w = static_cast<int>(std::ceil((terrain.max_x_m() - terrain.origin_x_m()) / texel));
  const int h = static_cast<int>(std::ceil((terrain.max_y_m() - terrain.origin_y_m()) / texel));
  std::vector<uint8_t> base(static_cast<size_t>(w) * h);
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      const double x = terrain.origin_x_m() + (i + 0.5) * texel;
      const double y = terrain.origin_y_m() + (j + 0.5) * texel;
      base[static_cast<size_t>(j) * w + i] = static_cast<uint8_t>(std::lround(
          128.0 + 60.0 * std::sin(2.0 * kPi * x / 0.6) + 60.0 * std::cos(2.0 * kPi * y / 0.45)));
    }
  }
  return Texture(w, h, texel, terrain.origin_x_m(), terrain.origin_y_m(), std::move(base));
}

double Bilinear(const cv::Mat& image, const Eigen::Vector2d& uv) {
  const int u0 = static_cast<int>(std::floor(uv.x()));
  const int v0 = static_cast<int>(std::floor(uv.y()));
  const double fu = uv.x() - u0, fv = uv.y() - v0;
  const auto at = [&](int du, int dv) {
    return static_cast<double>(image.at<uint8_t>(v0 + dv, u0 + du));
  };
  return (1 - fv) * ((1 - fu) * at(0, 0) + fu * at(1, 0)) +
         fv * ((1 - fu) * at(0, 1) + fu * at(1, 1));
}

class RendererGeometryTest : public ::testing::TestWithParam<bool> {};

// Terrain points projected with the true pose and calibration land where the image shows
// their texture value, on relief, box tops and a ramp, with and without distortion.
TEST_P(RendererGeometryTest, ProjectedTerrainPointsShowTheirTexture) {
  const bool distorted = GetParam();
  SceneConfig config = SmallScene(16.0);
  config.terrain.relief_m = 0.5;
  config.terrain.relief_wavelength_m = 6.0;
  config.texture.texel_size_m = 0.04;
  config.obstacles.boxes = {1.0, 0.5, 1.5, 1.0, 0.6, 25.0};
  config.obstacles.ramps = {-1.5, -1.0, 2.5, 1.5, 20.0, 100.0};
  Scene scene = BuildScene(config, 5);
  scene.texture = SmoothTexture(scene.terrain);
  const core::CameraCalibration calibration = EurocCamera(distorted);
  const core::CameraModel camera(calibration);
  const Renderer renderer(scene, calibration);
  const core::SE3d T_world_cam = DownLookingPose(Eigen::Vector3d(0.3, -0.2, 4.0), 15.0, 35.0);
  cv::Mat image, depth;
  renderer.Render(T_world_cam, RenderOptions(), &image, &depth);
  ASSERT_EQ(image.type(), CV_8UC1);
  ASSERT_EQ(depth.type(), CV_32FC1);

  const core::SE3d T_cam_world = T_world_cam.inverse();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> coordinate(-4.0, 4.0);
  int checked = 0;
  double sum_abs_error = 0.0;
  for (int trial = 0; trial < 4000; ++trial) {
    const double x = coordinate(rng), y = coordinate(rng);
    const Eigen::Vector3d p_cam = T_cam_world * Eigen::Vector3d(x, y, scene.terrain.Height(x, y));
    Eigen::Vector2d uv;
    if (!camera.Project(p_cam, &uv) || !camera.IsInImage(uv, 2.0)) continue;
    // Skip points hidden behind an obstacle or next to a depth edge.
    const int u = static_cast<int>(std::floor(uv.x())), v = static_cast<int>(std::floor(uv.y()));
    bool visible = true;
    for (int dv = 0; dv <= 1; ++dv) {
      for (int du = 0; du <= 1; ++du) {
        visible = visible && std::abs(depth.at<float>(v + dv, u + du) - p_cam.z()) < 0.02;
      }
    }
    if (!visible) continue;
    const double error = Bilinear(image, uv) - scene.texture.SampleLevel(x, y, 0);
    EXPECT_LT(std::abs(error), 3.0) << "at (" << x << ", " << y << "), pixel " << uv.transpose();
    sum_abs_error += std::abs(error);
    ++checked;
  }
  EXPECT_GT(checked, 1500);
  EXPECT_LT(sum_abs_error / checked, 0.8);
}

INSTANTIATE_TEST_SUITE_P(Distortion, RendererGeometryTest, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "RadTan" : "Pinhole"; });

TEST(Renderer, DepthOverFlatGroundIsThePlaneDepth) {
  SceneConfig config = SmallScene(30.0);
  config.terrain.relief_m = 0.0;
  config.terrain.micro_relief_m = 0.0;
  config.texture.texel_size_m = 0.05;
  const Scene scene = BuildScene(config, 2);
  const core::CameraCalibration calibration = EurocCamera(true);
  const core::CameraModel camera(calibration);
  const Renderer renderer(scene, calibration);
  const core::SE3d T_world_cam = DownLookingPose(Eigen::Vector3d(1.0, 2.0, 7.5), 25.0, -60.0);
  cv::Mat image, depth;
  renderer.Render(T_world_cam, RenderOptions(), &image, &depth);
  const Eigen::Matrix3d R = T_world_cam.rotationMatrix();
  double max_relative_error = 0.0;
  int missed = 0;
  for (int v = 0; v < calibration.height; ++v) {
    for (int u = 0; u < calibration.width; ++u) {
      const Eigen::Vector3d bearing = camera.Unproject(Eigen::Vector2d(u, v));
      const Eigen::Vector3d ray_cam = bearing / bearing.z();
      // The plane z = 0 is hit where p.z + t (R ray).z = 0; t is the camera-frame depth.
      const Eigen::Vector3d ray_world = R * ray_cam;
      const double expected = -T_world_cam.translation().z() / ray_world.z();
      const Eigen::Vector3d p_world = T_world_cam.translation() + expected * ray_world;
      if (!scene.terrain.Contains(p_world.x(), p_world.y())) {
        EXPECT_EQ(depth.at<float>(v, u), 0.0f);  // beyond the terrain
        ++missed;
        continue;
      }
      max_relative_error =
          std::max(max_relative_error, std::abs(depth.at<float>(v, u) - expected) / expected);
    }
  }
  EXPECT_LT(max_relative_error, 1e-5);
  EXPECT_LT(missed, calibration.width * calibration.height / 20);
}

TEST(Renderer, RaysThatMissTheTerrainGetTheBackground) {
  SceneConfig config = SmallScene(4.0);
  config.texture.texel_size_m = 0.05;
  const Scene scene = BuildScene(config, 2);
  const Renderer renderer(scene, EurocCamera(false));
  RenderOptions options;
  options.background = 7;
  cv::Mat image, depth;
  renderer.Render(DownLookingPose(Eigen::Vector3d(0.0, 0.0, 10.0), 0.0, 0.0), options, &image,
                  &depth);
  // At 10 m the view is about 16 x 10 m, so the corners see past the 4 m terrain.
  EXPECT_EQ(image.at<uint8_t>(0, 0), 7);
  EXPECT_EQ(depth.at<float>(0, 0), 0.0f);
  EXPECT_GT(depth.at<float>(240, 376), 9.0f);
}

// A texture alternating 0 / 255 every texel, seen at 10 m (about 2 texels per pixel): with
// the right mip level every pixel averages the pattern to mid-gray; point sampling would
// alias into black and white.
TEST(Renderer, MipMappingFiltersTextureFinerThanPixels) {
  SceneConfig config = SmallScene(20.0);
  config.terrain.relief_m = 0.0;
  config.terrain.micro_relief_m = 0.0;
  config.texture.texel_size_m = 0.1;
  Scene scene = BuildScene(config, 2);
  const int n = 2000;
  std::vector<uint8_t> checker(n * n);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) checker[j * n + i] = (i + j) % 2 == 0 ? 0 : 255;
  }
  scene.texture = Texture(n, n, 0.01, -10.0, -10.0, std::move(checker));
  const Renderer renderer(scene, EurocCamera(false));
  cv::Mat image;
  renderer.Render(DownLookingPose(Eigen::Vector3d(0.0, 0.0, 10.0), 10.0, 0.0), RenderOptions(),
                  &image);
  cv::Scalar mean, stddev;
  cv::meanStdDev(image, mean, stddev);
  EXPECT_NEAR(mean[0], 127.5, 2.0);
  EXPECT_LT(stddev[0], 4.0);
}

TEST(Renderer, GainAndNoiseHaveTheRequestedStatistics) {
  SceneConfig config = SmallScene(40.0);
  config.terrain.relief_m = 0.0;
  config.terrain.micro_relief_m = 0.0;
  config.texture.texel_size_m = 0.5;
  Scene scene = BuildScene(config, 2);
  scene.texture = Texture(1, 1, 40.0, -20.0, -20.0, {80});
  const Renderer renderer(scene, EurocCamera(true));
  RenderOptions options;
  options.gain = 1.5;
  options.noise_sigma_gray = 3.0;
  cv::Mat image;
  renderer.Render(DownLookingPose(Eigen::Vector3d(0.0, 0.0, 5.0), 0.0, 0.0), options, &image);
  cv::Scalar mean, stddev;
  cv::meanStdDev(image, mean, stddev);
  EXPECT_NEAR(mean[0], 120.0, 0.05);
  // Rounding to integers adds 1/12 to the variance.
  EXPECT_NEAR(stddev[0], std::sqrt(9.0 + 1.0 / 12.0), 0.05);
}

TEST(Renderer, OutputIsDeterministicAndDependsOnTheSeeds) {
  SceneConfig config = SmallScene(12.0);
  config.texture.texel_size_m = 0.02;
  config.obstacles.num_boxes = 3;
  config.obstacles.num_rock_patches = 2;
  config.obstacles.keep_clear_radius_m = 0.0;
  const Scene scene = BuildScene(config, 1);
  const Scene other_scene = BuildScene(config, 2);
  const core::SE3d T_world_cam = DownLookingPose(Eigen::Vector3d(0.5, 0.5, 6.0), 10.0, 20.0);
  RenderOptions options;
  options.noise_sigma_gray = 2.0;
  options.noise_seed = 9;
  options.frame_index = 4;
  const auto render = [&](const Scene& s, const RenderOptions& o, int threads) {
    const Renderer renderer(s, EurocCamera(true));
    const int previous_threads = cv::getNumThreads();
    cv::setNumThreads(threads);
    cv::Mat image;
    renderer.Render(T_world_cam, o, &image);
    cv::setNumThreads(previous_threads);
    return image;
  };
  const auto same = [](const cv::Mat& a, const cv::Mat& b) {
    return cv::norm(a, b, cv::NORM_INF) == 0.0;
  };
  const cv::Mat reference = render(scene, options, 2);
  EXPECT_TRUE(same(reference, render(BuildScene(config, 1), options, 2))) << "scene rebuilt";
  EXPECT_TRUE(same(reference, render(scene, options, 1))) << "thread count changed the output";
  EXPECT_FALSE(same(reference, render(other_scene, options, 2))) << "scene seed ignored";
  RenderOptions other_noise = options;
  other_noise.noise_seed = 10;
  EXPECT_FALSE(same(reference, render(scene, other_noise, 2))) << "noise seed ignored";
  RenderOptions other_frame = options;
  other_frame.frame_index = 5;
  EXPECT_FALSE(same(reference, render(scene, other_frame, 2))) << "frame index ignored";
}

// Rectified stereo (no distortion, identical intrinsics, 0.11 m baseline) over flat ground:
// cv::StereoSGBM recovers the true disparity f b / z on the procedural texture.
TEST(Renderer, StereoSgbmRecoversTheTrueDisparity) {
  SceneConfig config = SmallScene(24.0);
  config.terrain.relief_m = 0.0;
  config.terrain.micro_relief_m = 0.0;
  const Scene scene = BuildScene(config, 3);
  const core::CameraCalibration calibration = EurocCamera(false);
  const Renderer renderer(scene, calibration);
  const double baseline_m = 0.11;
  const core::SE3d T_world_left = DownLookingPose(Eigen::Vector3d(0.0, 0.0, 4.0), 20.0, 10.0);
  const core::SE3d T_world_right =
      T_world_left * core::SE3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(baseline_m, 0.0, 0.0));
  RenderOptions options;
  options.noise_sigma_gray = 1.0;
  cv::Mat left, right, depth;
  renderer.Render(T_world_left, options, &left, &depth);
  options.frame_index = 1;
  renderer.Render(T_world_right, options, &right);

  const cv::Ptr<cv::StereoSGBM> sgbm = cv::StereoSGBM::create(0, 32, 5, 8 * 25, 32 * 25, 1, 0, 10);
  cv::Mat disparity_fixed;
  sgbm->compute(left, right, disparity_fixed);
  int valid = 0, good = 0;
  for (int v = 0; v < left.rows; ++v) {
    for (int u = 40; u < left.cols; ++u) {
      const int16_t d = disparity_fixed.at<int16_t>(v, u);
      if (d <= 0) continue;
      const double truth = calibration.fx * baseline_m / depth.at<float>(v, u);
      ++valid;
      good += std::abs(d / 16.0 - truth) <= 1.0;
    }
  }
  EXPECT_GT(valid, 0.7 * left.rows * (left.cols - 40));
  EXPECT_GE(good, 0.95 * valid);
}

}  // namespace
}  // namespace perch::sim
