// The camera model and the rectifier on the real EuRoC calibration and images.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/camera_model.h"
#include "core/sensor_yaml.h"
#include "core/stereo_rectifier.h"
#include "tests/support/test_data.h"

namespace perch::core {
namespace {

constexpr char kMav0[] = "euroc/V1_01_easy_micro/mav0";

StereoRigCalibration ReadRig(const std::filesystem::path& mav0) {
  StereoRigCalibration rig;
  rig.left = ReadCameraYaml(mav0 / "cam0" / "sensor.yaml", "cam0");
  rig.right = ReadCameraYaml(mav0 / "cam1" / "sensor.yaml", "cam1");
  return rig;
}

// First image name of cam0 (cam1 has the same names).
std::string FirstImageName(const std::filesystem::path& mav0) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(mav0 / "cam0" / "data")) {
    if (entry.path().extension() == ".png") names.push_back(entry.path().filename().string());
  }
  return *std::min_element(names.begin(), names.end());
}

// Row offsets (right - left) of left corners matched into the right image by normalized
// cross-correlation over a band of rows and a range of disparities.
std::vector<int> MatchedRowOffsets(const cv::Mat& left, const cv::Mat& right) {
  constexpr int kHalfPatch = 7;
  constexpr int kRowSearch = 12;
  constexpr int kMaxDisparity = 120;
  constexpr int kMargin = kHalfPatch + kRowSearch;
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(left, corners, 300, 0.01, 12.0);
  std::vector<int> offsets;
  for (const cv::Point2f& corner : corners) {
    const int u = cvRound(corner.x);
    const int v = cvRound(corner.y);
    if (u < kMaxDisparity + kHalfPatch + 2 || u > left.cols - kHalfPatch - 3 || v < kMargin ||
        v >= left.rows - kMargin) {
      continue;
    }
    const cv::Rect patch(u - kHalfPatch, v - kHalfPatch, 2 * kHalfPatch + 1, 2 * kHalfPatch + 1);
    const cv::Rect search(u - kMaxDisparity - kHalfPatch, v - kMargin,
                          kMaxDisparity + 2 * kHalfPatch + 3, 2 * kMargin + 1);
    cv::Mat score;
    cv::matchTemplate(right(search), left(patch), score, cv::TM_CCOEFF_NORMED);
    double best = 0.0;
    cv::Point best_at;
    cv::minMaxLoc(score, nullptr, &best, nullptr, &best_at);
    if (best > 0.9) offsets.push_back(best_at.y + search.y + kHalfPatch - v);
  }
  return offsets;
}

double FractionWithin(const std::vector<int>& offsets, int max_abs) {
  const auto within = std::count_if(offsets.begin(), offsets.end(),
                                    [max_abs](int dv) { return std::abs(dv) <= max_abs; });
  return static_cast<double>(within) / static_cast<double>(offsets.size());
}

TEST(CameraDataTest, EurocCalibrationGivesAnElevenCentimetreBaseline) {
  PERCH_REQUIRE_SHARED_DATA(mav0, kMav0);
  const StereoRigCalibration rig = ReadRig(mav0);
  const CameraModel left(rig.left);
  Eigen::Vector3d bearing;
  EXPECT_TRUE(left.Unproject(Eigen::Vector2d(0.0, 0.0), &bearing));
  const StereoRectifier rectifier(rig);
  EXPECT_NEAR(rectifier.baseline_m(), 0.110, 0.001);
  EXPECT_EQ(rectifier.width(), 752);
  EXPECT_EQ(rectifier.height(), 480);
}

// Corners matched between the rectified images lie on the same row; in the raw images
// they do not (cam1's principal point alone is 7 px lower), so the check has teeth.
TEST(CameraDataTest, RectifiedEurocImagesHaveAlignedRows) {
  PERCH_REQUIRE_SHARED_DATA(mav0, kMav0);
  const StereoRectifier rectifier(ReadRig(mav0));
  const std::string name = FirstImageName(mav0);
  const cv::Mat left = cv::imread((mav0 / "cam0" / "data" / name).string(), cv::IMREAD_GRAYSCALE);
  const cv::Mat right = cv::imread((mav0 / "cam1" / "data" / name).string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(left.empty());
  ASSERT_FALSE(right.empty());
  cv::Mat left_rect, right_rect;
  rectifier.Rectify(left, right, &left_rect, &right_rect);

  const std::vector<int> rectified = MatchedRowOffsets(left_rect, right_rect);
  ASSERT_GE(rectified.size(), 30u);
  EXPECT_GT(FractionWithin(rectified, 1), 0.8);

  const std::vector<int> raw = MatchedRowOffsets(left, right);
  ASSERT_GE(raw.size(), 30u);
  EXPECT_LT(FractionWithin(raw, 1), 0.5);
}

}  // namespace
}  // namespace perch::core
