// `perch run` checks the dataset, the config and the ground truth with perch info's limits
// before it processes a frame or creates its output folder; each case names the file.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "tests/support/test_data.h"
#include "tests/support/tiny_dataset.h"
#include "tests/tools/run_support.h"

namespace perch::tools {
namespace {

namespace fs = std::filesystem;

class RunCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::MakeTempDir();
    mav0_ = test::WriteTinyDataset(dir_, 20, 200);
  }

  // The InputError of `perch run` on the dataset, or "" when it ran; the output folder
  // must not exist afterwards.
  std::string RunError(const std::vector<std::string>& extra = {},
                       const std::string& config = "vo.yaml") {
    std::vector<std::string> args = {
        "--dataset", dir_.string(),  "--config", (test::SourceDir() / "configs" / config).string(),
        "--out",     out().string(), "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    std::string error;
    try {
      test::RunPerch(AddRunCommand, "run", args);
    } catch (const core::InputError& e) {
      error = e.what();
    }
    EXPECT_FALSE(fs::exists(out())) << "output created before the checks";
    return error;
  }

  fs::path out() const { return dir_ / "run"; }
  std::string Csv(const std::string& sensor) const {
    return (mav0_ / sensor / "data.csv").string();
  }
  void RemoveImage(const std::string& cam, int frame) const {
    const int64_t t_ns = test::kTinyT0Ns + frame * test::kTinyFramePeriodNs;
    fs::remove(mav0_ / cam / "data" / (std::to_string(t_ns) + ".png"));
  }

  fs::path dir_;
  fs::path mav0_;
};

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST_F(RunCommandTest, MissingImagesOverTheLimitStopBeforeProcessing) {
  RemoveImage("cam0", 3);
  RemoveImage("cam0", 7);
  const std::string error = RunError();
  EXPECT_TRUE(Contains(error, Csv("cam0") +
                                  ": 18 accepted, 2 rejected (2 missing file); more than 5 % of "
                                  "rows rejected"))
      << error;
}

TEST_F(RunCommandTest, StrictRefusesASingleMissingImage) {
  RemoveImage("cam1", 5);
  const std::string error = RunError({"--strict"});
  EXPECT_TRUE(Contains(error, Csv("cam1") +
                                  ": 19 accepted, 1 rejected (1 missing file); strict mode allows "
                                  "no rejected rows"))
      << error;
}

TEST_F(RunCommandTest, CutCameraTableIsHeldToTheLimit) {
  std::ofstream cam1(Csv("cam1"));
  for (int i = 0; i < 15; ++i) {
    const int64_t t_ns = test::kTinyT0Ns + i * test::kTinyFramePeriodNs;
    cam1 << t_ns << "," << t_ns << ".png\n";
  }
  cam1.close();
  const std::string error = RunError();
  EXPECT_TRUE(Contains(error, "stereo pairs: 15 accepted, 5 rejected (5 unpaired); more than 5 %"))
      << error;
}

TEST_F(RunCommandTest, EmptyCam0TableIsNamed) {
  std::ofstream(Csv("cam0"), std::ios::trunc).close();
  EXPECT_EQ(RunError(), Csv("cam0") + ": 0 accepted, 0 rejected; no usable frame, but " +
                            Csv("cam1") + " has 20");
}

TEST_F(RunCommandTest, GarbageImuTableIsNamed) {
  std::ofstream imu(Csv("imu0"));
  for (int i = 0; i < 10; ++i) imu << "garbage row " << i << "\n";
  imu.close();
  const std::string error = RunError({}, "vio.yaml");
  EXPECT_TRUE(Contains(error, Csv("imu0") + ": 0 accepted, 10 rejected (10 column count)"))
      << error;
  EXPECT_TRUE(Contains(error, Csv("imu0") + ":1: wrong column count (expected 7 columns, got 1)"))
      << error;
}

// Was "the flight has 0 IMU samples" (exit 4), naming no file.
TEST_F(RunCommandTest, EmptyImuTableIsNamedForImuPipelines) {
  std::ofstream(Csv("imu0"), std::ios::trunc).close();
  EXPECT_EQ(RunError({}, "vio.yaml"),
            Csv("imu0") +
                ": 0 IMU samples, but the pipeline uses the IMU (backend.factors.imu.enabled or "
                "run.gyro_rotation_prior)");
}

TEST_F(RunCommandTest, ConfigFolderIsBadInput) {
  std::string error;
  try {
    test::RunPerch(AddRunCommand, "run",
                   {"--dataset", dir_.string(), "--config",
                    (test::SourceDir() / "configs").string(), "--out", out().string(), "--quiet"});
  } catch (const core::InputError& e) {
    error = e.what();
  }
  EXPECT_EQ(error, (test::SourceDir() / "configs").string() + ": is a folder, not a file");
}

TEST_F(RunCommandTest, BadGroundTruthStopsBeforeProcessing) {
  const fs::path gt_dir = mav0_ / "state_groundtruth_estimate0";
  fs::create_directories(gt_dir);
  std::ofstream gt(gt_dir / "data.csv");
  gt << test::kTinyT0Ns << ",0,0,0,1,0,0,0\n";
  for (int i = 1; i < 5; ++i) gt << test::kTinyT0Ns + i << ",0,0,x,1,0,0,0\n";
  gt.close();
  const std::string error = RunError();
  EXPECT_TRUE(Contains(error, (gt_dir / "data.csv").string() +
                                  ": 1 accepted, 4 rejected (4 bad number); more than 5 %"))
      << error;
}

TEST_F(RunCommandTest, EmptyGroundTruthStopsBeforeProcessing) {
  const fs::path gt_dir = mav0_ / "state_groundtruth_estimate0";
  fs::create_directories(gt_dir);
  std::ofstream(gt_dir / "data.csv") << "#timestamp,p_x,p_y,p_z,q_w,q_x,q_y,q_z\n";
  const std::string error = RunError();
  EXPECT_TRUE(Contains(error, (gt_dir / "data.csv").string() + ": no poses")) << error;
}

}  // namespace
}  // namespace perch::tools
