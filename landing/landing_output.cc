#include "landing/landing_output.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <system_error>

#include "core/atomic_file.h"
#include "core/error.h"
#include "mapping/ply_io.h"
#include "mapping/raster_image.h"

namespace perch::landing {
namespace {

using mapping::Rgb;

constexpr Rgb kBackground = {255, 255, 255};
constexpr Rgb kInk = {20, 20, 20};
constexpr Rgb kSiteColor = {255, 255, 255};
constexpr Rgb kTrajectoryColor = {30, 110, 255};
constexpr int kStripPx = 44;  // below the map: scale bar and legend

const Rgb& ClassColor(CellClass cls) {
  switch (cls) {
    case CellClass::kSafe:
      return kSafeColor;
    case CellClass::kUnsafe:
      return kUnsafeColor;
    case CellClass::kUnknown:
      break;
  }
  return kUnknownColor;
}

// The largest 1, 2 or 5 times a power of ten not above `value` (> 0).
double NiceLength(double value) {
  const double power = std::pow(10.0, std::floor(std::log10(value)));
  for (const double step : {5.0, 2.0, 1.0}) {
    if (step * power <= value) return step * power;
  }
  return power;
}

std::string LengthLabel(double length_m) {
  char text[32];
  std::snprintf(text, sizeof(text), length_m >= 1.0 ? "%.0f m" : "%.2g m", length_m);
  return text;
}

// JSON number; NaN and infinities (never produced for valid cells) become null.
std::string Json(double value) {
  if (!std::isfinite(value)) return "null";
  char text[32];
  std::snprintf(text, sizeof(text), "%.6g", value);
  return text;
}

}  // namespace

void WriteLandingImage(const LandingMap& map, const std::vector<Eigen::Vector3d>& trajectory_world,
                       const std::filesystem::path& path) {
  const int ppc = std::clamp(800 / std::max({map.num_x, map.num_y, 1}), 1, 40);
  const int map_w = map.num_x * ppc, map_h = map.num_y * ppc;
  mapping::RgbImage image(std::max(map_w, 420), map_h + kStripPx, kBackground);
  for (int iy = 0; iy < map.num_y; ++iy) {
    const int row = (map.num_y - 1 - iy) * ppc;  // +y up
    for (int ix = 0; ix < map.num_x; ++ix) {
      image.FillRect(ix * ppc, row, (ix + 1) * ppc, row + ppc,
                     ClassColor(map.cells[map.Index(ix, iy)].cls));
    }
  }
  const auto pixel = [&](double x, double y) {
    return Eigen::Vector2d((x - map.origin_x_m) / map.cell_size_m * ppc + 0.5 * ppc,
                           map_h - ((y - map.origin_y_m) / map.cell_size_m * ppc + 0.5 * ppc));
  };
  std::vector<Eigen::Vector2d> track;
  for (const Eigen::Vector3d& p : trajectory_world) track.push_back(pixel(p.x(), p.y()));
  image.DrawPolyline(track, kTrajectoryColor, 2);
  if (!track.empty()) image.DrawCircle(track.front(), 4.0, kTrajectoryColor, -1);
  const double footprint_px = map.config.footprint_radius_m() / map.cell_size_m * ppc;
  for (size_t rank = 0; rank < map.sites.size(); ++rank) {
    const Eigen::Vector2d centre = pixel(map.sites[rank].x_m, map.sites[rank].y_m);
    image.DrawCircle(centre, std::max(3.0, footprint_px), kSiteColor, 2);
    image.DrawCircle(centre, 2.0, kInk, -1);
    image.DrawText(std::to_string(rank + 1), centre + Eigen::Vector2d(footprint_px + 3, -3), 0.5,
                   kInk);
  }
  // Scale bar of about a fifth of the map width.
  const double bar_m = NiceLength(std::max(map_w, 5) / 5.0 / ppc * map.cell_size_m);
  const double bar_px = bar_m / map.cell_size_m * ppc;
  const int base = map_h + 28;
  image.FillRect(10, base - 4, 10 + static_cast<int>(std::lround(bar_px)), base, kInk);
  image.DrawText(LengthLabel(bar_m), {16.0 + bar_px, base + 1.0}, 0.45, kInk);
  int x = static_cast<int>(bar_px) + 80;
  for (const CellClass cls : {CellClass::kSafe, CellClass::kUnsafe, CellClass::kUnknown}) {
    image.FillRect(x, base - 12, x + 12, base, ClassColor(cls));
    image.DrawText(CellClassName(cls), {x + 16.0, base + 1.0}, 0.45, kInk);
    x += 100;
  }
  image.WritePng(path);
}

std::string LandingSitesJson(const LandingMap& map) {
  const LandingConfig& c = map.config;
  std::ostringstream out;
  out << "{\n  \"grid\": {\"num_x\": " << map.num_x << ", \"num_y\": " << map.num_y
      << ", \"cell_size_m\": " << Json(map.cell_size_m)
      << ", \"origin_x_m\": " << Json(map.origin_x_m)
      << ", \"origin_y_m\": " << Json(map.origin_y_m) << "},\n";
  out << "  \"config\": {\"vehicle_radius_m\": " << Json(c.vehicle_radius_m)
      << ", \"margin_m\": " << Json(c.margin_m) << ", \"max_slope_deg\": " << Json(c.max_slope_deg)
      << ", \"max_roughness_m\": " << Json(c.max_roughness_m)
      << ", \"max_step_m\": " << Json(c.max_step_m)
      << ", \"min_coverage\": " << Json(c.min_coverage)
      << ", \"min_cell_points\": " << c.min_cell_points
      << ", \"min_clearance_m\": " << Json(c.min_clearance_m) << "},\n";
  const double cell_area = map.cell_size_m * map.cell_size_m;
  out << "  \"cells\": {\"safe\": " << map.Count(CellClass::kSafe)
      << ", \"unsafe\": " << map.Count(CellClass::kUnsafe)
      << ", \"unknown\": " << map.Count(CellClass::kUnknown)
      << ", \"safe_area_m2\": " << Json(map.Count(CellClass::kSafe) * cell_area) << "},\n";
  out << "  \"reasons\": {\"no_data\": " << map.CountReason(kNoData)
      << ", \"low_coverage\": " << map.CountReason(kLowCoverage)
      << ", \"slope\": " << map.CountReason(kSlope)
      << ", \"roughness\": " << map.CountReason(kRoughness)
      << ", \"step\": " << map.CountReason(kStep)
      << ", \"rejected\": " << map.CountReason(kRejected) << "},\n";
  out << "  \"sites\": [";
  for (size_t i = 0; i < map.sites.size(); ++i) {
    const LandingSite& s = map.sites[i];
    out << (i == 0 ? "\n" : ",\n") << "    {\"rank\": " << i + 1 << ", \"x_m\": " << Json(s.x_m)
        << ", \"y_m\": " << Json(s.y_m) << ", \"z_m\": " << Json(s.z_m)
        << ", \"clearance_m\": " << Json(s.clearance_m) << ", \"score\": " << Json(s.score)
        << ", \"slope_deg\": " << Json(s.slope_deg) << ", \"roughness_m\": " << Json(s.roughness_m)
        << ", \"step_m\": " << Json(s.step_m) << "}";
  }
  out << (map.sites.empty() ? "]\n" : "\n  ]\n") << "}\n";
  return out.str();
}

void WriteLandingCloud(const LandingMap& map, const mapping::PointCloud& cloud_world,
                       const std::filesystem::path& path) {
  std::vector<Rgb> colors;
  colors.reserve(cloud_world.size());
  for (const Eigen::Vector3f& p : cloud_world) {
    int ix, iy;
    colors.push_back(map.CellOf(p.x(), p.y(), &ix, &iy)
                         ? ClassColor(map.cells[map.Index(ix, iy)].cls)
                         : kUnknownColor);
  }
  mapping::WritePly(path, cloud_world, &colors);
}

void WriteLandingOutputs(const LandingMap& map, const mapping::PointCloud& cloud_world,
                         const std::vector<Eigen::Vector3d>& trajectory_world,
                         const std::filesystem::path& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) {
    throw core::OutputError(dir.string() + ": cannot create the folder: " + error.message());
  }
  WriteLandingImage(map, trajectory_world, dir / "landing.png");
  core::WriteFileAtomic(dir / "landing_sites.json", LandingSitesJson(map));
  WriteLandingCloud(map, cloud_world, dir / "landing_map.ply");
}

}  // namespace perch::landing
