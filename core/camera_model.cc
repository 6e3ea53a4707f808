#include "core/camera_model.h"

#include <Eigen/LU>
#include <algorithm>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"

namespace perch::core {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr int kMaxUndistortIterations = 50;
// Newton stops when |D(xn) - xd| is below this (normalized units, ~1e-9 px).
constexpr double kUndistortTolerance = 1e-12;
// Spacing of the border pixels the constructor checks for invertibility.
constexpr int kBorderCheckStepPx = 4;

// Smallest s = r^2 > 0 where d/dr [r (1 + k1 r^2 + k2 r^4)] = 1 + 3 k1 s + 5 k2 s^2 vanishes.
double RadialTangentialMaxR2(double k1, double k2) {
  const double a = 5.0 * k2;
  const double b = 3.0 * k1;
  if (a == 0.0) return b < 0.0 ? -1.0 / b : kInfinity;
  const double discriminant = b * b - 4.0 * a;
  if (discriminant < 0.0) return kInfinity;  // never zero, and positive at s = 0
  const double sqrt_d = std::sqrt(discriminant);
  double best = kInfinity;
  for (const double s : {(-b - sqrt_d) / (2.0 * a), (-b + sqrt_d) / (2.0 * a)}) {
    if (s > 0.0 && s < best) best = s;
  }
  return best;
}

// First theta in (0, pi/2) where d(theta_d)/d(theta) vanishes, as r^2 = tan^2(theta).
double EquidistantMaxR2(const double* k) {
  const auto slope = [k](double theta) {
    const double t2 = theta * theta;
    return 1.0 + t2 * (3.0 * k[0] + t2 * (5.0 * k[1] + t2 * (7.0 * k[2] + t2 * 9.0 * k[3])));
  };
  constexpr int kSteps = 2000;
  constexpr double kHalfPi = 1.57079632679489661923;
  const double step = kHalfPi / kSteps;
  for (int i = 1; i < kSteps; ++i) {
    double hi = i * step;
    if (slope(hi) > 0.0) continue;
    double lo = hi - step;
    for (int j = 0; j < 60; ++j) {
      const double mid = 0.5 * (lo + hi);
      (slope(mid) > 0.0 ? lo : hi) = mid;
    }
    const double tan_theta = std::tan(lo);
    return tan_theta * tan_theta;
  }
  return kInfinity;  // Z > 0 already bounds theta below pi/2
}

std::string Prefix(const CameraCalibration& calibration) {
  return (calibration.name.empty() ? std::string("camera") : calibration.name) + ": ";
}

}  // namespace

CameraModel::CameraModel(const CameraCalibration& calibration)
    : width_(calibration.width), height_(calibration.height), model_(calibration.distortion_model) {
  const std::string prefix = Prefix(calibration);
  if (width_ <= 0 || height_ <= 0) {
    throw InputError(prefix + "image size must be positive, got " + std::to_string(width_) + "x" +
                     std::to_string(height_));
  }
  if (!(calibration.fx > 0.0 && calibration.fy > 0.0 && std::isfinite(calibration.fx) &&
        std::isfinite(calibration.fy) && std::isfinite(calibration.cx) &&
        std::isfinite(calibration.cy))) {
    throw InputError(prefix + "focal lengths must be positive and finite");
  }
  const std::vector<double>& coeffs = calibration.distortion;
  if (model_ == DistortionModel::kNone) {
    // Four zeros are how EuRoC files spell "no distortion".
    const bool zeros = std::all_of(coeffs.begin(), coeffs.end(), [](double c) { return c == 0.0; });
    if (!(coeffs.empty() || (coeffs.size() == 4 && zeros))) {
      throw InputError(prefix + "distortion model none takes no coefficients (or 4 zeros)");
    }
  } else if (coeffs.size() != 4) {
    throw InputError(prefix + "expected 4 distortion coefficients, got " +
                     std::to_string(coeffs.size()));
  }
  intrinsics_ = {
      calibration.fx, calibration.fy, calibration.cx, calibration.cy, 0.0, 0.0, 0.0, 0.0};
  for (size_t i = 0; i < coeffs.size(); ++i) {
    if (!std::isfinite(coeffs[i])) {
      throw InputError(prefix + "distortion coefficient " + std::to_string(i) + " is not finite");
    }
    intrinsics_[4 + i] = coeffs[i];
  }
  switch (model_) {
    case DistortionModel::kNone:
      max_r2_ = kInfinity;
      break;
    case DistortionModel::kRadialTangential:
      max_r2_ = RadialTangentialMaxR2(intrinsics_[4], intrinsics_[5]);
      break;
    case DistortionModel::kEquidistant:
      max_r2_ = EquidistantMaxR2(&intrinsics_[4]);
      break;
  }

  // The radially farthest pixels are on the border, so if they invert, the image does; this
  // rejects calibrations whose distortion folds over inside the image.
  const auto check = [&](int u, int v) {
    Eigen::Vector3d bearing;
    if (!Unproject(Eigen::Vector2d(u, v), &bearing)) {
      std::ostringstream message;
      message << prefix << "distortion cannot be inverted at pixel (" << u << ", " << v
              << ") of the " << width_ << "x" << height_ << " image";
      throw InputError(message.str());
    }
  };
  for (int u = 0; u < width_; u += kBorderCheckStepPx) {
    check(u, 0);
    check(u, height_ - 1);
  }
  for (int v = 0; v < height_; v += kBorderCheckStepPx) {
    check(0, v);
    check(width_ - 1, v);
  }
  check(width_ - 1, height_ - 1);
}

