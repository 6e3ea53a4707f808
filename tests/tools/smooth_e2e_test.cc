// `perch run` with run.record_measurements, then `perch smooth` of the recording, on the
// short simulated flight (configs/sim/short.yaml, 241 frames).

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/trajectory_io.h"
#include "tests/support/test_data.h"
#include "tests/tools/run_support.h"
#include "tools/g2o_pose_graph.h"
#include "tools/recorded_measurements.h"

namespace perch::tools {
namespace {

namespace fs = std::filesystem;

int Smooth(const fs::path& run, const std::string& pipeline, const fs::path& out,
           const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {
      "--run",    run.string(),
      "--config", (test::SourceDir() / "configs" / (pipeline + ".yaml")).string(),
      "--out",    out.string(),
      "--quiet"};
  args.insert(args.end(), extra.begin(), extra.end());
  return test::RunPerch(AddSmoothCommand, "smooth", args);
}

core::Trajectory Keyframes(const fs::path& dir) {
  return core::ReadTrajectory(dir / "trajectory_keyframes.tum", {}).poses;
}

double MaxPositionDifference(const core::Trajectory& a, const core::Trajectory& b) {
  EXPECT_EQ(a.size(), b.size());
  double max_m = 0.0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
    EXPECT_EQ(a[i].t_ns, b[i].t_ns);
    max_m =
        std::max(max_m, (a[i].T_world_body.translation() - b[i].T_world_body.translation()).norm());
  }
  return max_m;
}

TEST(SmoothE2eTest, RecordedRunSmoothsAgainWithAnyBackend) {
  const fs::path dir = test::MakeTempDir();
  const fs::path flight = dir / "flight";
  ASSERT_EQ(test::SimulateScenario("short", flight), kExitOk);
  const fs::path run = dir / "vio_batch";
  ASSERT_EQ(test::RunPerch(AddRunCommand, "run",
                           {"--dataset", flight.string(), "--config",
                            (test::SourceDir() / "configs" / "vio_batch.yaml").string(), "--out",
                            run.string(), "--quiet", "--set", "run.record_measurements=true",
                            "--set", "run.build_map=false"}),
            kExitOk);
  ASSERT_TRUE(fs::exists(run / "measurements" / "manifest.json"));
  const nlohmann::json manifest = test::ReadJson(run / "measurements" / "manifest.json");
  EXPECT_EQ(manifest["version"], kMeasurementsVersion);
  EXPECT_GT(manifest["keyframes"].get<int>(), 20);

  // The run's own backend reproduces its batch result.
  ASSERT_EQ(Smooth(run, "vio_batch", dir / "again"), kExitOk);
  EXPECT_LT(MaxPositionDifference(Keyframes(run), Keyframes(dir / "again")), 1e-6);
  const nlohmann::json again = test::ReadJson(dir / "again" / "report.json");
  EXPECT_GT(again["factors"]["imu"].get<int>(), 20) << again.dump();
  EXPECT_LT(again["metrics"]["ate_translation_rmse_m"].get<double>(), 0.03) << again.dump();
  EXPECT_TRUE(fs::exists(dir / "again" / "eval.json"));

  // The pose graph loads back with the smoothed poses.
  const G2oPoseGraph graph =
      ParseG2o(test::ReadText(dir / "again" / "pose_graph.g2o"), "pose_graph.g2o");
  const core::Trajectory smoothed = Keyframes(dir / "again");
  ASSERT_EQ(graph.vertices.size(), smoothed.size());
  EXPECT_EQ(graph.edges.size(), smoothed.size() - 1);  // odometry only: no ICP here
  for (size_t i = 0; i < smoothed.size(); ++i) {
    EXPECT_LT(
        (graph.vertices[i].T_world_body.translation() - smoothed[i].T_world_body.translation())
            .norm(),
        1e-9);
  }

  // Ablation: without the IMU factors (vo_batch's backend), and the window replayed.
  ASSERT_EQ(Smooth(run, "vo_batch", dir / "no_imu"), kExitOk);
  const nlohmann::json no_imu = test::ReadJson(dir / "no_imu" / "report.json");
  EXPECT_EQ(no_imu["factors"]["imu"], 0) << no_imu.dump();
  EXPECT_LT(no_imu["metrics"]["ate_translation_rmse_m"].get<double>(), 0.05) << no_imu.dump();
  EXPECT_GT(MaxPositionDifference(Keyframes(run), Keyframes(dir / "no_imu")), 1e-4);
  ASSERT_EQ(Smooth(run, "vio", dir / "window", {"--mode", "window"}), kExitOk);
  const nlohmann::json window = test::ReadJson(dir / "window" / "report.json");
  EXPECT_EQ(window["mode"], "window");
  EXPECT_EQ(window["keyframes_estimated"], manifest["keyframes"]);
  EXPECT_LT(window["metrics"]["ate_translation_rmse_m"].get<double>(), 0.05) << window.dump();

  // Without the recording there is nothing to smooth, and nothing is written.
  EXPECT_THROW(Smooth(flight, "vio_batch", dir / "none"), core::InputError);
  EXPECT_FALSE(fs::exists(dir / "none"));
}

}  // namespace
}  // namespace perch::tools
