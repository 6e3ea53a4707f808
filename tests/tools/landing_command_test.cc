// `perch landing` on small synthetic map clouds: outputs, classification, bad input.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "mapping/ply_io.h"
#include "tests/support/test_data.h"
#include "tests/tools/run_support.h"

namespace perch::tools {
namespace {

namespace fs = std::filesystem;

// 6 x 6 m of flat ground every 2 cm, with a 1 x 1 m box 0.5 m tall in the +x half.
mapping::PointCloud GroundWithBox() {
  mapping::PointCloud cloud;
  for (float x = -3.0f; x <= 3.0f; x += 0.02f) {
    for (float y = -3.0f; y <= 3.0f; y += 0.02f) {
      const bool box = x > 1.0f && x < 2.0f && y > -0.5f && y < 0.5f;
      cloud.emplace_back(x, y, box ? 0.5f : 0.0f);
    }
  }
  return cloud;
}

TEST(LandingCommandTest, FlatGroundIsSafeAndTheBoxIsNot) {
  const fs::path dir = test::MakeTempDir();
  mapping::WritePly(dir / "map.ply", GroundWithBox());
  const fs::path out = dir / "landing";
  ASSERT_EQ(test::RunPerch(AddLandingCommand, "landing",
                           {"--map", (dir / "map.ply").string(), "--out", out.string(), "--config",
                            (test::SourceDir() / "configs" / "landing.yaml").string()}),
            kExitOk);
  for (const char* name : {"landing.png", "landing_sites.json", "landing_map.ply", "config.yaml"}) {
    EXPECT_TRUE(fs::exists(out / name)) << name;
  }
  const nlohmann::json sites = test::ReadJson(out / "landing_sites.json");
  ASSERT_FALSE(sites["sites"].empty()) << sites.dump();
  for (const nlohmann::json& site : sites["sites"]) {
    // Every candidate keeps its footprint (0.4 m) off the box.
    const double x = site["x_m"], y = site["y_m"];
    const double dx = std::max({1.0 - x, 0.0, x - 2.0}), dy = std::max({-0.5 - y, 0.0, y - 0.5});
    EXPECT_GT(std::hypot(dx, dy), 0.4) << site.dump();
  }
}

TEST(LandingCommandTest, EmptyOrMissingMapsAreInputErrors) {
  const fs::path dir = test::MakeTempDir();
  mapping::WritePly(dir / "empty.ply", {});
  for (const char* name : {"empty.ply", "missing.ply"}) {
    EXPECT_THROW(test::RunPerch(AddLandingCommand, "landing",
                                {"--map", (dir / name).string(), "--out", (dir / "out").string()}),
                 core::InputError)
        << name;
  }
  EXPECT_FALSE(fs::exists(dir / "out"));
}

}  // namespace
}  // namespace perch::tools
