#pragma once
// Map fusion of `perch run`: keyframe clouds placed with final poses into the voxel map
// and an elevation grid covering it, and the landing evaluation of that grid.
//
// The grid covers the voxel map's x-y extent (landing.cell_size_m, at most
// landing.max_grid_size_m per axis) and is fed the keyframe clouds themselves, not the
// voxel means, so each cell averages every point that falls into it.

#include <cstdint>
#include <map>
#include <memory>

#include "core/se3.h"
#include "landing/landing_map.h"
#include "mapping/elevation_grid.h"
#include "mapping/mapping_config.h"
#include "mapping/point_cloud.h"
#include "mapping/voxel_map.h"
#include "tools/stage_timings.h"

namespace perch::tools {

// A keyframe's dense stereo in the rectified left camera frame: its cloud and the points
// the residual gate dropped (mapping::DenseStereoResult::gated_rect0).
struct KeyframeCloud {
  mapping::PointCloud points;
  mapping::PointCloud rejected;
};

struct FusedMap {
  int64_t keyframes = 0;             // clouds fused (those with a pose)
  mapping::PointCloud points_world;  // voxel means
  mapping::VoxelMapStats voxel_stats;
  std::unique_ptr<mapping::ElevationGrid> grid;
  landing::LandingMap landing;
};

// `clouds_cam` per keyframe time in the camera frame T_world_cam places; keyframes missing
// from `T_world_cam` are skipped. Rejected points only count in the grid cells' `rejected`.
// Per-keyframe fusion and the landing evaluation are timed into `timings` when given ("map fusion",
// "landing evaluation").
FusedMap FuseKeyframeClouds(const std::map<int64_t, KeyframeCloud>& clouds_cam,
                            const std::map<int64_t, core::SE3d>& T_world_cam,
                            const mapping::MappingConfig& mapping,
                            const landing::CloudLandingConfig& landing,
                            StageTimings* timings = nullptr);

}  // namespace perch::tools
