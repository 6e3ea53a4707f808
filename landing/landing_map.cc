#include "landing/landing_map.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "core/config.h"
#include "core/error.h"

namespace perch::landing {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

std::string Number(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.3g", value);
  return text;
}

// The footprint disk in cells: row dy in [-radius, radius] spans
// dx in [-half_width[dy + radius], half_width[dy + radius]] (as sim/landing_truth.cc).
struct Disk {
  int radius = 0;
  std::vector<int> half_width;
  int count = 0;
};

Disk MakeDisk(double radius_cells) {
  Disk disk;
  disk.radius = static_cast<int>(std::floor(radius_cells));
  const double r2 = radius_cells * radius_cells;
  for (int dy = -disk.radius; dy <= disk.radius; ++dy) {
    const int w = static_cast<int>(std::floor(std::sqrt(std::max(0.0, r2 - dy * dy))));
    disk.half_width.push_back(w);
    disk.count += 2 * w + 1;
  }
  return disk;
}

struct Footprint {
  int observed = 0;
  double slope_deg = 0.0;
  double roughness_m = 0.0;
  double step_m = 0.0;
  bool plane_ok = false;
};

// Plane fit and step over the observed cells in the disk around (ix, iy); see the header.
Footprint EvaluateFootprint(const mapping::ElevationGrid& grid, const std::vector<uint8_t>& known,
                            const Disk& disk, double step_noise_sigmas, int ix, int iy) {
  Footprint f;
  const double cell = grid.cell_size_m();
  const double centre = grid.cell(ix, iy).mean_m;
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  double sum_hh = 0.0;
  const auto height = [&](int x, int y) { return grid.cell(x, y).mean_m - centre; };
  const auto observed = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < grid.num_x() && y < grid.num_y() && known[grid.Index(x, y)];
  };
  const auto squared_error = [&](int x, int y) {
    const mapping::ElevationCell& c = grid.cell(x, y);
    return c.count > 1 ? static_cast<double>(c.variance_m2()) / c.count : 0.0;
  };
  const auto step = [&](int x0, int y0, int x1, int y1) {
    const double noise =
        step_noise_sigmas * std::sqrt(squared_error(x0, y0) + squared_error(x1, y1));
    return std::abs(height(x0, y0) - height(x1, y1)) - noise;
  };

  for (int dy = -disk.radius; dy <= disk.radius; ++dy) {
    const int w = disk.half_width[dy + disk.radius];
    const int w_below = dy > -disk.radius ? disk.half_width[dy - 1 + disk.radius] : -1;
    const int y = iy + dy;
    for (int dx = -w; dx <= w; ++dx) {
      const int x = ix + dx;
      if (!observed(x, y)) continue;
      ++f.observed;
      const double h = height(x, y);
      const Eigen::Vector3d row(1.0, dx * cell, dy * cell);
      normal += row * row.transpose();
      rhs += row * h;
      sum_hh += h * h;
      if (dx > -w && observed(x - 1, y)) f.step_m = std::max(f.step_m, step(x, y, x - 1, y));
      if (std::abs(dx) <= w_below && observed(x, y - 1)) {
        f.step_m = std::max(f.step_m, step(x, y, x, y - 1));
      }
    }
  }
  const Eigen::LDLT<Eigen::Matrix3d> solver(normal);
  if (f.observed < 3 || solver.info() != Eigen::Success || !(solver.rcond() > 1e-9)) return f;
  const Eigen::Vector3d abc = solver.solve(rhs);
  const double residual = std::max(0.0, sum_hh - abc.dot(rhs));
  f.plane_ok = abc.allFinite();
  f.slope_deg = std::atan(std::hypot(abc[1], abc[2])) * kRadToDeg;
  f.roughness_m = std::sqrt(residual / f.observed);
  return f;
}

