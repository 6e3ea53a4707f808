#pragma once
// Stereo rectification of a calibrated rig with OpenCV (cv::stereoRectify, or
// cv::fisheye::stereoRectify for equidistant lenses) and the remap maps that apply it.
//
// Frames: rect0 and rect1 are cam0 and cam1 rotated (p_rect0 = R_rect0_cam0 * p_cam0) so
// that their axes are parallel and x runs along the baseline; rect1 is rect0 moved by
// baseline_m along +x (p_rect1 = p_rect0 - (baseline_m, 0, 0)). Both rectified images are
// ideal pinhole images with the same K and the same size as the raw ones, so a point at
// depth z in rect0 has the same row in both and disparity u0 - u1 = fx * baseline_m / z.
// The focal length keeps only valid pixels (OpenCV alpha = 0, fisheye balance = 0).

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "core/calibration.h"
#include "core/se3.h"

namespace perch::core {

class StereoRectifier {
 public:
  // Throws InputError for unusable calibrations (see CameraModel, plus different image
  // sizes or an equidistant camera paired with a non-equidistant one) and
  // DegenerateInputError for rigs that are not left-right (cam1 must be to the right of
  // cam0, along the image rows).
  explicit StereoRectifier(const StereoRigCalibration& rig);

  // Raw images (any type cv::remap takes, of the calibrated size) -> rectified images of
  // the same size and type; pixels without a source are 0. Outputs must not alias inputs.
  // Throws InputError for images of the wrong size.
  void Rectify(const cv::Mat& left, const cv::Mat& right, cv::Mat* left_rect,
               cv::Mat* right_rect) const;

  int width() const { return size_.width; }
  int height() const { return size_.height; }
  // Rectified projection matrices: P0 = K [I | 0] maps rect0 points to left pixels,
  // P1 = K [I | (-fx * baseline_m, 0, 0)] maps rect0 points to right pixels.
  const Eigen::Matrix<double, 3, 4>& P0() const { return P0_; }
  const Eigen::Matrix<double, 3, 4>& P1() const { return P1_; }
  Eigen::Matrix3d K() const { return P0_.leftCols<3>(); }
  double fx() const { return P0_(0, 0); }
  double fy() const { return P0_(1, 1); }
  double cx() const { return P0_(0, 2); }
  double cy() const { return P0_(1, 2); }
  double baseline_m() const { return baseline_m_; }
  // OpenCV's R1 and R2.
  const Eigen::Matrix3d& R_rect0_cam0() const { return R_rect0_cam0_; }
  const Eigen::Matrix3d& R_rect1_cam1() const { return R_rect1_cam1_; }
  SE3d T_cam0_rect0() const { return SE3d(R_rect0_cam0_.transpose(), Eigen::Vector3d::Zero()); }
  SE3d T_cam1_rect1() const { return SE3d(R_rect1_cam1_.transpose(), Eigen::Vector3d::Zero()); }

  // The rectified cameras as distortion-free calibrations ("<name>_rect"), with
  // T_body_cam = T_body_rect, for models of the rectified images.
  const CameraCalibration& rectified_left() const { return rectified_left_; }
  const CameraCalibration& rectified_right() const { return rectified_right_; }

 private:
  cv::Size size_;
  Eigen::Matrix<double, 3, 4> P0_;
  Eigen::Matrix<double, 3, 4> P1_;
  Eigen::Matrix3d R_rect0_cam0_;
  Eigen::Matrix3d R_rect1_cam1_;
  double baseline_m_ = 0.0;
  CameraCalibration rectified_left_;
  CameraCalibration rectified_right_;
  // cv::remap maps (CV_16SC2 coordinates + CV_16UC1 interpolation table) per camera.
  cv::Mat left_map_xy_, left_map_table_;
  cv::Mat right_map_xy_, right_map_table_;
};

}  // namespace perch::core
