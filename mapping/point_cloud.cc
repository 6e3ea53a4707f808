#include "mapping/point_cloud.h"

#include <string>

#include "core/error.h"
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

void CheckIntensityCount(const Intensities& intensities, size_t num_points, const char* what) {
  if (intensities.empty() || intensities.size() == num_points) return;
  throw core::InputError(std::string(what) + ": " + std::to_string(intensities.size()) +
                         " intensities for " + std::to_string(num_points) + " points");
}

Eigen::Vector3d Centroid(const PointCloud& cloud) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3f& p : cloud) sum += p.cast<double>();
  return cloud.empty() ? sum : Eigen::Vector3d(sum / static_cast<double>(cloud.size()));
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
  return VoxelDownsample(cloud, {}, voxel_size_m, nullptr);
}

PointCloud VoxelDownsample(const PointCloud& cloud, const Intensities& intensities,
                           double voxel_size_m, Intensities* intensities_out) {
  CheckIntensityCount(intensities, cloud.size(), "voxel downsampling");
  const bool shaded = !intensities.empty();
  if (intensities_out != nullptr) intensities_out->clear();
  const bool voxelize = voxel_size_m > 0.0;
  const double inv_size = voxelize ? 1.0 / voxel_size_m : 0.0;
  struct Sum {
    Eigen::Vector3d sum;
    double intensity;
    int count;
  };
  // Sized for a few points per voxel; both grow if needed.
  std::vector<Sum> sums;
  sums.reserve(voxelize ? cloud.size() / 4 : cloud.size());
  VoxelSlotMap slots(voxelize ? cloud.size() / 4 : 0);
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud[i];
    const double intensity = shaded ? intensities[i] : 0.0;
    if (!voxelize) {  // every finite point
      if (IsFinite(p)) sums.push_back({p.cast<double>(), intensity, 1});
      continue;
    }
    uint64_t key;
    if (!VoxelKeyOf(p, inv_size, &key)) continue;
    bool inserted;
    const uint32_t slot = slots.Insert(key, &inserted);
    if (inserted) sums.push_back({Eigen::Vector3d::Zero(), 0.0, 0});
    Sum& s = sums[slot];
    s.sum += p.cast<double>();
    s.intensity += intensity;
    ++s.count;
  }
  PointCloud out;
  out.reserve(sums.size());
  for (const Sum& s : sums) out.push_back((s.sum / s.count).cast<float>());
  if (shaded && intensities_out != nullptr) {
    intensities_out->reserve(sums.size());
    for (const Sum& s : sums) intensities_out->push_back(static_cast<float>(s.intensity / s.count));
  }
  return out;
}

}  // namespace perch::mapping
