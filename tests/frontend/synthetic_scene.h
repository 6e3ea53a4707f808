#pragma once
// Synthetic rectified stereo images for the frontend tests: a textured ground plane z = 0
// (world frame, z up) seen by ideal pinhole cameras, rendered exactly by the plane's
// homography (cv::warpPerspective), so depths and motions are known.

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/se3.h"
#include "frontend/visual/stereo_camera.h"

namespace perch::frontend::test {

// Multi-scale random texture (octaves of smooth noise) with random sharp-edged rectangles,
// so that it has both FAST corners and smooth gradients at every scale.
inline cv::Mat MakeTexture(int size, uint32_t seed) {
  cv::RNG rng(seed);
  cv::Mat sum = cv::Mat::zeros(size, size, CV_32F);
  for (int cell = 4; cell <= 128; cell *= 2) {
    cv::Mat noise(size / cell + 2, size / cell + 2, CV_32F);
    rng.fill(noise, cv::RNG::UNIFORM, 0.0f, 1.0f);
    cv::Mat up;
    cv::resize(noise, up, cv::Size(size, size), 0, 0, cv::INTER_LINEAR);
    sum += up * std::sqrt(static_cast<float>(cell));
  }
  cv::Mat texture;
  cv::normalize(sum, sum, 30, 220, cv::NORM_MINMAX);
  sum.convertTo(texture, CV_8U);
  for (int i = 0; i < size * size / 2000; ++i) {
    const cv::Rect box(rng.uniform(0, size), rng.uniform(0, size), rng.uniform(4, 40),
                       rng.uniform(4, 40));
    cv::rectangle(texture, box, cv::Scalar(rng.uniform(0, 256)), cv::FILLED);
  }
  cv::GaussianBlur(texture, texture, cv::Size(3, 3), 0.7);
  return texture;
}

// One texture per test binary (MakeTexture takes a while on a loaded machine).
inline const cv::Mat& SharedTexture() {
  static const cv::Mat texture = MakeTexture(1024, 7);
  return texture;
}

// The camera of the tests: EuRoC-like intrinsics, 11 cm baseline, body = camera.
inline StereoCamera TestCamera(int width = 752, int height = 480) {
  const double scale = width / 752.0;
  return StereoCamera(width, height, 450.0 * scale, 450.0 * scale, 0.5 * (width - 1),
                      0.5 * (height - 1), 0.11, core::SE3d());
}

// A camera at `height_m` above the plane looking straight down, image x along world x.
inline core::SE3d LookDown(double x_m, double y_m, double height_m) {
  Eigen::Matrix3d R_world_cam;
  R_world_cam << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  return core::SE3d(R_world_cam, Eigen::Vector3d(x_m, y_m, height_m));
}

class TexturedPlane {
 public:
  // The texture is centred on the world origin, `m_per_px` metres per texture pixel.
  TexturedPlane(cv::Mat texture, double m_per_px) : texture_(std::move(texture)), m_(m_per_px) {}

  // Image of the camera with pose T_world_cam, offset by `x_shift_m` along its own x axis
  // (the right camera of a rectified pair has x_shift_m = baseline).
  cv::Mat Render(const StereoCamera& camera, const core::SE3d& T_world_cam,
                 double x_shift_m = 0.0) const {
    const core::SE3d T_cam_world =
        core::SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-x_shift_m, 0, 0)) *
        T_world_cam.inverse();
    Eigen::Matrix3d K;
    K << camera.fx(), 0, camera.cx(), 0, camera.fy(), camera.cy(), 0, 0, 1;
    const Eigen::Matrix3d R = T_cam_world.rotationMatrix();
    Eigen::Matrix3d plane_to_cam;
    plane_to_cam << R.col(0), R.col(1), T_cam_world.translation();
    const double half = 0.5 * (texture_.cols - 1) * m_;
    Eigen::Matrix3d texture_to_plane;
    texture_to_plane << m_, 0, -half, 0, m_, -half, 0, 0, 1;
    const Eigen::Matrix3d H = K * plane_to_cam * texture_to_plane;
    cv::Mat H_cv(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) H_cv.at<double>(r, c) = H(r, c);
    }
    cv::Mat image;
    cv::warpPerspective(texture_, image, H_cv, cv::Size(camera.width(), camera.height()),
                        cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
    return image;
  }

  // Camera-frame point where the ray through uv meets the plane.
  static Eigen::Vector3d PointOnPlane(const StereoCamera& camera, const core::SE3d& T_world_cam,
                                      const Eigen::Vector2d& uv) {
    const Eigen::Vector3d ray_world = T_world_cam.rotationMatrix() * camera.Bearing(uv);
    const double s = -T_world_cam.translation().z() / ray_world.z();
    return s * camera.Bearing(uv);
  }

 private:
  cv::Mat texture_;
  double m_;
};

}  // namespace perch::frontend::test
