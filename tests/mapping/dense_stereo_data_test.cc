// Dense stereo on Middlebury 2003 "Cones" (../shared/data/stereo/middlebury_cones): the
// fraction of non-occluded pixels with ground truth whose disparity is off by more than
// 1 px ("bad 1.0"; pixels without a disparity count as bad) must stay under 20 %.

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <opencv2/imgcodecs.hpp>

#include "mapping/dense_stereo.h"
#include "tests/support/test_data.h"

namespace perch::mapping {
namespace {

struct BadPixels {
  int evaluated = 0;
  int bad = 0;
  int missing = 0;
  double fraction() const { return static_cast<double>(bad) / evaluated; }
};

BadPixels CountBadPixels(const cv::Mat& disparity, const cv::Mat& truth, const cv::Mat& visible,
                         double scale) {
  BadPixels count;
  for (int v = 0; v < truth.rows; ++v) {
    for (int u = 0; u < truth.cols; ++u) {
      const float gt = truth.at<float>(v, u);
      if (!(gt > 0.0f) || visible.at<uint8_t>(v, u) != 255) continue;
      ++count.evaluated;
      const float d = disparity.at<float>(v, u) * static_cast<float>(scale);
      if (d <= 0.0f) ++count.missing;
      if (d <= 0.0f || std::abs(d - gt) > 1.0f) ++count.bad;
    }
  }
  return count;
}

TEST(DenseStereoDataTest, MiddleburyConesBadPixelsUnderTwentyPercent) {
  PERCH_REQUIRE_SHARED_DATA(dir, "stereo/middlebury_cones");
  const cv::Mat left = cv::imread((dir / "left.tif").string(), cv::IMREAD_GRAYSCALE);
  const cv::Mat right = cv::imread((dir / "right.tif").string(), cv::IMREAD_GRAYSCALE);
  const cv::Mat truth = cv::imread((dir / "disp_left.tif").string(), cv::IMREAD_UNCHANGED);
  const cv::Mat visible = cv::imread((dir / "occlusion.png").string(), cv::IMREAD_GRAYSCALE);
  ASSERT_EQ(left.size(), cv::Size(450, 375));
  ASSERT_EQ(truth.type(), CV_32F);
  ASSERT_EQ(visible.size(), left.size());

  DenseStereoConfig config;
  config.downsample = 1;
  config.num_disparities = 64;  // Cones reaches about 60 px at this size
  config.Validate();
  // Any positive camera: the test looks at disparities only.
  const DenseStereo stereo(config, {400.0, 400.0, 225.0, 187.0, 0.1});
  const DenseStereoResult result = stereo.Compute(left, right);
  ASSERT_EQ(result.disparity_px.size(), left.size());
  const BadPixels count = CountBadPixels(result.disparity_px, truth, visible, 1.0);
  RecordProperty("bad_1px_percent", std::to_string(100.0 * count.fraction()));
  std::cout << "bad 1.0: " << 100.0 * count.fraction() << " % of " << count.evaluated << " pixels ("
            << 100.0 * count.missing / count.evaluated << " % without disparity)\n";
  EXPECT_GT(count.evaluated, 100000);
  EXPECT_LT(count.fraction(), 0.20);
}

}  // namespace
}  // namespace perch::mapping
