#include "mapping/point_cloud.h"

#include "mapping/voxel_key.h"

namespace perch::mapping {

PointCloud FiniteOnly(const PointCloud& cloud) {
  PointCloud out;
  out.reserve(cloud.size());
  for (const Eigen::Vector3f& p : cloud) {
    if (IsFinite(p)) out.push_back(p);
  }
  return out;
}

PointCloud TransformCloud(const core::SE3d& T_a_b, const PointCloud& cloud_b) {
  const Eigen::Matrix3d R = T_a_b.rotationMatrix();
  const Eigen::Vector3d& t = T_a_b.translation();
  PointCloud cloud_a;
  cloud_a.reserve(cloud_b.size());
  for (const Eigen::Vector3f& p : cloud_b) {
    cloud_a.push_back((R * p.cast<double>() + t).cast<float>());
  }
  return cloud_a;
}

PointCloud VoxelDownsample(const PointCloud& cloud, double voxel_size_m) {
  if (!(voxel_size_m > 0.0)) return FiniteOnly(cloud);
  const double inv_size = 1.0 / voxel_size_m;
  struct Sum {
    Eigen::Vector3d sum;
    int count;
  };
  // Sized for a few points per voxel; both grow if needed.
  std::vector<Sum> sums;
  sums.reserve(cloud.size() / 4);
  VoxelSlotMap slots(cloud.size() / 4);
  for (const Eigen::Vector3f& p : cloud) {
    uint64_t key;
    if (!VoxelKeyOf(p, inv_size, &key)) continue;
    bool inserted;
    const uint32_t slot = slots.Insert(key, &inserted);
    if (inserted) sums.push_back({Eigen::Vector3d::Zero(), 0});
    Sum& s = sums[slot];
    s.sum += p.cast<double>();
    ++s.count;
  }
  PointCloud out;
  out.reserve(sums.size());
  for (const Sum& s : sums) out.push_back((s.sum / s.count).cast<float>());
  return out;
}

}  // namespace perch::mapping
