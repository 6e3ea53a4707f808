#include "tools/study_plots.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <string>

#include "core/error.h"

namespace perch::tools {
namespace {

// tab10 blue, orange and green in BGR: the colours of groups or series 0, 1 and 2.
const cv::Vec3b kBlue(180, 119, 31);
const cv::Vec3b kOrange(14, 127, 255);
const cv::Vec3b kGreen(44, 160, 44);

class StudyPlotsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("perch_study_plots_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // Writes `plot` to `name` in dir_ with `write` (WriteBoxPlot or WriteLinePlot), reads the
  // PNG back and checks its documented size.
  template <typename Plot>
  cv::Mat Draw(void (*write)(const Plot&, const std::filesystem::path&), const Plot& plot,
               const std::string& name) {
    const std::filesystem::path path = dir_ / name;
    write(plot, path);
    const cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
    EXPECT_EQ(image.cols, kStudyPlotWidth);
    EXPECT_EQ(image.rows, kStudyPlotHeight);
    return image;
  }

  std::filesystem::path dir_;
};

int CountPixels(const cv::Mat& image, const cv::Vec3b& color) {
  int count = 0;
  for (int r = 0; r < image.rows; ++r) {
    for (int c = 0; c < image.cols; ++c) count += image.at<cv::Vec3b>(r, c) == color;
  }
  return count;
}

int CountNonWhite(const cv::Mat& image) {
  return image.rows * image.cols - CountPixels(image, cv::Vec3b(255, 255, 255));
}

std::string Bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

BoxPlot TwoPipelines() {
  BoxPlot plot{"ATE over 10 seeds", "ATE RMSE [m]", {{"vio", {}}, {"vio_icp", {}}}};
  for (int i = 0; i < 10; ++i) {
    plot.groups[0].values.push_back(0.20 + 0.01 * i);
    plot.groups[1].values.push_back(0.12 + 0.005 * i);
  }
  plot.groups[1].values.push_back(0.6);  // an outlier
  return plot;
}

LinePlot DriftPlot(bool bands) {
  LinePlot plot{"drift vs segment length", "segment length [m]", "drift [%]", {}, true};
  for (int s = 0; s < 2; ++s) {
    LinePlotSeries series{s == 0 ? "vio" : "vio_icp", {}, {}, {}, {}};
    for (const double length : {10.0, 20.0, 50.0, 100.0, 200.0}) {
      const double drift = (s == 0 ? 2.0 : 1.2) + 0.3 * std::log10(length);
      series.x.push_back(length);
      series.y.push_back(drift);
      if (!bands) continue;
      series.y_low.push_back(drift - 0.4);
      series.y_high.push_back(drift + 0.4);
    }
    plot.series.push_back(series);
  }
  return plot;
}

TEST_F(StudyPlotsTest, BoxPlotDrawsEachGroupInItsColour) {
  const cv::Mat image = Draw(WriteBoxPlot, TwoPipelines(), "box.png");
  EXPECT_GT(CountNonWhite(image), 10000);
  EXPECT_GT(CountPixels(image, kBlue), 100);
  EXPECT_GT(CountPixels(image, kOrange), 100);
  EXPECT_EQ(CountPixels(image, kGreen), 0);  // there is no third group
}

TEST_F(StudyPlotsTest, BoxPlotLeavesOutNonFiniteValues) {
  BoxPlot plot = TwoPipelines();
  plot.groups[0].values = {NAN, INFINITY};  // every run of the first pipeline failed
  const cv::Mat image = Draw(WriteBoxPlot, plot, "box_failed.png");
  EXPECT_EQ(CountPixels(image, kBlue), 0);
  EXPECT_GT(CountPixels(image, kOrange), 100);
}

TEST_F(StudyPlotsTest, BoxPlotIsDeterministic) {
  WriteBoxPlot(TwoPipelines(), dir_ / "first.png");
  WriteBoxPlot(TwoPipelines(), dir_ / "second.png");
  const std::string first = Bytes(dir_ / "first.png");
  EXPECT_FALSE(first.empty());
  EXPECT_EQ(first, Bytes(dir_ / "second.png"));
}

TEST_F(StudyPlotsTest, EmptyBoxPlotStillHasAxes) {
  const cv::Mat image = Draw(WriteBoxPlot, {"nothing", "m", {}}, "empty.png");
  EXPECT_GT(CountNonWhite(image), 1000);
  EXPECT_EQ(CountPixels(image, kBlue), 0);
}

TEST_F(StudyPlotsTest, LinePlotDrawsSeriesAndBands) {
  const cv::Mat plain = Draw(WriteLinePlot, DriftPlot(false), "lines.png");
  const cv::Mat banded = Draw(WriteLinePlot, DriftPlot(true), "bands.png");
  EXPECT_GT(CountPixels(plain, kBlue), 100);
  EXPECT_GT(CountPixels(plain, kOrange), 100);
  EXPECT_EQ(CountPixels(plain, kGreen), 0);
  // Each band covers about a fifth of the plot area in a light tint.
  EXPECT_GT(CountNonWhite(banded), CountNonWhite(plain) + 50000);
}

TEST_F(StudyPlotsTest, LinePlotOnALinearAxis) {
  LinePlot plot = DriftPlot(true);
  plot.log_x = false;
  const cv::Mat image = Draw(WriteLinePlot, plot, "linear.png");
  EXPECT_GT(CountPixels(image, kBlue), 100);
  EXPECT_GT(CountPixels(image, kOrange), 100);
}

TEST_F(StudyPlotsTest, LinePlotRefusesMismatchedSizes) {
  LinePlot plot = DriftPlot(true);
  plot.series[1].y.pop_back();
  try {
    WriteLinePlot(plot, dir_ / "bad.png");
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "WriteLinePlot: series 'vio_icp' has 5 x and 4 y values");
  }
  plot = DriftPlot(true);
  plot.series[0].y_high.clear();
  try {
    WriteLinePlot(plot, dir_ / "bad.png");
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "WriteLinePlot: series 'vio' has 5 y_low and 0 y_high values for 5 y values");
  }
  EXPECT_FALSE(std::filesystem::exists(dir_ / "bad.png"));
}

TEST_F(StudyPlotsTest, UnwritablePathThrowsOutputError) {
  EXPECT_THROW(WriteBoxPlot(TwoPipelines(), "/proc/forbidden/x.png"), core::OutputError);
  EXPECT_THROW(WriteLinePlot(DriftPlot(true), "/proc/forbidden/x.png"), core::OutputError);
}

}  // namespace
}  // namespace perch::tools
