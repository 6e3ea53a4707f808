// Exactness of the renderer's shortcuts: level surfaces (box tops, flat ground) are where
// the traversal's height bounds coincide with the surface (the bottom and top of the scene's
// height range and every pyramid node over a box top have zero thickness there, and a ray
// reaches them exactly at a bound); a renderer that rounds such an interval away shows holes
// (background stripes) in box tops. And the packet width must not change the image.

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/camera_model.h"
#include "sim/renderer.h"

namespace perch::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Half of perch simulate's default camera, so the test is quick.
core::CameraCalibration SmallPinhole() {
  core::CameraCalibration c;
  c.width = 376;
  c.height = 240;
  c.fx = 229.0;
  c.fy = 229.0;
  c.cx = 187.5;
  c.cy = 119.5;
  return c;
}

// Whether (x, y) lies at least `margin` inside the obstacle's rectangle (negative margin:
// within -margin outside it).
bool InsideFootprint(const Obstacle& o, double x, double y, double margin) {
  const double c = std::cos(o.yaw_rad), s = std::sin(o.yaw_rad);
  const double lx = c * (x - o.x_m) + s * (y - o.y_m);
  const double ly = -s * (x - o.x_m) + c * (y - o.y_m);
  return std::abs(lx) <= 0.5 * o.length_m - margin && std::abs(ly) <= 0.5 * o.width_m - margin;
}

