#include <gtest/gtest.h>

#include "core/config.h"
#include "core/error.h"
#include "landing/landing_map.h"
#include "tests/support/test_data.h"

namespace perch::landing {
namespace {

TEST(LandingConfigTest, ShippedConfigHoldsTheDefaults) {
  const CloudLandingConfig loaded =
      core::LoadConfigFile<CloudLandingConfig>(test::SourceDir() / "configs/landing.yaml");
  EXPECT_EQ(core::ConfigToYaml(loaded), core::ConfigToYaml(CloudLandingConfig()));
}

TEST(LandingConfigTest, EvaluatesACloudOnAGridFittedToIt) {
  mapping::PointCloud cloud;
  for (double y = 10.0; y < 14.0; y += 0.05) {
    for (double x = -3.0; x < 3.0; x += 0.05) cloud.emplace_back(x, y, 0.01 * x);
  }
  CloudLandingConfig config;
  config.Validate();
  const LandingMap map = EvaluateLandingOnCloud(cloud, config);
  EXPECT_NEAR(map.num_x * map.cell_size_m, 6.1, 0.15);
  EXPECT_NEAR(map.num_y * map.cell_size_m, 4.1, 0.15);
  int ix, iy;
  ASSERT_TRUE(map.CellOf(0.0, 12.0, &ix, &iy));
  EXPECT_EQ(map.cells[map.Index(ix, iy)].cls, CellClass::kSafe);
  EXPECT_NEAR(map.cells[map.Index(ix, iy)].slope_deg, 0.573, 0.01);
  ASSERT_FALSE(map.sites.empty());
  config.cell_size_m = 0.0;
  EXPECT_THROW(config.Validate(), core::ConfigValueError);
  config.cell_size_m = 0.5;  // above the 0.4 m footprint radius
  EXPECT_THROW(config.Validate(), core::ConfigValueError);
  mapping::ElevationGridConfig coarse;
  coarse.cell_size_m = 0.5;
  EXPECT_THROW(EvaluateLanding(mapping::ElevationGrid(coarse), config.landing),
               core::DegenerateInputError);
}

}  // namespace
}  // namespace perch::landing
