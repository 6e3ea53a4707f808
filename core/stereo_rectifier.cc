#include "core/stereo_rectifier.h"

#include <Eigen/Core>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>

#include "core/camera_model.h"
#include "core/error.h"

namespace perch::core {
namespace {

cv::Mat ToCv(const Eigen::MatrixXd& m) {
  cv::Mat out;
  cv::eigen2cv(m, out);
  return out;
}

cv::Mat DistortionToCv(const CameraModel& camera) {
  const auto& intrinsics = camera.intrinsics();
  return (cv::Mat_<double>(4, 1) << intrinsics[4], intrinsics[5], intrinsics[6], intrinsics[7]);
}

CameraCalibration RectifiedCalibration(const CameraCalibration& raw, const Eigen::Matrix3d& K,
                                       const SE3d& T_cam_rect) {
  CameraCalibration rectified;
  rectified.name = raw.name + "_rect";
  rectified.width = raw.width;
  rectified.height = raw.height;
  rectified.rate_hz = raw.rate_hz;
  rectified.fx = K(0, 0);
  rectified.fy = K(1, 1);
  rectified.cx = K(0, 2);
  rectified.cy = K(1, 2);
  rectified.T_body_cam = raw.T_body_cam * T_cam_rect;
  return rectified;
}

std::string SizeText(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

}  // namespace

StereoRectifier::StereoRectifier(const StereoRigCalibration& rig) {
  const CameraModel left(rig.left);
  const CameraModel right(rig.right);
  if (left.width() != right.width() || left.height() != right.height()) {
    throw InputError("stereo rig: " + rig.left.name + " is " +
                     SizeText(left.width(), left.height()) + " but " + rig.right.name + " is " +
                     SizeText(right.width(), right.height()));
  }
  const bool fisheye = left.distortion_model() == DistortionModel::kEquidistant;
  if (fisheye != (right.distortion_model() == DistortionModel::kEquidistant)) {
    throw InputError("stereo rig: cannot rectify an equidistant camera with a non-equidistant one");
  }
  const SE3d T_cam1_cam0 = rig.right.T_body_cam.inverse() * rig.left.T_body_cam;
  const Eigen::Vector3d p_cam0_cam1 = T_cam1_cam0.inverse().translation();
  if (!(p_cam0_cam1.x() > std::abs(p_cam0_cam1.y()))) {
    std::ostringstream message;
    message << "stereo rig: " << rig.right.name << " must sit to the right of " << rig.left.name
            << " (along +x of " << rig.left.name << "), but it is at (" << p_cam0_cam1.transpose()
            << ") m";
    throw DegenerateInputError(message.str());
  }

  size_ = cv::Size(left.width(), left.height());
  const cv::Mat K0 = ToCv(left.K());
  const cv::Mat K1 = ToCv(right.K());
  const cv::Mat D0 = DistortionToCv(left);
  const cv::Mat D1 = DistortionToCv(right);
  const cv::Mat R = ToCv(T_cam1_cam0.rotationMatrix());
  const cv::Mat t = ToCv(T_cam1_cam0.translation());
  cv::Mat R0, R1, P0, P1, Q;
  if (fisheye) {
    cv::fisheye::stereoRectify(K0, D0, K1, D1, size_, R, t, R0, R1, P0, P1, Q,
                               cv::fisheye::CALIB_ZERO_DISPARITY, size_, /*balance=*/0.0);
    cv::fisheye::initUndistortRectifyMap(K0, D0, R0, P0, size_, CV_16SC2, left_map_xy_,
                                         left_map_table_);
    cv::fisheye::initUndistortRectifyMap(K1, D1, R1, P1, size_, CV_16SC2, right_map_xy_,
                                         right_map_table_);
  } else {
    cv::stereoRectify(K0, D0, K1, D1, size_, R, t, R0, R1, P0, P1, Q, cv::CALIB_ZERO_DISPARITY,
                      /*alpha=*/0.0, size_);
    cv::initUndistortRectifyMap(K0, D0, R0, P0, size_, CV_16SC2, left_map_xy_, left_map_table_);
    cv::initUndistortRectifyMap(K1, D1, R1, P1, size_, CV_16SC2, right_map_xy_, right_map_table_);
  }
  cv::cv2eigen(R0, R_rect0_cam0_);
  cv::cv2eigen(R1, R_rect1_cam1_);
  cv::cv2eigen(P0, P0_);
  cv::cv2eigen(P1, P1_);
  baseline_m_ = -P1_(0, 3) / P1_(0, 0);

  rectified_left_ = RectifiedCalibration(rig.left, K(), T_cam0_rect0());
  rectified_right_ = RectifiedCalibration(rig.right, P1_.leftCols<3>(), T_cam1_rect1());
}

void StereoRectifier::Rectify(const cv::Mat& left, const cv::Mat& right, cv::Mat* left_rect,
                              cv::Mat* right_rect) const {
  for (const cv::Mat* image : {&left, &right}) {
    if (image->size() != size_) {
      throw InputError(std::string(image == &left ? "left" : "right") + " image is " +
                       SizeText(image->cols, image->rows) + ", the calibration expects " +
                       SizeText(size_.width, size_.height));
    }
  }
  cv::remap(left, *left_rect, left_map_xy_, left_map_table_, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
            cv::Scalar::all(0));
  cv::remap(right, *right_rect, right_map_xy_, right_map_table_, cv::INTER_LINEAR,
            cv::BORDER_CONSTANT, cv::Scalar::all(0));
}

}  // namespace perch::core