// Two boxes (one rotated) on exactly flat ground: the taller top is the top of the scene's
// height range, the ground its bottom. Cameras look straight down with rotations that are
// exact in floating point (rays along grid lines) and also tilted, from several heights and
// sub-cell offsets. Every pixel whose ray meets a box top well inside its rectangle, or the
// open ground well away from the boxes, must show that surface at its exact depth.
TEST(RendererExactness, BoxTopsAndFlatGroundHaveNoHoles) {
  SceneConfig config;
  config.terrain.size_x_m = 12.0;
  config.terrain.size_y_m = 12.0;
  config.terrain.relief_m = 0.0;
  config.terrain.micro_relief_m = 0.0;
  config.texture.texel_size_m = 0.05;
  ObstacleConfig& o = config.obstacles;
  o.num_boxes = o.num_tables = o.num_ramps = 0;
  o.num_rock_patches = o.num_vegetation_patches = o.num_pads = 0;
  o.boxes = {0.3, -0.2, 3.0, 2.0, 0.7, 0.0, -3.0, 2.5, 2.2, 1.6, 0.5, 30.0};
  const Scene scene = BuildScene(config, 3);
  ASSERT_EQ(scene.obstacles.size(), 2u);
  ASSERT_FLOAT_EQ(scene.max_height_m, 0.7f);
  ASSERT_FLOAT_EQ(scene.min_height_m, 0.0f);
  const core::CameraCalibration calibration = SmallPinhole();
  const core::CameraModel camera(calibration);
  const Renderer renderer(scene, calibration);
  // Cell borders at these offsets: 0 and multiples of 0.02 m.
  const double cell = scene.terrain.cell_size_m();
  Eigen::Matrix3d R_nadir;  // perch simulate's cam0 with the body level, heading +x
  R_nadir << 0.0, -1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0;
  std::vector<Eigen::Matrix3d> rotations = {
      R_nadir, Eigen::Matrix3d(Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal()),
      R_nadir * Eigen::AngleAxisd(20.0 * kPi / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix()};
  int checked = 0, wrong = 0;
  for (const Eigen::Matrix3d& R_world_cam : rotations) {
    for (const double altitude : {1.5, 4.0, 9.0}) {
      for (const double offset : {0.0, 3.0 * cell, 0.37 * cell}) {
        const core::SE3d T_world_cam(R_world_cam, Eigen::Vector3d(offset, 0.5 * offset, altitude));
        cv::Mat image, depth;
        renderer.Render(T_world_cam, RenderOptions(), &image, &depth);
        for (int v = 0; v < calibration.height; ++v) {
          for (int u = 0; u < calibration.width; ++u) {
            const Eigen::Vector3d bearing = camera.Unproject(Eigen::Vector2d(u, v));
            const Eigen::Vector3d ray = R_world_cam * (bearing / bearing.z());
            const Eigen::Vector3d& p = T_world_cam.translation();
            // The first level surface along the ray: a top the ray reaches inside its box,
            // else the ground if the ray passes clear of every box.
            double expected = -1.0;
            bool clear = true;
            for (const Obstacle& box : scene.obstacles) {
              const double top = box.height_m;
              const double t_top = (top - p.z()) / ray.z();
              const Eigen::Vector3d at_top = p + t_top * ray;
              if (InsideFootprint(box, at_top.x(), at_top.y(), 2.0 * cell)) {
                if (expected < 0.0 || t_top < expected) expected = t_top;
              }
              // Clear of the box: its walls and top, widened by the wall cells, stay off the
              // ray between the top's height and the ground.
              for (double f = 0.0; f <= 1.0 && clear; f += 0.02) {
                const Eigen::Vector3d q = p + ((top * (1.0 - f) - p.z()) / ray.z()) * ray;
                clear = !InsideFootprint(box, q.x(), q.y(), -2.0 * cell);
              }
            }
            if (expected < 0.0 && clear) {
              const double t_ground = -p.z() / ray.z();
              const Eigen::Vector3d at_ground = p + t_ground * ray;
              if (!scene.terrain.Contains(at_ground.x(), at_ground.y())) continue;
              expected = t_ground;
            }
            if (expected < 0.0) continue;
            ++checked;
            const double rendered = depth.at<float>(v, u);
            if (std::abs(rendered - expected) > 1e-5 * expected) {
              if (++wrong <= 5) {
                ADD_FAILURE() << "pixel (" << u << ", " << v << ") at altitude " << altitude
                              << ", offset " << offset << ": depth " << rendered << ", expected "
                              << expected;
              }
            }
          }
        }
      }
    }
  }
  EXPECT_GT(checked, 500000);
  EXPECT_EQ(wrong, 0);
}

// Four-lane and eight-lane packets (the latter where the CPU has AVX2) trace each pixel
// with the same operations from the same guess, over relief, obstacles and the terrain's
// edge, with distortion and noise.
TEST(RendererExactness, PacketWidthDoesNotChangeTheImage) {
  SceneConfig config;
  config.terrain.size_x_m = 16.0;
  config.terrain.size_y_m = 16.0;
  config.obstacles.keep_clear_radius_m = 0.0;
  config.obstacles.num_boxes = 3;
  config.obstacles.num_rock_patches = 2;
  const Scene scene = BuildScene(config, 4);
  core::CameraCalibration calibration = SmallPinhole();
  calibration.distortion_model = core::DistortionModel::kRadialTangential;
  calibration.distortion = {-0.28, 0.07, 0.0002, 0.00002};
  const Renderer four(scene, calibration, Renderer::Lanes::kFour);
  const Renderer automatic(scene, calibration);
  RenderOptions options;
  options.noise_sigma_gray = 2.0;
  Eigen::Matrix3d R_nadir;
  R_nadir << 0.0, -1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0;
  int misses = 0;
  for (const double tilt_deg : {0.0, 35.0, 70.0}) {
    const Eigen::Matrix3d R_world_cam =
        R_nadir *
        Eigen::AngleAxisd(tilt_deg * kPi / 180.0, Eigen::Vector3d(1.0, 0.3, 0.0).normalized())
            .toRotationMatrix();
    const core::SE3d T_world_cam(R_world_cam, Eigen::Vector3d(1.3, -0.4, 5.0));
    cv::Mat image_four, depth_four, image_auto, depth_auto;
    four.Render(T_world_cam, options, &image_four, &depth_four);
    automatic.Render(T_world_cam, options, &image_auto, &depth_auto);
    EXPECT_EQ(cv::norm(image_four, image_auto, cv::NORM_INF), 0.0) << "tilt " << tilt_deg;
    EXPECT_EQ(cv::norm(depth_four, depth_auto, cv::NORM_INF), 0.0) << "tilt " << tilt_deg;
    misses += cv::countNonZero(depth_four == 0.0f);
  }
  EXPECT_GT(misses, 1000);  // the steepest view sees past the terrain's edge
}

}  // namespace
}  // namespace perch::sim
