#include "mapping/elevation_grid.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <system_error>

#include "core/atomic_file.h"
#include "core/config.h"
#include "core/error.h"
#include "core/image_io.h"

namespace perch::mapping {

void ElevationGridConfig::Validate() const {
  using core::RequireConfig;
  RequireConfig(cell_size_m > 0.0, "cell_size_m",
                "must be positive (got " + std::to_string(cell_size_m) + ")");
  RequireConfig(size_x_m >= cell_size_m, "size_x_m", "must be at least cell_size_m");
  RequireConfig(size_y_m >= cell_size_m, "size_y_m", "must be at least cell_size_m");
  RequireConfig(size_x_m * size_y_m / (cell_size_m * cell_size_m) <= 1e8, "size_x_m",
                "size_x_m * size_y_m gives more than 1e8 cells of cell_size_m");
}

ElevationGrid::ElevationGrid(const ElevationGridConfig& config)
    : config_(config),
      num_x_(std::max(1, static_cast<int>(std::lround(config.size_x_m / config.cell_size_m)))),
      num_y_(std::max(1, static_cast<int>(std::lround(config.size_y_m / config.cell_size_m)))),
      origin_x_m_(config.center_x_m - 0.5 * (num_x_ - 1) * config.cell_size_m),
      origin_y_m_(config.center_y_m - 0.5 * (num_y_ - 1) * config.cell_size_m),
      cells_(static_cast<size_t>(num_x_) * num_y_) {}

bool ElevationGrid::CellOf(double x, double y, int* ix, int* iy) const {
  const double fx = std::floor((x - origin_x_m_) / config_.cell_size_m + 0.5);
  const double fy = std::floor((y - origin_y_m_) / config_.cell_size_m + 0.5);
  // Also false for NaN.
  if (!(fx >= 0.0 && fx < num_x_ && fy >= 0.0 && fy < num_y_)) return false;
  *ix = static_cast<int>(fx);
  *iy = static_cast<int>(fy);
  return true;
}

void ElevationGrid::Add(const Eigen::Vector3f& p) {
  int ix, iy;
  if (!std::isfinite(p.z()) || !CellOf(p.x(), p.y(), &ix, &iy)) {
    ++points_outside_;
    return;
  }
  ElevationCell& c = cells_[Index(ix, iy)];
  ++c.count;
  const float delta = p.z() - c.mean_m;
  c.mean_m += delta / static_cast<float>(c.count);
  c.m2 += delta * (p.z() - c.mean_m);
  c.min_m = std::min(c.min_m, p.z());
  c.max_m = std::max(c.max_m, p.z());
  ++points_inserted_;
}

void ElevationGrid::Insert(const PointCloud& cloud_world) {
  for (const Eigen::Vector3f& p : cloud_world) Add(p);
}

template <class Visit>
void ElevationGrid::ForEachWorldPoint(const PointCloud& cloud_cam, const core::SE3d& T_world_cam,
                                      Visit visit) const {
  const Eigen::Matrix3f R = T_world_cam.rotationMatrix().cast<float>();
  const Eigen::Vector3f t = T_world_cam.translation().cast<float>();
  for (const Eigen::Vector3f& p : cloud_cam) visit(R * p + t);
}

void ElevationGrid::Insert(const PointCloud& cloud_cam, const core::SE3d& T_world_cam) {
  ForEachWorldPoint(cloud_cam, T_world_cam, [this](const Eigen::Vector3f& p) { Add(p); });
}

void ElevationGrid::InsertRejected(const PointCloud& cloud_cam, const core::SE3d& T_world_cam) {
  ForEachWorldPoint(cloud_cam, T_world_cam, [this](const Eigen::Vector3f& p) {
    int ix, iy;
    if (std::isfinite(p.z()) && CellOf(p.x(), p.y(), &ix, &iy)) ++cells_[Index(ix, iy)].rejected;
  });
}

size_t ElevationGrid::num_observed() const {
  return static_cast<size_t>(std::count_if(cells_.begin(), cells_.end(),
                                           [](const ElevationCell& c) { return c.observed(); }));
}

ElevationGridConfig GridCoveringCloud(const PointCloud& cloud_world, double cell_size_m,
                                      double max_size_m) {
  ElevationGridConfig config;
  config.cell_size_m = cell_size_m;
  Eigen::Vector2d lo(std::numeric_limits<double>::infinity(),
                     std::numeric_limits<double>::infinity());
  Eigen::Vector2d hi = -lo;
  for (const Eigen::Vector3f& p : cloud_world) {
    if (!IsFinite(p)) continue;
    lo = lo.cwiseMin(p.head<2>().cast<double>());
    hi = hi.cwiseMax(p.head<2>().cast<double>());
  }
  if (!(lo.x() <= hi.x())) {
    config.size_x_m = config.size_y_m = cell_size_m;
    return config;
  }
  const Eigen::Vector2d center = 0.5 * (lo + hi);
  const Eigen::Vector2d size =
      ((hi - lo).array() + cell_size_m).min(max_size_m).max(cell_size_m).matrix();
  config.center_x_m = center.x();
  config.center_y_m = center.y();
  // Whole cells, so that round(size / cell) in the grid reproduces the count.
  config.size_x_m = std::ceil(size.x() / cell_size_m) * cell_size_m;
  config.size_y_m = std::ceil(size.y() / cell_size_m) * cell_size_m;
  return config;
}

namespace {

struct FileNames {
  std::string height = "height.tiff";
  std::string variance = "variance.tiff";
  std::string min = "min.tiff";
  std::string max = "max.tiff";
  std::string count = "count.png";
  std::string rejected = "rejected.png";
  std::string height_mm = "height_mm.png";
  std::string preview = "height_preview.png";

