#include "frontend/visual/visual_frontend_config.h"

#include <gtest/gtest.h>

#include "core/config.h"

namespace perch::frontend {
namespace {

TEST(VisualFrontendConfigTest, DefaultsAreValid) {
  EXPECT_NO_THROW(VisualFrontendConfig{}.Validate());
}

TEST(VisualFrontendConfigTest, ReadsYamlAndWritesItBack) {
  VisualFrontendConfig config;
  core::ApplyConfigYaml(
      "pyramid_levels: 4\n"
      "sparse_alignment: {coarsest_level: 3, robust: {loss: huber, threshold_sigmas: 2.0}}\n"
      "keyframe: {max_interval_s: 1.5}\n"
      "relocalization: {algorithm: epnp}\n",
      "test.yaml", &config);
  EXPECT_EQ(config.pyramid_levels, 4);
  EXPECT_EQ(config.sparse_alignment.coarsest_level, 3);
  EXPECT_EQ(config.sparse_alignment.robust.loss, RobustLoss::kHuber);
  EXPECT_DOUBLE_EQ(config.keyframe.max_interval_s, 1.5);
  EXPECT_EQ(config.relocalization.algorithm, AbsolutePoseAlgorithm::kEpnp);
  VisualFrontendConfig again;
  core::ApplyConfigYaml(core::ConfigToYaml(config), "written.yaml", &again);
  EXPECT_EQ(core::ConfigToYaml(again), core::ConfigToYaml(config));
}

TEST(VisualFrontendConfigTest, NamesTheOffendingKey) {
  VisualFrontendConfig config;
  try {
    core::ApplyConfigYaml("stereo: {min_depth_m: 5.0, max_depth_m: 2.0}\n", "test.yaml", &config);
    FAIL() << "expected a ConfigError";
  } catch (const core::ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("stereo.max_depth_m"), std::string::npos)
        << error.what();
    EXPECT_NE(std::string(error.what()).find("greater than min_depth_m"), std::string::npos);
  }
  EXPECT_THROW(core::ApplyConfigYaml("detector: {grid_cel_px: 20}\n", "test.yaml", &config),
               core::ConfigError);
}

TEST(VisualFrontendConfigTest, CrossSectionBounds) {
  VisualFrontendConfig config;
  config.pyramid_levels = 3;
  EXPECT_THROW(config.Validate(), core::ConfigValueError);  // coarsest level 4 needs 5 levels
  config.sparse_alignment.coarsest_level = 2;
  EXPECT_NO_THROW(config.Validate());
  config.detector.levels = 4;
  EXPECT_THROW(config.Validate(), core::ConfigValueError);
  config.detector.levels = 3;
  config.sparse_alignment.max_points = 5;  // fewer than min_points (10)
  EXPECT_THROW(config.Validate(), core::ConfigValueError);
  config.sparse_alignment.max_points = 0;  // all
  EXPECT_NO_THROW(config.Validate());
}

}  // namespace
}  // namespace perch::frontend
