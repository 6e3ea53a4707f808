#pragma once
// Pinhole camera with the lens distortions of core/calibration.h, in OpenCV's conventions
// (plumb bob for kRadialTangential, cv::fisheye for kEquidistant), so pixels agree with
// cv::projectPoints and the remap maps of core/stereo_rectifier.h.
//
// Coordinates: p_cam = (X, Y, Z) in the camera frame (z forward); normalized coordinates
// xn = (X/Z, Y/Z); distorted normalized coordinates xd = D(xn); pixels uv = (fx xd_x + cx,
// fy xd_y + cy), with pixel centres at integer coordinates.
//
// The projection math is templated on the scalar and takes its parameters as arrays, so
// Ceres autodiff (Jets) can differentiate it with respect to points, poses or intrinsics.

#include <Eigen/Core>
#include <array>
#include <cmath>

#include "core/calibration.h"

namespace perch::core {

// Intrinsics as one array: fx fy cx cy c0 c1 c2 c3 (the four distortion coefficients in
// calibration order; zeros for kNone).
constexpr int kCameraIntrinsicsSize = 8;

// Points closer to the image plane than this depth [m] do not project.
constexpr double kMinProjectionDepthM = 1e-6;

// Distortion xd = D(xn) of normalized coordinates; `coeffs` are the four coefficients (unused
// for kNone). Optionally writes the row-major 2x2 Jacobian d_xd_d_xn. Returns false when
// |xn|^2 > max_r2, the region beyond which the distortion stops being invertible (see
// CameraModel::max_r2()).
template <typename T>
bool DistortNormalized(DistortionModel model, const T* coeffs, double max_r2, const T* xn, T* xd,
                       T* d_xd_d_xn = nullptr) {
  using std::atan;
  using std::sqrt;
  const T& x = xn[0];
  const T& y = xn[1];
  const T r2 = x * x + y * y;
  if (r2 > T(max_r2)) return false;
  switch (model) {
    case DistortionModel::kNone: {
      xd[0] = x;
      xd[1] = y;
      if (d_xd_d_xn != nullptr) {
        d_xd_d_xn[0] = T(1.0);
        d_xd_d_xn[1] = T(0.0);
        d_xd_d_xn[2] = T(0.0);
        d_xd_d_xn[3] = T(1.0);
      }
      return true;
    }
    case DistortionModel::kRadialTangential: {
      const T& k1 = coeffs[0];
      const T& k2 = coeffs[1];
      const T& p1 = coeffs[2];
      const T& p2 = coeffs[3];
      const T radial = T(1.0) + r2 * (k1 + k2 * r2);
      xd[0] = x * radial + T(2.0) * p1 * x * y + p2 * (r2 + T(2.0) * x * x);
      xd[1] = y * radial + p1 * (r2 + T(2.0) * y * y) + T(2.0) * p2 * x * y;
      if (d_xd_d_xn != nullptr) {
        // d(radial)/dx = 2 x (k1 + 2 k2 r2), likewise for y.
        const T d_radial_d_r2 = k1 + T(2.0) * k2 * r2;
        d_xd_d_xn[0] = radial + T(2.0) * x * x * d_radial_d_r2 + T(2.0) * p1 * y + T(6.0) * p2 * x;
        d_xd_d_xn[1] = T(2.0) * x * y * d_radial_d_r2 + T(2.0) * p1 * x + T(2.0) * p2 * y;
        d_xd_d_xn[2] = d_xd_d_xn[1];
        d_xd_d_xn[3] = radial + T(2.0) * y * y * d_radial_d_r2 + T(6.0) * p1 * y + T(2.0) * p2 * x;
      }
      return true;
    }
    case DistortionModel::kEquidistant: {
      // theta_d = theta (1 + k1 theta^2 + ... + k4 theta^8), theta = atan(r), xd = xn theta_d / r.
      // Near the axis the scale theta_d / r -> 1; the branch avoids sqrt(0), whose Jet
      // derivative is infinite.
      if (r2 < T(1e-14)) {
        xd[0] = x;
        xd[1] = y;
        if (d_xd_d_xn != nullptr) {
          d_xd_d_xn[0] = T(1.0);
          d_xd_d_xn[1] = T(0.0);
          d_xd_d_xn[2] = T(0.0);
          d_xd_d_xn[3] = T(1.0);
        }
        return true;
      }
      const T r = sqrt(r2);
      const T theta = atan(r);
      const T t2 = theta * theta;
      const T poly =
          T(1.0) + t2 * (coeffs[0] + t2 * (coeffs[1] + t2 * (coeffs[2] + t2 * coeffs[3])));
      const T theta_d = theta * poly;
      const T scale = theta_d / r;
      xd[0] = scale * x;
      xd[1] = scale * y;
      if (d_xd_d_xn != nullptr) {
        const T d_theta_d_d_theta =
            T(1.0) +
            t2 * (T(3.0) * coeffs[0] +
                  t2 * (T(5.0) * coeffs[1] + t2 * (T(7.0) * coeffs[2] + t2 * T(9.0) * coeffs[3])));
        const T d_theta_d_r = T(1.0) / (T(1.0) + r2);
        const T d_scale_d_r = (d_theta_d_d_theta * d_theta_d_r * r - theta_d) / r2;
        // d(scale * xn)/d(xn) = scale I + (d_scale_d_r / r) xn xn^T.
        const T c = d_scale_d_r / r;
        d_xd_d_xn[0] = scale + c * x * x;
        d_xd_d_xn[1] = c * x * y;
        d_xd_d_xn[2] = d_xd_d_xn[1];
        d_xd_d_xn[3] = scale + c * y * y;
      }
      return true;
    }
  }
  return false;
}

// Pixel of a camera-frame point for `intrinsics` (kCameraIntrinsicsSize values). Returns
// false for points with Z <= kMinProjectionDepthM or outside the distortion's domain.
template <typename T>
bool ProjectWithIntrinsics(DistortionModel model, const T* intrinsics, double max_r2,
                           const T* p_cam, T* uv) {
  if (p_cam[2] <= T(kMinProjectionDepthM)) return false;
  const T xn[2] = {p_cam[0] / p_cam[2], p_cam[1] / p_cam[2]};
  T xd[2];
  if (!DistortNormalized(model, intrinsics + 4, max_r2, xn, xd)) return false;
  uv[0] = intrinsics[0] * xd[0] + intrinsics[2];
  uv[1] = intrinsics[1] * xd[1] + intrinsics[3];
  return true;
}

class CameraModel {
 public:
  // Throws InputError for an unusable calibration: non-positive size or focal length, the
  // wrong number of coefficients, or a distortion that cannot be inverted inside the image.
  explicit CameraModel(const CameraCalibration& calibration);

