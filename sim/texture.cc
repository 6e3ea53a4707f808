#include "sim/texture.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <utility>

#include "core/error.h"

namespace perch::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Uniform in [0, 1) from the top 53 bits, identical on every standard library.
double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * Uniform01(rng);
}

std::vector<uint8_t> Downsample(const std::vector<uint8_t>& src, int width, int height,
                                int out_width, int out_height) {
  std::vector<uint8_t> out(static_cast<size_t>(out_width) * out_height);
  for (int j = 0; j < out_height; ++j) {
    const int j0 = 2 * j;
    const int j1 = std::min(j0 + 1, height - 1);
    const uint8_t* row0 = &src[static_cast<size_t>(j0) * width];
    const uint8_t* row1 = &src[static_cast<size_t>(j1) * width];
    uint8_t* dst = &out[static_cast<size_t>(j) * out_width];
    for (int i = 0; i < out_width; ++i) {
      const int i0 = 2 * i;
      const int i1 = std::min(i0 + 1, width - 1);
      dst[i] = static_cast<uint8_t>((row0[i0] + row0[i1] + row1[i0] + row1[i1] + 2) / 4);
    }
  }
  return out;
}

// Octaves of value noise: random lattices of decreasing spacing, upsampled with bicubic
// interpolation, amplitude proportional to spacing^0.6 (a little flatter than 1/f, so fine
// detail survives next to the large-scale variation).
cv::Mat ValueNoise(const TextureGrid& grid, std::mt19937_64& rng) {
  cv::Mat sum(grid.height, grid.width, CV_32F, cv::Scalar(0.0));
  cv::Mat octave;
  const double extent = std::max(grid.width, grid.height) * grid.texel_size_m;
  double total_variance = 0.0;
  for (double spacing_m = 16.0; spacing_m >= 2.5 * grid.texel_size_m; spacing_m *= 0.5) {
    if (spacing_m > extent) continue;
    const int lattice_w =
        std::max(2, static_cast<int>(std::ceil(grid.width * grid.texel_size_m / spacing_m)) + 1);
    const int lattice_h =
        std::max(2, static_cast<int>(std::ceil(grid.height * grid.texel_size_m / spacing_m)) + 1);
    cv::Mat lattice(lattice_h, lattice_w, CV_32F);
    for (int j = 0; j < lattice_h; ++j) {
      float* row = lattice.ptr<float>(j);
      for (int i = 0; i < lattice_w; ++i) row[i] = static_cast<float>(Uniform(rng, -1.0, 1.0));
    }
    cv::resize(lattice, octave, sum.size(), 0.0, 0.0, cv::INTER_CUBIC);
    const double amplitude = std::pow(spacing_m, 0.6);
    cv::scaleAdd(octave, amplitude, sum, sum);
    total_variance += amplitude * amplitude / 3.0;
  }
  if (total_variance > 0.0) sum *= 1.0 / std::sqrt(total_variance);
  return sum;  // roughly unit variance
}

cv::Point TexelPoint(const TextureGrid& grid, double x_m, double y_m) {
  // Sub-texel precision for the polygon rasterizer (shift = 4 bits).
  return cv::Point(static_cast<int>(std::lround(16.0 * x_m / grid.texel_size_m)),
                   static_cast<int>(std::lround(16.0 * y_m / grid.texel_size_m)));
}

// Sharp-edged shapes as albedo offsets around 128 (the layer's neutral value): large
// patches, stones of sizes from 4 cm to 1.5 m with a power-law count (equal coverage per
// octave), and long straight stripes. Corners and edges at every scale.
cv::Mat ShapeLayer(const TextureGrid& grid, std::mt19937_64& rng) {
  cv::Mat layer(grid.height, grid.width, CV_8U, cv::Scalar(128));
  const double size_x = grid.width * grid.texel_size_m;
  const double size_y = grid.height * grid.texel_size_m;
  const double area = size_x * size_y;
  const auto polygon = [&](double radius_m, double max_offset) {
    const double cx = Uniform(rng, 0.0, size_x);
    const double cy = Uniform(rng, 0.0, size_y);
    const int corners = 3 + static_cast<int>(rng() % 5);
    const double phase = Uniform(rng, 0.0, 2.0 * kPi);
    std::vector<cv::Point> points;
    for (int k = 0; k < corners; ++k) {
      const double angle = phase + 2.0 * kPi * (k + Uniform(rng, -0.3, 0.3)) / corners;
      const double r = radius_m * Uniform(rng, 0.5, 1.0);
      points.push_back(TexelPoint(grid, cx + r * std::cos(angle), cy + r * std::sin(angle)));
    }
    const double offset = Uniform(rng, -max_offset, max_offset);
    const int value = std::clamp(static_cast<int>(std::lround(128.0 + offset)), 0, 255);
    cv::fillConvexPoly(layer, points, cv::Scalar(value), cv::LINE_AA, 4);
  };
  // Albedo patches of 2-8 m (about 30 % coverage).
  for (double r = 4.0; r >= 1.0; r *= 0.5) {
    const int count = static_cast<int>(0.1 * area / (r * r)) + 1;
    for (int k = 0; k < count; ++k) polygon(r, 35.0);
  }
  // Stones: about 6 % coverage per octave.
  for (double r = 0.75; r >= 2.0 * grid.texel_size_m; r *= 0.5) {
    const int count = static_cast<int>(0.02 * area / (r * r)) + 1;
    for (int k = 0; k < count; ++k) polygon(r, 90.0);
  }
  // Stripes (painted lines, tracks, cracks): one per 100 m^2, 2-20 m long.
  const int stripes = static_cast<int>(area / 100.0) + 1;
  for (int k = 0; k < stripes; ++k) {
    const double cx = Uniform(rng, 0.0, size_x);
    const double cy = Uniform(rng, 0.0, size_y);
    const double half_length = Uniform(rng, 1.0, 10.0);
    const double angle = Uniform(rng, 0.0, kPi);
    const double dx = half_length * std::cos(angle);
    const double dy = half_length * std::sin(angle);
    const int thickness =
        std::max(1, static_cast<int>(std::lround(Uniform(rng, 0.03, 0.15) / grid.texel_size_m)));
    const double offset = Uniform(rng, -80.0, 80.0);
    cv::line(layer, TexelPoint(grid, cx - dx, cy - dy), TexelPoint(grid, cx + dx, cy + dy),
             cv::Scalar(std::clamp(128.0 + offset, 0.0, 255.0)), thickness, cv::LINE_AA, 4);
  }
  return layer;
}

