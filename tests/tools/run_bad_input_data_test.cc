// `perch run` on the real EuRoC excerpt with one image removed or truncated: either is a
// counted and reported skip within the row-rejection limits, and --strict refuses both.
// The excerpt is linked file by file into a fresh folder, so one image can be broken, and
// its camera tables are copied without the rows of the 4 images the excerpt lacks, so
// that it passes --strict.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "tests/support/test_data.h"
#include "tests/tools/run_support.h"

namespace perch::tools {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

// Rewrites a camera table without the rows whose image does not exist.
void DropMissingImageRows(const fs::path& camera_dir) {
  std::ifstream in(camera_dir / "data.csv");
  std::string rows;
  std::string line;
  while (std::getline(in, line)) {
    const size_t comma = line.find(',');
    if (!line.empty() && line.front() != '#' &&
        !fs::exists(camera_dir / "data" / line.substr(comma + 1)))
      continue;
    rows += line + "\n";
  }
  in.close();
  fs::remove(camera_dir / "data.csv");
  std::ofstream(camera_dir / "data.csv") << rows;
}

// A folder whose files are symbolic links to the dataset's (camera tables cleaned).
fs::path LinkedCopy(const fs::path& dataset) {
  const fs::path copy = test::MakeTempDir() / "dataset";
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(dataset)) {
    const fs::path target = copy / fs::relative(entry.path(), dataset);
    if (entry.is_directory()) {
      fs::create_directories(target);
    } else {
      fs::create_symlink(entry.path(), target);
    }
  }
  for (const char* cam : {"cam0", "cam1"}) DropMissingImageRows(copy / "mav0" / cam);
  return copy;
}

// The fifth cam0 image of the copy (its stamp is in cam1 too).
fs::path FifthCam0Image(const fs::path& copy) {
  std::vector<fs::path> images;
  for (const auto& entry : fs::directory_iterator(copy / "mav0" / "cam0" / "data")) {
    images.push_back(entry.path());
  }
  std::sort(images.begin(), images.end());
  return images.at(4);
}

std::vector<std::string> RunArgs(const fs::path& dataset, const fs::path& out,
                                 const std::string& config = "vo") {
  return {"--dataset", dataset.string(),
          "--config",  (test::SourceDir() / "configs" / (config + ".yaml")).string(),
          "--out",     out.string(),
          "--quiet",   "--max-frames",
          "20"};
}

