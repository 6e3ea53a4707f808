// The shipped pipeline configs load and mean what their names say; bad keys and values
// are rejected with file, line and key.

#include <gtest/gtest.h>

#include <string>

#include "backend/backend_config.h"
#include "core/config.h"
#include "core/error.h"
#include "tests/support/test_data.h"

namespace perch::backend {
namespace {

BackendConfig LoadShipped(const std::string& name) {
  return core::LoadConfigSection<BackendConfig>(test::SourceDir() / "configs" / name, "backend");
}

std::string LoadError(const std::string& yaml) {
  BackendConfig config;
  try {
    core::ApplyConfigYaml(yaml, "test.yaml", &config);
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(BackendConfigTest, VioConfigLoads) {
  const BackendConfig config = LoadShipped("vio.yaml");
  EXPECT_TRUE(config.factors.visual.enabled);
  EXPECT_TRUE(config.factors.imu.enabled);
  EXPECT_FALSE(config.factors.icp.enabled);
  EXPECT_EQ(config.factors.visual.loss.type, factors::RobustLossType::kHuber);
  EXPECT_EQ(config.window.size, 10);
  EXPECT_TRUE(config.window.marginalization);
  EXPECT_TRUE(config.window.first_estimate_jacobians);
  EXPECT_EQ(config.solver.type, SolverType::kWindowSchur);
  EXPECT_EQ(config.solver.max_iterations, 8);
  EXPECT_FALSE(config.batch.enabled);
  EXPECT_EQ(config.batch.solver.type, SolverType::kSparseSchur);
}

TEST(BackendConfigTest, VoConfigIsVisualOnly) {
  const BackendConfig config = LoadShipped("vo.yaml");
  EXPECT_TRUE(config.factors.visual.enabled);
  EXPECT_FALSE(config.factors.imu.enabled);
  EXPECT_FALSE(config.factors.icp.enabled);
}

TEST(BackendConfigTest, ImuOnlyConfigHasNoVisualFactors) {
  const BackendConfig config = LoadShipped("imu_only.yaml");
  EXPECT_FALSE(config.factors.visual.enabled);
  EXPECT_TRUE(config.factors.imu.enabled);
  EXPECT_EQ(config.solver.type, SolverType::kDenseNormalCholesky);
  EXPECT_DOUBLE_EQ(config.factors.priors.velocity_sigma_m_s, 0.1);
}

TEST(BackendConfigTest, BatchVariantsDifferOnlyInTheBatchSwitch) {
  BackendConfig vio_batch = LoadShipped("vio_batch.yaml");
  EXPECT_TRUE(vio_batch.batch.enabled);
  vio_batch.batch.enabled = false;
  EXPECT_EQ(core::ConfigToYaml(vio_batch), core::ConfigToYaml(LoadShipped("vio.yaml")));
  BackendConfig vo_batch = LoadShipped("vo_batch.yaml");
  EXPECT_TRUE(vo_batch.batch.enabled);
  vo_batch.batch.enabled = false;
  EXPECT_EQ(core::ConfigToYaml(vo_batch), core::ConfigToYaml(LoadShipped("vo.yaml")));
}

TEST(BackendConfigTest, EffectiveConfigRoundTrips) {
  const BackendConfig config = LoadShipped("vio.yaml");
  BackendConfig reloaded;
  core::ApplyConfigYaml(core::ConfigToYaml(config), "effective.yaml", &reloaded);
  EXPECT_EQ(core::ConfigToYaml(reloaded), core::ConfigToYaml(config));
}

TEST(BackendConfigTest, RejectsUnknownKeysAndBadValues) {
  EXPECT_EQ(LoadError("window:\n  sise: 4\n"),
            "test.yaml:2:3: window.sise: unknown key (did you mean 'size'?)");
  EXPECT_EQ(LoadError("window:\n  size: 1\n"),
            "test.yaml:2:9: window.size: must be at least 2 (got 1)");
  EXPECT_EQ(LoadError("factors:\n  visual:\n    pixel_sigma_scale: 0\n"),
            "test.yaml:3:24: factors.visual.pixel_sigma_scale: must be finite and > 0 (got 0)");
  EXPECT_EQ(LoadError("factors:\n  visual: {enabled: false}\n  imu: {enabled: false}\n"
                      "  icp: {enabled: false}\n"),
            "test.yaml:2:3: factors: enable at least one of visual, imu, icp");
}

}  // namespace
}  // namespace perch::backend
