#pragma once
// Ray-casting renderer of a Scene for one camera.
//
// Each pixel's ray (bearing from core::CameraModel::Unproject of the pixel centre,
// precomputed once) is intersected with the bilinear heightfield surface. Empty space is
// skipped with a two-level min/max hierarchy (tiles of 8x8 cells, blocks of 8x8 tiles):
// a ray descends into a node only over the part of its path that lies inside the node's
// height range; a ray that crosses a block's range within a few cells walks those cells
// directly. The hit point's intensity is the trilinear mip-mapped texture sample at its
// (x, y) for the pixel's footprint on level ground, depth * sqrt(A / |d_z|) with A the
// pixel's area on the camera's z = 1 plane (distortion included) and d_z the world z of the
// ray (x, y, 1): the geometric mean of the footprint's axes, so texture does not alias at
// altitude. The texture is a planar (x, y) mapping, so vertical walls show it stretched.
//
// Speed (tools/bench/render_bench.cc): about 120-160 ns per ray and core on a 2.1 GHz
// EPYC, of which ~35 ns is ray setup, texture and noise; the rest is traversal, bound by
// the latency of its dependent steps.
//
// Photometry: value = clamp(round(gain * texture + noise), 0, 255); rays that miss the
// terrain get `background`. Noise is approximately Gaussian (sum of four uniforms from a
// counter-based hash of (seed, frame_index, pixel)), so the output does not depend on how
// rows are split between threads. Rows are rendered in parallel with cv::parallel_for_.

#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

#include "core/calibration.h"
#include "core/se3.h"
#include "sim/terrain.h"

namespace perch::sim {

struct RenderOptions {
  double gain = 1.0;              // exposure / gain factor on the texture value
  double noise_sigma_gray = 0.0;  // std-dev of the photometric noise [gray levels]
  uint64_t noise_seed = 0;
  int64_t frame_index = 0;  // decorrelates the noise between frames
  uint8_t background = 0;   // value of rays that miss the terrain
};

class Renderer {
 public:
  // Keeps a reference to `scene`, which must outlive the renderer. Throws core::InputError
  // for an unusable calibration (see core::CameraModel).
  Renderer(const Scene& scene, const core::CameraCalibration& calibration);

  // Renders the camera at T_world_cam into `image` (CV_8UC1, width x height) and, if
  // `depth` is given, the z coordinate in the camera frame of each pixel's hit into it
  // (CV_32FC1; 0 where the ray misses).
  void Render(const core::SE3d& T_world_cam, const RenderOptions& options, cv::Mat* image,
              cv::Mat* depth = nullptr) const;

  int width() const { return width_; }
  int height() const { return height_; }

  // Hierarchy node sizes: tiles in cells, blocks in tiles.
  static constexpr int kTileCells = 8;
  static constexpr int kBlockTiles = 8;
  // A ray that crosses a block's height range within this many cells walks them directly.
  static constexpr int kDirectWalkCells = 6;

 private:
  struct Range {
    float min;
    float max;
  };
  struct Ray;
  struct Hit;

  void BuildHierarchy();
  bool Intersect(const Ray& ray, Hit* hit) const;
  bool IntersectCell(int cx, int cy, const Ray& ray, double t0, double t1, Hit* hit) const;

  const Scene& scene_;
  int width_ = 0;
  int height_ = 0;
  // Per pixel: the ray direction in the camera frame scaled to z = 1 (x, y), and the square
  // root of the area that the pixel covers on the z = 1 plane (its footprint per unit
  // depth, distortion included).
  std::vector<float> rays_xy_;
  std::vector<float> pixel_scales_;
  double inv_cell_ = 1.0;
  double inv_tile_ = 1.0;
  double inv_block_ = 1.0;
  int num_cells_x_ = 0;
  int num_cells_y_ = 0;
  int num_tiles_x_ = 0;
  int num_tiles_y_ = 0;
  int num_blocks_x_ = 0;
  int num_blocks_y_ = 0;
  std::vector<Range> tile_ranges_;
  std::vector<Range> block_ranges_;
};

}  // namespace perch::sim
