#pragma once
// Gravity-aligned elevation grid: the world frame's z is up (gravity along -z, as in the
// VIO world and the simulator), and each cell of a regular x-y grid keeps the running
// statistics of the heights (z) of the points that fall into it.
//
// Cell (ix, iy) is centred at (origin_x_m + ix * cell_size_m, origin_y_m + iy * cell_size_m)
// and covers half a cell either side, as in sim/landing_truth.h, so the two grids compare
// cell by cell. The grid has num_x = round(size_x_m / cell_size_m) columns centred on
// center_x_m (likewise y); points outside it are counted and dropped, so memory is fixed.

#include <cstdint>
#include <filesystem>
#include <limits>
#include <vector>

#include "core/se3.h"
#include "mapping/point_cloud.h"

namespace perch::mapping {

struct ElevationGridConfig {
  double cell_size_m = 0.1;
  double size_x_m = 60.0;
  double size_y_m = 60.0;
  double center_x_m = 0.0;
  double center_y_m = 0.0;

  template <class V>
  void Visit(V& v) {
    v("cell_size_m", cell_size_m);
    v("size_x_m", size_x_m);
    v("size_y_m", size_y_m);
    v("center_x_m", center_x_m);
    v("center_y_m", center_y_m);
  }
  void Validate() const;
};

// Height statistics of one cell (Welford's running mean and sum of squared deviations).
struct ElevationCell {
  uint32_t count = 0;
  uint32_t rejected = 0;  // points the sensor refused to vouch for (InsertRejected)
  float mean_m = 0.0f;
  float m2 = 0.0f;
  float min_m = std::numeric_limits<float>::infinity();
  float max_m = -std::numeric_limits<float>::infinity();

  bool observed() const { return count > 0; }
  // Sample variance of the heights; 0 below two points.
  float variance_m2() const { return count > 1 ? m2 / static_cast<float>(count - 1) : 0.0f; }
};

class ElevationGrid {
 public:
  // `config` must be Validate()d.
  explicit ElevationGrid(const ElevationGridConfig& config);

  void Insert(const PointCloud& cloud_world);
  void Insert(const PointCloud& cloud_cam, const core::SE3d& T_world_cam);
  // Counts points in their cells' `rejected` without touching the height statistics, e.g.
  // dense stereo's gated points (mapping/dense_stereo.h).
  void InsertRejected(const PointCloud& cloud_cam, const core::SE3d& T_world_cam);

  int num_x() const { return num_x_; }
  int num_y() const { return num_y_; }
  double cell_size_m() const { return config_.cell_size_m; }
  double origin_x_m() const { return origin_x_m_; }  // centre of cell (0, 0)
  double origin_y_m() const { return origin_y_m_; }
  double X(int ix) const { return origin_x_m_ + ix * config_.cell_size_m; }
  double Y(int iy) const { return origin_y_m_ + iy * config_.cell_size_m; }
  size_t Index(int ix, int iy) const { return static_cast<size_t>(iy) * num_x_ + ix; }
  // The cell containing (x, y); false outside the grid.
  bool CellOf(double x, double y, int* ix, int* iy) const;

  const ElevationCell& cell(int ix, int iy) const { return cells_[Index(ix, iy)]; }
  const std::vector<ElevationCell>& cells() const { return cells_; }
  size_t num_observed() const;
  int64_t points_inserted() const { return points_inserted_; }
  int64_t points_outside() const { return points_outside_; }  // or non-finite

 private:
  void Add(const Eigen::Vector3f& p_world);
  template <class Visit>
  void ForEachWorldPoint(const PointCloud& cloud_cam, const core::SE3d& T_world_cam,
                         Visit visit) const;

  ElevationGridConfig config_;
  int num_x_ = 0;
  int num_y_ = 0;
  double origin_x_m_ = 0.0;
  double origin_y_m_ = 0.0;
  std::vector<ElevationCell> cells_;
  int64_t points_inserted_ = 0;
  int64_t points_outside_ = 0;
};

// A config whose grid covers the x-y bounding box of the finite points of `cloud_world`
// (plus one cell), clipped to max_size_m per axis around the box centre. An empty cloud
// gives a one-cell grid at the origin.
ElevationGridConfig GridCoveringCloud(const PointCloud& cloud_world, double cell_size_m,
                                      double max_size_m);

// Writes into `dir` (created if missing), each file atomically:
//   elevation.yaml       grid size, cell size, origin, height offset, file list
//   height.tiff, variance.tiff, min.tiff, max.tiff   float32 per cell, NaN where unobserved
//   count.png            uint16 points per cell (saturated at 65535)
//   rejected.png         uint16 rejected points per cell (saturated at 65535)
//   height_mm.png        uint16 (height - height_offset_m) in mm + 1, 0 where unobserved
//   height_preview.png   colour-mapped height, unobserved cells grey, north (+y) up
// Image row iy / column ix is cell (ix, iy) in all but the preview (as landing_truth.h).
// Throws core::OutputError.
void WriteElevationGrid(const ElevationGrid& grid, const std::filesystem::path& dir);

}  // namespace perch::mapping
