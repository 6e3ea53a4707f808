#include "sim/landing_truth.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>

#include "core/error.h"
#include "tests/support/test_data.h"

namespace perch::sim {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
constexpr double kRampSlopeDeg = 12.0;
constexpr double kBoxHeightM = 0.3;

// A level 12 x 12 m terrain with one ramp and one box, nothing random.
SceneConfig TestSceneConfig() {
  SceneConfig config;
  config.terrain.size_x_m = 12.0;
  config.terrain.size_y_m = 12.0;
  config.terrain.relief_m = 0.0;
  config.terrain.micro_relief_m = 0.0;
  config.texture.texel_size_m = 0.04;  // texture plays no part here
  ObstacleConfig& o = config.obstacles;
  o.num_boxes = o.num_tables = o.num_ramps = 0;
  o.num_rock_patches = o.num_vegetation_patches = o.num_pads = 0;
  o.ramps = {-3.0, 0.0, 4.0, 3.0, kRampSlopeDeg, 30.0};
  o.boxes = {3.0, 2.0, 1.6, 1.4, kBoxHeightM, 20.0};
  return config;
}

// Local coordinates of (x, y) in an obstacle's rectangle frame.
void Local(const Obstacle& o, double x, double y, double* lx, double* ly) {
  const double c = std::cos(o.yaw_rad), s = std::sin(o.yaw_rad);
  *lx = c * (x - o.x_m) + s * (y - o.y_m);
  *ly = -s * (x - o.x_m) + c * (y - o.y_m);
}

// Signed distance to the rectangle's boundary, positive inside.
double InsideDistance(const Obstacle& o, double x, double y) {
  double lx, ly;
  Local(o, x, y, &lx, &ly);
  const double ex = std::abs(lx) - 0.5 * o.length_m;
  const double ey = std::abs(ly) - 0.5 * o.width_m;
  if (ex <= 0.0 && ey <= 0.0) return -std::max(ex, ey);
  return -std::hypot(std::max(ex, 0.0), std::max(ey, 0.0));
}

class LandingTruthTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new Scene(BuildScene(TestSceneConfig(), 1));
    truth_ = new LandingTruth(ComputeLandingTruth(*scene_, LandingTruthConfig()));
  }
  static void TearDownTestSuite() {
    delete truth_;
    delete scene_;
  }
  const Obstacle& Find(ObstacleType type) const {
    for (const Obstacle& o : scene_->obstacles) {
      if (o.type == type) return o;
    }
    throw std::logic_error("obstacle missing");
  }

  static Scene* scene_;
  static LandingTruth* truth_;
};

Scene* LandingTruthTest::scene_ = nullptr;
LandingTruth* LandingTruthTest::truth_ = nullptr;

TEST_F(LandingTruthTest, GridCoversTheTerrainWithFullFootprints) {
  const LandingTruth& t = *truth_;
  EXPECT_DOUBLE_EQ(t.config.cell_size_m, 0.1);
  // 601 samples, footprint radius 20 samples, stride 5: (600 - 40) / 5 + 1 cells.
  EXPECT_EQ(t.num_x, 113);
  EXPECT_EQ(t.num_y, 113);
  EXPECT_NEAR(t.origin_x_m, -6.0 + 0.4, 1e-9);
  EXPECT_NEAR(t.X(t.num_x - 1), 6.0 - 0.4, 1e-9);
}

TEST_F(LandingTruthTest, RampCellsHaveTheRampSlope) {
  const LandingTruth& t = *truth_;
  const Obstacle& ramp = Find(ObstacleType::kRamp);
  const double r = t.config.footprint_radius_m();
  int checked = 0;
  for (int iy = 0; iy < t.num_y; ++iy) {
    for (int ix = 0; ix < t.num_x; ++ix) {
      if (InsideDistance(ramp, t.X(ix), t.Y(iy)) < r + 0.05) continue;
      const size_t k = t.Index(ix, iy);
      EXPECT_NEAR(t.slope_deg[k], kRampSlopeDeg, 0.1) << ix << " " << iy;
      EXPECT_LT(t.roughness_m[k], 1e-4);
      EXPECT_LT(t.step_m[k], 0.02 * std::tan(kRampSlopeDeg * kDegToRad) + 1e-5);
      EXPECT_EQ(t.safe[k], 0) << "12 deg exceeds max_slope_deg 10";
      ++checked;
    }
  }
  EXPECT_GT(checked, 200);
}

TEST_F(LandingTruthTest, CellsOverTheBoxEdgeAreUnsafeByStep) {
  const LandingTruth& t = *truth_;
  const Obstacle& box = Find(ObstacleType::kBox);
  const double r = t.config.footprint_radius_m();
  int edge = 0, top = 0;
  for (int iy = 0; iy < t.num_y; ++iy) {
    for (int ix = 0; ix < t.num_x; ++ix) {
      const double d = InsideDistance(box, t.X(ix), t.Y(iy));
      const size_t k = t.Index(ix, iy);
      if (std::abs(d) < r - 0.04) {
        // The disk holds samples at least two cells on either side of the wall.
        EXPECT_NEAR(t.step_m[k], kBoxHeightM, 1e-5) << ix << " " << iy;
        EXPECT_EQ(t.safe[k], 0);
        ++edge;
      } else if (d > r + 0.04) {
        EXPECT_NEAR(t.height_m[k], kBoxHeightM, 1e-6);
        EXPECT_EQ(t.step_m[k], 0.0f);
        EXPECT_EQ(t.safe[k], 1);
        ++top;
      }
    }
  }
  EXPECT_GT(edge, 100);
  EXPECT_GT(top, 20);
}

