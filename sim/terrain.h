#pragma once
// Synthetic scene: a heightfield terrain with obstacles and a ground texture.
//
// World frame: z up (gravity along -z), terrain height h(x, y). The terrain is a regular
// grid of height samples; between samples the surface is the bilinear interpolation of the
// four surrounding samples (this is the surface the renderer intersects and landing truth
// measures).
//
// Obstacles are written into the heightfield, so overhangs do not exist:
//  - box: a level top at ground(centre) + height over a rotated rectangle, vertical walls
//    (one cell wide in the bilinear surface).
//  - table: a top slab on legs; as a heightfield only the raised flat top is visible, so it
//    is the same geometry as a box (tables differ in their default sizes and albedo).
//  - ramp: a wedge over a rotated rectangle rising along its length at slope_deg from
//    ground(low end) to length * tan(slope) above it, ending in a vertical drop.
//  - rock patch: rubble, a disk of randomly placed half-ellipsoid rocks up to height_m.
//  - vegetation: low plants, a disk of high-frequency height noise of peak height_m.
//  - pad: a level square at ground(centre), blended into the terrain over a short border.
// Boxes, tables and ramps never lower the ground (height = max(ground, obstacle)).
//
// Randomness: std::mt19937_64 seeded explicitly, turned into numbers with our own
// arithmetic (no std::*_distribution, whose output differs between standard libraries), so
// a seed gives the same scene everywhere.

#include <cstdint>
#include <vector>

#include "sim/scene_config.h"
#include "sim/texture.h"

namespace perch::sim {

class Heightfield {
 public:
  Heightfield() = default;
  // num_x x num_y samples, all zero; sample (ix, iy) is at (origin_x + ix * cell,
  // origin_y + iy * cell).
  Heightfield(int num_x, int num_y, double cell_size_m, double origin_x_m, double origin_y_m);

  int num_x() const { return num_x_; }
  int num_y() const { return num_y_; }
  double cell_size_m() const { return cell_size_m_; }
  double origin_x_m() const { return origin_x_m_; }
  double origin_y_m() const { return origin_y_m_; }
  double max_x_m() const { return origin_x_m_ + (num_x_ - 1) * cell_size_m_; }
  double max_y_m() const { return origin_y_m_ + (num_y_ - 1) * cell_size_m_; }
  double X(int ix) const { return origin_x_m_ + ix * cell_size_m_; }
  double Y(int iy) const { return origin_y_m_ + iy * cell_size_m_; }

  float At(int ix, int iy) const { return heights_[Index(ix, iy)]; }
  float& At(int ix, int iy) { return heights_[Index(ix, iy)]; }
  // Row-major samples, index iy * num_x + ix.
  const std::vector<float>& heights() const { return heights_; }

  bool Contains(double x, double y) const;
  // Bilinear height; points outside the grid take the height of the nearest border point.
  double Height(double x, double y) const;

 private:
  size_t Index(int ix, int iy) const { return static_cast<size_t>(iy) * num_x_ + ix; }

  int num_x_ = 0;
  int num_y_ = 0;
  double cell_size_m_ = 1.0;
  double origin_x_m_ = 0.0;
  double origin_y_m_ = 0.0;
  std::vector<float> heights_;
};

enum class ObstacleType { kBox, kTable, kRamp, kRocks, kVegetation, kPad };

struct Obstacle {
  ObstacleType type = ObstacleType::kBox;
  double x_m = 0.0;  // centre of the footprint
  double y_m = 0.0;
  // Box, table, ramp: rectangle sides (length along the obstacle's x axis, which a ramp
  // climbs). Rocks, vegetation: diameter in both. Pad: side in both.
  double length_m = 0.0;
  double width_m = 0.0;
  double yaw_rad = 0.0;    // rotation of the obstacle's x axis from world x, about z
  double height_m = 0.0;   // box/table top above ground; tallest rock; plant height
  double slope_deg = 0.0;  // ramps only
  uint64_t seed = 0;       // rocks and vegetation: layout of the rubble / plants

  // Radius of a disk around the centre that contains the footprint.
  double BoundingRadius() const;
};

struct Scene {
  Heightfield terrain;
  Texture texture;
  std::vector<Obstacle> obstacles;
  // Range of terrain.heights(), for ray clipping.
  float min_height_m = 0.0f;
  float max_height_m = 0.0f;
};

// The obstacles of `config` for `seed`: the random ones first, then the explicit lists.
std::vector<Obstacle> PlaceObstacles(const SceneConfig& config, uint64_t seed);

// Terrain (base relief + obstacles) and texture. Deterministic in (config, seed). Throws
// core::InputError when a texture image cannot be read; config must be Validate()d.
Scene BuildScene(const SceneConfig& config, uint64_t seed);
// As above with the obstacle list given (e.g. edited PlaceObstacles output).
Scene BuildScene(const SceneConfig& config, const std::vector<Obstacle>& obstacles, uint64_t seed);

}  // namespace perch::sim
