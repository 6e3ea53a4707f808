#include "mapping/voxel_map.h"

#include <algorithm>
#include <string>

#include "core/config.h"

namespace perch::mapping {

void VoxelMapConfig::Validate() const {
  core::RequireConfig(voxel_size_m > 0.0, "voxel_size_m",
                      "must be positive (got " + std::to_string(voxel_size_m) + ")");
  core::RequireConfig(extent_m > 0.0, "extent_m",
                      "must be positive (got " + std::to_string(extent_m) + ")");
  // Voxel keys hold 2^20 voxels either side of the origin.
  core::RequireConfig(extent_m / voxel_size_m < 2.0 * kVoxelIndexLimit, "extent_m",
                      "spans more than 2^21 voxels of voxel_size_m");
  core::RequireConfig(max_voxels > 0 && max_voxels < 0xffffffffLL, "max_voxels",
                      "must be in [1, 2^32 - 1) (got " + std::to_string(max_voxels) + ")");
}

VoxelMap::VoxelMap(const VoxelMapConfig& config)
    : config_(config),
      inv_voxel_size_(1.0 / config.voxel_size_m),
      half_extent_(static_cast<float>(0.5 * config.extent_m)) {}

void VoxelMap::Insert(const PointCloud& cloud_cam, const core::SE3d& T_world_cam) {
  const Eigen::Matrix3f R = T_world_cam.rotationMatrix().cast<float>();
  const Eigen::Vector3f t = T_world_cam.translation().cast<float>();
  for (const Eigen::Vector3f& p_cam : cloud_cam) {
    if (!IsFinite(p_cam)) {
      ++stats_.points_non_finite;
      continue;
    }
    const Eigen::Vector3f p = R * p_cam + t;
    uint64_t key;
    if (p.cwiseAbs().maxCoeff() > half_extent_ || !VoxelKeyOf(p, inv_voxel_size_, &key)) {
      ++stats_.points_outside_extent;
      continue;
    }
    uint32_t slot = slots_.Find(key);
    if (slot == VoxelSlotMap::kNone) {
      if (static_cast<int64_t>(voxels_.size()) >= config_.max_voxels) {
        ++stats_.points_map_full;
        continue;
      }
      bool inserted;
      slot = slots_.Insert(key, &inserted);
      voxels_.push_back({key, p, 0});
    }
    Voxel& voxel = voxels_[slot];
    ++voxel.count;
    voxel.mean_world += (p - voxel.mean_world) / static_cast<float>(voxel.count);
    ++stats_.points_inserted;
  }
}

void VoxelMap::Clear() {
  slots_ = VoxelSlotMap();
  voxels_.clear();
  stats_ = VoxelMapStats();
}

PointCloud VoxelMap::Points(std::vector<uint32_t>* counts) const {
  std::vector<uint32_t> order(voxels_.size());
  for (uint32_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](uint32_t a, uint32_t b) { return voxels_[a].key < voxels_[b].key; });
  PointCloud points;
  points.reserve(order.size());
  if (counts != nullptr) counts->clear();
  for (const uint32_t i : order) {
    points.push_back(voxels_[i].mean_world);
    if (counts != nullptr) counts->push_back(voxels_[i].count);
  }
  return points;
}

}  // namespace perch::mapping
