// `perch run` with the shipped vio pipeline on flights that are hard for the IMU side:
// - one that starts in motion (configs/sim/inflight.yaml, cut to 8 s: 2.5 m/s at the first
//   frame, no hover): the visual-inertial start is a moving one, within 2 s, with gravity
//   and velocity close to the truth, and the keyframes are tracked within centimetres;
// - one whose camera stamps are 10 ms late (configs/sim/short.yaml with the fault): with
//   backend.factors.time_offset on, the offset is recovered within 1 ms.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/support/test_data.h"
#include "tests/tools/run_support.h"

namespace perch::tools {
namespace {

namespace fs = std::filesystem;

TEST(RunInflightE2eTest, VioStartsInMotion) {
  const fs::path dir = test::MakeTempDir();
  const fs::path flight = dir / "flight";
  ASSERT_EQ(test::RunPerch(
                AddSimulateCommand, "simulate",
                {"--config", (test::SourceDir() / "configs" / "sim" / "inflight.yaml").string(),
                 "--duration", "8", "--out", flight.string(), "--quiet"}),
            kExitOk);
  const fs::path out = dir / "vio";
  ASSERT_EQ(test::RunPerch(AddRunCommand, "run",
                           {"--dataset", flight.string(), "--config",
                            (test::SourceDir() / "configs" / "vio.yaml").string(), "--out",
                            out.string(), "--quiet"}),
            kExitOk);
  const nlohmann::json report = test::ReadJson(out / "report.json");
  const nlohmann::json& init = report["initialization"];
  ASSERT_TRUE(init["done"].get<bool>()) << init.dump();
  EXPECT_EQ(init["mode"], "moving");
  EXPECT_LT(init["after_first_frame_s"].get<double>(), 2.0);
  const nlohmann::json& truth = init["truth"];
  EXPECT_NEAR(truth["speed_m_s"].get<double>(), 2.5, 0.1);
  EXPECT_LT(truth["gravity_direction_error_deg"].get<double>(), 0.5) << truth.dump();
  EXPECT_LT(truth["velocity_error_m_s"].get<double>(), 0.05) << truth.dump();
  EXPECT_LT(report["metrics"]["keyframes"]["ate_translation_rmse_m"].get<double>(), 0.03)
      << report["metrics"].dump();
  EXPECT_EQ(report["counters"]["frames_without_visual_pose"], 0);
}

void WriteText(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

TEST(RunInflightE2eTest, VioRecoversTheCameraTimeOffset) {
  const fs::path dir = test::MakeTempDir();
  const fs::path scenario = dir / "late_camera.yaml";
  WriteText(scenario, test::ReadText(test::SourceDir() / "configs" / "sim" / "short.yaml") +
                          "faults:\n  camera_time_offset_s: 0.01\n");
  const fs::path flight = dir / "flight";
  ASSERT_EQ(test::RunPerch(AddSimulateCommand, "simulate",
                           {"--config", scenario.string(), "--out", flight.string(), "--quiet"}),
            kExitOk);
  std::string pipeline = test::ReadText(test::SourceDir() / "configs" / "vio.yaml");
  const std::string off = "    time_offset:\n      enabled: false";
  ASSERT_NE(pipeline.find(off), std::string::npos);
  pipeline.replace(pipeline.find(off), off.size(), "    time_offset:\n      enabled: true");
  const fs::path config = dir / "vio_time_offset.yaml";
  WriteText(config, pipeline);
  const fs::path out = dir / "vio";
  ASSERT_EQ(test::RunPerch(AddRunCommand, "run",
                           {"--dataset", flight.string(), "--config", config.string(), "--out",
                            out.string(), "--quiet"}),
            kExitOk);
  const nlohmann::json report = test::ReadJson(out / "report.json");
  EXPECT_NEAR(report["initialization"]["time_offset_s"].get<double>(), 0.01, 0.001)
      << report["initialization"].dump();
  // Stamped in the IMU clock, the keyframes match the ground truth at true time.
  EXPECT_LT(report["metrics"]["keyframes"]["ate_translation_rmse_m"].get<double>(), 0.03)
      << report["metrics"].dump();
}

}  // namespace
}  // namespace perch::tools