TEST_F(LandingTruthTest, FlatGroundFarFromObstaclesIsSafe) {
  const LandingTruth& t = *truth_;
  const double r = t.config.footprint_radius_m();
  int checked = 0;
  for (int iy = 0; iy < t.num_y; ++iy) {
    for (int ix = 0; ix < t.num_x; ++ix) {
      bool far = true;
      for (const Obstacle& o : scene_->obstacles) {
        far = far && std::hypot(t.X(ix) - o.x_m, t.Y(iy) - o.y_m) > o.BoundingRadius() + r + 0.05;
      }
      if (!far) continue;
      const size_t k = t.Index(ix, iy);
      EXPECT_EQ(t.slope_deg[k], 0.0f);
      EXPECT_EQ(t.roughness_m[k], 0.0f);
      EXPECT_EQ(t.step_m[k], 0.0f);
      EXPECT_EQ(t.safe[k], 1);
      ++checked;
    }
  }
  EXPECT_GT(checked, 5000);
}

TEST_F(LandingTruthTest, TheRampsHighEndIsAStep) {
  const LandingTruth& t = *truth_;
  const Obstacle& ramp = Find(ObstacleType::kRamp);
  // Centre of the ramp's high edge, where it drops by length * tan(slope) to the ground.
  const double x = ramp.x_m + 0.5 * ramp.length_m * std::cos(ramp.yaw_rad);
  const double y = ramp.y_m + 0.5 * ramp.length_m * std::sin(ramp.yaw_rad);
  const int ix = static_cast<int>(std::lround((x - t.origin_x_m) / t.config.cell_size_m));
  const int iy = static_cast<int>(std::lround((y - t.origin_y_m) / t.config.cell_size_m));
  const size_t k = t.Index(ix, iy);
  EXPECT_GT(t.step_m[k], 0.8);
  EXPECT_EQ(t.safe[k], 0);
}

TEST_F(LandingTruthTest, WritesImagesAndYamlThatReadBack) {
  const std::filesystem::path dir = test::MakeTempDir() / "truth";
  WriteLandingTruth(*truth_, dir);
  for (const char* name :
       {"landing_truth.yaml", "height.tiff", "height_mm.png", "slope_deg.tiff", "roughness_m.tiff",
        "step_m.tiff", "safe.png", "slope_ok.png", "roughness_ok.png", "step_ok.png"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / name)) << name;
  }
  const LandingTruth read = ReadLandingTruth(dir);
  EXPECT_EQ(read.num_x, truth_->num_x);
  EXPECT_EQ(read.num_y, truth_->num_y);
  EXPECT_DOUBLE_EQ(read.origin_x_m, truth_->origin_x_m);
  EXPECT_DOUBLE_EQ(read.config.cell_size_m, truth_->config.cell_size_m);
  EXPECT_DOUBLE_EQ(read.config.max_step_m, truth_->config.max_step_m);
  EXPECT_EQ(read.height_m, truth_->height_m);
  EXPECT_EQ(read.slope_deg, truth_->slope_deg);
  EXPECT_EQ(read.roughness_m, truth_->roughness_m);
  EXPECT_EQ(read.step_m, truth_->step_m);
  EXPECT_EQ(read.safe, truth_->safe);

  const cv::Mat safe = cv::imread((dir / "safe.png").string(), cv::IMREAD_UNCHANGED);
  const cv::Mat height_mm = cv::imread((dir / "height_mm.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(safe.type(), CV_8U);
  ASSERT_EQ(height_mm.type(), CV_16U);
  for (int iy = 0; iy < truth_->num_y; iy += 7) {
    for (int ix = 0; ix < truth_->num_x; ix += 7) {
      const size_t k = truth_->Index(ix, iy);
      EXPECT_EQ(safe.at<uint8_t>(iy, ix), truth_->safe[k] ? 255 : 0);
      // The ground is at 0, the lowest height, so the offset is 0.
      EXPECT_EQ(height_mm.at<uint16_t>(iy, ix), std::lround(truth_->height_m[k] * 1000.0));
    }
  }
}

TEST(LandingTruth, ReadRejectsAMissingFolder) {
  EXPECT_THROW(ReadLandingTruth(test::MakeTempDir() / "none"), core::InputError);
}

TEST(LandingTruth, FootprintLargerThanTheTerrainIsDegenerate) {
  SceneConfig config = TestSceneConfig();
  config.terrain.size_x_m = config.terrain.size_y_m = 1.0;
  config.obstacles.ramps.clear();
  config.obstacles.boxes.clear();
  const Scene scene = BuildScene(config, 1);
  LandingTruthConfig truth_config;
  truth_config.vehicle_radius_m = 0.6;
  EXPECT_THROW(ComputeLandingTruth(scene, truth_config), core::DegenerateInputError);
}

TEST(LandingTruth, MicroReliefKeepsOpenGroundSafe) {
  SceneConfig config = TestSceneConfig();
  config.terrain.size_x_m = config.terrain.size_y_m = 4.0;
  config.terrain.relief_m = 0.1;
  config.terrain.micro_relief_m = 0.002;
  config.obstacles.ramps.clear();
  config.obstacles.boxes.clear();
  const Scene scene = BuildScene(config, 3);
  const LandingTruth truth = ComputeLandingTruth(scene, LandingTruthConfig());
  for (size_t k = 0; k < truth.safe.size(); ++k) {
    EXPECT_LT(truth.roughness_m[k], 0.005);
    EXPECT_GT(truth.roughness_m[k], 0.0005);
    EXPECT_EQ(truth.safe[k], 1);
  }
}

}  // namespace
}  // namespace perch::sim
