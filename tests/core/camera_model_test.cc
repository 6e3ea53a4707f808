#include "core/camera_model.h"

#include <ceres/jet.h>  // header-only; checks that the templated projection takes Jets
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <random>
#include <vector>

#include "core/error.h"

namespace perch::core {
namespace {

CameraCalibration EurocCam0() {
  CameraCalibration calibration;
  calibration.name = "cam0";
  calibration.width = 752;
  calibration.height = 480;
  calibration.fx = 458.654;
  calibration.fy = 457.296;
  calibration.cx = 367.215;
  calibration.cy = 248.375;
  calibration.distortion_model = DistortionModel::kRadialTangential;
  calibration.distortion = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  return calibration;
}

CameraCalibration Fisheye() {
  CameraCalibration calibration;
  calibration.name = "fisheye";
  calibration.width = 752;
  calibration.height = 480;
  calibration.fx = 280.0;
  calibration.fy = 281.5;
  calibration.cx = 370.0;
  calibration.cy = 242.0;
  calibration.distortion_model = DistortionModel::kEquidistant;
  calibration.distortion = {-0.01, 0.02, -0.005, 0.001};
  return calibration;
}

cv::Mat KToCv(const CameraModel& camera) {
  return (cv::Mat_<double>(3, 3) << camera.fx(), 0.0, camera.cx(), 0.0, camera.fy(), camera.cy(),
          0.0, 0.0, 1.0);
}

cv::Mat DistortionToCv(const CameraCalibration& calibration) {
  return cv::Mat(calibration.distortion, true);
}

// Points in front of the camera whose rays are up to max_angle_rad off the optical axis.
std::vector<Eigen::Vector3d> RandomPoints(int count, double max_angle_rad, std::mt19937* rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < count; ++i) {
    const double angle = max_angle_rad * std::sqrt(unit(*rng));
    const double azimuth = 2.0 * M_PI * unit(*rng);
    const double depth = 0.3 + 20.0 * unit(*rng);
    const Eigen::Vector3d ray(std::sin(angle) * std::cos(azimuth),
                              std::sin(angle) * std::sin(azimuth), std::cos(angle));
    points.push_back(depth * ray / ray.z());
  }
  return points;
}

std::vector<Eigen::Vector2d> RandomPixels(int count, const CameraModel& camera, std::mt19937* rng) {
  std::uniform_real_distribution<double> u(0.0, camera.width() - 1.0);
  std::vector<Eigen::Vector2d> pixels;
  for (int i = 0; i < count; ++i) {
    const double col = u(*rng);
    const double row = u(*rng) * (camera.height() - 1.0) / (camera.width() - 1.0);
    pixels.emplace_back(col, row);
  }
  return pixels;
}

std::vector<cv::Point3d> ToCv(const std::vector<Eigen::Vector3d>& points) {
  std::vector<cv::Point3d> out;
  for (const auto& p : points) out.emplace_back(p.x(), p.y(), p.z());
  return out;
}

std::vector<cv::Point2d> ToCv(const std::vector<Eigen::Vector2d>& pixels) {
  std::vector<cv::Point2d> out;
  for (const auto& uv : pixels) out.emplace_back(uv.x(), uv.y());
  return out;
}

// Radial-tangential rays up to 50 deg off axis cover the EuRoC image with margin.
constexpr double kRadTanMaxAngleRad = 50.0 * M_PI / 180.0;
constexpr double kFisheyeMaxAngleRad = 80.0 * M_PI / 180.0;

TEST(CameraModelTest, RadialTangentialProjectionMatchesOpenCv) {
  const CameraCalibration calibration = EurocCam0();
  const CameraModel camera(calibration);
  std::mt19937 rng(1);
  const std::vector<Eigen::Vector3d> points = RandomPoints(500, kRadTanMaxAngleRad, &rng);
  std::vector<cv::Point2d> expected;
  cv::projectPoints(ToCv(points), cv::Vec3d::all(0.0), cv::Vec3d::all(0.0), KToCv(camera),
                    DistortionToCv(calibration), expected);
  for (size_t i = 0; i < points.size(); ++i) {
    Eigen::Vector2d uv;
    ASSERT_TRUE(camera.Project(points[i], &uv)) << points[i].transpose();
    EXPECT_NEAR(uv.x(), expected[i].x, 1e-6);
    EXPECT_NEAR(uv.y(), expected[i].y, 1e-6);
  }
}

TEST(CameraModelTest, EquidistantProjectionMatchesOpenCvFisheye) {
  const CameraCalibration calibration = Fisheye();
  const CameraModel camera(calibration);
  std::mt19937 rng(2);
  const std::vector<Eigen::Vector3d> points = RandomPoints(500, kFisheyeMaxAngleRad, &rng);
  std::vector<cv::Point2d> expected;
  cv::fisheye::projectPoints(ToCv(points), expected, cv::Vec3d::all(0.0), cv::Vec3d::all(0.0),
                             KToCv(camera), DistortionToCv(calibration));
  for (size_t i = 0; i < points.size(); ++i) {
    Eigen::Vector2d uv;
    ASSERT_TRUE(camera.Project(points[i], &uv)) << points[i].transpose();
    EXPECT_NEAR(uv.x(), expected[i].x, 1e-6);
    EXPECT_NEAR(uv.y(), expected[i].y, 1e-6);
  }
}

TEST(CameraModelTest, NoDistortionIsPinhole) {
  CameraCalibration calibration = EurocCam0();
  calibration.distortion_model = DistortionModel::kNone;
  calibration.distortion.clear();
  const CameraModel camera(calibration);
  Eigen::Vector2d uv;
  ASSERT_TRUE(camera.Project(Eigen::Vector3d(1.0, -0.5, 2.0), &uv));
  EXPECT_NEAR(uv.x(), 458.654 * 0.5 + 367.215, 1e-12);
  EXPECT_NEAR(uv.y(), 457.296 * -0.25 + 248.375, 1e-12);
  EXPECT_TRUE(camera.Undistort(uv).isApprox(uv, 1e-12));
}

void ExpectJacobiansMatchNumeric(const CameraModel& camera, double max_angle_rad, int seed) {
  std::mt19937 rng(seed);
  for (const Eigen::Vector3d& p : RandomPoints(100, max_angle_rad, &rng)) {
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> d_uv_d_p;
    ASSERT_TRUE(camera.Project(p, &uv, &d_uv_d_p));
    Eigen::Matrix<double, 2, 3> numeric;
    const double h = 1e-6 * p.norm();
    for (int j = 0; j < 3; ++j) {
      Eigen::Vector2d plus, minus;
      ASSERT_TRUE(camera.Project(p + h * Eigen::Vector3d::Unit(j), &plus));
      ASSERT_TRUE(camera.Project(p - h * Eigen::Vector3d::Unit(j), &minus));
      numeric.col(j) = (plus - minus) / (2.0 * h);
    }
    EXPECT_LT((d_uv_d_p - numeric).norm(), 1e-5 * (1.0 + numeric.norm())) << p.transpose();
  }
}

TEST(CameraModelTest, AnalyticJacobianMatchesNumeric) {
  ExpectJacobiansMatchNumeric(CameraModel(EurocCam0()), kRadTanMaxAngleRad, 3);
  ExpectJacobiansMatchNumeric(CameraModel(Fisheye()), kFisheyeMaxAngleRad, 4);
}

// The templated path, differentiated by Jets, agrees with the analytic Jacobian, including
// on the optical axis where the equidistant model switches to its small-angle branch.
void ExpectJetJacobianMatchesAnalytic(const CameraModel& camera, const Eigen::Vector3d& p) {
  using Jet = ceres::Jet<double, 3>;
  const Jet p_jet[3] = {Jet(p.x(), 0), Jet(p.y(), 1), Jet(p.z(), 2)};
  Jet uv_jet[2];
  ASSERT_TRUE(camera.Project(p_jet, uv_jet));
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 3> d_uv_d_p;
  ASSERT_TRUE(camera.Project(p, &uv, &d_uv_d_p));
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(uv_jet[i].a, uv[i], 1e-9);
    EXPECT_LT((uv_jet[i].v.transpose() - d_uv_d_p.row(i)).norm(), 1e-9) << p.transpose();
  }
}

