#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/sensor_yaml.h"
#include "tests/support/test_data.h"
#include "tools/command.h"

namespace perch::tools {
namespace {

constexpr int64_t kT0 = 1'000'000'000'000;
constexpr int64_t kPeriod = 50'000'000;

// Parses `perch info ARGS...` and runs it with stdout captured into `out`; exceptions from
// the command propagate (main maps them to exit codes).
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

// Four 8x6 stereo frames, cam1 lacking the last; cam0 has one unreadable row.
std::filesystem::path WriteBrokenDataset() {
  const std::filesystem::path mav0 = test::MakeTempDir() / "mav0";
  for (const std::string cam : {"cam0", "cam1"}) {
    std::filesystem::create_directories(mav0 / cam / "data");
    core::CameraCalibration camera;
    camera.name = cam;
    camera.width = 8;
    camera.height = 6;
    camera.rate_hz = 20.0;
    camera.fx = camera.fy = 5.0;
    camera.cx = 3.5;
    camera.cy = 2.5;
    camera.T_body_cam.translation().x() = cam == "cam0" ? 0.0 : 0.12;
    core::WriteCameraYaml(mav0 / cam / "sensor.yaml", camera);
    std::ofstream csv(mav0 / cam / "data.csv");
    csv << "#timestamp [ns],filename\n";
    for (int i = 0; i < (cam == "cam0" ? 4 : 3); ++i) {
      const std::string name = std::to_string(kT0 + i * kPeriod) + ".png";
      cv::imwrite((mav0 / cam / "data" / name).string(), cv::Mat(6, 8, CV_8UC1, cv::Scalar(0)));
      csv << kT0 + i * kPeriod << "," << name << "\n";
    }
    if (cam == "cam0") csv << "12x4,a.png\n";
  }
  std::filesystem::create_directories(mav0 / "imu0");
  core::ImuCalibration imu;
  imu.rate_hz = 200.0;
  imu.gyro_noise_density = imu.gyro_random_walk = 1e-4;
  imu.accel_noise_density = imu.accel_random_walk = 1e-3;
  core::WriteImuYaml(mav0 / "imu0" / "sensor.yaml", imu);
  std::ofstream(mav0 / "imu0" / "data.csv") << kT0 << ",0,0,0,0,0,9.81\n"
                                            << kT0 + 5'000'000 << ",0,0,0,0,0,9.81\n";
  return mav0.parent_path();
}

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(InfoCommandTest, MissingDatasetIsInputError) {
  const std::filesystem::path dir = test::MakeTempDir() / "absent";
  std::string out;
  try {
    RunInfo({dir.string()}, &out);
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_EQ(std::string(e.what()), dir.string() + ": no such dataset folder");
  }
  EXPECT_EQ(out, "");
}

TEST(InfoCommandTest, BadOptionsAreUsageErrors) {
  std::string out;
  EXPECT_THROW(RunInfo({}, &out), CLI::ParseError);
  EXPECT_THROW(RunInfo({"x", "--max-rejected-fraction", "1.5"}, &out), CLI::ParseError);
  EXPECT_THROW(RunInfo({"x", "--pair-tolerance-ms", "-1"}, &out), CLI::ParseError);
}

TEST(InfoCommandTest, BrokenDatasetIsReportedThenFails) {
  const std::filesystem::path dir = WriteBrokenDataset();
  const std::string csv0 = (dir / "mav0" / "cam0" / "data.csv").string();
  std::string out;
  try {
    RunInfo({dir.string()}, &out);
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    // 1 of 5 cam0 rows and 1 of 4 stereo frames rejected, both over 5 %.
    EXPECT_TRUE(Contains(e.what(), csv0 + ":6: bad timestamp in column 1 (expected an integer "
                                          "in ns, got '12x4')"))
        << e.what();
    EXPECT_TRUE(Contains(e.what(), "stereo pairs: 3 accepted, 1 rejected (1 unpaired)"))
        << e.what();
  }
  EXPECT_TRUE(Contains(out, "\n  cam0              4  1000.000000000  1000.150000000")) << out;
  EXPECT_TRUE(Contains(out, "\n  stereo pairs      3  1000.000000000  1000.100000000")) << out;
  EXPECT_TRUE(Contains(out, "\n  ground truth   none\n")) << out;
  EXPECT_TRUE(Contains(out, "\n  cam0                 4         1   20.00 %  1 bad number\n"))
      << out;
  EXPECT_TRUE(Contains(out, "\n  stereo pairs         3         1   25.00 %  1 unpaired\n")) << out;
  EXPECT_TRUE(Contains(out, "\n  unpaired frames: 1 cam0, 0 cam1\n")) << out;
  EXPECT_TRUE(Contains(out, "\n    " + csv0 +
                                ":5: unpaired cam0 frame 1000150000000 (expected "
                                "a cam1 frame within 2 ms, got no further cam1 "
                                "frames)\n"))
      << out;
  EXPECT_TRUE(Contains(out, "\n  cam1              8 x 6         20   5   5  3.5  2.5  none\n"))
      << out;
  EXPECT_TRUE(Contains(out, "\n  stereo baseline: 0.120000 m\n")) << out;
  EXPECT_TRUE(Contains(out, "\nchecks: FAILED (max rejected fraction 0.05 per table")) << out;
}

TEST(InfoCommandTest, LimitsFromTheCommandLine) {
  const std::filesystem::path dir = WriteBrokenDataset();
  const std::filesystem::path json_path = dir / "info.json";
  std::string out;
  EXPECT_EQ(
      RunInfo({dir.string(), "--max-rejected-fraction", "0.3", "--json", json_path.string()}, &out),
      kExitOk);
  EXPECT_TRUE(Contains(out,
                       "\nchecks: passed (max rejected fraction 0.3 per table, strict off, "
                       "stereo pair tolerance 2 ms)\n"))
      << out;
  std::ifstream json_file(json_path);
  const nlohmann::json json = nlohmann::json::parse(json_file);
  EXPECT_EQ(json["streams"]["cam0"]["count"], 4);
  EXPECT_EQ(json["rejects"]["cam0"]["by_kind"]["bad number"], 1);
  EXPECT_EQ(json["unpaired"]["cam0"], 1);
  EXPECT_EQ(json["checks"]["passed"], true);
  EXPECT_TRUE(json["ground_truth"].is_null());

  EXPECT_THROW(RunInfo({dir.string(), "--max-rejected-fraction", "0.3", "--strict"}, &out),
               core::InputError);
}

// Every row of a table has the same width: right-aligned columns line up.
TEST(InfoCommandTest, TablesAreAligned) {
  const std::filesystem::path dir = WriteBrokenDataset();
  std::string out;
  RunInfo({dir.string(), "--max-rejected-fraction", "1"}, &out);
  std::istringstream lines(out);
  std::string line;
  std::vector<size_t> widths;
  while (std::getline(lines, line) && line != "streams") {
  }
  while (std::getline(lines, line) && line.rfind("  ground truth ", 0) != 0) {
    widths.push_back(line.size());
  }
  ASSERT_EQ(widths.size(), 5u);  // header, cam0, cam1, stereo pairs, imu0
  for (size_t width : widths) EXPECT_EQ(width, widths.front()) << out;
}

}  // namespace
}  // namespace perch::tools
