#pragma once
// Mip-mapped grayscale ground texture over the world xy plane, and the albedo generators
// (multi-scale procedural, or an image file) that fill its base level.
//
// Texel (i, j) of level k covers [origin_x + i s_k, origin_x + (i + 1) s_k) x [origin_y +
// j s_k, ...) with s_k = texel_size_m * 2^k, so its centre is at origin + (i + 0.5) s_k.
// Level k + 1 is the 2x2 box average of level k (a trailing odd texel is averaged with
// itself). Sampling clamps to the border texels.

#include <cstdint>
#include <vector>

#include "sim/scene_config.h"

namespace perch::sim {

class Texture {
 public:
  Texture() = default;
  // `base` holds width x height texels, row-major (j * width + i). Builds all mip levels
  // down to 1x1.
  Texture(int width, int height, double texel_size_m, double origin_x_m, double origin_y_m,
          std::vector<uint8_t> base);

  // Trilinear sample for a pixel whose footprint on the ground has side footprint_m: the
  // level is log2(footprint_m / texel_size_m), so a texel is never smaller than the pixel
  // (no aliasing) and never much larger (no extra blur).
  float Sample(double x, double y, double footprint_m) const;
  // As Sample with a fractional level (clamped to [0, num_levels() - 1]).
  float SampleAtLevel(double x, double y, double level) const {
    const int coarsest = num_levels() - 1;
    if (!(level > 0.0)) return SampleLevel(x, y, 0);
    if (level >= coarsest) return SampleLevel(x, y, coarsest);
    const int l0 = static_cast<int>(level);
    const float f = static_cast<float>(level - l0);
    const float a = SampleLevel(x, y, l0);
    return a + f * (SampleLevel(x, y, l0 + 1) - a);
  }
  // Bilinear sample of one level.
  float SampleLevel(double x, double y, int level) const {
    const Level& l = levels_[level];
    // Texel coordinates with centres at integers, clamped to the border texels (truncation
    // is floor on the clamped, non-negative values).
    const float u = Clamp(static_cast<float>((x - origin_x_m_) * l.inv_texel - 0.5), l.width);
    const float v = Clamp(static_cast<float>((y - origin_y_m_) * l.inv_texel - 0.5), l.height);
    const int i0 = static_cast<int>(u);
    const int j0 = static_cast<int>(v);
    const int di = i0 + 1 < l.width ? 1 : 0;
    const size_t dj = j0 + 1 < l.height ? static_cast<size_t>(l.width) : 0;
    const float fu = u - static_cast<float>(i0);
    const float fv = v - static_cast<float>(j0);
    const uint8_t* p = &l.texels[static_cast<size_t>(j0) * l.width + i0];
    const float top = p[0] + fu * (static_cast<float>(p[di]) - p[0]);
    const float bottom = p[dj] + fu * (static_cast<float>(p[dj + di]) - p[dj]);
    return top + fv * (bottom - top);
  }

  int num_levels() const { return static_cast<int>(levels_.size()); }
  int width(int level) const { return levels_[level].width; }
  int height(int level) const { return levels_[level].height; }
  uint8_t Texel(int level, int i, int j) const {
    return levels_[level].texels[static_cast<size_t>(j) * levels_[level].width + i];
  }
  double texel_size_m() const { return texel_size_m_; }
  double origin_x_m() const { return origin_x_m_; }
  double origin_y_m() const { return origin_y_m_; }

 private:
  struct Level {
    int width = 0;
    int height = 0;
    double inv_texel = 1.0;
    std::vector<uint8_t> texels;
  };

  static float Clamp(float u, int size) {
    return u > 0.0f ? (u < static_cast<float>(size - 1) ? u : static_cast<float>(size - 1)) : 0.0f;
  }

  std::vector<Level> levels_;
  double texel_size_m_ = 1.0;
  double origin_x_m_ = 0.0;
  double origin_y_m_ = 0.0;
};

// Placement of the base level on the world plane.
struct TextureGrid {
  int width = 0;
  int height = 0;
  double texel_size_m = 0.01;
  double origin_x_m = 0.0;
  double origin_y_m = 0.0;
};

// Base-level albedo in [0, 255] for `grid`: the image of config.image_path tiled with
// config.image_texel_size_m (throws core::InputError when it cannot be read), or else a
// procedural texture of `seed`. The procedural texture has structure from centimetres to
// tens of metres (octaves of value noise, stones and blotches of random size, a few long
// straight edges), so corners and edges can be tracked from 2 to 15 m altitude.
std::vector<uint8_t> GroundAlbedo(const TextureConfig& config, const TextureGrid& grid,
                                  uint64_t seed);

}  // namespace perch::sim
