#pragma once
// Ground-truth landing map, derived from the scene geometry itself.
//
// The map is a grid whose cell centres lie on terrain samples, every
// round(cell_size_m / terrain cell) samples; cell (ix, iy) is centred at
// (origin_x_m + ix * cell_size_m, origin_y_m + iy * cell_size_m). Cells whose footprint does
// not fit inside the terrain are left out, so every cell sees a full footprint.
//
// For each cell, over the terrain samples within the footprint disk (radius
// vehicle_radius_m + margin_m around the centre):
//  - a plane h = a + b x + c y is fitted to the heights by least squares;
//  - slope_deg = angle between the plane normal (-b, -c, 1) and vertical;
//  - roughness_m = RMS of the heights' residuals to that plane;
//  - step_m = largest height difference between two 4-neighbour samples (one terrain cell
//    apart) that both lie in the disk. A wall between samples shows up at its full height;
//    a smooth slope shows up as cell * tan(slope), far below any step threshold unless the
//    slope is near vertical;
//  - safe iff slope_deg <= max_slope_deg, roughness_m <= max_roughness_m and
//    step_m <= max_step_m.
// height_m is the terrain height at the cell centre.

#include <cstdint>
#include <filesystem>
#include <vector>

#include "sim/scene_config.h"
#include "sim/terrain.h"

namespace perch::sim {

struct LandingTruth {
  LandingTruthConfig config;  // cell_size_m is the one actually used
  int num_x = 0;
  int num_y = 0;
  double origin_x_m = 0.0;  // centre of cell (0, 0)
  double origin_y_m = 0.0;
  // Row-major per cell, index iy * num_x + ix.
  std::vector<float> height_m;
  std::vector<float> slope_deg;
  std::vector<float> roughness_m;
  std::vector<float> step_m;
  std::vector<uint8_t> safe;  // 1 safe, 0 unsafe

  size_t Index(int ix, int iy) const { return static_cast<size_t>(iy) * num_x + ix; }
  double X(int ix) const { return origin_x_m + ix * config.cell_size_m; }
  double Y(int iy) const { return origin_y_m + iy * config.cell_size_m; }
};

// Throws core::DegenerateInputError when the footprint does not fit into the terrain;
// config must be Validate()d.
LandingTruth ComputeLandingTruth(const Scene& scene, const LandingTruthConfig& config);

// Writes into `dir` (created if missing), each file atomically:
//   landing_truth.yaml  grid size, cell size, origin, footprint, thresholds, file list
//   height.tiff, slope_deg.tiff, roughness_m.tiff, step_m.tiff   float32, one per cell
//   height_mm.png       uint16, (height - height_offset_m) in millimetres (offset in YAML)
//   safe.png            uint8 mask, 255 safe / 0 unsafe
//   slope_ok.png, roughness_ok.png, step_ok.png   uint8 masks of the single criteria
// Image row iy / column ix is cell (ix, iy), so y grows downwards in an image viewer.
// Throws core::OutputError on failure.
void WriteLandingTruth(const LandingTruth& truth, const std::filesystem::path& dir);

// Reads what WriteLandingTruth wrote; throws core::InputError on missing or bad files.
LandingTruth ReadLandingTruth(const std::filesystem::path& dir);

}  // namespace perch::sim