TEST(CameraModelTest, JetProjectionMatchesAnalytic) {
  std::mt19937 rng(5);
  for (const CameraCalibration& calibration : {EurocCam0(), Fisheye()}) {
    const CameraModel camera(calibration);
    ExpectJetJacobianMatchesAnalytic(camera, Eigen::Vector3d(0.0, 0.0, 2.0));
    for (const Eigen::Vector3d& p : RandomPoints(20, kRadTanMaxAngleRad, &rng)) {
      ExpectJetJacobianMatchesAnalytic(camera, p);
    }
  }
}

void ExpectUnprojectInvertsProject(const CameraModel& camera, double max_angle_rad, int seed) {
  std::mt19937 rng(seed);
  for (const Eigen::Vector3d& p : RandomPoints(300, max_angle_rad, &rng)) {
    Eigen::Vector2d uv;
    ASSERT_TRUE(camera.Project(p, &uv));
    Eigen::Vector3d bearing;
    ASSERT_TRUE(camera.Unproject(uv, &bearing)) << uv.transpose();
    EXPECT_NEAR(bearing.norm(), 1.0, 1e-12);
    EXPECT_LT((bearing - p.normalized()).norm(), 1e-9) << p.transpose();
  }
}

TEST(CameraModelTest, UnprojectInvertsProject) {
  ExpectUnprojectInvertsProject(CameraModel(EurocCam0()), kRadTanMaxAngleRad, 6);
  ExpectUnprojectInvertsProject(CameraModel(Fisheye()), kFisheyeMaxAngleRad, 7);
}

