#include "sim/motion_blur.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <vector>

#include "core/time.h"
#include "sim/renderer.h"

namespace perch::sim {
namespace {

core::CameraCalibration SmallCamera() {
  core::CameraCalibration c;
  c.name = "cam0";
  c.width = 200;
  c.height = 120;
  c.fx = c.fy = 120.0;
  c.cx = 99.5;
  c.cy = 59.5;
  return c;
}

Scene FlatScene() {
  SceneConfig config;
  config.terrain.size_x_m = config.terrain.size_y_m = 30.0;
  config.terrain.cell_size_m = 0.05;
  config.terrain.relief_m = 0.0;
  ObstacleConfig& o = config.obstacles;
  o.num_boxes = o.num_tables = o.num_ramps = 0;
  o.num_rock_patches = o.num_vegetation_patches = o.num_pads = 0;
  return BuildScene(config, 3);
}

// Looking straight down (cam z = -world z), image x along world x.
const core::SE3d kBodyCam(Eigen::Matrix3d(Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal()),
                          Eigen::Vector3d::Zero());

// 4 m above level ground along +x at `speed`, over the origin at t = 5 s.
FlightTrajectory Flight(double speed) {
  const Eigen::Vector3d p0(-5.0 * speed, 0, 4);
  return FlightTrajectory({{0.0, p0}, {10.0, p0 + Eigen::Vector3d(10.0 * speed, 0, 0)}},
                          {{0.0, 0.0}}, 0.5, 10.0);
}

TEST(MotionBlurTest, ExposureTimesCoverTheExposureInOnePixelSteps) {
  const Scene scene = FlatScene();
  const core::CameraModel camera(SmallCamera());
  const int64_t t_ns = 5'000'000'000;
  // No exposure, or no motion: one render.
  EXPECT_EQ(ExposureTimes(Flight(2.0), scene.terrain, camera, kBodyCam, t_ns, 0.0, 9),
            std::vector<int64_t>{t_ns});
  EXPECT_EQ(ExposureTimes(Flight(0.0), scene.terrain, camera, kBodyCam, t_ns, 0.01, 9),
            std::vector<int64_t>{t_ns});
  // 2 m/s at 4 m: 60 px/s, 0.6 px over 10 ms (one render); 3.0 px over 50 ms: three renders,
  // 1 px apart, centred on t.
  EXPECT_EQ(ExposureTimes(Flight(2.0), scene.terrain, camera, kBodyCam, t_ns, 0.01, 9).size(), 1u);
  const std::vector<int64_t> times =
      ExposureTimes(Flight(2.0), scene.terrain, camera, kBodyCam, t_ns, 0.049, 9);
  ASSERT_EQ(times.size(), 3u);
  EXPECT_EQ(times[1], t_ns);
  EXPECT_EQ(times[2] - times[1], std::llround(0.049e9 / 3.0));
  EXPECT_EQ(times[1] - times[0], times[2] - times[1]);
  // Faster: more renders, but never more than the cap.
  EXPECT_EQ(ExposureTimes(Flight(8.0), scene.terrain, camera, kBodyCam, t_ns, 0.049, 9).size(), 9u);
  EXPECT_EQ(ExposureTimes(Flight(8.0), scene.terrain, camera, kBodyCam, t_ns, 0.049, 5).size(), 5u);
}

TEST(MotionBlurTest, RenderExposureOfOnePoseIsRender) {
  const Scene scene = FlatScene();
  const Renderer renderer(scene, SmallCamera());
  RenderOptions options;
  options.noise_sigma_gray = 2.0;
  options.noise_seed = 5;
  const core::SE3d pose(kBodyCam.quaternion(), Eigen::Vector3d(1, 2, 4));
  cv::Mat sharp, exposed, sharp_depth, exposed_depth;
  renderer.Render(pose, options, &sharp, &sharp_depth);
  renderer.RenderExposure({pose}, options, &exposed, &exposed_depth);
  EXPECT_EQ(cv::norm(sharp, exposed, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(sharp_depth, exposed_depth, cv::NORM_INF), 0.0);
  // Three equal poses average to the same image but for rounding of the mean.
  renderer.RenderExposure({pose, pose, pose}, options, &exposed, &exposed_depth);
  EXPECT_LE(cv::norm(sharp, exposed, cv::NORM_INF), 1.0);
  EXPECT_EQ(cv::norm(sharp_depth, exposed_depth, cv::NORM_INF), 0.0);
}

TEST(MotionBlurTest, BlurSmoothsAlongTheMotionOnly) {
  const Scene scene = FlatScene();
  const Renderer renderer(scene, SmallCamera());
  const FlightTrajectory flight = Flight(8.0);  // 240 px/s
  const int64_t t_ns = 5'000'000'000;
  std::vector<core::SE3d> poses;
  for (const int64_t t : ExposureTimes(flight, scene.terrain, core::CameraModel(SmallCamera()),
                                       kBodyCam, t_ns, 0.03, 9)) {
    poses.push_back(flight.At(t).T_world_body() * kBodyCam);
  }
  ASSERT_EQ(poses.size(), 9u);  // 7.2 px: rounded up to the next odd count
  cv::Mat sharp, blurred;
  renderer.Render(poses[4], RenderOptions(), &sharp);
  renderer.RenderExposure(poses, RenderOptions(), &blurred);
  // The motion is along image x: the blur takes the detail out along it (measured: 39 % left),
  // much less across it (80 % left; averaging along x also mixes the y gradients).
  const auto detail = [](const cv::Mat& image, int dx, int dy) {
    cv::Mat gradient;
    cv::Sobel(image, gradient, CV_32F, dx, dy);
    return cv::norm(gradient, cv::NORM_L1);
  };
  const double along = detail(blurred, 1, 0) / detail(sharp, 1, 0);
  const double across = detail(blurred, 0, 1) / detail(sharp, 0, 1);
  EXPECT_LT(along, 0.5);
  EXPECT_LT(along, 0.6 * across);
}

}  // namespace
}  // namespace perch::sim
