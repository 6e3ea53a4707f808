#pragma once
// The rectified stereo rig the visual frontend works in: two ideal pinhole cameras with the
// same K, the right one baseline_m along +x of the left one (core/stereo_rectifier.h).
// "cam" is the rectified left camera (rect0); T_body_cam is T_body_rect0. A point at depth z
// has disparity u_left - u_right = fx * baseline_m / z.

#include <Eigen/Core>

#include "core/se3.h"
#include "core/stereo_rectifier.h"

namespace perch::frontend {

class StereoCamera {
 public:
  // Throws core::InputError for a non-positive size, focal length or baseline.
  StereoCamera(int width, int height, double fx, double fy, double cx, double cy, double baseline_m,
               const core::SE3d& T_body_cam);
  static StereoCamera FromRectifier(const core::StereoRectifier& rectifier);

  // Pixel of p_cam (Z must be positive) and d_uv_d_p.
  Eigen::Vector2d Project(const Eigen::Vector3d& p_cam) const {
    return Eigen::Vector2d(fx_ * p_cam.x() / p_cam.z() + cx_, fy_ * p_cam.y() / p_cam.z() + cy_);
  }
  Eigen::Matrix<double, 2, 3> ProjectJacobian(const Eigen::Vector3d& p_cam) const {
    const double z_inv = 1.0 / p_cam.z();
    Eigen::Matrix<double, 2, 3> J;
    J << fx_ * z_inv, 0.0, -fx_ * p_cam.x() * z_inv * z_inv,  //
        0.0, fy_ * z_inv, -fy_ * p_cam.y() * z_inv * z_inv;
    return J;
  }
  // Unit bearing of the ray through uv.
  Eigen::Vector3d Bearing(const Eigen::Vector2d& uv) const {
    return Eigen::Vector3d((uv.x() - cx_) / fx_, (uv.y() - cy_) / fy_, 1.0).normalized();
  }
  bool IsInImage(const Eigen::Vector2d& uv, double border_px) const {
    return uv.x() >= border_px && uv.y() >= border_px && uv.x() <= width_ - 1 - border_px &&
           uv.y() <= height_ - 1 - border_px;
  }
  // Depth z from a disparity (disparity > 0) and back.
  double DepthFromDisparity(double disparity_px) const { return fx_ * baseline_m_ / disparity_px; }
  double DisparityFromDepth(double z_m) const { return fx_ * baseline_m_ / z_m; }

  // The left-camera point of a rectified stereo match at left pixel uv, disparity > 0.
  Eigen::Vector3d Triangulate(const Eigen::Vector2d& uv, double disparity_px) const;
  // First-order covariance of Triangulate for isotropic pixel noise sigma_px on uv and
  // sigma_disparity_px on the disparity [m^2].
  Eigen::Matrix3d TriangulationCovariance(const Eigen::Vector2d& uv, double disparity_px,
                                          double sigma_px, double sigma_disparity_px) const;

  int width() const { return width_; }
  int height() const { return height_; }
  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  double baseline_m() const { return baseline_m_; }
  const core::SE3d& T_body_cam() const { return T_body_cam_; }
  const core::SE3d& T_cam_body() const { return T_cam_body_; }

 private:
  int width_;
  int height_;
  double fx_, fy_, cx_, cy_;
  double baseline_m_;
  core::SE3d T_body_cam_;
  core::SE3d T_cam_body_;
};

}  // namespace perch::frontend