// Exact squared Euclidean distance transform of one line (Felzenszwalb & Huttenlocher's
// lower envelope of parabolas): out[i] = min_j (i - j)^2 + f[j], infinite f[j] = no site.
void DistanceTransform1d(const std::vector<double>& f, std::vector<double>* out) {
  const double inf = std::numeric_limits<double>::infinity();
  const int n = static_cast<int>(f.size());
  out->assign(n, inf);
  std::vector<int> vertex;        // parabolas of the envelope, left to right
  std::vector<double> left_edge;  // where each one starts
  for (int q = 0; q < n; ++q) {
    if (f[q] == inf) continue;
    double s = -inf;
    while (!vertex.empty()) {
      const int p = vertex.back();
      s = ((f[q] + q * q) - (f[p] + p * p)) / (2.0 * (q - p));
      if (s > left_edge.back()) break;
      vertex.pop_back();
      left_edge.pop_back();
      s = -inf;
    }
    vertex.push_back(q);
    left_edge.push_back(s);
  }
  size_t k = 0;
  for (int q = 0; q < n && !vertex.empty(); ++q) {
    while (k + 1 < vertex.size() && left_edge[k + 1] < q) ++k;
    const double d = q - vertex[k];
    (*out)[q] = d * d + f[vertex[k]];
  }
}

// Clearance of every safe cell in metres: the grid is padded by one ring of non-safe
// cells, so the border counts as an obstacle.
void ComputeClearance(LandingMap* map) {
  const int nx = map->num_x + 2, ny = map->num_y + 2;
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> d2(static_cast<size_t>(nx) * ny, 0.0);
  for (int iy = 0; iy < map->num_y; ++iy) {
    for (int ix = 0; ix < map->num_x; ++ix) {
      const bool safe = map->cells[map->Index(ix, iy)].cls == CellClass::kSafe;
      d2[static_cast<size_t>(iy + 1) * nx + ix + 1] = safe ? inf : 0.0;
    }
  }
  std::vector<double> line, out;
  for (int x = 0; x < nx; ++x) {
    line.resize(ny);
    for (int y = 0; y < ny; ++y) line[y] = d2[static_cast<size_t>(y) * nx + x];
    DistanceTransform1d(line, &out);
    for (int y = 0; y < ny; ++y) d2[static_cast<size_t>(y) * nx + x] = out[y];
  }
  for (int y = 0; y < ny; ++y) {
    line.assign(d2.begin() + static_cast<size_t>(y) * nx,
                d2.begin() + static_cast<size_t>(y + 1) * nx);
    DistanceTransform1d(line, &out);
    std::copy(out.begin(), out.end(), d2.begin() + static_cast<size_t>(y) * nx);
  }
  for (int iy = 0; iy < map->num_y; ++iy) {
    for (int ix = 0; ix < map->num_x; ++ix) {
      LandingCell& cell = map->cells[map->Index(ix, iy)];
      if (cell.cls != CellClass::kSafe) continue;
      cell.clearance_m = static_cast<float>(
          std::sqrt(d2[static_cast<size_t>(iy + 1) * nx + ix + 1]) * map->cell_size_m);
    }
  }
}

double Quality(const LandingCell& cell, const LandingConfig& config) {
  const double worst =
      std::max({cell.slope_deg / config.max_slope_deg, cell.roughness_m / config.max_roughness_m,
                cell.step_m / config.max_step_m});
  return std::clamp(1.0 - worst, 0.0, 1.0);
}

void SelectSites(LandingMap* map) {
  const LandingConfig& config = map->config;
  std::vector<LandingSite> candidates;
  for (int iy = 0; iy < map->num_y; ++iy) {
    for (int ix = 0; ix < map->num_x; ++ix) {
      const LandingCell& cell = map->cells[map->Index(ix, iy)];
      if (cell.cls != CellClass::kSafe || cell.clearance_m < config.min_clearance_m) continue;
      LandingSite site;
      site.ix = ix;
      site.iy = iy;
      site.x_m = map->X(ix);
      site.y_m = map->Y(iy);
      site.z_m = cell.height_m;
      site.clearance_m = cell.clearance_m;
      site.slope_deg = cell.slope_deg;
      site.roughness_m = cell.roughness_m;
      site.step_m = cell.step_m;
      site.score = 0.5 * std::min(cell.clearance_m / config.clearance_saturation_m, 1.0) +
                   0.5 * Quality(cell, config);
      candidates.push_back(site);
    }
  }
  // Best score first; ties by clearance, then by cell (deterministic).
  std::sort(candidates.begin(), candidates.end(), [](const LandingSite& a, const LandingSite& b) {
    if (a.score != b.score) return a.score > b.score;
    if (a.clearance_m != b.clearance_m) return a.clearance_m > b.clearance_m;
    return a.iy != b.iy ? a.iy < b.iy : a.ix < b.ix;
  });
  const double separation_sq = config.candidate_separation_m * config.candidate_separation_m;
  for (const LandingSite& candidate : candidates) {
    if (static_cast<int>(map->sites.size()) >= config.max_candidates) break;
    const bool far_enough =
        std::all_of(map->sites.begin(), map->sites.end(), [&](const LandingSite& s) {
          return std::pow(s.x_m - candidate.x_m, 2) + std::pow(s.y_m - candidate.y_m, 2) >=
                 separation_sq;
        });
    if (far_enough) map->sites.push_back(candidate);
  }
}

}  // namespace