std::vector<uint8_t> ProceduralAlbedo(const TextureGrid& grid, uint64_t seed) {
  std::mt19937_64 rng(seed);
  const cv::Mat noise = ValueNoise(grid, rng);
  const cv::Mat shapes = ShapeLayer(grid, rng);
  std::vector<uint8_t> albedo(static_cast<size_t>(grid.width) * grid.height);
  constexpr float kNoiseGray = 28.0f;
  cv::parallel_for_(cv::Range(0, grid.height), [&](const cv::Range& rows) {
    for (int j = rows.start; j < rows.end; ++j) {
      const float* n = noise.ptr<float>(j);
      const uint8_t* s = shapes.ptr<uint8_t>(j);
      uint8_t* out = &albedo[static_cast<size_t>(j) * grid.width];
      for (int i = 0; i < grid.width; ++i) {
        const float value = 128.0f + kNoiseGray * n[i] + (static_cast<float>(s[i]) - 128.0f);
        out[i] = static_cast<uint8_t>(std::clamp(std::lround(value), 0L, 255L));
      }
    }
  });
  return albedo;
}

std::vector<uint8_t> ImageAlbedo(const TextureConfig& config, const TextureGrid& grid) {
  const cv::Mat image = cv::imread(config.image_path, cv::IMREAD_GRAYSCALE);
  if (image.empty()) {
    throw core::InputError(config.image_path + ": cannot read the texture image");
  }
  const double scale = config.image_texel_size_m / grid.texel_size_m;
  const cv::Size size(std::max(1, static_cast<int>(std::lround(image.cols * scale))),
                      std::max(1, static_cast<int>(std::lround(image.rows * scale))));
  cv::Mat scaled;
  cv::resize(image, scaled, size, 0.0, 0.0, scale < 1.0 ? cv::INTER_AREA : cv::INTER_LINEAR);
  std::vector<uint8_t> albedo(static_cast<size_t>(grid.width) * grid.height);
  for (int j = 0; j < grid.height; ++j) {
    const uint8_t* row = scaled.ptr<uint8_t>(j % scaled.rows);
    for (int i = 0; i < grid.width; ++i) {
      albedo[static_cast<size_t>(j) * grid.width + i] = row[i % scaled.cols];
    }
  }
  return albedo;
}

}  // namespace

Texture::Texture(int width, int height, double texel_size_m, double origin_x_m, double origin_y_m,
                 std::vector<uint8_t> base)
    : texel_size_m_(texel_size_m), origin_x_m_(origin_x_m), origin_y_m_(origin_y_m) {
  CV_Assert(width > 0 && height > 0 && texel_size_m > 0.0);
  CV_Assert(base.size() == static_cast<size_t>(width) * height);
  levels_.push_back({width, height, 1.0 / texel_size_m, std::move(base)});
  while (levels_.back().width > 1 || levels_.back().height > 1) {
    const Level& fine = levels_.back();
    const int w = (fine.width + 1) / 2;
    const int h = (fine.height + 1) / 2;
    Level coarse{w, h, 0.5 * fine.inv_texel,
                 Downsample(fine.texels, fine.width, fine.height, w, h)};
    levels_.push_back(std::move(coarse));
  }
}

float Texture::Sample(double x, double y, double footprint_m) const {
  const double ratio = footprint_m / texel_size_m_;
  return SampleAtLevel(x, y, ratio > 1.0 ? std::log2(ratio) : 0.0);
}

std::vector<uint8_t> GroundAlbedo(const TextureConfig& config, const TextureGrid& grid,
                                  uint64_t seed) {
  if (!config.image_path.empty()) return ImageAlbedo(config, grid);
  return ProceduralAlbedo(grid, seed);
}

}  // namespace perch::sim
