// `perch run` on the real EuRoC excerpt (V1_01_easy_micro: 95 stereo frames while the MAV
// sits on the ground, rotors spinning): every frame tracked, the estimate within 2 cm and
// 0.5 deg of the ground truth after SE(3) alignment, and a map built.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"

#include "tests/support/test_data.h"
#include "tests/tools/run_support.h"

namespace perch::tools {
namespace {

namespace fs = std::filesystem;

void ExpectStillMavTracked(const std::string& pipeline) {
  PERCH_REQUIRE_SHARED_DATA(dataset, "euroc/V1_01_easy_micro");
  const fs::path out = test::MakeTempDir() / pipeline;
  ASSERT_EQ(test::RunPerch(AddRunCommand, "run",
                           {"--dataset", dataset.string(), "--config",
                            (test::SourceDir() / "configs" / (pipeline + ".yaml")).string(),
                            "--out", out.string(), "--quiet"}),
            kExitOk);
  const nlohmann::json report = test::ReadJson(out / "report.json");
  const nlohmann::json& counters = report["counters"];
  EXPECT_EQ(counters["frames"], 95);
  EXPECT_EQ(counters["tracking_status"].value("tracking", 0), 94) << counters.dump();
  EXPECT_TRUE(counters["backend_rejections"].empty()) << counters.dump();
  EXPECT_GT(report["map"]["voxels"].get<int64_t>(), 1000) << report["map"].dump();
  EXPECT_TRUE(fs::exists(out / "landing.png"));
  for (const char* trajectory : {"keyframes", "frames"}) {
    const nlohmann::json& m = report["metrics"][trajectory];
    EXPECT_LT(m["ate_translation_rmse_m"].get<double>(), 0.02) << pipeline << " " << trajectory;
    EXPECT_LT(m["ate_rotation_rmse_deg"].get<double>(), 0.5) << pipeline << " " << trajectory;
  }
}

TEST(RunEurocDataTest, VoTracksTheStillMav) { ExpectStillMavTracked("vo"); }

TEST(RunEurocDataTest, RefusesANonEmptyOutputFolder) {
  PERCH_REQUIRE_SHARED_DATA(dataset, "euroc/V1_01_easy_micro");
  const fs::path out = test::MakeTempDir() / "occupied";
  fs::create_directories(out);
  std::ofstream(out / "notes.txt") << "keep me\n";
  EXPECT_THROW(test::RunPerch(AddRunCommand, "run",
                              {"--dataset", dataset.string(), "--config",
                               (test::SourceDir() / "configs" / "vo.yaml").string(), "--out",
                               out.string(), "--quiet", "--max-frames", "3"}),
               core::OutputError);
  EXPECT_TRUE(fs::exists(out / "notes.txt"));
}
TEST(RunEurocDataTest, VioTracksTheStillMav) { ExpectStillMavTracked("vio"); }

// ICP runs on the real clouds too (EuRoC looks forward, so the landing map means little);
// the map outputs are written.
TEST(RunEurocDataTest, VioIcpTracksTheStillMavAndWritesTheMap) { ExpectStillMavTracked("vio_icp"); }

}  // namespace
}  // namespace perch::tools