std::string StrictError(const fs::path& dataset) {
  std::vector<std::string> args = RunArgs(dataset, dataset.parent_path() / "strict");
  args.push_back("--strict");
  try {
    test::RunPerch(AddRunCommand, "run", args);
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(RunBadInputDataTest, MissingImageIsSkippedCountedAndReported) {
  PERCH_REQUIRE_SHARED_DATA(dataset, "euroc/V1_01_easy_micro");
  const fs::path copy = LinkedCopy(dataset);
  const fs::path image = FifthCam0Image(copy);
  fs::remove(image);
  const fs::path out = copy.parent_path() / "run";
  ASSERT_EQ(test::RunPerch(AddRunCommand, "run", RunArgs(copy, out)), kExitOk);
  const Json report = test::ReadJson(out / "report.json");
  const Json& rejects = report["dataset_checks"]["rejects"];
  EXPECT_EQ(rejects["cam0"]["by_kind"]["missing file"], 1) << rejects.dump();
  EXPECT_EQ(rejects["stereo pairs"]["by_kind"]["unpaired"], 1) << rejects.dump();  // its cam1 frame
  EXPECT_EQ(report["counters"]["frames"], 20);
  EXPECT_TRUE(fs::exists(out / "eval.json"));
  const std::string error = StrictError(copy);
  EXPECT_NE(error.find("strict mode allows no rejected rows"), std::string::npos) << error;
  EXPECT_NE(error.find(image.string()), std::string::npos) << error;
}

TEST(RunBadInputDataTest, TruncatedImageIsSkippedCountedAndReported) {
  PERCH_REQUIRE_SHARED_DATA(dataset, "euroc/V1_01_easy_micro");
  const fs::path copy = LinkedCopy(dataset);
  const fs::path image = FifthCam0Image(copy);
  std::string bytes(1000, '\0');
  std::ifstream(fs::read_symlink(image), std::ios::binary).read(bytes.data(), 1000);
  fs::remove(image);
  std::ofstream(image, std::ios::binary) << bytes;
  const fs::path out = copy.parent_path() / "run";
  ASSERT_EQ(test::RunPerch(AddRunCommand, "run", RunArgs(copy, out)), kExitOk);
  const Json report = test::ReadJson(out / "report.json");
  const Json& images = report["dataset_checks"]["rejects"]["stereo images"];
  EXPECT_EQ(images["by_kind"]["unreadable image"], 1) << images.dump();
  EXPECT_EQ(images["messages"][0].get<std::string>().rfind(image.string(), 0), 0u) << images.dump();
  EXPECT_EQ(report["counters"]["frames"], 19);
  const std::string error = StrictError(copy);
  EXPECT_NE(error.find(image.string() + ": cannot read or decode image"), std::string::npos)
      << error;
}

// IMU stamps in microseconds: a 1000x rate and no overlap with the frames, both warned
// about before the run (which then stays visual-only) and kept in the report.
TEST(RunBadInputDataTest, MicrosecondImuStampsAreWarned) {
  PERCH_REQUIRE_SHARED_DATA(dataset, "euroc/V1_01_easy_micro");
  const fs::path copy = LinkedCopy(dataset);
  const fs::path imu = copy / "mav0" / "imu0" / "data.csv";
  std::ifstream in(fs::read_symlink(imu));
  std::string rows;
  std::string line;
  while (std::getline(in, line)) {
    const size_t comma = line.find(',');
    if (line.empty() || line.front() == '#' || comma < 3) continue;
    rows += line.substr(0, comma - 3) + line.substr(comma) + "\n";  // ns -> us
  }
  fs::remove(imu);
  std::ofstream(imu) << rows;
  const fs::path out = copy.parent_path() / "run";
  ASSERT_EQ(test::RunPerch(AddRunCommand, "run", RunArgs(copy, out, "vio")), kExitOk);
  const Json warnings = test::ReadJson(out / "report.json")["dataset_checks"]["warnings"];
  ASSERT_EQ(warnings.size(), 2u) << warnings.dump();
  EXPECT_EQ(warnings[0].get<std::string>().rfind(
                "imu0: mean rate 199999.999 Hz, but its sensor.yaml says 200 Hz", 0),
            0u)
      << warnings.dump();
  EXPECT_NE(warnings[1].get<std::string>().find(
                "miss the frames (1403715273262142976 to 1403715274212143104 ns): are both "
                "stamped in nanoseconds of the same clock?"),
            std::string::npos)
      << warnings.dump();
}

// 20 frames of the still MAV make a single keyframe: it has no RPE pair, and is reported
// as not evaluated while the frames are.
TEST(RunBadInputDataTest, OneTrajectoryThatCannotBeEvaluatedLeavesTheOther) {
  PERCH_REQUIRE_SHARED_DATA(dataset, "euroc/V1_01_easy_micro");
  const fs::path out = test::MakeTempDir() / "run";
  ASSERT_EQ(test::RunPerch(AddRunCommand, "run", RunArgs(dataset, out)), kExitOk);
  const Json report = test::ReadJson(out / "report.json");
  EXPECT_EQ(report["counters"]["keyframes"], 1);
  ASSERT_EQ(report["metrics_errors"].size(), 1u);
  EXPECT_EQ(report["metrics_errors"][0], "estimate 'keyframes' (" +
                                             (out / "trajectory_keyframes.tum").string() +
                                             "): RPE: no pose pairs are 1 frames apart "
                                             "(estimate: 1 matched poses, path 0 m)");
  EXPECT_TRUE(report["metrics"].contains("frames")) << report["metrics"].dump();
  EXPECT_FALSE(report["metrics"].contains("keyframes"));
  EXPECT_TRUE(fs::exists(out / "eval.json"));
}

// Ground truth without time overlap: nothing is evaluated, every other output is written.
TEST(RunBadInputDataTest, FailedEvaluationStillWritesTheOutputs) {
  PERCH_REQUIRE_SHARED_DATA(dataset, "euroc/V1_01_easy_micro");
  const fs::path copy = LinkedCopy(dataset);
  const fs::path gt = copy / "mav0" / "state_groundtruth_estimate0" / "data.csv";
  fs::remove(gt);
  std::ofstream rows(gt);
  for (int i = 0; i < 10; ++i) rows << 1'000'000'000 + i * 50'000'000 << ",0,0,0,1,0,0,0\n";
  rows.close();
  const fs::path out = copy.parent_path() / "run";
  ASSERT_EQ(test::RunPerch(AddRunCommand, "run", RunArgs(copy, out)), kExitOk);
  const Json report = test::ReadJson(out / "report.json");
  EXPECT_EQ(report["metrics_errors"].size(), 2u) << report["metrics_errors"].dump();
  EXPECT_TRUE(report["metrics"].empty());
  for (const char* file :
       {"map.ply", "landing.png", "landing_sites.json", "report.md", "trajectory_frames.tum"}) {
    EXPECT_TRUE(fs::exists(out / file)) << file;
  }
  EXPECT_FALSE(fs::exists(out / "eval.json"));
}

}  // namespace
}  // namespace perch::tools