TEST(CameraModelTest, RadialTangentialUndistortMatchesOpenCv) {
  const CameraCalibration calibration = EurocCam0();
  const CameraModel camera(calibration);
  std::mt19937 rng(8);
  const std::vector<Eigen::Vector2d> pixels = RandomPixels(300, camera, &rng);
  std::vector<cv::Point2d> expected;
  const cv::Mat K = KToCv(camera);
  // OpenCV's default is 5 fixed-point iterations, too few for EuRoC's distortion.
  cv::undistortPoints(
      ToCv(pixels), expected, K, DistortionToCv(calibration), cv::noArray(), K,
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 500, 1e-12));
  for (size_t i = 0; i < pixels.size(); ++i) {
    const Eigen::Vector2d uv = camera.Undistort(pixels[i]);
    EXPECT_NEAR(uv.x(), expected[i].x, 1e-6);
    EXPECT_NEAR(uv.y(), expected[i].y, 1e-6);
  }
}

TEST(CameraModelTest, EquidistantUndistortMatchesOpenCvFisheye) {
  const CameraCalibration calibration = Fisheye();
  const CameraModel camera(calibration);
  std::mt19937 rng(9);
  const std::vector<Eigen::Vector2d> pixels = RandomPixels(300, camera, &rng);
  std::vector<cv::Point2d> expected;
  const cv::Mat K = KToCv(camera);
  cv::fisheye::undistortPoints(
      ToCv(pixels), expected, K, DistortionToCv(calibration), cv::noArray(), K,
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-14));
  for (size_t i = 0; i < pixels.size(); ++i) {
    const Eigen::Vector2d uv = camera.Undistort(pixels[i]);
    EXPECT_NEAR(uv.x(), expected[i].x, 1e-6);
    EXPECT_NEAR(uv.y(), expected[i].y, 1e-6);
  }
}

TEST(CameraModelTest, PointsBehindOrOnTheImagePlaneDoNotProject) {
  for (const CameraCalibration& calibration : {EurocCam0(), Fisheye()}) {
    const CameraModel camera(calibration);
    Eigen::Vector2d uv(-7.0, -7.0);
    EXPECT_FALSE(camera.Project(Eigen::Vector3d(0.1, 0.2, -1.0), &uv));
    EXPECT_FALSE(camera.Project(Eigen::Vector3d(0.1, 0.2, 0.0), &uv));
    EXPECT_FALSE(camera.Project(Eigen::Vector3d(0.0, 0.0, 1e-9), &uv));
    const double p[3] = {0.1, 0.2, -1.0};
    double uv_t[2];
    EXPECT_FALSE(camera.Project(p, uv_t));
    EXPECT_EQ(uv, Eigen::Vector2d(-7.0, -7.0));
  }
}

// k1 = -0.5 alone folds over at |xn|^2 = 1 / (3 * 0.5): farther points would share pixels
// with nearer ones, so they do not project and their pixels do not unproject.
CameraCalibration FoldingRadialCamera() {
  CameraCalibration calibration;
  calibration.name = "narrow";
  calibration.width = 201;
  calibration.height = 201;
  calibration.fx = calibration.fy = 500.0;
  calibration.cx = calibration.cy = 100.0;
  calibration.distortion_model = DistortionModel::kRadialTangential;
  calibration.distortion = {-0.5, 0.0, 0.0, 0.0};
  return calibration;
}

