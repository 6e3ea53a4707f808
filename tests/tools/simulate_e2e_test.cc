#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/error.h"
#include "sim/flight_config.h"
#include "tests/support/test_data.h"
#include "tests/tools/run_support.h"

namespace perch::tools {
namespace {

int RunSimulate(const std::vector<std::string>& args) {
  return test::RunPerch(AddSimulateCommand, "simulate", args);
}

// A 1 s flight over a 12 x 12 m scene with 64 x 40 images.
std::filesystem::path WriteTinyScenario(const std::filesystem::path& dir) {
  const std::filesystem::path path = dir / "tiny.yaml";
  std::ofstream(path) << R"(seed: 5
scene:
  terrain: {size_x_m: 12.0, size_y_m: 12.0, cell_size_m: 0.05}
  texture: {texel_size_m: 0.02}
  obstacles: {num_boxes: 1, num_tables: 0, num_ramps: 0, num_rock_patches: 0,
              num_vegetation_patches: 0, num_pads: 1}
landing_truth: {cell_size_m: 0.5}
flight:
  duration_s: 1.0
  altitude: 3.0
  start_altitude: 3.0
  descent_altitude: 3.0
  initial_hover_s: 0.2
  final_hover_s: 0.2
  knot_spacing_s: 0.3
  speed: 1.0
  lawnmower: {lanes: 1, lane_length: 2.0}
sensors: {width: 64, height: 40, fx: 40.0, fy: 40.0, cx: 31.5, cy: 19.5}
)";
  return path;
}

TEST(SimulateCommandTest, WritesTheDatasetAndAppliesTheOverrides) {
  const std::filesystem::path dir = test::MakeTempDir();
  const std::filesystem::path config = WriteTinyScenario(dir);
  const std::filesystem::path out = dir / "out";
  EXPECT_EQ(RunSimulate({"--config", config.string(), "--out", out.string(), "--seed", "9",
                         "--duration", "1.5", "--quiet"}),
            kExitOk);
  const auto scenario = core::LoadConfigFile<sim::SimulationConfig>(out / "scenario.yaml");
  EXPECT_EQ(scenario.seed, 9);
  EXPECT_DOUBLE_EQ(scenario.flight.duration_s, 1.5);
  EXPECT_EQ(scenario.sensors.width, 64);
  EXPECT_TRUE(std::filesystem::exists(out / "mav0" / "cam1" / "data" / "1000000000000000000.png"));
  EXPECT_TRUE(std::filesystem::exists(out / "landing_truth" / "safe.png"));
}

TEST(SimulateCommandTest, RefusesANonEmptyFolderUnlessForced) {
  const std::filesystem::path dir = test::MakeTempDir();
  const std::filesystem::path config = WriteTinyScenario(dir);
  const std::filesystem::path out = dir / "out";
  std::filesystem::create_directories(out / "mav0" / "cam0" / "data");
  std::ofstream(out / "mav0" / "cam0" / "data" / "stale.png") << "old";
  std::ofstream(out / "notes.txt") << "keep me";
  try {
    RunSimulate({"--config", config.string(), "--out", out.string(), "--quiet"});
    FAIL() << "expected OutputError";
  } catch (const core::OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("is not empty; use --force"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(RunSimulate({"--config", config.string(), "--out", out.string(), "--quiet", "--force",
                         "--no-images"}),
            kExitOk);
  // --force replaced the earlier simulation's files and left the user's own alone.
  EXPECT_FALSE(std::filesystem::exists(out / "mav0" / "cam0" / "data" / "stale.png"));
  EXPECT_TRUE(std::filesystem::exists(out / "notes.txt"));
  EXPECT_TRUE(std::filesystem::exists(out / "mav0" / "imu0" / "data.csv"));
  EXPECT_TRUE(std::filesystem::is_empty(out / "mav0" / "cam0" / "data"));  // --no-images
}

TEST(SimulateCommandTest, BadOverridesAndPlansFailBeforeAnyOutput) {
  const std::filesystem::path dir = test::MakeTempDir();
  const std::filesystem::path config = WriteTinyScenario(dir);
  const std::filesystem::path out = dir / "out";
  // The two 0.2 s hovers take all of 0.4 s, leaving nothing for the survey.
  EXPECT_THROW(RunSimulate({"--config", config.string(), "--out", out.string(), "--duration", "0.4",
                            "--quiet"}),
               core::DegenerateInputError);
  EXPECT_FALSE(std::filesystem::exists(out));
  std::ofstream(dir / "bad.yaml") << "flight: {duration_s: 1.0, sped: 2.0}\n";
  try {
    RunSimulate({"--config", (dir / "bad.yaml").string(), "--out", out.string(), "--quiet"});
    FAIL() << "expected ConfigError";
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("speed"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace perch::tools
