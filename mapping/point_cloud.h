#pragma once
// Point clouds as plain Eigen points, so the headers that frontend/ and tools/ include stay
// free of PCL. A cloud carries no frame; name it after its frame (`cloud_cam`,
// `cloud_world`).

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/se3.h"

namespace perch::mapping {

using PointCloud = std::vector<Eigen::Vector3f>;
// Gray levels of a cloud's points, in the cloud's order; empty when the cloud has none.
using Intensities = std::vector<float>;
using Rgb = std::array<uint8_t, 3>;

inline bool IsFinite(const Eigen::Vector3f& p) {
  return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z());
}

// The points with finite coordinates, in their order.
PointCloud FiniteOnly(const PointCloud& cloud);

// Throws core::InputError naming `what` unless `intensities` is empty or has one value per
// point of a cloud of `num_points`.
void CheckIntensityCount(const Intensities& intensities, size_t num_points, const char* what);

// The mean of the points (computed in double); zero for an empty cloud.
Eigen::Vector3d Centroid(const PointCloud& cloud);

// p_a = T_a_b * p_b for every point (computed in double).
PointCloud TransformCloud(const core::SE3d& T_a_b, const PointCloud& cloud_b);

// One point per occupied voxel of edge `voxel_size_m` (voxel (i, j, k) spans
// [i, i + 1) * voxel_size_m along x, likewise y and z): the centroid of its points.
// Non-finite points and points beyond the voxel index range (about +-1e6 voxels) are
// dropped. Voxels come in the order of their first point (deterministic for a given input).
// voxel_size_m <= 0 returns FiniteOnly(cloud).
PointCloud VoxelDownsample(const PointCloud& cloud, double voxel_size_m);
// The same, also averaging per voxel the intensities of the points (`intensities` empty or
// one per point, else core::InputError) into *intensities_out (empty if `intensities` is).
PointCloud VoxelDownsample(const PointCloud& cloud, const Intensities& intensities,
                           double voxel_size_m, Intensities* intensities_out);

}  // namespace perch::mapping