void LandingConfig::Validate() const {
  using core::RequireConfig;
  RequireConfig(vehicle_radius_m > 0.0, "vehicle_radius_m",
                "must be positive (got " + Number(vehicle_radius_m) + ")");
  RequireConfig(margin_m >= 0.0, "margin_m", "must be non-negative (got " + Number(margin_m) + ")");
  RequireConfig(max_slope_deg > 0.0 && max_slope_deg < 90.0, "max_slope_deg",
                "must be in (0, 90) (got " + Number(max_slope_deg) + ")");
  RequireConfig(max_roughness_m > 0.0, "max_roughness_m", "must be positive");
  RequireConfig(max_step_m > 0.0, "max_step_m", "must be positive");
  RequireConfig(step_noise_sigmas >= 0.0, "step_noise_sigmas", "must be non-negative");
  RequireConfig(min_coverage > 0.0 && min_coverage <= 1.0, "min_coverage",
                "must be in (0, 1] (got " + Number(min_coverage) + ")");
  RequireConfig(min_cell_points >= 1, "min_cell_points", "must be at least 1");
  RequireConfig(max_rejected_fraction >= 0.0 && max_rejected_fraction <= 1.0,
                "max_rejected_fraction", "must be in [0, 1]");
  RequireConfig(min_clearance_m >= 0.0, "min_clearance_m", "must be non-negative");
  RequireConfig(clearance_saturation_m > 0.0, "clearance_saturation_m", "must be positive");
  RequireConfig(candidate_separation_m >= 0.0, "candidate_separation_m", "must be non-negative");
  RequireConfig(max_candidates >= 0, "max_candidates", "must be non-negative");
}

bool LandingMap::CellOf(double x, double y, int* ix, int* iy) const {
  const double fx = std::floor((x - origin_x_m) / cell_size_m + 0.5);
  const double fy = std::floor((y - origin_y_m) / cell_size_m + 0.5);
  if (!(fx >= 0.0 && fx < num_x && fy >= 0.0 && fy < num_y)) return false;
  *ix = static_cast<int>(fx);
  *iy = static_cast<int>(fy);
  return true;
}

size_t LandingMap::Count(CellClass cls) const {
  return static_cast<size_t>(std::count_if(cells.begin(), cells.end(),
                                           [cls](const LandingCell& c) { return c.cls == cls; }));
}

size_t LandingMap::CountReason(CellReason reason) const {
  return static_cast<size_t>(std::count_if(
      cells.begin(), cells.end(), [reason](const LandingCell& c) { return c.reasons & reason; }));
}

