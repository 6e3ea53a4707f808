#include "tools/map_fusion.h"

#include "core/stopwatch.h"

namespace perch::tools {
namespace {

using Clock = core::SteadyClock;

using core::MsSince;

}  // namespace

FusedMap FuseKeyframeClouds(const std::map<int64_t, KeyframeCloud>& clouds_cam,
                            const std::map<int64_t, core::SE3d>& T_world_cam,
                            const mapping::MappingConfig& mapping,
                            const landing::CloudLandingConfig& landing, StageTimings* timings) {
  FusedMap fused;
  mapping::VoxelMap voxels(mapping.voxel_map);
  for (const auto& [t_ns, cloud_cam] : clouds_cam) {
    const auto pose = T_world_cam.find(t_ns);
    if (pose == T_world_cam.end()) continue;
    const Clock::time_point start = Clock::now();
    voxels.Insert(cloud_cam.points, pose->second);
    if (timings != nullptr) timings->Add("map fusion", MsSince(start));
    ++fused.keyframes;
  }
  fused.points_world = voxels.Points();
  fused.voxel_stats = voxels.stats();

  const Clock::time_point start = Clock::now();
  fused.grid = std::make_unique<mapping::ElevationGrid>(
      mapping::GridCoveringCloud(fused.points_world, landing.cell_size_m, landing.max_grid_size_m));
  for (const auto& [t_ns, cloud_cam] : clouds_cam) {
    const auto pose = T_world_cam.find(t_ns);
    if (pose == T_world_cam.end()) continue;
    fused.grid->Insert(cloud_cam.points, pose->second);
    fused.grid->InsertRejected(cloud_cam.rejected, pose->second);
  }
  fused.landing = landing::EvaluateLanding(*fused.grid, landing.landing);
  if (timings != nullptr) timings->Add("landing evaluation", MsSince(start));
  return fused;
}

}  // namespace perch::tools
