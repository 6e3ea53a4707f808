// `perch report` end to end: a run of the short simulated flight (vio, with its map) gets a
// report.html that headless Chromium loads without console messages, whose tables hold the
// numbers of report.json and eval.json, and whose 3D view draws the map (the screenshot's
// canvas is not blank).

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "tests/support/test_data.h"
#include "tests/tools/chromium_support.h"
#include "tests/tools/run_support.h"

namespace perch::tools {
namespace {

namespace fs = std::filesystem;

// The canvas rectangle the page recorded once laid out (body[data-view3d-rect]).
cv::Rect CanvasRect(const std::string& dom) {
  std::smatch match;
  static const std::regex rect("data-view3d-rect=\"([-0-9.]+),([-0-9.]+),([0-9.]+),([0-9.]+)\"");
  if (!std::regex_search(dom, match, rect)) return {};
  return cv::Rect(static_cast<int>(std::stod(match[1])), static_cast<int>(std::stod(match[2])),
                  static_cast<int>(std::stod(match[3])), static_cast<int>(std::stod(match[4])));
}

TEST(ReportChromiumE2eTest, RunPageLoadsHoldsTheJsonNumbersAndDrawsTheMap) {
  if (!fs::exists(test::kChromium)) {
    GTEST_SKIP() << test::kChromium.string()
                 << " is not installed (scripts/install_deps.sh installs it)";
  }
  const fs::path dir = test::MakeTempDir();
  ASSERT_EQ(test::SimulateScenario("short", dir / "flight"), kExitOk);
  const fs::path run = dir / "run";
  ASSERT_EQ(test::RunPerch(AddRunCommand, "run",
                           {"--dataset", (dir / "flight").string(), "--config",
                            (test::SourceDir() / "configs" / "vio.yaml").string(), "--out",
                            run.string(), "--quiet"}),
            kExitOk);
  ASSERT_EQ(test::RunPerch(AddReportCommand, "report", {run.string()}), kExitOk);
  const fs::path page = run / "report.html";
  ASSERT_TRUE(fs::exists(page));

  const test::ChromiumResult dom = test::RunChromium(page, {"--dump-dom"}, dir);
  ASSERT_EQ(dom.status, 0) << dom.log;
  EXPECT_EQ(test::ConsoleMessages(dom.log), std::vector<std::string>{});
  EXPECT_NE(dom.out.find("data-view3d=\"ok\""), std::string::npos)
      << "the 3D view did not draw: " << dom.out.substr(0, 2000);

  // Every sourced cell holds its JSON value, and the headline numbers are among them.
  const std::vector<test::SourcedCell> cells = test::SourcedCells(dom.out);
  test::ExpectCellsHoldTheJson(cells, run);
  std::set<std::string> shown;
  for (const test::SourcedCell& cell : cells) shown.insert(cell.src + cell.pointer);
  for (const char* pointer :
       {"report.json/metrics/keyframes/ate_translation_rmse_m",
        "report.json/metrics/frames/ate_translation_rmse_m", "report.json/processing_s",
        "report.json/real_time_factor", "report.json/counters/frames",
        "report.json/backend_health/failed_solves", "eval.json/estimates/0/ate/translation_m/mean",
        "report.json/map/landing_sites"}) {
    EXPECT_EQ(shown.count(pointer), 1u) << pointer;
  }
  EXPECT_NE(dom.out.find("<img alt=\"eval.png\" src=\"data:image/png;base64,"), std::string::npos);
  EXPECT_NE(dom.out.find("<img alt=\"landing.png\" src=\"data:image/png;base64,"),
            std::string::npos);

  // The canvas shows the clear colour and, over it, the coloured points.
  const fs::path png = dir / "screenshot.png";
  const test::ChromiumResult shot = test::RunChromium(page, {"--screenshot=" + png.string()}, dir);
  ASSERT_EQ(shot.status, 0) << shot.log;
  EXPECT_EQ(test::ConsoleMessages(shot.log), std::vector<std::string>{});
  const cv::Mat image = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty()) << png;
  const cv::Rect rect = CanvasRect(dom.out);
  ASSERT_GT(rect.area(), 0) << "no canvas rectangle in the DOM";
  ASSERT_EQ(rect & cv::Rect(0, 0, image.cols, image.rows), rect) << "canvas off the screenshot";
  const cv::Mat canvas = image(rect);
  const cv::Vec3b background(0x28, 0x22, 0x1e);  // 0x1e2228 as BGR
  int clear = 0, drawn = 0;
  for (int y = 0; y < canvas.rows; ++y) {
    for (int x = 0; x < canvas.cols; ++x) {
      const cv::Vec3b pixel = canvas.at<cv::Vec3b>(y, x);
      int difference = 0;
      for (int c = 0; c < 3; ++c)
        difference = std::max(difference, std::abs(pixel[c] - background[c]));
      if (difference <= 2) ++clear;
      if (difference > 40) ++drawn;
    }
  }
  const double area = static_cast<double>(rect.area());
  EXPECT_GT(clear / area, 0.05) << "WebGL did not clear the canvas";
  EXPECT_GT(drawn / area, 0.01) << "no points drawn";
  cv::Scalar mean, stddev;
  cv::meanStdDev(canvas, mean, stddev);
  EXPECT_GT(stddev[0] + stddev[1] + stddev[2], 10.0);
}

}  // namespace
}  // namespace perch::tools