bool CameraModel::Project(const Eigen::Vector3d& p_cam, Eigen::Vector2d* uv,
                          Eigen::Matrix<double, 2, 3>* d_uv_d_p) const {
  if (p_cam.z() <= kMinProjectionDepthM) return false;
  const double z_inv = 1.0 / p_cam.z();
  const double xn[2] = {p_cam.x() * z_inv, p_cam.y() * z_inv};
  double xd[2];
  Eigen::Matrix<double, 2, 2, Eigen::RowMajor> d_xd_d_xn;
  if (!DistortNormalized(model_, &intrinsics_[4], max_r2_, xn, xd,
                         d_uv_d_p != nullptr ? d_xd_d_xn.data() : nullptr)) {
    return false;
  }
  *uv = Eigen::Vector2d(fx() * xd[0] + cx(), fy() * xd[1] + cy());
  if (d_uv_d_p != nullptr) {
    Eigen::Matrix<double, 2, 3> d_xn_d_p;
    d_xn_d_p << z_inv, 0.0, -xn[0] * z_inv, 0.0, z_inv, -xn[1] * z_inv;
    *d_uv_d_p = Eigen::Vector2d(fx(), fy()).asDiagonal() * d_xd_d_xn * d_xn_d_p;
  }
  return true;
}

bool CameraModel::UndistortNormalized(const Eigen::Vector2d& xd, Eigen::Vector2d* xn) const {
  Eigen::Vector2d x = xd;
  Eigen::Vector2d f;
  Eigen::Matrix<double, 2, 2, Eigen::RowMajor> jacobian;
  if (!DistortNormalized(model_, &intrinsics_[4], max_r2_, x.data(), f.data(), jacobian.data())) {
    return false;
  }
  for (int iteration = 0; iteration < kMaxUndistortIterations; ++iteration) {
    const double error = (f - xd).norm();
    if (error < kUndistortTolerance) {
      *xn = x;
      return true;
    }
    if (!(std::abs(jacobian.determinant()) > 1e-12)) return false;
    const Eigen::Vector2d step = jacobian.inverse() * (f - xd);
    // Halve the step until it stays in the domain and reduces the error, so the iteration
    // cannot jump across the fold where the distortion stops being monotonic.
    bool improved = false;
    for (double scale = 1.0; scale > 1e-6 && !improved; scale *= 0.5) {
      const Eigen::Vector2d candidate = x - scale * step;
      Eigen::Vector2d f_candidate;
      Eigen::Matrix<double, 2, 2, Eigen::RowMajor> jacobian_candidate;
      if (DistortNormalized(model_, &intrinsics_[4], max_r2_, candidate.data(), f_candidate.data(),
                            jacobian_candidate.data()) &&
          (f_candidate - xd).norm() < error) {
        x = candidate;
        f = f_candidate;
        jacobian = jacobian_candidate;
        improved = true;
      }
    }
    if (!improved) return false;
  }
  return false;
}

bool CameraModel::PixelToNormalized(const Eigen::Vector2d& uv, Eigen::Vector2d* xn) const {
  return UndistortNormalized(Eigen::Vector2d((uv.x() - cx()) / fx(), (uv.y() - cy()) / fy()), xn);
}

bool CameraModel::Unproject(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing) const {
  Eigen::Vector2d xn;
  if (!PixelToNormalized(uv, &xn)) return false;
  *bearing = xn.homogeneous().normalized();
  return true;
}

Eigen::Vector3d CameraModel::Unproject(const Eigen::Vector2d& uv) const {
  Eigen::Vector3d bearing;
  if (!Unproject(uv, &bearing)) {
    std::ostringstream message;
    message << "cannot unproject pixel (" << uv.x() << ", " << uv.y()
            << "): outside the invertible region of the distortion";
    throw DegenerateInputError(message.str());
  }
  return bearing;
}

bool CameraModel::Undistort(const Eigen::Vector2d& uv, Eigen::Vector2d* uv_ideal) const {
  Eigen::Vector2d xn;
  if (!PixelToNormalized(uv, &xn)) return false;
  *uv_ideal = Eigen::Vector2d(fx() * xn.x() + cx(), fy() * xn.y() + cy());
  return true;
}

Eigen::Vector2d CameraModel::Undistort(const Eigen::Vector2d& uv) const {
  Eigen::Vector2d uv_ideal;
  if (!Undistort(uv, &uv_ideal)) {
    std::ostringstream message;
    message << "cannot undistort pixel (" << uv.x() << ", " << uv.y()
            << "): outside the invertible region of the distortion";
    throw DegenerateInputError(message.str());
  }
  return uv_ideal;
}

bool CameraModel::IsInImage(const Eigen::Vector2d& uv, double border_px) const {
  return uv.x() >= border_px && uv.y() >= border_px && uv.x() <= width_ - 1 - border_px &&
         uv.y() <= height_ - 1 - border_px;
}

Eigen::Matrix3d CameraModel::K() const {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  K(0, 0) = fx();
  K(1, 1) = fy();
  K(0, 2) = cx();
  K(1, 2) = cy();
  return K;
}

}  // namespace perch::core
