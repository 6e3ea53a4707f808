#include "sim/height_pyramid.h"

#include <algorithm>
#include <limits>

namespace perch::sim {

HeightPyramid::HeightPyramid(const Heightfield& terrain) {
  const int num_cells_x = terrain.num_x() - 1;
  const int num_cells_y = terrain.num_y() - 1;
  // Node maxima of the level below, at first the samples themselves.
  std::vector<float> node_max(terrain.heights());
  int width = terrain.num_x();
  int height = terrain.num_y();
  int node_cells = 1;
  for (Level& level : levels_) {
    // Per axis a node gathers fan-out + 1 samples (its cells' far border is the next node's
    // near one) at the first level, and fan-out child nodes above it.
    const int span = node_cells == 1 ? kFanOut + 1 : kFanOut;
    node_cells *= kFanOut;
    level.node_cells = static_cast<float>(node_cells);
    level.inv_node_cells = 1.0f / level.node_cells;
    level.width = (num_cells_x + node_cells - 1) / node_cells;
    level.height = (num_cells_y + node_cells - 1) / node_cells;
    std::vector<float> parent(static_cast<size_t>(level.width) * level.height);
    for (int j = 0; j < level.height; ++j) {
      for (int i = 0; i < level.width; ++i) {
        float m = std::numeric_limits<float>::lowest();
        for (int b = j * kFanOut; b < std::min(j * kFanOut + span, height); ++b) {
          for (int a = i * kFanOut; a < std::min(i * kFanOut + span, width); ++a) {
            m = std::max(m, node_max[static_cast<size_t>(b) * width + a]);
          }
        }
        parent[static_cast<size_t>(j) * level.width + i] = m;
      }
    }
    level.top.resize(parent.size());
    for (int j = 0; j < level.height; ++j) {
      for (int i = 0; i < level.width; ++i) {
        float m = std::numeric_limits<float>::lowest();
        for (int b = std::max(j - 1, 0); b <= std::min(j + 1, level.height - 1); ++b) {
          for (int a = std::max(i - 1, 0); a <= std::min(i + 1, level.width - 1); ++a) {
            m = std::max(m, parent[static_cast<size_t>(b) * level.width + a]);
          }
        }
        level.top[static_cast<size_t>(j) * level.width + i] = m;
      }
    }
    node_max = std::move(parent);
    width = level.width;
    height = level.height;
  }
}

}  // namespace perch::sim
