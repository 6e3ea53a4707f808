#include "mapping/raster_image.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "tests/support/test_data.h"

namespace perch::mapping {
namespace {

TEST(RasterImageTest, DrawsAndWritesRgb) {
  RgbImage image(40, 30, {10, 20, 30});
  image.FillRect(-5, -5, 5, 5, {255, 0, 0});  // clipped to [0, 5)^2
  image.Set(100, 100, {1, 1, 1});             // outside: ignored
  image.DrawCircle({30.0, 20.0}, 4.0, {0, 255, 0}, -1);
  image.DrawPolyline({{0.0, 29.0}, {39.0, 29.0}}, {0, 0, 255}, 1);
  image.DrawText("1 m", {10.0, 15.0}, 0.3, {255, 255, 255});
  EXPECT_EQ(image.At(0, 0), (Rgb{255, 0, 0}));
  EXPECT_EQ(image.At(4, 4), (Rgb{255, 0, 0}));
  EXPECT_EQ(image.At(5, 5), (Rgb{10, 20, 30}));
  EXPECT_EQ(image.At(30, 20), (Rgb{0, 255, 0}));
  EXPECT_GT(image.At(20, 29)[2], 200);  // anti-aliased
  const auto path = test::MakeTempDir() / "image.png";
  image.WritePng(path);
  const cv::Mat read = cv::imread(path.string(), cv::IMREAD_COLOR);
  ASSERT_EQ(read.size(), cv::Size(40, 30));
  EXPECT_EQ(read.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 255));  // BGR on disk
  EXPECT_EQ(read.at<cv::Vec3b>(10, 30), cv::Vec3b(30, 20, 10));
}

}  // namespace
}  // namespace perch::mapping
