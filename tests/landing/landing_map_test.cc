#include "landing/landing_map.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "core/config.h"

namespace perch::landing {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

// A size_m x size_m grid of 0.1 m cells; add_points(x, y, cloud) adds the points of the
// cell centred at (x, y).
mapping::ElevationGrid Grid(
    double size_m, const std::function<void(double, double, mapping::PointCloud*)>& add_points) {
  mapping::ElevationGridConfig config;
  config.cell_size_m = 0.1;
  config.size_x_m = config.size_y_m = size_m;
  mapping::ElevationGrid grid(config);
  mapping::PointCloud cloud;
  for (int iy = 0; iy < grid.num_y(); ++iy) {
    for (int ix = 0; ix < grid.num_x(); ++ix) add_points(grid.X(ix), grid.Y(iy), &cloud);
  }
  grid.Insert(cloud);
  return grid;
}

// One point per cell at height(x, y).
mapping::ElevationGrid Terrain(const std::function<double(double, double)>& height,
                               double size_m = 6.0) {
  return Grid(size_m, [&](double x, double y, mapping::PointCloud* cloud) {
    cloud->emplace_back(x, y, height(x, y));
  });
}

LandingConfig Config() {
  LandingConfig config;
  config.Validate();
  return config;
}

const LandingCell& CellAt(const LandingMap& map, double x, double y) {
  int ix, iy;
  EXPECT_TRUE(map.CellOf(x, y, &ix, &iy)) << x << ", " << y;
  return map.cells[map.Index(ix, iy)];
}

TEST(LandingMapTest, RampSlopeIsMeasuredAndClassified) {
  for (const double slope_deg : {5.0, 15.0}) {
    const double gradient = std::tan(slope_deg * kDegToRad);
    const LandingMap map = EvaluateLanding(
        Terrain([&](double x, double y) { return gradient * (0.6 * x + 0.8 * y); }), Config());
    const LandingCell& centre = CellAt(map, 0.0, 0.0);
    EXPECT_NEAR(centre.slope_deg, slope_deg, 1e-3);
    EXPECT_NEAR(centre.roughness_m, 0.0, 1e-4);
    // The largest 4-neighbour difference: one cell along y, 0.8 of the gradient.
    EXPECT_NEAR(centre.step_m, 0.1 * 0.8 * gradient, 1e-4);
    EXPECT_FLOAT_EQ(centre.coverage, 1.0f);
    if (slope_deg < 10.0) {
      EXPECT_EQ(centre.cls, CellClass::kSafe);
      EXPECT_EQ(centre.reasons, 0);
      EXPECT_EQ(ReasonText(centre, map.config), "");
    } else {
      EXPECT_EQ(centre.cls, CellClass::kUnsafe);
      EXPECT_EQ(centre.reasons, kSlope);
      EXPECT_EQ(ReasonText(centre, map.config), "slope 15 deg > 10");
      EXPECT_EQ(map.Count(CellClass::kSafe), 0u);
      EXPECT_TRUE(map.sites.empty());
    }
    // The border, where the footprint leaves the map, is unknown.
    const LandingCell& corner = map.cells[map.Index(0, 0)];
    EXPECT_EQ(corner.cls, CellClass::kUnknown);
    EXPECT_EQ(corner.reasons, kLowCoverage);
  }
}

TEST(LandingMapTest, BoxEdgesAreStepsAndTheBoxIsFoundByItsHeight) {
  // A 0.3 m box over [1, 2] x [-0.5, 0.5] on flat ground.
  const auto box = [](double x, double y) {
    return (x > 1.0 && x < 2.0 && std::abs(y) < 0.5) ? 0.3 : 0.0;
  };
  const LandingMap map = EvaluateLanding(Terrain(box), Config());
  // Footprint radius 0.4 m: cells within 0.4 m of an edge see the step.
  const LandingCell& near_edge = CellAt(map, 0.75, 0.0);
  EXPECT_EQ(near_edge.cls, CellClass::kUnsafe);
  EXPECT_TRUE(near_edge.reasons & kStep);
  EXPECT_NEAR(near_edge.step_m, 0.3, 1e-5);
  const LandingCell& on_edge = CellAt(map, 1.05, 0.0);
  EXPECT_EQ(on_edge.cls, CellClass::kUnsafe);
  EXPECT_NEAR(on_edge.step_m, 0.3, 1e-5);
  EXPECT_GT(on_edge.roughness_m, 0.02);
  EXPECT_EQ(CellAt(map, 0.45, 0.0).cls, CellClass::kSafe);  // 0.55 m from the edge
  EXPECT_EQ(CellAt(map, -2.0, 1.5).cls, CellClass::kSafe);
  // The top (1 m wide) has no point farther than 0.4 m from all edges except its centre
  // row and column, which are flat: safe.
  const LandingCell& top = CellAt(map, 1.45, 0.0);
  EXPECT_EQ(top.cls, CellClass::kSafe);
  EXPECT_NEAR(top.height_m, 0.3, 1e-6);
  // Sites avoid the box: none within footprint + clearance of it.
  ASSERT_FALSE(map.sites.empty());
  for (const LandingSite& site : map.sites) {
    EXPECT_EQ(CellAt(map, site.x_m, site.y_m).cls, CellClass::kSafe);
    EXPECT_GE(site.clearance_m, map.config.min_clearance_m);
  }
}

// Flat ground whose cells hold 4 points each, 3 cm either side of the cell height (a
// standard error of 1.7 cm), with one cell raised by `bump_m`.
mapping::ElevationGrid NoisyGroundWithBump(double bump_m) {
  return Grid(3.0, [&](double x, double y, mapping::PointCloud* cloud) {
    const double h = (std::abs(x) < 0.05 && std::abs(y) < 0.05) ? bump_m : 0.0;
    for (const double offset : {-0.03, -0.03, 0.03, 0.03}) cloud->emplace_back(x, y, h + offset);
  });
}

TEST(LandingMapTest, StepsWithinTheMapNoiseDoNotMakeGroundUnsafe) {
  // Raw, the 5.2 cm bump is a step over the 5 cm threshold; less 0.25 standard errors of
  // the difference (0.25 * 2.4 cm) it is not.
  LandingConfig raw = Config();
  raw.step_noise_sigmas = 0.0;
  const LandingCell& raw_bump = CellAt(EvaluateLanding(NoisyGroundWithBump(0.052), raw), 0.0, 0.0);
  EXPECT_EQ(raw_bump.cls, CellClass::kUnsafe);
  EXPECT_NEAR(raw_bump.step_m, 0.052, 1e-6);

  const LandingCell& bump = CellAt(EvaluateLanding(NoisyGroundWithBump(0.052), Config()), 0.0, 0.0);
  EXPECT_EQ(bump.cls, CellClass::kSafe) << ReasonText(bump, Config());
  EXPECT_NEAR(bump.step_m, 0.052 - 0.25 * std::sqrt(2.0 * 0.0012 / 4.0), 1e-6);
  // A 10 cm step stands well above the noise.
  const LandingCell& rock = CellAt(EvaluateLanding(NoisyGroundWithBump(0.10), Config()), 0.0, 0.0);
  EXPECT_EQ(rock.cls, CellClass::kUnsafe);
  EXPECT_TRUE(rock.reasons & kStep);
}

TEST(LandingMapTest, EmptyMapIsAllUnknown) {
  mapping::ElevationGridConfig config;
  config.cell_size_m = 0.1;
  config.size_x_m = config.size_y_m = 3.0;
  const LandingMap map = EvaluateLanding(mapping::ElevationGrid(config), Config());
  EXPECT_EQ(map.Count(CellClass::kUnknown), map.cells.size());
  EXPECT_EQ(map.CountReason(kNoData), map.cells.size());
  EXPECT_TRUE(map.sites.empty());
  EXPECT_EQ(ReasonText(map.cells[0], map.config), "no data at the centre");
}

TEST(LandingMapTest, HolesMakeTheirSurroundingsUnknown) {
  mapping::ElevationGrid grid = Terrain([](double, double) { return 0.0; });
  const LandingMap full = EvaluateLanding(grid, Config());
  // A grid with a 0.5 m hole at the origin: only points outside it.
  const mapping::ElevationGrid holed =
      Grid(6.0, [](double x, double y, mapping::PointCloud* cloud) {
        if (std::hypot(x, y) > 0.25) cloud->emplace_back(x, y, 0.0);
      });
  const LandingMap map = EvaluateLanding(holed, Config());
  EXPECT_EQ(CellAt(map, 0.0, 0.0).reasons, kNoData);
  const LandingCell& beside = CellAt(map, 0.35, 0.0);
  EXPECT_EQ(beside.cls, CellClass::kUnknown);
  EXPECT_EQ(beside.reasons, kLowCoverage);
  EXPECT_LT(beside.coverage, 0.9f);
  EXPECT_EQ(ReasonText(beside, map.config).rfind("coverage 0.", 0), 0u);
  EXPECT_EQ(CellAt(map, 1.0, 0.0).cls, CellClass::kSafe);
  EXPECT_EQ(CellAt(full, 0.35, 0.0).cls, CellClass::kSafe);
}

TEST(LandingMapTest, CellsWithTooManyRejectedPointsAreUnknown) {
  // Flat ground with 2 points per cell; the stereo also rejected 1 point (a third of the
  // cell's) in the cells within 0.25 m of the origin, 2 (a half) within 0.15 m.
  mapping::ElevationGrid grid = Grid(6.0, [](double x, double y, mapping::PointCloud* cloud) {
    cloud->emplace_back(x, y, 0.0);
    cloud->emplace_back(x, y, 0.0);
  });
  mapping::PointCloud rejected;
  size_t within = 0;
  for (int iy = 0; iy < grid.num_y(); ++iy) {
    for (int ix = 0; ix < grid.num_x(); ++ix) {
      const double r = std::hypot(grid.X(ix), grid.Y(iy));
      const int n = r < 0.15 ? 2 : (r < 0.25 ? 1 : 0);
      within += n > 0;
      for (int k = 0; k < n; ++k) rejected.emplace_back(grid.X(ix), grid.Y(iy), 0.0);
    }
  }
  grid.InsertRejected(rejected, core::SE3d());
  const LandingMap map = EvaluateLanding(grid, Config());  // at most 0.3 rejected
  const LandingCell& centre = CellAt(map, 0.0, 0.0);
  EXPECT_EQ(centre.cls, CellClass::kUnknown);
  EXPECT_EQ(centre.reasons, kRejected);
  EXPECT_EQ(ReasonText(centre, map.config), "too many points at the centre rejected by the stereo");
  EXPECT_EQ(map.CountReason(kRejected), within);
  EXPECT_GT(within, 10u);
  EXPECT_EQ(CellAt(map, 0.35, 0.0).reasons, kLowCoverage);  // its footprint holds them
  EXPECT_EQ(CellAt(map, 1.5, 0.0).cls, CellClass::kSafe);
  LandingConfig tolerant = Config();
  tolerant.max_rejected_fraction = 0.4;  // keeps the cells with 1 of 3 rejected
  const LandingMap tolerant_map = EvaluateLanding(grid, tolerant);
  EXPECT_GT(tolerant_map.CountReason(kRejected), 0u);
  EXPECT_LT(tolerant_map.CountReason(kRejected), within);
  tolerant.max_rejected_fraction = 1.0;
  EXPECT_EQ(EvaluateLanding(grid, tolerant).CountReason(kRejected), 0u);
  EXPECT_EQ(CellAt(EvaluateLanding(grid, tolerant), 0.0, 0.0).cls, CellClass::kSafe);
}

TEST(LandingMapTest, ClearanceIsTheDistanceToTheNearestCellThatIsNotSafe) {
  const auto pole = [](double x, double y) { return std::hypot(x - 0.5, y) < 0.1 ? 1.0 : 0.0; };
  const LandingMap map = EvaluateLanding(Terrain(pole, 10.0), Config());
  for (int iy = 0; iy < map.num_y; iy += 7) {
    for (int ix = 0; ix < map.num_x; ix += 5) {
      const LandingCell& cell = map.cells[map.Index(ix, iy)];
      if (cell.cls != CellClass::kSafe) continue;
      double nearest = 1e9;
      for (int y = -1; y <= map.num_y; ++y) {
        for (int x = -1; x <= map.num_x; ++x) {
          const bool inside = x >= 0 && y >= 0 && x < map.num_x && y < map.num_y;
          if (inside && map.cells[map.Index(x, y)].cls == CellClass::kSafe) continue;
          nearest = std::min(nearest, std::hypot(x - ix, y - iy) * map.cell_size_m);
        }
      }
      ASSERT_NEAR(cell.clearance_m, nearest, 1e-5) << ix << ", " << iy;
    }
  }
  // Ranked sites: best first, separated, at most max_candidates.
  ASSERT_EQ(map.sites.size(), static_cast<size_t>(map.config.max_candidates));
  for (size_t i = 1; i < map.sites.size(); ++i) {
    EXPECT_GE(map.sites[i - 1].score, map.sites[i].score);
    for (size_t j = 0; j < i; ++j) {
      EXPECT_GE(
          std::hypot(map.sites[i].x_m - map.sites[j].x_m, map.sites[i].y_m - map.sites[j].y_m),
          map.config.candidate_separation_m - 1e-9);
    }
  }
  EXPECT_NEAR(map.sites[0].score, 1.0, 1e-6);  // flat and at least 2 m from everything
}

TEST(LandingMapTest, ConfigValidationNamesTheKey) {
  LandingConfig config;
  config.min_coverage = 0.0;
  try {
    config.Validate();
    FAIL() << "expected a ConfigValueError";
  } catch (const core::ConfigValueError& e) {
    EXPECT_EQ(e.key(), "min_coverage");
  }
}

}  // namespace
}  // namespace perch::landing
