#pragma once
// Output files of a landing evaluation:
//   landing.png         top view (x right, y up): safe green, unsafe red, unknown grey,
//                       candidate sites as footprint circles with their rank, the
//                       trajectory (if given) as a polyline, a scale bar and a legend
//   landing_sites.json  grid, config, class and reason counts, ranked sites
//   landing_map.ply     the map points coloured by the class of their cell (points
//                       outside the grid grey)
// Each file is written atomically; errors are core::OutputError.

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "landing/landing_map.h"
#include "mapping/point_cloud.h"

namespace perch::landing {

inline constexpr mapping::Rgb kSafeColor = {46, 160, 67};
inline constexpr mapping::Rgb kUnsafeColor = {205, 45, 45};
inline constexpr mapping::Rgb kUnknownColor = {128, 128, 128};

void WriteLandingImage(const LandingMap& map, const std::vector<Eigen::Vector3d>& trajectory_world,
                       const std::filesystem::path& path);

std::string LandingSitesJson(const LandingMap& map);

void WriteLandingCloud(const LandingMap& map, const mapping::PointCloud& cloud_world,
                       const std::filesystem::path& path);

// All three into `dir` (created if missing).
void WriteLandingOutputs(const LandingMap& map, const mapping::PointCloud& cloud_world,
                         const std::vector<Eigen::Vector3d>& trajectory_world,
                         const std::filesystem::path& dir);

}  // namespace perch::landing
