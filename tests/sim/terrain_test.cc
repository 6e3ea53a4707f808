#include "sim/terrain.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>

#include "core/config.h"
#include "core/error.h"
#include "tests/support/test_data.h"

namespace perch::sim {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

SceneConfig EmptyScene(double size_m) {
  SceneConfig config;
  config.terrain.size_x_m = size_m;
  config.terrain.size_y_m = size_m;
  config.texture.texel_size_m = 0.04;
  ObstacleConfig& o = config.obstacles;
  o.num_boxes = o.num_tables = o.num_ramps = 0;
  o.num_rock_patches = o.num_vegetation_patches = o.num_pads = 0;
  return config;
}

bool SameTexture(const Texture& a, const Texture& b) {
  if (a.num_levels() != b.num_levels()) return false;
  for (int j = 0; j < a.height(0); ++j) {
    for (int i = 0; i < a.width(0); ++i) {
      if (a.Texel(0, i, j) != b.Texel(0, i, j)) return false;
    }
  }
  return true;
}

TEST(Terrain, SameSeedGivesTheSameSceneAndOtherSeedsDiffer) {
  SceneConfig config = EmptyScene(12.0);
  config.obstacles.num_boxes = 2;
  config.obstacles.num_ramps = 1;
  config.obstacles.num_rock_patches = 1;
  config.obstacles.num_vegetation_patches = 1;
  config.obstacles.keep_clear_radius_m = 1.0;
  const Scene a = BuildScene(config, 42);
  const Scene b = BuildScene(config, 42);
  const Scene c = BuildScene(config, 43);
  EXPECT_EQ(a.terrain.heights(), b.terrain.heights());
  EXPECT_TRUE(SameTexture(a.texture, b.texture));
  ASSERT_EQ(a.obstacles.size(), b.obstacles.size());
  for (size_t i = 0; i < a.obstacles.size(); ++i) {
    EXPECT_EQ(a.obstacles[i].x_m, b.obstacles[i].x_m);
    EXPECT_EQ(a.obstacles[i].seed, b.obstacles[i].seed);
  }
  EXPECT_NE(a.terrain.heights(), c.terrain.heights());
  EXPECT_FALSE(SameTexture(a.texture, c.texture));
}

TEST(Terrain, GridIsCentredOnTheOrigin) {
  const Scene scene = BuildScene(EmptyScene(6.0), 1);
  EXPECT_EQ(scene.terrain.num_x(), 301);
  EXPECT_DOUBLE_EQ(scene.terrain.origin_x_m(), -3.0);
  EXPECT_NEAR(scene.terrain.max_y_m(), 3.0, 1e-12);
  EXPECT_TRUE(scene.terrain.Contains(2.99, -2.99));
  EXPECT_FALSE(scene.terrain.Contains(3.01, 0.0));
}

TEST(Terrain, HeightInterpolatesBilinearlyAndClampsOutside) {
  Heightfield terrain(3, 2, 0.5, 1.0, 2.0);
  terrain.At(0, 0) = 0.0f;
  terrain.At(1, 0) = 1.0f;
  terrain.At(2, 0) = 3.0f;
  terrain.At(0, 1) = 2.0f;
  terrain.At(1, 1) = 2.0f;
  terrain.At(2, 1) = 2.0f;
  EXPECT_DOUBLE_EQ(terrain.Height(1.25, 2.0), 0.5);
  EXPECT_DOUBLE_EQ(terrain.Height(1.25, 2.25), 0.5 * 0.5 + 0.5 * 2.0);
  EXPECT_DOUBLE_EQ(terrain.Height(2.0, 2.0), 3.0);
  EXPECT_DOUBLE_EQ(terrain.Height(5.0, 1.0), 3.0);  // clamped to sample (2, 0)
}

TEST(Terrain, ReliefHasTheConfiguredScale) {
  SceneConfig config = EmptyScene(20.0);
  config.terrain.relief_m = 0.4;
  config.terrain.micro_relief_m = 0.0;
  const Scene scene = BuildScene(config, 5);
  EXPECT_LE(scene.max_height_m, 0.4f);
  EXPECT_GE(scene.min_height_m, -0.4f);
  EXPECT_GT(scene.max_height_m - scene.min_height_m, 0.2f);
}

TEST(Terrain, ObstaclesHaveTheirConfiguredShape) {
  SceneConfig config = EmptyScene(16.0);
  config.terrain.relief_m = 0.3;
  config.terrain.micro_relief_m = 0.0;
  config.obstacles.boxes = {-4.0, -4.0, 1.0, 0.6, 0.5, 30.0};
  config.obstacles.tables = {4.0, 4.0, 1.5, 1.0, 0.8, 0.0};
  config.obstacles.ramps = {4.0, -4.0, 3.0, 1.5, 15.0, 90.0};
  config.obstacles.pads = {-4.0, 4.0, 2.0};
  const Scene flat = [&] {
    SceneConfig without = config;
    without.obstacles.boxes.clear();
    without.obstacles.tables.clear();
    without.obstacles.ramps.clear();
    without.obstacles.pads.clear();
    return BuildScene(without, 8);
  }();
  const Scene scene = BuildScene(config, 8);
  const Heightfield& t = scene.terrain;
  ASSERT_EQ(scene.obstacles.size(), 4u);

  // Box: level top 0.5 m above the ground at its centre, inside the rotated rectangle only.
  const double box_top = flat.terrain.Height(-4.0, -4.0) + 0.5;
  const double c = std::cos(30.0 * kDegToRad), s = std::sin(30.0 * kDegToRad);
  EXPECT_NEAR(t.Height(-4.0 + 0.45 * c, -4.0 + 0.45 * s), box_top, 1e-5);
  EXPECT_NEAR(t.Height(-4.0 - 0.25 * s, -4.0 + 0.25 * c), box_top, 1e-5);
  EXPECT_NEAR(t.Height(-4.0 + 0.55 * c, -4.0 + 0.55 * s),
              flat.terrain.Height(-4.0 + 0.55 * c, -4.0 + 0.55 * s), 1e-6);
  // Table: a raised flat top too.
  EXPECT_NEAR(t.Height(4.7, 4.45), flat.terrain.Height(4.0, 4.0) + 0.8, 1e-5);
  // Ramp, climbing along +y (yaw 90 deg): slope 15 deg from its low end at y = -5.5.
  const double low = flat.terrain.Height(4.0, -5.5);
  for (const double along : {0.5, 1.5, 2.9}) {
    EXPECT_NEAR(t.Height(4.0, -5.5 + along), low + along * std::tan(15.0 * kDegToRad), 1e-5);
  }
  // Pad: level at the ground height of its centre.
  const double level = flat.terrain.Height(-4.0, 4.0);
  for (const double dx : {-0.9, 0.0, 0.9}) {
    EXPECT_NEAR(t.Height(-4.0 + dx, 4.0 + 0.8), level, 1e-5);
  }
}

TEST(Terrain, RocksAndVegetationStayInTheirDisks) {
  SceneConfig config = EmptyScene(10.0);
  config.terrain.relief_m = 0.0;
  config.terrain.micro_relief_m = 0.0;
  config.obstacles.rock_patches = {-2.0, 0.0, 1.5, 0.2};
  config.obstacles.vegetation = {2.5, 0.0, 1.0, 0.1};
  const Scene scene = BuildScene(config, 3);
  const Heightfield& t = scene.terrain;
  double rock_max = 0.0, plant_max = 0.0, rock_covered = 0.0, rock_samples = 0.0;
  for (int iy = 0; iy < t.num_y(); ++iy) {
    for (int ix = 0; ix < t.num_x(); ++ix) {
      const double h = t.At(ix, iy);
      const double to_rocks = std::hypot(t.X(ix) + 2.0, t.Y(iy));
      const double to_plants = std::hypot(t.X(ix) - 2.5, t.Y(iy));
      if (to_plants < 1.0) {
        plant_max = std::max(plant_max, h);
      } else if (to_rocks < 1.5) {
        rock_max = std::max(rock_max, h);
        rock_covered += h > 0.0;
        ++rock_samples;
      } else if (to_rocks > 1.5 + 2.5 * 0.2) {  // rocks are at most 2.5 x as wide as tall
        ASSERT_EQ(h, 0.0f) << t.X(ix) << " " << t.Y(iy);
      }
    }
  }
  EXPECT_LE(rock_max, 0.2 + 1e-6);
  EXPECT_GT(rock_max, 0.1);
  EXPECT_GT(rock_covered / rock_samples, 0.3);
  EXPECT_LE(plant_max, 0.1 + 1e-6);
  EXPECT_GT(plant_max, 0.07);
}

TEST(Terrain, RandomObstaclesKeepApartAndClearOfTheOrigin) {
  SceneConfig config;
  config.terrain.size_x_m = config.terrain.size_y_m = 40.0;
  const std::vector<Obstacle> obstacles = PlaceObstacles(config, 17);
  const ObstacleConfig& c = config.obstacles;
  EXPECT_EQ(obstacles.size(),
            static_cast<size_t>(c.num_boxes + c.num_tables + c.num_ramps + c.num_rock_patches +
                                c.num_vegetation_patches + c.num_pads));
  for (size_t i = 0; i < obstacles.size(); ++i) {
    const Obstacle& a = obstacles[i];
    EXPECT_GT(std::hypot(a.x_m, a.y_m), c.keep_clear_radius_m + a.BoundingRadius());
    EXPECT_LT(std::abs(a.x_m) + a.BoundingRadius(), 20.0);
    EXPECT_LT(std::abs(a.y_m) + a.BoundingRadius(), 20.0);
    for (size_t j = 0; j < i; ++j) {
      const Obstacle& b = obstacles[j];
      EXPECT_GT(std::hypot(a.x_m - b.x_m, a.y_m - b.y_m), a.BoundingRadius() + b.BoundingRadius());
    }
  }
}

TEST(Texture, MipLevelsAverageAndSamplingHitsTexelCentres) {
  // 3 x 2 texels of 0.5 m at origin (1, 1).
  const Texture texture(3, 2, 0.5, 1.0, 1.0, {10, 20, 30, 40, 50, 60});
  ASSERT_EQ(texture.num_levels(), 3);
  EXPECT_EQ(texture.width(1), 2);
  EXPECT_EQ(texture.height(1), 1);
  EXPECT_EQ(texture.Texel(1, 0, 0), 30);  // (10 + 20 + 40 + 50) / 4
  EXPECT_EQ(texture.Texel(1, 1, 0), 45);  // the odd column averages with itself
  EXPECT_FLOAT_EQ(texture.SampleLevel(1.25, 1.25, 0), 10.0f);
  EXPECT_FLOAT_EQ(texture.SampleLevel(1.75, 1.75, 0), 50.0f);
  EXPECT_FLOAT_EQ(texture.SampleLevel(1.5, 1.25, 0), 15.0f);
  EXPECT_FLOAT_EQ(texture.SampleLevel(0.0, 0.0, 0), 10.0f);  // clamped
  EXPECT_FLOAT_EQ(texture.SampleAtLevel(1.25, 1.25, 0.5), 0.5f * (10.0f + 30.0f));
  // A 1 m footprint on 0.5 m texels is level 1.
  EXPECT_FLOAT_EQ(texture.Sample(1.5, 1.5, 1.0), texture.SampleLevel(1.5, 1.5, 1));
}

TEST(Texture, ImageFileIsTiledOverTheGround) {
  const std::filesystem::path path = test::MakeTempDir() / "ground.png";
  cv::Mat image(4, 5, CV_8U);
  for (int i = 0; i < 20; ++i) image.data[i] = static_cast<uint8_t>(10 * i);
  ASSERT_TRUE(cv::imwrite(path.string(), image));
  SceneConfig config = EmptyScene(1.0);
  config.terrain.relief_m = 0.0;
  config.terrain.micro_relief_m = 0.0;
  config.texture.image_path = path.string();
  config.texture.texel_size_m = 0.01;
  config.texture.image_texel_size_m = 0.01;
  const Scene scene = BuildScene(config, 1);
  for (int j = 0; j < 12; ++j) {
    for (int i = 0; i < 12; ++i)
      EXPECT_EQ(scene.texture.Texel(0, i, j), image.at<uint8_t>(j % 4, i % 5));
  }
  config.texture.image_path = (test::MakeTempDir() / "missing.png").string();
  EXPECT_THROW(BuildScene(config, 1), core::InputError);
}

TEST(SceneConfig, LoadsFromYamlAndRejectsBadObstacleLists) {
  SceneConfig config;
  core::ApplyConfigYaml("terrain:\n  size_x_m: 30\nobstacles:\n  boxes: [1, 2, 1, 1, 0.5, 0]\n",
                        "scene.yaml", &config);
  EXPECT_EQ(config.terrain.size_x_m, 30.0);
  EXPECT_EQ(config.obstacles.boxes.size(), 6u);
  try {
    SceneConfig bad;
    core::ApplyConfigYaml("obstacles:\n  boxes: [1, 2, 1, 1, 0.5]\n", "scene.yaml", &bad);
    FAIL() << "expected a ConfigError";
  } catch (const core::ConfigError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("scene.yaml:2:"));
    EXPECT_THAT(e.what(),
                ::testing::HasSubstr("obstacles.boxes: must hold groups of 6 numbers (got 5)"));
  }
  SceneConfig bad_range;
  bad_range.obstacles.ramp_slope_deg = {10.0, 70.0};
  EXPECT_THROW(bad_range.Validate(), core::ConfigValueError);
  LandingTruthConfig bad_truth;
  bad_truth.vehicle_radius_m = 0.0;
  EXPECT_THROW(bad_truth.Validate(), core::ConfigValueError);
}

}  // namespace
}  // namespace perch::sim
