#pragma once
// An image feature as the detector finds it and keyframes keep it.

#include <Eigen/Core>

namespace perch::frontend {

enum class FeatureType {
  kCorner,   // FAST corner: a 2D position
  kEdgelet,  // gradient-magnitude maximum: a position only along grad_dir
};

struct Feature {
  Eigen::Vector2d uv_px = Eigen::Vector2d::Zero();  // level-0 (full-resolution) pixel
  int level = 0;                                    // pyramid level it was detected at
  FeatureType type = FeatureType::kCorner;
  Eigen::Vector2d grad_dir = Eigen::Vector2d::UnitX();  // unit image gradient (edgelets)
  double score = 0.0;                                   // detector response
};

}  // namespace perch::frontend
