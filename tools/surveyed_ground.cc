#include "tools/surveyed_ground.h"

#include <algorithm>
#include <cmath>

namespace perch::tools {
namespace {

// Where the image corners' rays meet level ground is found at most this far along a ray
// (rays near the horizon), plus this margin for relief.
constexpr double kMaxRayM = 20.0;
constexpr double kReliefMarginM = 1.0;

bool InImage(double x, double y, double z, const RectifiedPair& pair) {
  if (z <= 0.0) return false;
  const double u = pair.fx * x / z + pair.cx, v = pair.fy * y / z + pair.cy;
  return u >= 0.0 && v >= 0.0 && u <= pair.width - 1.0 && v <= pair.height - 1.0;
}

// Cells whose centre one pose images in both cameras are set to 1 in `imaged`.
void MarkImaged(const sim::LandingTruth& truth, const core::SE3d& T_world_left,
                const RectifiedPair& pair, std::vector<uint8_t>* imaged) {
  const Eigen::Vector3d c = T_world_left.translation();
  const double cell = truth.config.cell_size_m;
  // The grid index nearest to a coordinate, clamped to the grid.
  const auto index = [cell](double value, double origin, int n) {
    return std::clamp(static_cast<int>(std::lround((value - origin) / cell)), 0, n - 1);
  };
  const size_t below = truth.Index(index(c.x(), truth.origin_x_m, truth.num_x),
                                   index(c.y(), truth.origin_y_m, truth.num_y));
  const double ground_m = truth.height_m[below];
  // The x-y box of the view on level ground at the height below the camera.
  double x0 = c.x(), x1 = c.x(), y0 = c.y(), y1 = c.y();
  for (const double u : {0.0, pair.width - 1.0}) {
    for (const double v : {0.0, pair.height - 1.0}) {
      const Eigen::Vector3d ray =
          T_world_left.quaternion() *
          Eigen::Vector3d((u - pair.cx) / pair.fx, (v - pair.cy) / pair.fy, 1.0).normalized();
      const double t = ray.z() < 0.0 ? std::min((ground_m - c.z()) / ray.z(), kMaxRayM) : kMaxRayM;
      const Eigen::Vector3d p = c + std::max(t, 0.0) * ray;
      x0 = std::min(x0, p.x()), x1 = std::max(x1, p.x());
      y0 = std::min(y0, p.y()), y1 = std::max(y1, p.y());
    }
  }
  const core::SE3d T_left_world = T_world_left.inverse();
  const int ix0 = index(x0 - kReliefMarginM, truth.origin_x_m, truth.num_x);
  const int ix1 = index(x1 + kReliefMarginM, truth.origin_x_m, truth.num_x);
  const int iy0 = index(y0 - kReliefMarginM, truth.origin_y_m, truth.num_y);
  const int iy1 = index(y1 + kReliefMarginM, truth.origin_y_m, truth.num_y);
  for (int iy = iy0; iy <= iy1; ++iy) {
    for (int ix = ix0; ix <= ix1; ++ix) {
      const size_t k = truth.Index(ix, iy);
      if ((*imaged)[k]) continue;
      const Eigen::Vector3d p =
          T_left_world * Eigen::Vector3d(truth.X(ix), truth.Y(iy), truth.height_m[k]);
      if (InImage(p.x(), p.y(), p.z(), pair) &&
          InImage(p.x() - pair.baseline_m, p.y(), p.z(), pair)) {
        (*imaged)[k] = 1;
      }
    }
  }
}

}  // namespace

std::vector<uint8_t> SurveyedCells(const sim::LandingTruth& truth,
                                   const std::vector<core::SE3d>& T_world_left,
                                   const RectifiedPair& pair) {
  std::vector<uint8_t> imaged(static_cast<size_t>(truth.num_x) * truth.num_y, 0);
  if (imaged.empty()) return imaged;
  for (const core::SE3d& T : T_world_left) MarkImaged(truth, T, pair, &imaged);
  // Erode by the footprint disk: every cell a touchdown there would cover was imaged.
  const double radius = truth.config.footprint_radius_m() / truth.config.cell_size_m;
  const int r = static_cast<int>(std::floor(radius));
  std::vector<uint8_t> surveyed(imaged.size(), 0);
  for (int iy = r; iy < truth.num_y - r; ++iy) {
    for (int ix = r; ix < truth.num_x - r; ++ix) {
      bool all = true;
      for (int dy = -r; dy <= r && all; ++dy) {
        for (int dx = -r; dx <= r && all; ++dx) {
          if (dx * dx + dy * dy <= radius * radius)
            all = imaged[truth.Index(ix + dx, iy + dy)] != 0;
        }
      }
      surveyed[truth.Index(ix, iy)] = all ? 1 : 0;
    }
  }
  return surveyed;
}

}  // namespace perch::tools
