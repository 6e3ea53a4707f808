#pragma once
// Pyramid of neighbourhood maxima over a Heightfield, for skipping empty space when casting
// rays at the bilinear surface (sim/renderer.h).
//
// Level l has nodes of kFanOut^(l + 1) cells on a side; node (i, j) covers cells
// [n i, n i + n) x [n j, n j + n), clipped to the grid. Top(l, i, j) is the highest sample of
// node (i, j) and of its eight neighbours (samples on node borders count for both sides), so
// the surface over any point within one node side of node (i, j) lies at or below it: a ray
// above Top stays clear of the surface until it descends to Top or travels one node sideways.

#include <vector>

#include "sim/terrain.h"

namespace perch::sim {

class HeightPyramid {
 public:
  static constexpr int kFanOut = 4;
  static constexpr int kNumLevels = 4;

  struct Level {
    int width = 0;  // nodes
    int height = 0;
    float node_cells = 1.0f;  // node side in cells
    float inv_node_cells = 1.0f;
    std::vector<float> top;  // row-major, j * width + i
  };

  HeightPyramid() = default;
  explicit HeightPyramid(const Heightfield& terrain);

  const Level& level(int l) const { return levels_[l]; }
  float Top(int l, int i, int j) const {
    return levels_[l].top[static_cast<size_t>(j) * levels_[l].width + i];
  }

 private:
  Level levels_[kNumLevels];
};

}  // namespace perch::sim
