#include "frontend/visual/stereo_camera.h"

#include <string>

#include "core/error.h"

namespace perch::frontend {

StereoCamera::StereoCamera(int width, int height, double fx, double fy, double cx, double cy,
                           double baseline_m, const core::SE3d& T_body_cam)
    : width_(width),
      height_(height),
      fx_(fx),
      fy_(fy),
      cx_(cx),
      cy_(cy),
      baseline_m_(baseline_m),
      T_body_cam_(T_body_cam),
      T_cam_body_(T_body_cam.inverse()) {
  if (width <= 0 || height <= 0 || !(fx > 0.0) || !(fy > 0.0) || !(baseline_m > 0.0)) {
    throw core::InputError(
        "stereo camera: size, focal lengths and baseline must be positive (got " +
        std::to_string(width) + "x" + std::to_string(height) + ", fx " + std::to_string(fx) +
        ", fy " + std::to_string(fy) + ", baseline " + std::to_string(baseline_m) + " m)");
  }
}

Eigen::Vector3d StereoCamera::Triangulate(const Eigen::Vector2d& uv, double disparity_px) const {
  const double z = DepthFromDisparity(disparity_px);
  return Eigen::Vector3d((uv.x() - cx_) / fx_ * z, (uv.y() - cy_) / fy_ * z, z);
}

Eigen::Matrix3d StereoCamera::TriangulationCovariance(const Eigen::Vector2d& uv,
                                                      double disparity_px, double sigma_px,
                                                      double sigma_disparity_px) const {
  const double z = DepthFromDisparity(disparity_px);
  const double dz_dd = -z / disparity_px;
  // Columns: d/du, d/dv, d/d(disparity).
  Eigen::Matrix3d J;
  J << z / fx_, 0.0, (uv.x() - cx_) / fx_ * dz_dd,  //
      0.0, z / fy_, (uv.y() - cy_) / fy_ * dz_dd,   //
      0.0, 0.0, dz_dd;
  const Eigen::Vector3d variances(sigma_px * sigma_px, sigma_px * sigma_px,
                                  sigma_disparity_px * sigma_disparity_px);
  return J * variances.asDiagonal() * J.transpose();
}

StereoCamera StereoCamera::FromRectifier(const core::StereoRectifier& rectifier) {
  return StereoCamera(rectifier.width(), rectifier.height(), rectifier.fx(), rectifier.fy(),
                      rectifier.cx(), rectifier.cy(), rectifier.baseline_m(),
                      rectifier.rectified_left().T_body_cam);
}

}  // namespace perch::frontend
