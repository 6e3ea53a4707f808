#include "landing/landing_output.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "landing/landing_comparison.h"
#include "mapping/ply_io.h"
#include "tests/support/test_data.h"

namespace perch::landing {
namespace {

// 8 x 8 m of flat ground with a 0.5 m box over [1, 2] x [-1, 1].
double BoxHeight(double x, double y) {
  return (x > 1.0 && x < 2.0 && std::abs(y) < 1.0) ? 0.5 : 0.0;
}

mapping::PointCloud BoxCloud() {
  mapping::PointCloud cloud;
  for (double y = -3.98; y < 4.0; y += 0.04) {
    for (double x = -3.98; x < 4.0; x += 0.04) cloud.emplace_back(x, y, BoxHeight(x, y));
  }
  return cloud;
}

LandingMap BoxMap() {
  mapping::ElevationGridConfig grid_config;
  grid_config.size_x_m = grid_config.size_y_m = 8.0;
  mapping::ElevationGrid grid(grid_config);
  grid.Insert(BoxCloud());
  LandingConfig config;
  config.Validate();
  return EvaluateLanding(grid, config);
}

std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(LandingOutputTest, WritesImageJsonAndColouredCloud) {
  const LandingMap map = BoxMap();
  ASSERT_FALSE(map.sites.empty());
  const mapping::PointCloud cloud = BoxCloud();
  const auto dir = test::MakeTempDir() / "landing";
  WriteLandingOutputs(map, cloud, {{-3.0, -3.0, 5.0}, {0.0, 0.0, 5.0}, {3.0, 2.0, 5.0}}, dir);
  EXPECT_TRUE(std::filesystem::is_regular_file(dir / "landing.png"));
  const std::string json = ReadText(dir / "landing_sites.json");
  EXPECT_NE(json.find("\"sites\": [\n    {\"rank\": 1, "), std::string::npos) << json;
  EXPECT_NE(json.find("\"safe\": " + std::to_string(map.Count(CellClass::kSafe))),
            std::string::npos);
  EXPECT_NE(json.find("\"step\": " + std::to_string(map.CountReason(kStep))), std::string::npos);
  std::vector<mapping::Rgb> colors;
  const mapping::PointCloud read = mapping::ReadPly(dir / "landing_map.ply", &colors);
  ASSERT_EQ(read.size(), cloud.size());
  ASSERT_EQ(colors.size(), cloud.size());
  for (size_t i = 0; i < read.size(); i += 97) {
    int ix, iy;
    ASSERT_TRUE(map.CellOf(read[i].x(), read[i].y(), &ix, &iy));
    const CellClass cls = map.cells[map.Index(ix, iy)].cls;
    EXPECT_EQ(colors[i], cls == CellClass::kSafe     ? kSafeColor
                         : cls == CellClass::kUnsafe ? kUnsafeColor
                                                     : kUnknownColor);
  }
}

TEST(LandingOutputTest, EmptyMapGivesEmptySiteList) {
  mapping::ElevationGridConfig grid_config;
  grid_config.size_x_m = grid_config.size_y_m = 1.0;
  LandingConfig config;
  const LandingMap map = EvaluateLanding(mapping::ElevationGrid(grid_config), config);
  const std::string json = LandingSitesJson(map);
  EXPECT_NE(json.find("\"sites\": []"), std::string::npos) << json;
  EXPECT_NE(json.find("\"unknown\": 100"), std::string::npos) << json;
  const auto dir = test::MakeTempDir();
  WriteLandingOutputs(map, {}, {}, dir);
  EXPECT_TRUE(std::filesystem::is_regular_file(dir / "landing.png"));
}

// Truth from the geometry itself on a 0.2 m grid offset from the estimate's: safe where a
// disk of 0.3 m (less than the estimate's 0.4 m footprint, so that the estimate's safe
// cells are safe whatever the discretization) stays clear of the box edges.
SafetyMask BoxTruth() {
  SafetyMask truth;
  truth.cell_size_m = 0.2;
  truth.num_x = truth.num_y = 40;
  truth.origin_x_m = truth.origin_y_m = -3.9;
  const double r = 0.3;
  for (int iy = 0; iy < truth.num_y; ++iy) {
    for (int ix = 0; ix < truth.num_x; ++ix) {
      const double x = truth.origin_x_m + ix * truth.cell_size_m;
      const double y = truth.origin_y_m + iy * truth.cell_size_m;
      // Distance from (x, y) to the box outline.
      const double dx = std::max({1.0 - x, 0.0, x - 2.0}), dy = std::max(std::abs(y) - 1.0, 0.0);
      const bool inside = dx == 0.0 && dy == 0.0;
      const double to_edge =
          inside ? std::min({x - 1.0, 2.0 - x, 1.0 - std::abs(y)}) : std::hypot(dx, dy);
      truth.safe.push_back(to_edge > r);
    }
  }
  return truth;
}

TEST(LandingComparisonTest, EstimateOfTheBoxSceneAgreesWithItsTruth) {
  const LandingMap map = BoxMap();
  const LandingComparison c = CompareWithTruth(map, BoxTruth());
  EXPECT_EQ(c.compared(), 40 * 40);
  EXPECT_EQ(c.outside, 0);
  EXPECT_EQ(c.false_safe, 0);  // nothing unsafe is called safe
  EXPECT_DOUBLE_EQ(c.precision, 1.0);
  // Cells within a footprint of the map border are unknown to the estimate only.
  EXPECT_GT(c.unknown_truth_safe, 0);
  EXPECT_GT(c.recall, 0.75);
  EXPECT_GT(c.recall_observed, 0.9);
  EXPECT_LT(c.coverage, 1.0);
  EXPECT_NEAR(
      c.recall,
      static_cast<double>(c.true_safe) / (c.true_safe + c.missed_safe + c.unknown_truth_safe),
      1e-12);
}

TEST(LandingComparisonTest, CountsCellsOutsideAndRejectsBadMasks) {
  const LandingMap map = BoxMap();
  SafetyMask truth = BoxTruth();
  truth.origin_x_m = 100.0;  // entirely outside the estimate
  const LandingComparison c = CompareWithTruth(map, truth);
  EXPECT_EQ(c.outside, 40 * 40);
  EXPECT_EQ(c.compared(), 0);
  EXPECT_TRUE(std::isnan(c.precision));
  truth.safe.pop_back();
  EXPECT_THROW(CompareWithTruth(map, truth), core::InputError);
}

TEST(LandingComparisonTest, CountsMissedSafeCellsByTheirReasons) {
  const LandingMap map = BoxMap();
  const LandingComparison c = CompareWithTruth(map, BoxTruth());
  // An unknown cell has exactly one reason, an unsafe one at least one; the cells along
  // the map border lack coverage.
  EXPECT_EQ(c.missed_low_coverage + c.missed_no_data + c.missed_rejected, c.unknown_truth_safe);
  EXPECT_GE(c.missed_step + c.missed_roughness + c.missed_slope, c.missed_safe);
  EXPECT_GT(c.missed_low_coverage, 0);
}

TEST(LandingComparisonTest, ComparesOnlySelectedCells) {
  const LandingMap map = BoxMap();
  SafetyMask truth = BoxTruth();
  const LandingComparison all = CompareWithTruth(map, truth);
  // Select the inner 20 x 20 cells: no map border, so nothing is unknown there.
  truth.compared.assign(truth.safe.size(), 0);
  for (int iy = 10; iy < 30; ++iy) {
    for (int ix = 10; ix < 30; ++ix) truth.compared[static_cast<size_t>(iy) * truth.num_x + ix] = 1;
  }
  const LandingComparison inner = CompareWithTruth(map, truth);
  EXPECT_EQ(inner.compared(), 20 * 20);
  EXPECT_EQ(inner.not_selected, 40 * 40 - 20 * 20);
  EXPECT_EQ(inner.unknown_truth_safe, 0);
  EXPECT_LT(inner.true_safe, all.true_safe);
  EXPECT_GT(inner.recall, all.recall);
  truth.compared.pop_back();
  EXPECT_THROW(CompareWithTruth(map, truth), core::InputError);
}

}  // namespace
}  // namespace perch::landing
