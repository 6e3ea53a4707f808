#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "tests/support/test_data.h"
#include "tests/support/tiny_dataset.h"
#include "tools/command.h"

namespace perch::tools {
namespace {

using test::kTinyFramePeriodNs;
using test::kTinyT0Ns;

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
  const std::filesystem::path dir = test::MakeTempDir();
  const std::filesystem::path mav0 = test::WriteTinyDataset(dir, 4, 2);
  std::ofstream(mav0 / "cam0" / "data.csv", std::ios::app) << "12x4,a.png\n";
  std::ofstream cam1(mav0 / "cam1" / "data.csv");
  cam1 << "#timestamp [ns],filename\n";
  for (int i = 0; i < 3; ++i) {
    const int64_t t_ns = kTinyT0Ns + i * kTinyFramePeriodNs;
    cam1 << t_ns << "," << t_ns << ".png\n";
  }
  return dir;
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

// IMU stamps written in microseconds read as nanoseconds: 1000x the calibrated rate.
TEST(InfoCommandTest, ImplausibleImuRateIsWarned) {
  const std::filesystem::path dir = test::MakeTempDir();
  const std::filesystem::path mav0 = test::WriteTinyDataset(dir, 4, 0);
  std::ofstream imu(mav0 / "imu0" / "data.csv");
  for (int i = 0; i < 40; ++i) imu << kTinyT0Ns + i * 5'000 << ",0,0,0,0,0,9.81\n";
  imu.close();
  std::string out;
  EXPECT_EQ(RunInfo({dir.string()}, &out), kExitOk);
  EXPECT_TRUE(Contains(out,
                       "\n  warning: imu0: mean rate 200000.000 Hz, but its sensor.yaml says 200 "
                       "Hz: are the timestamps in nanoseconds? (microseconds read as nanoseconds "
                       "give 1000x the rate)\n"))
      << out;
}

// An empty cam0 table is named, rather than every cam1 frame blamed as unpaired.
TEST(InfoCommandTest, EmptyCameraTableIsNamed) {
  const std::filesystem::path dir = test::MakeTempDir();
  const std::filesystem::path mav0 = test::WriteTinyDataset(dir, 4, 2);
  std::ofstream(mav0 / "cam0" / "data.csv", std::ios::trunc).close();
  std::string out;
  try {
    RunInfo({dir.string()}, &out);
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_EQ(std::string(e.what()), (mav0 / "cam0" / "data.csv").string() +
                                         ": 0 accepted, 0 rejected; no usable frame, but " +
                                         (mav0 / "cam1" / "data.csv").string() + " has 4");
  }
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
