#pragma once
// Landing-zone evaluation of an elevation grid (mapping/elevation_grid.h).
//
// Every grid cell is a candidate touchdown point for a vehicle whose footprint is a disk
// of radius vehicle_radius_m + margin_m around the cell centre. Over the observed cells in
// the disk (a cell is observed with at least min_cell_points points) the quantities are
// those of the simulator's ground truth (sim/landing_truth.h), computed the same way on
// cells instead of terrain samples, so the two compare directly:
//  - a plane h = a + b x + c y is fitted to the cells' mean heights by least squares;
//  - slope_deg: angle between the plane normal (-b, -c, 1) and vertical (gravity);
//  - roughness_m: RMS of the heights' residuals to that plane;
//  - step_m: largest height difference between two 4-neighbour cells (one cell apart)
//    that are both observed and both in the disk, less step_noise_sigmas standard errors
//    of that difference (each cell's standard error of the mean is sqrt(variance /
//    count); a one-point cell has none). Map noise alone makes steps: with many neighbour
//    pairs per footprint the largest raw difference often exceeds the threshold on flat
//    ground; a larger step_noise_sigmas gains recall but admits plants the stereo cannot
//    resolve, so the default keeps precision (docs/mapping.md: noise steps);
//  - coverage: fraction of the disk's cells that are observed (cells beyond the grid
//    count as unobserved).
// A cell counts as observed with at least min_cell_points points and at most
// max_rejected_fraction of its points rejected (ElevationCell::rejected: dense stereo's
// gated points, ground whose stereo windows misfit, such as plants).
// Classification: unknown if the centre cell is unobserved or coverage < min_coverage
// (unknown ground is never safe); otherwise unsafe if slope_deg > max_slope_deg,
// roughness_m > max_roughness_m or step_m > max_step_m, and safe if none holds.
// Each cell records why (reason bits).
//
// Clearance: distance from a cell centre to the nearest centre of a cell that is not safe
// (or to the first cell beyond the grid). Candidate sites are safe cells with clearance
// >= min_clearance_m, ranked by
//   score = 0.5 min(clearance / clearance_saturation_m, 1) + 0.5 quality,
//   quality = 1 - max(slope / max_slope, roughness / max_roughness, step / max_step),
// best first, at least candidate_separation_m apart, at most max_candidates.

#include <cstdint>
#include <string>
#include <vector>

#include "mapping/elevation_grid.h"

namespace perch::landing {

struct LandingConfig {
  double vehicle_radius_m = 0.3;
  double margin_m = 0.1;  // footprint radius = vehicle_radius_m + margin_m
  double max_slope_deg = 10.0;
  double max_roughness_m = 0.02;
  double max_step_m = 0.05;
  double step_noise_sigmas = 0.25;  // 0: raw height differences
  double min_coverage = 0.9;
  int min_cell_points = 1;
  double max_rejected_fraction = 0.3;  // of a cell's points (with rejected ones); 1 = off
  double min_clearance_m = 0.0;
  double clearance_saturation_m = 2.0;
  double candidate_separation_m = 2.0;
  int max_candidates = 10;

  double footprint_radius_m() const { return vehicle_radius_m + margin_m; }

  template <class V>
  void Visit(V& v) {
    v("vehicle_radius_m", vehicle_radius_m);
    v("margin_m", margin_m);
    v("max_slope_deg", max_slope_deg);
    v("max_roughness_m", max_roughness_m);
    v("max_step_m", max_step_m);
    v("step_noise_sigmas", step_noise_sigmas);
    v("min_coverage", min_coverage);
    v("min_cell_points", min_cell_points);
    v("max_rejected_fraction", max_rejected_fraction);
    v("min_clearance_m", min_clearance_m);
    v("clearance_saturation_m", clearance_saturation_m);
    v("candidate_separation_m", candidate_separation_m);
    v("max_candidates", max_candidates);
  }
  void Validate() const;
};

enum class CellClass : uint8_t { kUnknown = 0, kUnsafe = 1, kSafe = 2 };

// Reason bits of a cell's class (none for a safe cell).
enum CellReason : uint8_t {
  kNoData = 1,       // centre cell unobserved
  kLowCoverage = 2,  // coverage < min_coverage
  kSlope = 4,
  kRoughness = 8,
  kStep = 16,
  kRejected = 32,  // centre cell observed, but too many of its points were rejected
};

struct LandingCell {
  CellClass cls = CellClass::kUnknown;
  uint8_t reasons = kNoData;
  float height_m = 0.0f;  // centre cell's mean height (valid unless kNoData)
  float coverage = 0.0f;
  // Valid when the cell is safe or unsafe (not unknown).
  float slope_deg = 0.0f;
  float roughness_m = 0.0f;
  float step_m = 0.0f;
  float clearance_m = 0.0f;  // 0 unless safe
};

struct LandingSite {
  int ix = 0;
  int iy = 0;
  double x_m = 0.0;
  double y_m = 0.0;
  double z_m = 0.0;
  double clearance_m = 0.0;
  double score = 0.0;
  double slope_deg = 0.0;
  double roughness_m = 0.0;
  double step_m = 0.0;
};

struct LandingMap {
  LandingConfig config;
  // Geometry of the evaluated elevation grid (same cell convention).
  int num_x = 0;
  int num_y = 0;
  double cell_size_m = 0.0;
  double origin_x_m = 0.0;  // centre of cell (0, 0)
  double origin_y_m = 0.0;
  std::vector<LandingCell> cells;  // row-major, Index(ix, iy)
  std::vector<LandingSite> sites;  // ranked, best first

  size_t Index(int ix, int iy) const { return static_cast<size_t>(iy) * num_x + ix; }
  double X(int ix) const { return origin_x_m + ix * cell_size_m; }
  double Y(int iy) const { return origin_y_m + iy * cell_size_m; }
  // The cell containing (x, y); false outside.
  bool CellOf(double x, double y, int* ix, int* iy) const;
  size_t Count(CellClass cls) const;
  size_t CountReason(CellReason reason) const;
};

// `config` must be Validate()d. Throws core::DegenerateInputError when the footprint radius
// is smaller than a grid cell (a footprint must cover at least 5 cells).
LandingMap EvaluateLanding(const mapping::ElevationGrid& grid, const LandingConfig& config);

// Landing evaluation of a whole cloud (configs/landing.yaml): the grid covers the cloud's
// x-y bounding box, at most max_grid_size_m per axis around its centre.
struct CloudLandingConfig {
  double cell_size_m = 0.1;
  double max_grid_size_m = 200.0;
  LandingConfig landing;

  template <class V>
  void Visit(V& v) {
    v("cell_size_m", cell_size_m);
    v("max_grid_size_m", max_grid_size_m);
    v("landing", landing);
  }
  void Validate() const;
};

// A world-frame cloud (z up) -> elevation grid (mapping::GridCoveringCloud) ->
// EvaluateLanding. For a map fused with mapping::VoxelMap, pass VoxelMap::Points().
// `config` must be Validate()d.
LandingMap EvaluateLandingOnCloud(const mapping::PointCloud& cloud_world,
                                  const CloudLandingConfig& config);

// "safe", "unsafe", "unknown".
const char* CellClassName(CellClass cls);
// Why a cell is not safe, with its values, e.g. "slope 12.3 deg > 10; step 0.21 m > 0.05";
// "" for a safe cell.
std::string ReasonText(const LandingCell& cell, const LandingConfig& config);

}  // namespace perch::landing
