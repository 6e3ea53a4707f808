#include "mapping/mapping_config.h"

#include <gtest/gtest.h>

#include "core/config.h"
#include "tests/support/test_data.h"

namespace perch::mapping {
namespace {

TEST(MappingConfigTest, ShippedPipelineSectionIsValid) {
  const MappingConfig loaded =
      core::LoadConfigSection<MappingConfig>(test::SourceDir() / "configs/vio_icp.yaml", "mapping");
  EXPECT_GT(loaded.dense_stereo.num_disparities, 0);
}

TEST(MappingConfigTest, BadValuesAndKeysAreErrorsWithTheirPath) {
  MappingConfig config;
  try {
    core::ApplyConfigYaml("dense_stereo:\n  num_disparities: 20\n", "test.yaml", &config);
    FAIL() << "expected a ConfigError";
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("dense_stereo.num_disparities"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(core::ApplyConfigYaml("dense_stereo:\n  method: census\n", "test.yaml", &config),
               core::ConfigError);
  EXPECT_THROW(core::ApplyConfigYaml("voxel_map:\n  voxel_sise_m: 0.1\n", "test.yaml", &config),
               core::ConfigError);
}

}  // namespace
}  // namespace perch::mapping
