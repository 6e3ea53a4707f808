#include "sim/height_pyramid.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>

namespace perch::sim {
namespace {

// Every top is exactly the highest sample over its node and the eight around it, border
// samples included, on a grid whose size is no multiple of any node size.
TEST(HeightPyramid, TopsAreTheMaximaOfTheNodeNeighbourhoods) {
  Heightfield terrain(301, 203, 0.1, -15.0, -10.0);
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> height(-1.0f, 1.0f);
  for (int iy = 0; iy < terrain.num_y(); ++iy) {
    for (int ix = 0; ix < terrain.num_x(); ++ix) terrain.At(ix, iy) = height(rng);
  }
  const HeightPyramid pyramid(terrain);
  int n = 1;
  for (int l = 0; l < HeightPyramid::kNumLevels; ++l) {
    n *= HeightPyramid::kFanOut;
    const HeightPyramid::Level& level = pyramid.level(l);
    ASSERT_EQ(level.node_cells, static_cast<float>(n));
    ASSERT_EQ(level.width, (terrain.num_x() - 1 + n - 1) / n);
    ASSERT_EQ(level.height, (terrain.num_y() - 1 + n - 1) / n);
    for (int j = 0; j < level.height; ++j) {
      for (int i = 0; i < level.width; ++i) {
        // Cells of nodes i - 1 .. i + 1 span samples n (i - 1) .. n (i + 2).
        float expected = std::numeric_limits<float>::lowest();
        for (int iy = std::max(n * (j - 1), 0); iy <= std::min(n * (j + 2), terrain.num_y() - 1);
             ++iy) {
          for (int ix = std::max(n * (i - 1), 0); ix <= std::min(n * (i + 2), terrain.num_x() - 1);
               ++ix) {
            expected = std::max(expected, terrain.At(ix, iy));
          }
        }
        ASSERT_EQ(pyramid.Top(l, i, j), expected) << "level " << l << " node " << i << ", " << j;
      }
    }
  }
}

}  // namespace
}  // namespace perch::sim
