// `perch info` on the real EuRoC V1_01_easy micro cut in ../shared/data.

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "tests/support/test_data.h"
#include "tools/command.h"

namespace perch::tools {
namespace {

int RunInfo(const std::vector<std::string>& args, std::string* out) {
  CLI::App app;
  CommandRunner run;
  AddInfoCommand(app, &run);
  std::vector<const char*> argv = {"perch", "info"};
  for (const std::string& arg : args) argv.push_back(arg.c_str());
  app.parse(static_cast<int>(argv.size()), argv.data());
  ::testing::internal::CaptureStdout();
  try {
    const int code = run();
    *out = ::testing::internal::GetCapturedStdout();
    return code;
  } catch (...) {
    *out = ::testing::internal::GetCapturedStdout();
    throw;
  }
}

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(InfoCommandDataTest, DescribesMicroDataset) {
  PERCH_REQUIRE_SHARED_DATA(dir, "euroc/V1_01_easy_micro");
  const std::filesystem::path json_path = test::MakeTempDir() / "info.json";
  std::string out;
  // cam1/data.csv lists 4 images the micro cut lacks (4 % of its rows, under the default 5 %).
  ASSERT_EQ(RunInfo({dir.string(), "--json", json_path.string()}, &out), kExitOk);
  const std::vector<std::string> expected_lines = {
      "dataset: " + (dir / "mav0").string(),
      "  cam0             95  1403715273.262142976  1403715277.962142976         4.700          "
      "20.000            50.000            0",
      "  stereo pairs     95  1403715273.262142976  1403715277.962142976         4.700          "
      "20.000            50.000            0",
      "  imu0          29120  1403715273.262142976  1403715418.857143040       145.595         "
      "200.000             5.000            0",
      "  ground truth: state_groundtruth_estimate0 (17-column state estimate: pose, velocity, "
      "biases)",
      "  cam1                95         4    4.04 %  4 missing file",
      "  unpaired frames: 0 cam0, 0 cam1",
      "  cam0          752 x 480         20  458.654  457.296  367.215  248.375  "
      "radial-tangential -0.28340811 0.07395907 0.00019359 1.76187114e-05",
      "  cam0           -0.021640  -0.064677  0.009811          89.155",
      "  stereo baseline: 0.110078 m",
      "  gyroscope noise density      1.6968e-04  rad/s/sqrt(Hz)",
      "  accelerometer random walk    3.0000e-03  m/s^3/sqrt(Hz)",
      "checks: passed (max rejected fraction 0.05 per table, strict off, stereo pair tolerance 2 "
      "ms)"};
  for (const std::string& line : expected_lines) {
    EXPECT_TRUE(Contains("\n" + out, "\n" + line + "\n")) << line << "\nin\n" << out;
  }

  std::ifstream json_file(json_path);
  const nlohmann::json json = nlohmann::json::parse(json_file);
  EXPECT_EQ(json["streams"]["stereo pairs"]["count"], 95);
  EXPECT_EQ(json["streams"]["ground truth"]["count"], 2895);
  EXPECT_EQ(json["rejects"]["cam1"]["by_kind"]["missing file"], 4);
  EXPECT_EQ(json["calibration"]["cam0"]["intrinsics"][0], 458.654);
  EXPECT_EQ(json["calibration"]["imu0"]["gyroscope_random_walk"], 1.9393e-05);
}

TEST(InfoCommandDataTest, TighterLimitRejectsTheMissingImages) {
  PERCH_REQUIRE_SHARED_DATA(dir, "euroc/V1_01_easy_micro");
  std::string out;
  try {
    RunInfo({dir.string(), "--max-rejected-fraction", "0.01"}, &out);
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    const std::string csv = (dir / "mav0" / "cam1" / "data.csv").string();
    EXPECT_TRUE(Contains(e.what(), csv + ": 95 accepted, 4 rejected (4 missing file); more "
                                         "than 1 % of rows rejected"))
        << e.what();
  }
  EXPECT_TRUE(Contains(out, "\nchecks: FAILED")) << out;
}

}  // namespace
}  // namespace perch::tools
