#pragma once
// Bounded voxel map of the world: one running-mean point per occupied voxel.
//
// Memory is bounded twice: points outside the cube of side extent_m centred on the world
// origin are dropped, and once max_voxels voxels exist new voxels are refused (both are
// counted). Revisiting a voxel only updates its mean and count, so flying over the same
// ground again does not grow the map.

#include <cstdint>
#include <vector>

#include "core/se3.h"
#include "mapping/point_cloud.h"
#include "mapping/voxel_key.h"

namespace perch::mapping {

struct VoxelMapConfig {
  double voxel_size_m = 0.05;
  double extent_m = 200.0;
  int64_t max_voxels = 20'000'000;

  template <class V>
  void Visit(V& v) {
    v("voxel_size_m", voxel_size_m);
    v("extent_m", extent_m);
    v("max_voxels", max_voxels);
  }
  void Validate() const;
};

struct VoxelMapStats {
  int64_t points_inserted = 0;  // fused into a voxel
  int64_t points_non_finite = 0;
  int64_t points_outside_extent = 0;
  int64_t points_map_full = 0;  // would have started a voxel beyond max_voxels
};

class VoxelMap {
 public:
  // `config` must be Validate()d.
  explicit VoxelMap(const VoxelMapConfig& config);

  // Fuses a cloud given in the camera (or any body) frame at pose T_world_cam.
  void Insert(const PointCloud& cloud_cam, const core::SE3d& T_world_cam);
  void Clear();

  size_t size() const { return voxels_.size(); }
  const VoxelMapStats& stats() const { return stats_; }
  const VoxelMapConfig& config() const { return config_; }

  // Voxel means in the world frame, ordered by voxel index (deterministic), with the
  // number of points each voxel fused if `counts` is given.
  PointCloud Points(std::vector<uint32_t>* counts = nullptr) const;

 private:
  struct Voxel {
    uint64_t key;
    Eigen::Vector3f mean_world;
    uint32_t count;
  };

  VoxelMapConfig config_;
  double inv_voxel_size_;
  float half_extent_;
  VoxelSlotMap slots_;
  std::vector<Voxel> voxels_;
  VoxelMapStats stats_;
};

}  // namespace perch::mapping