  // Pixel of p_cam and optionally d_uv_d_p; false when the point is behind the camera
  // (Z <= kMinProjectionDepthM) or outside the distortion's domain. The pixel may lie
  // outside the image (see IsInImage).
  bool Project(const Eigen::Vector3d& p_cam, Eigen::Vector2d* uv,
               Eigen::Matrix<double, 2, 3>* d_uv_d_p = nullptr) const;

  // Project for autodiff with these fixed intrinsics: p_cam has 3 values, uv 2.
  template <typename T>
  bool Project(const T* p_cam, T* uv) const {
    T intrinsics[kCameraIntrinsicsSize];
    for (int i = 0; i < kCameraIntrinsicsSize; ++i) intrinsics[i] = T(intrinsics_[i]);
    return ProjectWithIntrinsics(model_, intrinsics, max_r2_, p_cam, uv);
  }

  // Unit-norm bearing (Z > 0) of the ray through pixel uv. False when the undistortion does
  // not converge, which the constructor rules out for pixels inside the image.
  bool Unproject(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing) const;
  // As above for pixels known to be invertible (e.g. inside the image); throws
  // DegenerateInputError otherwise.
  Eigen::Vector3d Unproject(const Eigen::Vector2d& uv) const;

  // Distorted pixel -> pixel of an ideal pinhole camera with the same K (as
  // cv::undistortPoints with P = K). Same failure cases as Unproject.
  bool Undistort(const Eigen::Vector2d& uv, Eigen::Vector2d* uv_ideal) const;
  Eigen::Vector2d Undistort(const Eigen::Vector2d& uv) const;

  // Normalized coordinates xn with D(xn) = xd, by damped Newton iterations from xn = xd.
  bool UndistortNormalized(const Eigen::Vector2d& xd, Eigen::Vector2d* xn) const;

  // True when uv lies at least border_px inside the pixel-centre rectangle
  // [0, width - 1] x [0, height - 1].
  bool IsInImage(const Eigen::Vector2d& uv, double border_px = 0.0) const;

  int width() const { return width_; }
  int height() const { return height_; }
  double fx() const { return intrinsics_[0]; }
  double fy() const { return intrinsics_[1]; }
  double cx() const { return intrinsics_[2]; }
  double cy() const { return intrinsics_[3]; }
  Eigen::Matrix3d K() const;
  DistortionModel distortion_model() const { return model_; }
  // fx fy cx cy c0 c1 c2 c3, the layout ProjectWithIntrinsics expects.
  const std::array<double, kCameraIntrinsicsSize>& intrinsics() const { return intrinsics_; }
  // Largest |xn|^2 where the radial distortion is still monotonic (infinite if it always
  // is); beyond it two directions would share a pixel, so Project refuses them.
  double max_r2() const { return max_r2_; }

 private:
  // Pixel -> undistorted normalized coordinates.
  bool PixelToNormalized(const Eigen::Vector2d& uv, Eigen::Vector2d* xn) const;

  int width_ = 0;
  int height_ = 0;
  DistortionModel model_ = DistortionModel::kNone;
  std::array<double, kCameraIntrinsicsSize> intrinsics_{};
  double max_r2_ = 0.0;
};

}  // namespace perch::core
