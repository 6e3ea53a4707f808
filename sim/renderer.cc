#include "sim/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/camera_model.h"

namespace perch::sim {

struct Renderer::Ray {
  double ox, oy, oz;  // camera centre in the world frame
  double dx, dy, dz;  // world direction of the camera-frame ray (x, y, 1)
  double inv_dx, inv_dy, inv_dz;
};

struct Renderer::Hit {
  double t;  // depth (camera z) of the hit
  double x;
  double y;
};

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

uint64_t Mix(uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

double SafeInverse(double value) { return value != 0.0 ? 1.0 / value : kInfinity; }

// Narrows [t0, t1] to where the ray's z lies in [lo, hi]; false when nothing is left.
// Outside that part the ray is either above every surface point of the node (no hit) or
// below all of them, which it can only reach after crossing the surface.
template <class Ray>
bool ClipToSlab(const Ray& ray, double lo, double hi, double* t0, double* t1) {
  if (ray.dz != 0.0) {
    double ta = (lo - ray.oz) * ray.inv_dz;
    double tb = (hi - ray.oz) * ray.inv_dz;
    if (ta > tb) std::swap(ta, tb);
    *t0 = std::max(*t0, ta);
    *t1 = std::min(*t1, tb);
  } else if (ray.oz < lo || ray.oz > hi) {
    return false;
  }
  return *t0 <= *t1;
}

// Clips [t0, t1] to the box [x0, x1] x [y0, y1].
template <class Ray>
bool ClipToRectangle(const Ray& ray, double x0, double x1, double y0, double y1, double* t0,
                     double* t1) {
  const auto clip = [&](double o, double d, double inv, double lo, double hi) {
    if (d == 0.0) return o >= lo && o <= hi;
    double ta = (lo - o) * inv;
    double tb = (hi - o) * inv;
    if (ta > tb) std::swap(ta, tb);
    *t0 = std::max(*t0, ta);
    *t1 = std::min(*t1, tb);
    return true;
  };
  return clip(ray.ox, ray.dx, ray.inv_dx, x0, x1) && clip(ray.oy, ray.dy, ray.inv_dy, y0, y1) &&
         *t0 <= *t1;
}

// 2D DDA over the square nodes of side `size` (node (i, j) covers [gx + i size, gx + (i + 1)
// size) x ...) with indices in [i_lo, i_hi] x [j_lo, j_hi], along the ray for t in
// [t0, t1]. Calls visit(i, j, t_enter, t_exit) in ray order until it returns true.
template <class Ray, class Visit>
bool Walk(const Ray& ray, double gx, double gy, double size, double inv_size, int i_lo, int i_hi,
          int j_lo, int j_hi, double t0, double t1, Visit&& visit) {
  // Truncation equals floor here: the clamp maps both to i_lo >= 0 for negative arguments.
  int i = std::clamp(static_cast<int>((ray.ox + t0 * ray.dx - gx) * inv_size), i_lo, i_hi);
  int j = std::clamp(static_cast<int>((ray.oy + t0 * ray.dy - gy) * inv_size), j_lo, j_hi);
  const int step_i = ray.dx > 0.0 ? 1 : -1;
  const int step_j = ray.dy > 0.0 ? 1 : -1;
  double t_next_i = kInfinity;
  double t_delta_i = kInfinity;
  if (ray.dx != 0.0) {
    t_next_i = (gx + (i + (step_i > 0 ? 1 : 0)) * size - ray.ox) * ray.inv_dx;
    t_delta_i = size * std::abs(ray.inv_dx);
  }
  double t_next_j = kInfinity;
  double t_delta_j = kInfinity;
  if (ray.dy != 0.0) {
    t_next_j = (gy + (j + (step_j > 0 ? 1 : 0)) * size - ray.oy) * ray.inv_dy;
    t_delta_j = size * std::abs(ray.inv_dy);
  }
  double t_enter = t0;
  while (true) {
    const double t_exit = std::min(std::min(t_next_i, t_next_j), t1);
    if (t_exit >= t_enter && visit(i, j, t_enter, t_exit)) return true;
    if (t_exit >= t1) return false;
    if (t_next_i < t_next_j) {
      i += step_i;
      if (i < i_lo || i > i_hi) return false;
      t_enter = t_next_i;
      t_next_i += t_delta_i;
    } else {
      j += step_j;
      if (j < j_lo || j > j_hi) return false;
      t_enter = t_next_j;
      t_next_j += t_delta_j;
    }
  }
}

// log2(x) for x > 0 within 1e-4: exponent bits plus a polynomial in the mantissa. Mip
// level selection needs no more, and std::log2 is a costly call per pixel.
float FastLog2(float x) {
  uint32_t bits;
  std::memcpy(&bits, &x, sizeof(bits));
  const float exponent = static_cast<float>(static_cast<int>((bits >> 23) & 0xff) - 127);
  bits = (bits & 0x007fffffu) | 0x3f800000u;  // mantissa in [1, 2)
  float m;
  std::memcpy(&m, &bits, sizeof(m));
  // ln(m) by a quartic fit on [1, 2), converted to log2.
  const float ln_m =
      -1.7417939f + (2.8212026f + (-1.4699568f + (0.44717955f - 0.056570851f * m) * m) * m) * m;
  return exponent + 1.44269504f * ln_m;
}

// Approximately N(0, 1): the sum of four 16-bit uniforms of `bits`, centred and scaled.
float GaussianFromBits(uint64_t bits) {
  const uint32_t sum =
      static_cast<uint32_t>(bits & 0xffff) + static_cast<uint32_t>((bits >> 16) & 0xffff) +
      static_cast<uint32_t>((bits >> 32) & 0xffff) + static_cast<uint32_t>(bits >> 48);
  // Each uniform (k + 0.5) / 65536 has mean 1/2 and variance 1/12, the sum variance 1/3.
  constexpr float kScale = 1.7320508f / 65536.0f;
  return (static_cast<float>(sum) + 2.0f - 2.0f * 65536.0f) * kScale;
}

}  // namespace

Renderer::Renderer(const Scene& scene, const core::CameraCalibration& calibration) : scene_(scene) {
  const core::CameraModel camera(calibration);
  width_ = camera.width();
  height_ = camera.height();
  const size_t num_pixels = static_cast<size_t>(width_) * height_;
  // Normalized coordinates on a grid one pixel larger on every side, for the central
  // differences of the pixel footprints at the border.
  const int grid_w = width_ + 2;
  const int grid_h = height_ + 2;
  std::vector<double> xn(2 * static_cast<size_t>(grid_w) * grid_h);
  cv::parallel_for_(cv::Range(0, grid_h), [&](const cv::Range& rows) {
    for (int gv = rows.start; gv < rows.end; ++gv) {
      for (int gu = 0; gu < grid_w; ++gu) {
        // Just outside the image the undistortion may not exist; clamp to the border pixel,
        // which turns the central difference into a one-sided one.
        const Eigen::Vector2d uv(std::clamp(gu - 1, 0, width_ - 1),
                                 std::clamp(gv - 1, 0, height_ - 1));
        const Eigen::Vector3d bearing = camera.Unproject(uv);
        const size_t k = 2 * (static_cast<size_t>(gv) * grid_w + gu);
        xn[k] = bearing.x() / bearing.z();
        xn[k + 1] = bearing.y() / bearing.z();
      }
    }
  });
  rays_xy_.resize(2 * num_pixels);
  pixel_scales_.resize(num_pixels);
  const auto at = [&](int u, int v) {
    return &xn[2 * (static_cast<size_t>(v + 1) * grid_w + u + 1)];
  };
  for (int v = 0; v < height_; ++v) {
    for (int u = 0; u < width_; ++u) {
      const size_t k = static_cast<size_t>(v) * width_ + u;
      rays_xy_[2 * k] = static_cast<float>(at(u, v)[0]);
      rays_xy_[2 * k + 1] = static_cast<float>(at(u, v)[1]);
      const int u0 = std::max(u - 1, 0), u1 = std::min(u + 1, width_ - 1);
      const int v0 = std::max(v - 1, 0), v1 = std::min(v + 1, height_ - 1);
      const double du_x = (at(u1, v)[0] - at(u0, v)[0]) / (u1 - u0);
      const double du_y = (at(u1, v)[1] - at(u0, v)[1]) / (u1 - u0);
      const double dv_x = (at(u, v1)[0] - at(u, v0)[0]) / (v1 - v0);
      const double dv_y = (at(u, v1)[1] - at(u, v0)[1]) / (v1 - v0);
      pixel_scales_[k] = static_cast<float>(std::sqrt(std::abs(du_x * dv_y - du_y * dv_x)));
    }
  }
  inv_cell_ = 1.0 / scene_.terrain.cell_size_m();
  inv_tile_ = inv_cell_ / kTileCells;
  inv_block_ = inv_tile_ / kBlockTiles;
  BuildHierarchy();
}

void Renderer::BuildHierarchy() {
  const Heightfield& terrain = scene_.terrain;
  num_cells_x_ = terrain.num_x() - 1;
  num_cells_y_ = terrain.num_y() - 1;
  num_tiles_x_ = (num_cells_x_ + kTileCells - 1) / kTileCells;
  num_tiles_y_ = (num_cells_y_ + kTileCells - 1) / kTileCells;
  num_blocks_x_ = (num_tiles_x_ + kBlockTiles - 1) / kBlockTiles;
  num_blocks_y_ = (num_tiles_y_ + kBlockTiles - 1) / kBlockTiles;
  // A tile's cells span samples [8 t, 8 t + 8] (shared with the next tile).
  tile_ranges_.assign(static_cast<size_t>(num_tiles_x_) * num_tiles_y_,
                      {std::numeric_limits<float>::max(), std::numeric_limits<float>::lowest()});
  for (int iy = 0; iy < terrain.num_y(); ++iy) {
    const int ty0 = std::min(iy / kTileCells, num_tiles_y_ - 1);
    const int ty1 = iy % kTileCells == 0 && iy > 0 ? iy / kTileCells - 1 : ty0;
    for (int ix = 0; ix < terrain.num_x(); ++ix) {
      const float h = terrain.At(ix, iy);
      const int tx0 = std::min(ix / kTileCells, num_tiles_x_ - 1);
      const int tx1 = ix % kTileCells == 0 && ix > 0 ? ix / kTileCells - 1 : tx0;
      for (int ty = std::min(ty0, ty1); ty <= std::max(ty0, ty1); ++ty) {
        for (int tx = std::min(tx0, tx1); tx <= std::max(tx0, tx1); ++tx) {
          Range& r = tile_ranges_[static_cast<size_t>(ty) * num_tiles_x_ + tx];
          r.min = std::min(r.min, h);
          r.max = std::max(r.max, h);
        }
      }
    }
  }
  block_ranges_.assign(static_cast<size_t>(num_blocks_x_) * num_blocks_y_,
                       {std::numeric_limits<float>::max(), std::numeric_limits<float>::lowest()});
  for (int ty = 0; ty < num_tiles_y_; ++ty) {
    for (int tx = 0; tx < num_tiles_x_; ++tx) {
      const Range& t = tile_ranges_[static_cast<size_t>(ty) * num_tiles_x_ + tx];
      Range& b =
          block_ranges_[static_cast<size_t>(ty / kBlockTiles) * num_blocks_x_ + tx / kBlockTiles];
      b.min = std::min(b.min, t.min);
      b.max = std::max(b.max, t.max);
    }
  }
}

// First root in [t0, t1] of z(t) = h(x(t), y(t)) for the bilinear patch of cell (cx, cy).
bool Renderer::IntersectCell(int cx, int cy, const Ray& ray, double t0, double t1, Hit* hit) const {
  const Heightfield& terrain = scene_.terrain;
  const float* row0 = &terrain.heights()[static_cast<size_t>(cy) * terrain.num_x() + cx];
  const float* row1 = row0 + terrain.num_x();
  const double h00 = row0[0];
  const double h10 = row0[1];
  const double h01 = row1[0];
  const double h11 = row1[1];
  // h = h00 + b u + c v + e u v in cell coordinates u, v in [0, 1]; along the ray
  // u = ua + du s, v = va + dv s with s = t - t0, so f(s) = z - h = A s^2 + B s + C.
  const double ua = (ray.ox + t0 * ray.dx - terrain.X(cx)) * inv_cell_;
  const double va = (ray.oy + t0 * ray.dy - terrain.Y(cy)) * inv_cell_;
  const double du = ray.dx * inv_cell_;
  const double dv = ray.dy * inv_cell_;
  const double b = h10 - h00;
  const double c = h01 - h00;
  const double e = h00 - h10 - h01 + h11;
  const double A = -e * du * dv;
  const double B = ray.dz - b * du - c * dv - e * (ua * dv + va * du);
  const double C = ray.oz + t0 * ray.dz - h00 - b * ua - c * va - e * ua * va;
  double s = 0.0;
  if (C > 0.0) {
    // The smallest positive root is 2 C / (sqrt(D) - B) whenever that denominator is
    // positive, for either sign of A and B (the other root is negative or larger); this
    // form is also exact when A -> 0.
    const double discriminant = B * B - 4.0 * A * C;
    if (discriminant < 0.0) return false;
    const double denominator = std::sqrt(discriminant) - B;
    if (!(denominator > 0.0)) return false;
    s = 2.0 * C / denominator;
    // The interval comes from slab clipping, which rounding can shift by an ulp; a level
    // patch (box top, flat ground) has a zero-length interval.
    if (s > (t1 - t0) + 1e-9 * (1.0 + t1)) return false;
  }
  hit->t = t0 + s;
  hit->x = ray.ox + hit->t * ray.dx;
  hit->y = ray.oy + hit->t * ray.dy;
  return true;
}

bool Renderer::Intersect(const Ray& ray, Hit* hit) const {
  const Heightfield& terrain = scene_.terrain;
  double t0 = 0.0;
  double t1 = kInfinity;
  if (!ClipToRectangle(ray, terrain.origin_x_m(), terrain.max_x_m(), terrain.origin_y_m(),
                       terrain.max_y_m(), &t0, &t1) ||
      !ClipToSlab(ray, scene_.min_height_m, scene_.max_height_m, &t0, &t1)) {
    return false;
  }
  const double gx = terrain.origin_x_m();
  const double gy = terrain.origin_y_m();
  const double cell = terrain.cell_size_m();
  const double tile = cell * kTileCells;
  const double block = tile * kBlockTiles;
  const auto visit_cell = [&](int cx, int cy, double ta, double tb) {
    return IntersectCell(cx, cy, ray, ta, tb, hit);
  };
  const auto visit_tile = [&](int tx, int ty, double ta, double tb) {
    const Range& r = tile_ranges_[static_cast<size_t>(ty) * num_tiles_x_ + tx];
    if (!ClipToSlab(ray, r.min, r.max, &ta, &tb)) return false;
    return Walk(ray, gx, gy, cell, inv_cell_, tx * kTileCells,
                std::min(tx * kTileCells + kTileCells - 1, num_cells_x_ - 1), ty * kTileCells,
                std::min(ty * kTileCells + kTileCells - 1, num_cells_y_ - 1), ta, tb, visit_cell);
  };
  // Sideways travel per unit t along the faster axis.
  const double speed = std::max(std::abs(ray.dx), std::abs(ray.dy));
  const auto visit_block = [&](int bx, int by, double ta, double tb) {
    const Range& r = block_ranges_[static_cast<size_t>(by) * num_blocks_x_ + bx];
    if (!ClipToSlab(ray, r.min, r.max, &ta, &tb)) return false;
    // Over smooth ground the ray crosses the block's height range within a few cells; walking
    // those directly is cheaper than going through the tiles.
    if ((tb - ta) * speed < kDirectWalkCells * cell) {
      return Walk(ray, gx, gy, cell, inv_cell_, bx * kBlockTiles * kTileCells,
                  std::min((bx + 1) * kBlockTiles * kTileCells - 1, num_cells_x_ - 1),
                  by * kBlockTiles * kTileCells,
                  std::min((by + 1) * kBlockTiles * kTileCells - 1, num_cells_y_ - 1), ta, tb,
                  visit_cell);
    }
    return Walk(ray, gx, gy, tile, inv_tile_, bx * kBlockTiles,
                std::min(bx * kBlockTiles + kBlockTiles - 1, num_tiles_x_ - 1), by * kBlockTiles,
                std::min(by * kBlockTiles + kBlockTiles - 1, num_tiles_y_ - 1), ta, tb, visit_tile);
  };
  return Walk(ray, gx, gy, block, inv_block_, 0, num_blocks_x_ - 1, 0, num_blocks_y_ - 1, t0, t1,
              visit_block);
}

void Renderer::Render(const core::SE3d& T_world_cam, const RenderOptions& options, cv::Mat* image,
                      cv::Mat* depth) const {
  image->create(height_, width_, CV_8UC1);
  if (depth != nullptr) depth->create(height_, width_, CV_32FC1);
  // Plain locals, so the compiler keeps the rotation in registers across the stores.
  const Eigen::Matrix3d R_world_cam = T_world_cam.rotationMatrix();
  const double r00 = R_world_cam(0, 0), r01 = R_world_cam(0, 1), r02 = R_world_cam(0, 2);
  const double r10 = R_world_cam(1, 0), r11 = R_world_cam(1, 1), r12 = R_world_cam(1, 2);
  const double r20 = R_world_cam(2, 0), r21 = R_world_cam(2, 1), r22 = R_world_cam(2, 2);
  const Eigen::Vector3d& p = T_world_cam.translation();
  const Texture& texture = scene_.texture;
  const float inv_texel = static_cast<float>(1.0 / texture.texel_size_m());
  const uint64_t frame_key =
      Mix(options.noise_seed ^ Mix(static_cast<uint64_t>(options.frame_index)));
  const float gain = static_cast<float>(options.gain);
  const float sigma = static_cast<float>(options.noise_sigma_gray);
  cv::parallel_for_(cv::Range(0, height_), [&](const cv::Range& rows) {
    Ray ray;
    ray.ox = p.x();
    ray.oy = p.y();
    ray.oz = p.z();
    for (int v = rows.start; v < rows.end; ++v) {
      uint8_t* out = image->ptr<uint8_t>(v);
      float* out_depth = depth != nullptr ? depth->ptr<float>(v) : nullptr;
      for (int u = 0; u < width_; ++u) {
        const size_t k = static_cast<size_t>(v) * width_ + u;
        const double x = rays_xy_[2 * k];
        const double y = rays_xy_[2 * k + 1];
        ray.dx = r00 * x + r01 * y + r02;
        ray.dy = r10 * x + r11 * y + r12;
        ray.dz = r20 * x + r21 * y + r22;
        ray.inv_dx = SafeInverse(ray.dx);
        ray.inv_dy = SafeInverse(ray.dy);
        ray.inv_dz = SafeInverse(ray.dz);
        Hit hit;
        if (!Intersect(ray, &hit)) {
          out[u] = options.background;
          if (out_depth != nullptr) out_depth[u] = 0.0f;
          continue;
        }
        // Footprint on level ground: depth * sqrt(pixel area on z = 1 / |dz|) (see header).
        const float level = FastLog2(static_cast<float>(hit.t) * pixel_scales_[k] * inv_texel) -
                            0.5f * FastLog2(static_cast<float>(std::abs(ray.dz)));
        float value = gain * texture.SampleAtLevel(hit.x, hit.y, level);
        if (sigma > 0.0f) value += sigma * GaussianFromBits(Mix(frame_key + k));
        out[u] = static_cast<uint8_t>(std::clamp(value, 0.0f, 255.0f) + 0.5f);
        if (out_depth != nullptr) out_depth[u] = static_cast<float>(hit.t);
      }
    }
  });
}

}  // namespace perch::sim