  template <class V>
  void Visit(V& v) {
    v("height", height);
    v("variance", variance);
    v("min", min);
    v("max", max);
    v("count", count);
    v("rejected", rejected);
    v("height_mm", height_mm);
    v("preview", preview);
  }
  void Validate() const {}
};

// elevation.yaml.
struct Header {
  int num_x = 0;
  int num_y = 0;
  double cell_size_m = 0.0;
  double origin_x_m = 0.0;
  double origin_y_m = 0.0;
  double height_offset_m = 0.0;
  int64_t observed_cells = 0;
  FileNames files;

  template <class V>
  void Visit(V& v) {
    v("num_x", num_x);
    v("num_y", num_y);
    v("cell_size_m", cell_size_m);
    v("origin_x_m", origin_x_m);
    v("origin_y_m", origin_y_m);
    v("height_offset_m", height_offset_m);
    v("observed_cells", observed_cells);
    v("files", files);
  }
  void Validate() const {}
};

template <class Value>
cv::Mat FloatImage(const ElevationGrid& grid, Value value) {
  cv::Mat image(grid.num_y(), grid.num_x(), CV_32F);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int iy = 0; iy < grid.num_y(); ++iy) {
    for (int ix = 0; ix < grid.num_x(); ++ix) {
      const ElevationCell& c = grid.cell(ix, iy);
      image.at<float>(iy, ix) = c.observed() ? value(c) : nan;
    }
  }
  return image;
}

}  // namespace

void WriteElevationGrid(const ElevationGrid& grid, const std::filesystem::path& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) {
    throw core::OutputError(dir.string() + ": cannot create the folder: " + error.message());
  }
  Header header;
  header.num_x = grid.num_x();
  header.num_y = grid.num_y();
  header.cell_size_m = grid.cell_size_m();
  header.origin_x_m = grid.origin_x_m();
  header.origin_y_m = grid.origin_y_m();
  header.observed_cells = static_cast<int64_t>(grid.num_observed());
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (const ElevationCell& c : grid.cells()) {
    if (!c.observed()) continue;
    lo = std::min(lo, c.mean_m);
    hi = std::max(hi, c.mean_m);
  }
  const bool any = lo <= hi;
  header.height_offset_m = any ? std::floor(lo * 1000.0) / 1000.0 : 0.0;
  const FileNames& files = header.files;
  core::WriteImageAtomic(dir / files.height,
                         FloatImage(grid, [](const ElevationCell& c) { return c.mean_m; }));
  core::WriteImageAtomic(dir / files.variance,
                         FloatImage(grid, [](const ElevationCell& c) { return c.variance_m2(); }));
  core::WriteImageAtomic(dir / files.min,
                         FloatImage(grid, [](const ElevationCell& c) { return c.min_m; }));
  core::WriteImageAtomic(dir / files.max,
                         FloatImage(grid, [](const ElevationCell& c) { return c.max_m; }));
  cv::Mat count(grid.num_y(), grid.num_x(), CV_16U), rejected(count.size(), CV_16U);
  cv::Mat height_mm(grid.num_y(), grid.num_x(), CV_16U);
  cv::Mat normalized(grid.num_y(), grid.num_x(), CV_8U);
  const double range = any ? std::max(1e-3, static_cast<double>(hi - lo)) : 1.0;
  for (int iy = 0; iy < grid.num_y(); ++iy) {
    for (int ix = 0; ix < grid.num_x(); ++ix) {
      const ElevationCell& c = grid.cell(ix, iy);
      count.at<uint16_t>(iy, ix) = static_cast<uint16_t>(std::min<uint32_t>(c.count, 65535));
      rejected.at<uint16_t>(iy, ix) = static_cast<uint16_t>(std::min<uint32_t>(c.rejected, 65535));
      const double mm = c.observed() ? (c.mean_m - header.height_offset_m) * 1000.0 + 1.0 : 0.0;
      height_mm.at<uint16_t>(iy, ix) =
          static_cast<uint16_t>(std::clamp(std::lround(mm), 0L, 65535L));
      normalized.at<uint8_t>(iy, ix) =
          c.observed() ? static_cast<uint8_t>(std::lround(255.0 * (c.mean_m - lo) / range)) : 0;
    }
  }
  core::WriteImageAtomic(dir / files.count, count);
  core::WriteImageAtomic(dir / files.rejected, rejected);
  core::WriteImageAtomic(dir / files.height_mm, height_mm);
  cv::Mat preview;
  cv::applyColorMap(normalized, preview, cv::COLORMAP_TURBO);
  for (int iy = 0; iy < grid.num_y(); ++iy) {
    for (int ix = 0; ix < grid.num_x(); ++ix) {
      if (!grid.cell(ix, iy).observed()) preview.at<cv::Vec3b>(iy, ix) = cv::Vec3b(128, 128, 128);
    }
  }
  cv::flip(preview, preview, 0);  // +y up
  core::WriteImageAtomic(dir / files.preview, preview);
  core::WriteFileAtomic(dir / "elevation.yaml",
                        "# Elevation grid (perch mapping/elevation_grid.h). Cell (ix, iy) is "
                        "image column ix, row iy,\n# centred at origin + (ix, iy) * "
                        "cell_size_m; heights are world z (up).\n" +
                            core::ConfigToYaml(header));
}

}  // namespace perch::mapping
