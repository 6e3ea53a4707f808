#pragma once
// The ground a flight surveyed, for comparing landing maps with the simulator's truth: a
// map can only classify ground its cameras imaged, so recall is counted over that ground
// and not over the map's bounding box (whose corners a lawn-mower flight never sees).

#include <cstdint>
#include <vector>

#include "core/se3.h"
#include "sim/landing_truth.h"

namespace perch::tools {

// A rectified stereo pair: the left camera (width x height pixels, pinhole fx fy cx cy)
// and the right one `baseline_m` along its x axis, with the same intrinsics.
struct RectifiedPair {
  int width = 0;
  int height = 0;
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  double baseline_m = 0.0;
};

// Per truth cell (row-major, truth.Index), 1 if every cell of its footprint disk (radius
// truth.footprint_radius_m) lies in the truth grid and its centre, at the true height,
// projects into both images of the pair from at least one of the left-camera poses
// T_world_left. Independent of the estimator: pass true poses (e.g. the ground truth
// every 50 ms), not keyframe estimates.
std::vector<uint8_t> SurveyedCells(const sim::LandingTruth& truth,
                                   const std::vector<core::SE3d>& T_world_left,
                                   const RectifiedPair& pair);

}  // namespace perch::tools
