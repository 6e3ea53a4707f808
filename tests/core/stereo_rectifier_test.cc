#include "core/stereo_rectifier.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <random>
#include <vector>

#include "core/camera_model.h"
#include "core/error.h"

namespace perch::core {
namespace {

// EuRoC V1_01_easy cam0/cam1 (mav0/cam*/sensor.yaml).
StereoRigCalibration EurocRig() {
  StereoRigCalibration rig;
  CameraCalibration& left = rig.left;
  left.name = "cam0";
  left.width = 752;
  left.height = 480;
  left.rate_hz = 20.0;
  left.fx = 458.654;
  left.fy = 457.296;
  left.cx = 367.215;
  left.cy = 248.375;
  left.distortion_model = DistortionModel::kRadialTangential;
  left.distortion = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  Eigen::Matrix4d T_body_cam0;
  T_body_cam0 << 0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,
      0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768, -0.0257744366974,
      0.00375618835797, 0.999660727178, 0.00981073058949, 0.0, 0.0, 0.0, 1.0;
  left.T_body_cam = SE3d::FromMatrix(T_body_cam0);

  CameraCalibration& right = rig.right;
  right = left;
  right.name = "cam1";
  right.fx = 457.587;
  right.fy = 456.134;
  right.cx = 379.999;
  right.cy = 255.238;
  right.distortion = {-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05};
  Eigen::Matrix4d T_body_cam1;
  T_body_cam1 << 0.0125552670891, -0.999755099723, 0.0182237714554, -0.0198435579556,
      0.999598781151, 0.0130119051815, 0.0251588363115, 0.0453689425024, -0.0253898008918,
      0.0179005838253, 0.999517347078, 0.00786212447038, 0.0, 0.0, 0.0, 1.0;
  right.T_body_cam = SE3d::FromMatrix(T_body_cam1);
  return rig;
}

// The EuRoC extrinsics with equidistant lenses.
StereoRigCalibration FisheyeRig() {
  StereoRigCalibration rig = EurocRig();
  for (CameraCalibration* camera : {&rig.left, &rig.right}) {
    camera->distortion_model = DistortionModel::kEquidistant;
    camera->fx *= 0.7;
    camera->fy *= 0.7;
  }
  rig.left.distortion = {-0.01, 0.02, -0.005, 0.001};
  rig.right.distortion = {-0.012, 0.018, -0.004, 0.0008};
  return rig;
}

double RigBaseline(const StereoRigCalibration& rig) {
  return (rig.right.T_body_cam.inverse() * rig.left.T_body_cam).translation().norm();
}

cv::Mat KToCv(const CameraModel& camera) {
  return (cv::Mat_<double>(3, 3) << camera.fx(), 0.0, camera.cx(), 0.0, camera.fy(), camera.cy(),
          0.0, 0.0, 1.0);
}

cv::Mat ToCv(const Eigen::MatrixXd& m) {
  cv::Mat out(static_cast<int>(m.rows()), static_cast<int>(m.cols()), CV_64F);
  for (int r = 0; r < m.rows(); ++r) {
    for (int c = 0; c < m.cols(); ++c) out.at<double>(r, c) = m(r, c);
  }
  return out;
}

// Raw pixel -> rectified pixel with OpenCV's own point undistortion, run to convergence.
Eigen::Vector2d RectifyPoint(const CameraCalibration& calibration, const Eigen::Vector2d& uv,
                             const Eigen::Matrix3d& R, const Eigen::Matrix<double, 3, 4>& P) {
  const CameraModel camera(calibration);
  const std::vector<cv::Point2d> raw = {{uv.x(), uv.y()}};
  std::vector<cv::Point2d> rectified;
  const cv::Mat D(calibration.distortion, true);
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 500, 1e-12);
  if (calibration.distortion_model == DistortionModel::kEquidistant) {
    cv::fisheye::undistortPoints(raw, rectified, KToCv(camera), D, ToCv(R), ToCv(P), criteria);
  } else {
    cv::undistortPoints(raw, rectified, KToCv(camera), D, ToCv(R), ToCv(P), criteria);
  }
  return Eigen::Vector2d(rectified[0].x, rectified[0].y);
}

// Points seen by both raw cameras, drawn as a rectified left pixel and a depth in rect0.
std::vector<Eigen::Vector3d> PointsInRect0(const StereoRectifier& rectifier,
                                           const StereoRigCalibration& rig, int count,
                                           std::mt19937* rng) {
  const CameraModel left(rig.left);
  const CameraModel right(rig.right);
  const SE3d T_cam1_cam0 = rig.right.T_body_cam.inverse() * rig.left.T_body_cam;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Eigen::Vector3d> points;
  while (static_cast<int>(points.size()) < count) {
    const Eigen::Vector2d uv(unit(*rng) * (rectifier.width() - 1),
                             unit(*rng) * (rectifier.height() - 1));
    const double depth = 0.5 + 30.0 * unit(*rng);
    const Eigen::Vector3d p_rect0 = depth * rectifier.K().inverse() * uv.homogeneous();
    const Eigen::Vector3d p_cam0 = rectifier.T_cam0_rect0() * p_rect0;
    Eigen::Vector2d uv0, uv1;
    if (left.Project(p_cam0, &uv0) && left.IsInImage(uv0) &&
        right.Project(T_cam1_cam0 * p_cam0, &uv1) && right.IsInImage(uv1)) {
      points.push_back(p_rect0);
    }
  }
  return points;
}

void ExpectRowsAlignedAndDisparityMatchesDepth(const StereoRigCalibration& rig, int seed) {
  const StereoRectifier rectifier(rig);
  const CameraModel left(rig.left);
  const CameraModel right(rig.right);
  const SE3d T_cam1_cam0 = rig.right.T_body_cam.inverse() * rig.left.T_body_cam;
  std::mt19937 rng(seed);
  for (const Eigen::Vector3d& p_rect0 : PointsInRect0(rectifier, rig, 200, &rng)) {
    const Eigen::Vector3d p_cam0 = rectifier.T_cam0_rect0() * p_rect0;
    Eigen::Vector2d uv0, uv1;
    ASSERT_TRUE(left.Project(p_cam0, &uv0));
    ASSERT_TRUE(right.Project(T_cam1_cam0 * p_cam0, &uv1));
    const Eigen::Vector2d rect0 =
        RectifyPoint(rig.left, uv0, rectifier.R_rect0_cam0(), rectifier.P0());
    const Eigen::Vector2d rect1 =
        RectifyPoint(rig.right, uv1, rectifier.R_rect1_cam1(), rectifier.P1());
    EXPECT_NEAR(rect0.y(), rect1.y(), 0.05) << p_rect0.transpose();
    EXPECT_NEAR(rect0.x() - rect1.x(), rectifier.fx() * rectifier.baseline_m() / p_rect0.z(), 0.05)
        << p_rect0.transpose();
    // P0 and P1 project rect0 points to the same rectified pixels.
    EXPECT_LT((rect0 - (rectifier.P0() * p_rect0.homogeneous()).hnormalized()).norm(), 0.05);
    EXPECT_LT((rect1 - (rectifier.P1() * p_rect0.homogeneous()).hnormalized()).norm(), 0.05);
  }
}

TEST(StereoRectifierTest, EurocRowsAlignAndDisparityMatchesDepth) {
  ExpectRowsAlignedAndDisparityMatchesDepth(EurocRig(), 1);
}

TEST(StereoRectifierTest, FisheyeRowsAlignAndDisparityMatchesDepth) {
  ExpectRowsAlignedAndDisparityMatchesDepth(FisheyeRig(), 2);
}

TEST(StereoRectifierTest, EurocGeometry) {
  const StereoRigCalibration rig = EurocRig();
  const StereoRectifier rectifier(rig);
  EXPECT_NEAR(rectifier.baseline_m(), 0.110, 0.001);
  EXPECT_NEAR(rectifier.baseline_m(), RigBaseline(rig), 1e-9);
  EXPECT_EQ(rectifier.width(), 752);
  EXPECT_EQ(rectifier.height(), 480);
  for (const Eigen::Matrix3d& R : {rectifier.R_rect0_cam0(), rectifier.R_rect1_cam1()}) {
    EXPECT_LT((R * R.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-9);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-9);
  }
  EXPECT_EQ(rectifier.P0().leftCols<3>(), rectifier.P1().leftCols<3>());
  EXPECT_EQ(rectifier.P0().col(3), Eigen::Vector3d::Zero());
  EXPECT_NEAR(rectifier.P1()(0, 3), -rectifier.fx() * rectifier.baseline_m(), 1e-9);
  EXPECT_EQ(rectifier.P1()(1, 3), 0.0);
  EXPECT_EQ(rectifier.K()(0, 0), rectifier.fx());
  EXPECT_EQ(rectifier.K()(1, 2), rectifier.cy());
}

TEST(StereoRectifierTest, RectifiedCalibrationsDifferByTheBaselineAlongX) {
  const StereoRectifier rectifier(EurocRig());
  const CameraCalibration& left = rectifier.rectified_left();
  const CameraCalibration& right = rectifier.rectified_right();
  EXPECT_EQ(left.name, "cam0_rect");
  EXPECT_EQ(right.name, "cam1_rect");
  EXPECT_EQ(left.distortion_model, DistortionModel::kNone);
  EXPECT_TRUE(left.distortion.empty());
  EXPECT_EQ(left.fx, rectifier.fx());
  EXPECT_EQ(right.cx, rectifier.cx());
  EXPECT_EQ(left.width, 752);
  const SE3d T_rect0_rect1 = left.T_body_cam.inverse() * right.T_body_cam;
  EXPECT_LT((T_rect0_rect1.rotationMatrix() - Eigen::Matrix3d::Identity()).norm(), 1e-9);
  EXPECT_LT(
      (T_rect0_rect1.translation() - Eigen::Vector3d(rectifier.baseline_m(), 0.0, 0.0)).norm(),
      1e-9);
}

// Rectifying images whose values are their own raw column (or row) reads the remap maps:
// each rectified pixel must hold the raw coordinate that the camera model gives for its ray.
TEST(StereoRectifierTest, RectifiedPixelsSampleTheRawPixelsOfTheirRays) {
  const StereoRigCalibration rig = EurocRig();
  const StereoRectifier rectifier(rig);
  cv::Mat raw_u(rectifier.height(), rectifier.width(), CV_32F);
  cv::Mat raw_v(rectifier.height(), rectifier.width(), CV_32F);
  for (int v = 0; v < raw_u.rows; ++v) {
    for (int u = 0; u < raw_u.cols; ++u) {
      raw_u.at<float>(v, u) = static_cast<float>(u);
      raw_v.at<float>(v, u) = static_cast<float>(v);
    }
  }
  cv::Mat left_u, right_u, left_v, right_v;
  rectifier.Rectify(raw_u, raw_u, &left_u, &right_u);
  rectifier.Rectify(raw_v, raw_v, &left_v, &right_v);

  const CameraModel left(rig.left);
  const CameraModel right(rig.right);
  const Eigen::Matrix3d K_inv = rectifier.K().inverse();
  int checked = 0;
  for (int v = 0; v < rectifier.height(); v += 7) {
    for (int u = 0; u < rectifier.width(); u += 7) {
      const Eigen::Vector3d ray = K_inv * Eigen::Vector3d(u, v, 1.0);
      Eigen::Vector2d uv0, uv1;
      ASSERT_TRUE(left.Project(rectifier.T_cam0_rect0() * ray, &uv0));
      ASSERT_TRUE(right.Project(rectifier.T_cam1_rect1() * ray, &uv1));
      // Bilinear sampling reproduces the linear ramp only away from the zero border.
      if (!left.IsInImage(uv0, 1.0) || !right.IsInImage(uv1, 1.0)) continue;
      EXPECT_NEAR(left_u.at<float>(v, u), uv0.x(), 0.05) << u << " " << v;
      EXPECT_NEAR(left_v.at<float>(v, u), uv0.y(), 0.05) << u << " " << v;
      EXPECT_NEAR(right_u.at<float>(v, u), uv1.x(), 0.05) << u << " " << v;
      EXPECT_NEAR(right_v.at<float>(v, u), uv1.y(), 0.05) << u << " " << v;
      ++checked;
    }
  }
  // alpha = 0 keeps only valid pixels, so nearly the whole rectified image is checked.
  EXPECT_GT(checked, 0.95 * (752 / 7 + 1) * (480 / 7 + 1));
}

TEST(StereoRectifierTest, RectifyKeepsSizeAndType) {
  const StereoRectifier rectifier(EurocRig());
  cv::Mat left(480, 752, CV_8UC1), right(480, 752, CV_8UC1);
  cv::randu(left, 0, 255);
  cv::randu(right, 0, 255);
  cv::Mat left_rect, right_rect;
  rectifier.Rectify(left, right, &left_rect, &right_rect);
  EXPECT_EQ(left_rect.size(), left.size());
  EXPECT_EQ(right_rect.size(), right.size());
  EXPECT_EQ(left_rect.type(), CV_8UC1);
  EXPECT_EQ(right_rect.type(), CV_8UC1);
}

TEST(StereoRectifierTest, RejectsImagesOfTheWrongSize) {
  const StereoRectifier rectifier(EurocRig());
  const cv::Mat good(480, 752, CV_8UC1, cv::Scalar(0));
  const cv::Mat small(240, 376, CV_8UC1, cv::Scalar(0));
  cv::Mat left_rect, right_rect;
  try {
    rectifier.Rectify(good, small, &left_rect, &right_rect);
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_STREQ(error.what(), "right image is 376x240, the calibration expects 752x480");
  }
}

TEST(StereoRectifierTest, RejectsRigsThatAreNotLeftRight) {
  StereoRigCalibration swapped = EurocRig();
  std::swap(swapped.left, swapped.right);
  EXPECT_THROW(StereoRectifier{swapped}, DegenerateInputError);

  StereoRigCalibration coincident = EurocRig();
  coincident.right.T_body_cam = coincident.left.T_body_cam;
  EXPECT_THROW(StereoRectifier{coincident}, DegenerateInputError);
}

TEST(StereoRectifierTest, RejectsMismatchedCameras) {
  StereoRigCalibration mixed = EurocRig();
  mixed.right.distortion_model = DistortionModel::kEquidistant;
  mixed.right.distortion = {-0.01, 0.02, -0.005, 0.001};
  try {
    StereoRectifier rectifier(mixed);
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_STREQ(error.what(),
                 "stereo rig: cannot rectify an equidistant camera with a non-equidistant one");
  }

  StereoRigCalibration sizes = EurocRig();
  sizes.right.width = 640;
  try {
    StereoRectifier rectifier(sizes);
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_STREQ(error.what(), "stereo rig: cam0 is 752x480 but cam1 is 640x480");
  }
}

}  // namespace
}  // namespace perch::core