LandingMap EvaluateLanding(const mapping::ElevationGrid& grid, const LandingConfig& config) {
  if (config.footprint_radius_m() < grid.cell_size_m()) {
    throw core::DegenerateInputError(
        "landing: the footprint radius " + Number(config.footprint_radius_m()) +
        " m is smaller than the grid cell " + Number(grid.cell_size_m()) +
        " m, so no plane can be fitted under it");
  }
  LandingMap map;
  map.config = config;
  map.num_x = grid.num_x();
  map.num_y = grid.num_y();
  map.cell_size_m = grid.cell_size_m();
  map.origin_x_m = grid.origin_x_m();
  map.origin_y_m = grid.origin_y_m();
  map.cells.resize(grid.cells().size());
  std::vector<uint8_t> known(grid.cells().size());
  std::vector<uint8_t> rejected(grid.cells().size());
  for (size_t i = 0; i < known.size(); ++i) {
    const mapping::ElevationCell& c = grid.cells()[i];
    rejected[i] = c.rejected > config.max_rejected_fraction * (c.count + c.rejected);
    known[i] = c.count >= static_cast<uint32_t>(config.min_cell_points) && !rejected[i];
  }
  const Disk disk = MakeDisk(config.footprint_radius_m() / grid.cell_size_m());
  for (int iy = 0; iy < map.num_y; ++iy) {
    for (int ix = 0; ix < map.num_x; ++ix) {
      const size_t k = map.Index(ix, iy);
      LandingCell& cell = map.cells[k];
      if (!known[k]) {  // unknown
        if (rejected[k] && grid.cells()[k].count > 0) cell.reasons = kRejected;
        continue;
      }
      cell.height_m = grid.cell(ix, iy).mean_m;
      const Footprint f = EvaluateFootprint(grid, known, disk, config.step_noise_sigmas, ix, iy);
      cell.coverage = static_cast<float>(f.observed) / disk.count;
      if (cell.coverage < config.min_coverage || !f.plane_ok) {
        cell.reasons = kLowCoverage;
        continue;
      }
      cell.slope_deg = static_cast<float>(f.slope_deg);
      cell.roughness_m = static_cast<float>(f.roughness_m);
      cell.step_m = static_cast<float>(f.step_m);
      cell.reasons = 0;
      if (f.slope_deg > config.max_slope_deg) cell.reasons |= kSlope;
      if (f.roughness_m > config.max_roughness_m) cell.reasons |= kRoughness;
      if (f.step_m > config.max_step_m) cell.reasons |= kStep;
      cell.cls = cell.reasons == 0 ? CellClass::kSafe : CellClass::kUnsafe;
    }
  }
  ComputeClearance(&map);
  SelectSites(&map);
  return map;
}

void CloudLandingConfig::Validate() const {
  core::RequireConfig(cell_size_m > 0.0, "cell_size_m",
                      "must be positive (got " + Number(cell_size_m) + ")");
  core::RequireConfig(max_grid_size_m >= cell_size_m, "max_grid_size_m",
                      "must be at least cell_size_m (got " + Number(max_grid_size_m) + ")");
  core::RequireConfig(max_grid_size_m / cell_size_m <= 20000, "max_grid_size_m",
                      "gives more than 20000 cells per axis of cell_size_m");
  core::RequireConfig(landing.footprint_radius_m() >= cell_size_m, "cell_size_m",
                      "must not exceed the footprint radius (vehicle_radius_m + margin_m = " +
                          Number(landing.footprint_radius_m()) + " m), or no plane fits");
  core::ValidateSection("landing", landing);
}

LandingMap EvaluateLandingOnCloud(const mapping::PointCloud& cloud_world,
                                  const CloudLandingConfig& config) {
  mapping::ElevationGrid grid(
      mapping::GridCoveringCloud(cloud_world, config.cell_size_m, config.max_grid_size_m));
  grid.Insert(cloud_world);
  return EvaluateLanding(grid, config.landing);
}

const char* CellClassName(CellClass cls) {
  switch (cls) {
    case CellClass::kSafe:
      return "safe";
    case CellClass::kUnsafe:
      return "unsafe";
    case CellClass::kUnknown:
      return "unknown";
  }
  return "?";
}

std::string ReasonText(const LandingCell& cell, const LandingConfig& config) {
  std::string text;
  const auto add = [&text](const std::string& part) { text += (text.empty() ? "" : "; ") + part; };
  if (cell.reasons & kNoData) add("no data at the centre");
  if (cell.reasons & kRejected) add("too many points at the centre rejected by the stereo");
  if (cell.reasons & kLowCoverage) {
    add("coverage " + Number(cell.coverage) + " < " + Number(config.min_coverage));
  }
  if (cell.reasons & kSlope) {
    add("slope " + Number(cell.slope_deg) + " deg > " + Number(config.max_slope_deg));
  }
  if (cell.reasons & kRoughness) {
    add("roughness " + Number(cell.roughness_m) + " m > " + Number(config.max_roughness_m));
  }
  if (cell.reasons & kStep)
    add("step " + Number(cell.step_m) + " m > " + Number(config.max_step_m));
  return text;
}

}  // namespace perch::landing