TEST(CameraModelTest, PointsBeyondTheDistortionFoldDoNotProject) {
  const CameraModel camera(FoldingRadialCamera());
  EXPECT_NEAR(camera.max_r2(), 1.0 / 1.5, 1e-12);
  Eigen::Vector2d uv;
  EXPECT_TRUE(camera.Project(Eigen::Vector3d(0.8, 0.0, 1.0), &uv));
  EXPECT_FALSE(camera.Project(Eigen::Vector3d(0.9, 0.0, 1.0), &uv));
  // Distorted radii above (2/3) sqrt(2/3) = 0.544 have no preimage.
  const Eigen::Vector2d beyond(100.0 + 500.0 * 0.6, 100.0);
  Eigen::Vector3d bearing;
  EXPECT_FALSE(camera.Unproject(beyond, &bearing));
  EXPECT_THROW(camera.Unproject(beyond), DegenerateInputError);
  EXPECT_THROW(camera.Undistort(beyond), DegenerateInputError);
}

TEST(CameraModelTest, EquidistantDomainEndsWhereThetaDStopsIncreasing) {
  CameraCalibration calibration = Fisheye();
  // d(theta_d)/d(theta) = 1 - 0.6 theta^2 vanishes at theta = sqrt(1 / 0.6).
  calibration.distortion = {-0.2, 0.0, 0.0, 0.0};
  calibration.fx = calibration.fy = 800.0;
  const CameraModel camera(calibration);
  const double theta_max = std::sqrt(1.0 / 0.6);
  EXPECT_NEAR(camera.max_r2(), std::pow(std::tan(theta_max), 2), 1e-6);
  Eigen::Vector2d uv;
  EXPECT_TRUE(camera.Project(Eigen::Vector3d(std::tan(theta_max - 0.01), 0.0, 1.0), &uv));
  EXPECT_FALSE(camera.Project(Eigen::Vector3d(std::tan(theta_max + 0.01), 0.0, 1.0), &uv));
}

TEST(CameraModelTest, RejectsUnusableCalibrations) {
  const auto message_of = [](const CameraCalibration& calibration) -> std::string {
    try {
      CameraModel camera(calibration);
    } catch (const InputError& error) {
      return error.what();
    }
    return "no error";
  };
  CameraCalibration folded = EurocCam0();
  folded.distortion = {-0.5, 0.0, 0.0, 0.0};
  EXPECT_EQ(message_of(folded),
            "cam0: distortion cannot be inverted at pixel (0, 0) of the 752x480 image");
  CameraCalibration short_coeffs = EurocCam0();
  short_coeffs.distortion.pop_back();
  EXPECT_EQ(message_of(short_coeffs), "cam0: expected 4 distortion coefficients, got 3");
  CameraCalibration none_with_coeffs = EurocCam0();
  none_with_coeffs.distortion_model = DistortionModel::kNone;
  EXPECT_EQ(message_of(none_with_coeffs),
            "cam0: distortion model none takes no coefficients (or 4 zeros)");
  none_with_coeffs.distortion = {0.0, 0.0, 0.0, 0.0};
  EXPECT_EQ(message_of(none_with_coeffs), "no error");
  CameraCalibration no_size = EurocCam0();
  no_size.width = 0;
  EXPECT_EQ(message_of(no_size), "cam0: image size must be positive, got 0x480");
  CameraCalibration bad_focal = EurocCam0();
  bad_focal.fy = -1.0;
  EXPECT_EQ(message_of(bad_focal), "cam0: focal lengths must be positive and finite");
}

TEST(CameraModelTest, IsInImageHonoursTheBorder) {
  const CameraModel camera(EurocCam0());
  EXPECT_TRUE(camera.IsInImage(Eigen::Vector2d(0.0, 0.0)));
  EXPECT_TRUE(camera.IsInImage(Eigen::Vector2d(751.0, 479.0)));
  EXPECT_FALSE(camera.IsInImage(Eigen::Vector2d(751.1, 100.0)));
  EXPECT_FALSE(camera.IsInImage(Eigen::Vector2d(100.0, -0.1)));
  EXPECT_TRUE(camera.IsInImage(Eigen::Vector2d(10.0, 469.0), 10.0));
  EXPECT_FALSE(camera.IsInImage(Eigen::Vector2d(9.9, 100.0), 10.0));
  EXPECT_FALSE(camera.IsInImage(Eigen::Vector2d(100.0, 469.1), 10.0));
}

TEST(CameraModelTest, Accessors) {
  const CameraModel camera(EurocCam0());
  EXPECT_EQ(camera.width(), 752);
  EXPECT_EQ(camera.height(), 480);
  Eigen::Matrix3d K;
  K << 458.654, 0.0, 367.215, 0.0, 457.296, 248.375, 0.0, 0.0, 1.0;
  EXPECT_EQ(camera.K(), K);
  EXPECT_EQ(camera.intrinsics()[7], 1.76187114e-05);
  EXPECT_EQ(camera.distortion_model(), DistortionModel::kRadialTangential);
}

}  // namespace
}  // namespace perch::core
