// `perch run` end to end on the short simulated flight (configs/sim/short.yaml: 3 s hover,
// then a 16 m lane and a turn at 8 m; 241 frames), with the shipped vo, vio and vio_icp
// pipelines.
// One test simulates once and runs both (each test is its own process under ctest).

#include <gtest/gtest.h>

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

// `pipeline` names a shipped config, or is a path to a .yaml file.
nlohmann::json RunPipeline(const fs::path& flight, const std::string& pipeline, const fs::path& out,
                           const std::vector<std::string>& extra = {}) {
  const fs::path config = fs::path(pipeline).extension() == ".yaml"
                              ? fs::path(pipeline)
                              : test::SourceDir() / "configs" / (pipeline + ".yaml");
  std::vector<std::string> args = {"--dataset", flight.string(), "--config", config.string(),
                                   "--out",     out.string(),    "--quiet"};
  args.insert(args.end(), extra.begin(), extra.end());
  EXPECT_EQ(test::RunPerch(AddRunCommand, "run", args), kExitOk);
  for (const char* name :
       {"trajectory_frames.tum", "trajectory_keyframes.tum", "frames.csv", "config.yaml",
        "report.md", "eval.json", "eval.png", "map.ply", "landing.png", "landing_sites.json",
        "landing_map.ply", "elevation/height.tiff"}) {
    EXPECT_TRUE(fs::exists(out / name)) << pipeline << ": " << name;
  }
  return test::ReadJson(out / "report.json");
}

void ExpectTrackedThroughout(const nlohmann::json& report) {
  const nlohmann::json& counters = report["counters"];
  EXPECT_EQ(counters["frames"], 241);
  EXPECT_EQ(counters["tracking_status"].value("tracking", 0) +
                counters["tracking_status"].value("initialized", 0),
            241)
      << counters.dump();
  EXPECT_TRUE(counters["backend_rejections"].empty()) << counters.dump();
}

TEST(RunE2eTest, VoAndVioTrackTheShortFlightWithinCentimetres) {
  const fs::path dir = test::MakeTempDir();
  const fs::path flight = dir / "flight";
  ASSERT_EQ(test::SimulateScenario("short", flight), kExitOk);

  // About 20 m flown: 0.5 % is 10 cm; measured 0.7 cm (keyframes) and 1.7 cm (frames).
  const nlohmann::json vio = RunPipeline(flight, "vio", dir / "vio");
  ExpectTrackedThroughout(vio);
  EXPECT_EQ(vio["counters"]["keyframes_without_imu_segment"], 0);
  const nlohmann::json& vio_metrics = vio["metrics"];
  EXPECT_LT(vio_metrics["keyframes"]["ate_translation_rmse_m"].get<double>(), 0.03)
      << vio_metrics.dump();
  EXPECT_LT(vio_metrics["frames"]["ate_translation_rmse_m"].get<double>(), 0.05);
  EXPECT_LT(vio_metrics["keyframes"]["ate_rotation_rmse_deg"].get<double>(), 0.5);

  // ICP factors join the window; the map is compared with the landing truth.
  const nlohmann::json icp = RunPipeline(flight, "vio_icp", dir / "vio_icp");
  ExpectTrackedThroughout(icp);
  EXPECT_GT(icp["counters"]["icp_outcomes"].value("accepted", 0), 0) << icp["counters"].dump();
  EXPECT_LT(icp["metrics"]["keyframes"]["ate_translation_rmse_m"].get<double>(), 0.03)
      << icp["metrics"].dump();
  const nlohmann::json& map = icp["map"];
  EXPECT_EQ(map["keyframes_fused"], icp["counters"]["keyframes"]);
  for (const char* poses : {"estimated_poses", "true_poses"}) {
    const nlohmann::json& truth = map["truth"][poses];
    EXPECT_GT(truth["compared_cells"].get<int64_t>(), 1000) << truth.dump();
    EXPECT_GT(truth["flat_cells_count"].get<int64_t>(), 1000) << truth.dump();
    EXPECT_TRUE(truth["precision"].is_number()) << truth.dump();
  }

  // Measured 0.5 cm.
  const nlohmann::json vo = RunPipeline(flight, "vo", dir / "vo");
  ExpectTrackedThroughout(vo);
  EXPECT_LT(vo["metrics"]["keyframes"]["ate_translation_rmse_m"].get<double>(), 0.03)
      << vo["metrics"].dump();

  // Deterministic: the same run again writes the same trajectories, although the keyframe
  // job's timing relative to the frontend differs (images decoded beforehand, --preload).
  RunPipeline(flight, "vo", dir / "vo_again", {"--preload"});
  EXPECT_EQ(test::ReadText(dir / "vo" / "trajectory_keyframes.tum"),
            test::ReadText(dir / "vo_again" / "trajectory_keyframes.tum"));
  EXPECT_EQ(test::ReadText(dir / "vo" / "trajectory_frames.tum"),
            test::ReadText(dir / "vo_again" / "trajectory_frames.tum"));
  EXPECT_TRUE(test::ReadJson(dir / "vo_again" / "report.json")["images_preloaded"].get<bool>());

  // On one thread (the frontend waits for every update) the estimate is as good.
  std::string synchronous = test::ReadText(test::SourceDir() / "configs" / "vio.yaml");
  ASSERT_NE(synchronous.find("run:\n"), std::string::npos);
  synchronous.replace(synchronous.find("run:\n"), 5, "run:\n  backend_lag_frames: 0\n");
  const fs::path synchronous_path = dir / "vio_synchronous.yaml";
  std::ofstream(synchronous_path) << synchronous;
  const nlohmann::json vio0 = RunPipeline(flight, synchronous_path.string(), dir / "vio0");
  ExpectTrackedThroughout(vio0);
  EXPECT_LT(vio0["metrics"]["keyframes"]["ate_translation_rmse_m"].get<double>(), 0.03)
      << vio0["metrics"].dump();
  EXPECT_NE(
      test::ReadText(dir / "vio0" / "trajectory_frames.tum"),
      test::ReadText(dir / "vio" / "trajectory_frames.tum"));  // the frontend saw updates sooner
}

TEST(RunE2eTest, BadConfigFailsBeforeAnyOutput) {
  const fs::path dir = test::MakeTempDir();
  const fs::path config = dir / "bad.yaml";
  std::ofstream(config) << "backend:\n  window:\n    sise: 10\n";
  const fs::path out = dir / "run";
  try {
    test::RunPerch(AddRunCommand, "run",
                   {"--dataset", (dir / "no_dataset").string(), "--config", config.string(),
                    "--out", out.string(), "--quiet"});
    FAIL() << "no error";
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "bad.yaml:3:5: backend.window.sise: unknown key (did you mean 'size'?)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace perch::tools
