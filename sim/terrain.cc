#include "sim/terrain.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <random>

namespace perch::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
// Width of the band over which a pad blends into the surrounding terrain.
constexpr double kPadBlendM = 0.3;
// Free space kept between randomly placed obstacles and from the terrain border.
constexpr double kObstacleGapM = 0.5;
constexpr double kBorderGapM = 1.0;
constexpr int kPlacementAttempts = 200;

// splitmix64 finalizer: a counter-based hash, used for position-based noise.
uint64_t Mix(uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * Uniform01(rng);
}
double Uniform(std::mt19937_64& rng, const std::vector<double>& range) {
  return Uniform(rng, range[0], range[1]);
}

// Lattice value in [-1, 1] of (seed, i, j).
double LatticeValue(uint64_t seed, int64_t i, int64_t j) {
  const uint64_t h =
      Mix(seed ^ Mix(static_cast<uint64_t>(i) * 0x632be59bd9b4e019ULL + static_cast<uint64_t>(j)));
  return static_cast<double>(h >> 11) * 0x1.0p-52 - 1.0;
}

double SmoothStep(double f) { return f * f * (3.0 - 2.0 * f); }

// Value noise with unit lattice spacing in (u, v), values in [-1, 1].
double ValueNoise(uint64_t seed, double u, double v) {
  const double u_floor = std::floor(u);
  const double v_floor = std::floor(v);
  const auto i = static_cast<int64_t>(u_floor);
  const auto j = static_cast<int64_t>(v_floor);
  const double su = SmoothStep(u - u_floor);
  const double sv = SmoothStep(v - v_floor);
  const double a = LatticeValue(seed, i, j);
  const double b = LatticeValue(seed, i + 1, j);
  const double c = LatticeValue(seed, i, j + 1);
  const double d = LatticeValue(seed, i + 1, j + 1);
  return (a + su * (b - a)) + sv * ((c + su * (d - c)) - (a + su * (b - a)));
}

// RMS of ValueNoise: lattice variance 1/3 times (integral of the smoothstep weights^2)^2.
constexpr double kValueNoiseRms = 0.4296;

void AddBaseRelief(const TerrainConfig& config, uint64_t seed, Heightfield* terrain) {
  constexpr int kOctaves = 4;
  double amplitude_sum = 0.0;
  for (int k = 0; k < kOctaves; ++k) amplitude_sum += std::ldexp(1.0, -k);
  const double micro_scale = config.micro_relief_m / kValueNoiseRms;
  const double micro_wavelength = 2.0 * config.cell_size_m;
  cv::parallel_for_(cv::Range(0, terrain->num_y()), [&](const cv::Range& rows) {
    for (int iy = rows.start; iy < rows.end; ++iy) {
      const double y = terrain->Y(iy);
      for (int ix = 0; ix < terrain->num_x(); ++ix) {
        const double x = terrain->X(ix);
        double h = 0.0;
        if (config.relief_m > 0.0) {
          for (int k = 0; k < kOctaves; ++k) {
            const double wavelength = config.relief_wavelength_m * std::ldexp(1.0, -k);
            h += std::ldexp(1.0, -k) * ValueNoise(Mix(seed + k), x / wavelength, y / wavelength);
          }
          h *= config.relief_m / amplitude_sum;
        }
        if (micro_scale > 0.0) {
          h += micro_scale *
               ValueNoise(Mix(seed + kOctaves), x / micro_wavelength, y / micro_wavelength);
        }
        terrain->At(ix, iy) = static_cast<float>(h);
      }
    }
  });
}

// Calls f(ix, iy, x, y) for every sample within `radius` (box test) of (cx, cy).
template <class F>
void ForEachSampleNear(const Heightfield& terrain, double cx, double cy, double radius, F f) {
  const double cell = terrain.cell_size_m();
  const int ix0 =
      std::max(0, static_cast<int>(std::ceil((cx - radius - terrain.origin_x_m()) / cell)));
  const int ix1 =
      std::min(terrain.num_x() - 1,
               static_cast<int>(std::floor((cx + radius - terrain.origin_x_m()) / cell)));
  const int iy0 =
      std::max(0, static_cast<int>(std::ceil((cy - radius - terrain.origin_y_m()) / cell)));
  const int iy1 =
      std::min(terrain.num_y() - 1,
               static_cast<int>(std::floor((cy + radius - terrain.origin_y_m()) / cell)));
  for (int iy = iy0; iy <= iy1; ++iy) {
    for (int ix = ix0; ix <= ix1; ++ix) f(ix, iy, terrain.X(ix), terrain.Y(iy));
  }
}

// Coordinates of (x, y) in the obstacle's frame (x along its length).
void ToLocal(const Obstacle& o, double x, double y, double* lx, double* ly) {
  const double c = std::cos(o.yaw_rad);
  const double s = std::sin(o.yaw_rad);
  const double dx = x - o.x_m;
  const double dy = y - o.y_m;
  *lx = c * dx + s * dy;
  *ly = -s * dx + c * dy;
}

void RaiseBox(const Obstacle& o, Heightfield* terrain) {
  const float top = static_cast<float>(terrain->Height(o.x_m, o.y_m) + o.height_m);
  ForEachSampleNear(*terrain, o.x_m, o.y_m, o.BoundingRadius(),
                    [&](int ix, int iy, double x, double y) {
                      double lx, ly;
                      ToLocal(o, x, y, &lx, &ly);
                      if (std::abs(lx) <= 0.5 * o.length_m && std::abs(ly) <= 0.5 * o.width_m) {
                        terrain->At(ix, iy) = std::max(terrain->At(ix, iy), top);
                      }
                    });
}

void RaiseRamp(const Obstacle& o, Heightfield* terrain) {
  const double c = std::cos(o.yaw_rad);
  const double s = std::sin(o.yaw_rad);
  const double low = terrain->Height(o.x_m - 0.5 * o.length_m * c, o.y_m - 0.5 * o.length_m * s);
  const double rise = std::tan(o.slope_deg * kDegToRad);
  ForEachSampleNear(*terrain, o.x_m, o.y_m, o.BoundingRadius(),
                    [&](int ix, int iy, double x, double y) {
                      double lx, ly;
                      ToLocal(o, x, y, &lx, &ly);
                      if (std::abs(lx) <= 0.5 * o.length_m && std::abs(ly) <= 0.5 * o.width_m) {
                        const auto h = static_cast<float>(low + (lx + 0.5 * o.length_m) * rise);
                        terrain->At(ix, iy) = std::max(terrain->At(ix, iy), h);
                      }
                    });
}

void FlattenPad(const Obstacle& o, Heightfield* terrain) {
  const double level = terrain->Height(o.x_m, o.y_m);
  ForEachSampleNear(
      *terrain, o.x_m, o.y_m, o.BoundingRadius(), [&](int ix, int iy, double x, double y) {
        double lx, ly;
        ToLocal(o, x, y, &lx, &ly);
        const double outside =
            std::max(std::abs(lx) - 0.5 * o.length_m, std::abs(ly) - 0.5 * o.width_m);
        if (outside >= kPadBlendM) return;
        const double w = outside <= 0.0 ? 1.0 : 1.0 - SmoothStep(outside / kPadBlendM);
        float& h = terrain->At(ix, iy);
        h = static_cast<float>(h + w * (level - h));
      });
}

// Half-ellipsoid rocks, up to o.height_m tall, covering about 60 % of the disk.
void AddRocks(const Obstacle& o, Heightfield* terrain) {
  std::mt19937_64 rng(o.seed);
  const double radius = 0.5 * o.length_m;
  struct Rock {
    double x, y, a, b, c, yaw;
  };
  std::vector<Rock> rocks;
  double covered = 0.0;
  while (covered < 0.6 * kPi * radius * radius) {
    Rock rock;
    rock.c = o.height_m * Uniform(rng, 0.3, 1.0);
    rock.a = rock.c * Uniform(rng, 1.0, 2.5);
    rock.b = rock.c * Uniform(rng, 1.0, 2.5);
    rock.yaw = Uniform(rng, 0.0, kPi);
    const double r = radius * std::sqrt(Uniform01(rng));
    const double phi = Uniform(rng, 0.0, 2.0 * kPi);
    rock.x = o.x_m + r * std::cos(phi);
    rock.y = o.y_m + r * std::sin(phi);
    rocks.push_back(rock);
    covered += kPi * rock.a * rock.b;
  }
  // Rocks rest on the ground as it was before the patch; overlapping rocks take the max.
  const double cell = terrain->cell_size_m();
  const int ix0 =
      std::max(0, static_cast<int>((o.x_m - 2.0 * radius - terrain->origin_x_m()) / cell));
  const int iy0 =
      std::max(0, static_cast<int>((o.y_m - 2.0 * radius - terrain->origin_y_m()) / cell));
  const int nx = std::min(terrain->num_x() - ix0, static_cast<int>(4.0 * radius / cell) + 2);
  const int ny = std::min(terrain->num_y() - iy0, static_cast<int>(4.0 * radius / cell) + 2);
  if (nx <= 0 || ny <= 0) return;
  std::vector<float> added(static_cast<size_t>(nx) * ny, 0.0f);
  for (const Rock& rock : rocks) {
    const double c = std::cos(rock.yaw);
    const double s = std::sin(rock.yaw);
    ForEachSampleNear(*terrain, rock.x, rock.y, std::max(rock.a, rock.b),
                      [&](int ix, int iy, double x, double y) {
                        const int jx = ix - ix0;
                        const int jy = iy - iy0;
                        if (jx < 0 || jy < 0 || jx >= nx || jy >= ny) return;
                        const double dx = x - rock.x;
                        const double dy = y - rock.y;
                        const double u = (c * dx + s * dy) / rock.a;
                        const double v = (-s * dx + c * dy) / rock.b;
                        const double q = 1.0 - u * u - v * v;
                        if (q <= 0.0) return;
                        float& a = added[static_cast<size_t>(jy) * nx + jx];
                        a = std::max(a, static_cast<float>(rock.c * std::sqrt(q)));
                      });
  }
  for (int jy = 0; jy < ny; ++jy) {
    for (int jx = 0; jx < nx; ++jx)
      terrain->At(ix0 + jx, iy0 + jy) += added[static_cast<size_t>(jy) * nx + jx];
  }
}

// Plants: positive value noise of 6 cm wavelength, fading out over the outer 20 % of the disk.
void AddVegetation(const Obstacle& o, Heightfield* terrain) {
  const double radius = 0.5 * o.length_m;
  constexpr double kWavelengthM = 0.06;
  ForEachSampleNear(*terrain, o.x_m, o.y_m, radius, [&](int ix, int iy, double x, double y) {
    const double r = std::hypot(x - o.x_m, y - o.y_m) / radius;
    if (r >= 1.0) return;
    const double fade = r < 0.8 ? 1.0 : 1.0 - SmoothStep((r - 0.8) / 0.2);
    const double n = 0.5 * (1.0 + ValueNoise(o.seed, x / kWavelengthM, y / kWavelengthM));
    terrain->At(ix, iy) += static_cast<float>(o.height_m * fade * n);
  });
}

void AddObstacle(const Obstacle& o, Heightfield* terrain) {
  switch (o.type) {
    case ObstacleType::kBox:
    case ObstacleType::kTable:
      RaiseBox(o, terrain);
      return;
    case ObstacleType::kRamp:
      RaiseRamp(o, terrain);
      return;
    case ObstacleType::kRocks:
      AddRocks(o, terrain);
      return;
    case ObstacleType::kVegetation:
      AddVegetation(o, terrain);
      return;
    case ObstacleType::kPad:
      FlattenPad(o, terrain);
      return;
  }
}

// Albedo factor of an obstacle's top, so obstacles stand out from the ground around them.
double Tint(const Obstacle& o) {
  switch (o.type) {
    case ObstacleType::kBox:
      return 0.6 + 0.8 * static_cast<double>(Mix(o.seed) >> 11) * 0x1.0p-53;
    case ObstacleType::kTable:
      return 1.3;
    case ObstacleType::kPad:
      return 1.2;
    case ObstacleType::kVegetation:
      return 0.75;
    case ObstacleType::kRamp:
    case ObstacleType::kRocks:
      return 1.0;
  }
  return 1.0;
}

bool InsideFootprint(const Obstacle& o, double x, double y) {
  double lx, ly;
  ToLocal(o, x, y, &lx, &ly);
  if (o.type == ObstacleType::kRocks || o.type == ObstacleType::kVegetation) {
    return lx * lx + ly * ly <= 0.25 * o.length_m * o.length_m;
  }
  return std::abs(lx) <= 0.5 * o.length_m && std::abs(ly) <= 0.5 * o.width_m;
}

// Albedo times the obstacles' tints times Lambertian shading of the bilinear surface's
// normal (1 on level ground).
Texture BuildTexture(const TextureConfig& config, const Heightfield& terrain,
                     const std::vector<Obstacle>& obstacles, uint64_t seed) {
  TextureGrid grid;
  grid.texel_size_m = config.texel_size_m;
  grid.origin_x_m = terrain.origin_x_m();
  grid.origin_y_m = terrain.origin_y_m();
  grid.width = std::max(1, static_cast<int>(std::ceil((terrain.max_x_m() - terrain.origin_x_m()) /
                                                      config.texel_size_m)));
  grid.height = std::max(1, static_cast<int>(std::ceil((terrain.max_y_m() - terrain.origin_y_m()) /
                                                       config.texel_size_m)));
  std::vector<uint8_t> albedo = GroundAlbedo(config, grid, seed);

  for (const Obstacle& o : obstacles) {
    const double tint = Tint(o);
    if (tint == 1.0) continue;
    const double r = o.BoundingRadius();
    const int i0 = std::max(0, static_cast<int>((o.x_m - r - grid.origin_x_m) / grid.texel_size_m));
    const int i1 = std::min(grid.width - 1,
                            static_cast<int>((o.x_m + r - grid.origin_x_m) / grid.texel_size_m));
    const int j0 = std::max(0, static_cast<int>((o.y_m - r - grid.origin_y_m) / grid.texel_size_m));
    const int j1 = std::min(grid.height - 1,
                            static_cast<int>((o.y_m + r - grid.origin_y_m) / grid.texel_size_m));
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        const double x = grid.origin_x_m + (i + 0.5) * grid.texel_size_m;
        const double y = grid.origin_y_m + (j + 0.5) * grid.texel_size_m;
        if (!InsideFootprint(o, x, y)) continue;
        uint8_t& a = albedo[static_cast<size_t>(j) * grid.width + i];
        a = static_cast<uint8_t>(std::min(255.0, a * tint + 0.5));
      }
    }
  }

  const double elevation = config.sun_elevation_deg * kDegToRad;
  const double azimuth = config.sun_azimuth_deg * kDegToRad;
  const double sun[3] = {std::cos(elevation) * std::cos(azimuth),
                         std::cos(elevation) * std::sin(azimuth), std::sin(elevation)};
  const double cell = terrain.cell_size_m();
  cv::parallel_for_(cv::Range(0, grid.height), [&](const cv::Range& rows) {
    for (int j = rows.start; j < rows.end; ++j) {
      const double y = grid.origin_y_m + (j + 0.5) * grid.texel_size_m;
      const double v = std::clamp((y - terrain.origin_y_m()) / cell, 0.0, terrain.num_y() - 1.0001);
      const int cy = static_cast<int>(v);
      const double fv = v - cy;
      for (int i = 0; i < grid.width; ++i) {
        const size_t index = static_cast<size_t>(j) * grid.width + i;
        const double x = grid.origin_x_m + (i + 0.5) * grid.texel_size_m;
        const double u =
            std::clamp((x - terrain.origin_x_m()) / cell, 0.0, terrain.num_x() - 1.0001);
        const int cx = static_cast<int>(u);
        const double fu = u - cx;
        const double h00 = terrain.At(cx, cy), h10 = terrain.At(cx + 1, cy);
        const double h01 = terrain.At(cx, cy + 1), h11 = terrain.At(cx + 1, cy + 1);
        const double dh_dx = ((1.0 - fv) * (h10 - h00) + fv * (h11 - h01)) / cell;
        const double dh_dy = ((1.0 - fu) * (h01 - h00) + fu * (h11 - h10)) / cell;
        const double lambert = std::max(0.0, (-dh_dx * sun[0] - dh_dy * sun[1] + sun[2]) /
                                                 std::sqrt(1.0 + dh_dx * dh_dx + dh_dy * dh_dy));
        const double shade = (1.0 - config.shading) + config.shading * lambert / sun[2];
        const double value = albedo[index] * shade;
        albedo[index] = static_cast<uint8_t>(std::clamp(std::lround(value), 0L, 255L));
      }
    }
  });
  return Texture(grid.width, grid.height, grid.texel_size_m, grid.origin_x_m, grid.origin_y_m,
                 std::move(albedo));
}

// Random obstacles, each placed by rejection sampling so that it keeps kObstacleGapM from
// the others, kBorderGapM from the border and clears the take-off disk. An obstacle that
// finds no room after kPlacementAttempts is left out.
class Placer {
 public:
  Placer(const SceneConfig& config, uint64_t seed) : config_(config), rng_(Mix(seed ^ 3)) {}

  std::mt19937_64& rng() { return rng_; }

  void Place(Obstacle o, std::vector<Obstacle>* placed) {
    const double r = o.BoundingRadius();
    const double half_x = 0.5 * config_.terrain.size_x_m - r - kBorderGapM;
    const double half_y = 0.5 * config_.terrain.size_y_m - r - kBorderGapM;
    if (half_x <= 0.0 || half_y <= 0.0) return;
    for (int attempt = 0; attempt < kPlacementAttempts; ++attempt) {
      const double x = Uniform(rng_, -half_x, half_x);
      const double y = Uniform(rng_, -half_y, half_y);
      const double keep_clear = config_.obstacles.keep_clear_radius_m;
      if (keep_clear > 0.0 && std::hypot(x, y) < keep_clear + r) continue;
      const bool overlaps = std::any_of(placed->begin(), placed->end(), [&](const Obstacle& p) {
        return std::hypot(x - p.x_m, y - p.y_m) < r + p.BoundingRadius() + kObstacleGapM;
      });
      if (overlaps) continue;
      o.x_m = x;
      o.y_m = y;
      placed->push_back(o);
      return;
    }
  }

 private:
  const SceneConfig& config_;
  std::mt19937_64 rng_;
};

void AddExplicit(const ObstacleConfig& config, std::vector<Obstacle>* obstacles) {
  for (size_t i = 0; i + kBoxValues <= config.boxes.size() + config.tables.size();
       i += kBoxValues) {
    const bool table = i >= config.boxes.size();
    const double* g = table ? &config.tables[i - config.boxes.size()] : &config.boxes[i];
    Obstacle o;
    o.type = table ? ObstacleType::kTable : ObstacleType::kBox;
    o.x_m = g[0], o.y_m = g[1], o.length_m = g[2], o.width_m = g[3], o.height_m = g[4];
    o.yaw_rad = g[5] * kDegToRad;
    o.seed = i;
    obstacles->push_back(o);
  }
  for (size_t i = 0; i < config.ramps.size(); i += kRampValues) {
    const double* g = &config.ramps[i];
    Obstacle o;
    o.type = ObstacleType::kRamp;
    o.x_m = g[0], o.y_m = g[1], o.length_m = g[2], o.width_m = g[3], o.slope_deg = g[4];
    o.yaw_rad = g[5] * kDegToRad;
    obstacles->push_back(o);
  }
  const auto add_disks = [&](const std::vector<double>& values, int group, ObstacleType type) {
    for (size_t i = 0; i < values.size(); i += group) {
      Obstacle o;
      o.type = type;
      o.x_m = values[i], o.y_m = values[i + 1];
      o.length_m = o.width_m = 2.0 * values[i + 2];
      o.height_m = values[i + 3];
      o.seed = Mix(i + (type == ObstacleType::kRocks ? 0 : 1ULL << 32));
      obstacles->push_back(o);
    }
  };
  add_disks(config.rock_patches, kRockPatchValues, ObstacleType::kRocks);
  add_disks(config.vegetation, kVegetationValues, ObstacleType::kVegetation);
  for (size_t i = 0; i < config.pads.size(); i += kPadValues) {
    Obstacle o;
    o.type = ObstacleType::kPad;
    o.x_m = config.pads[i], o.y_m = config.pads[i + 1];
    o.length_m = o.width_m = config.pads[i + 2];
    obstacles->push_back(o);
  }
}

}  // namespace

Heightfield::Heightfield(int num_x, int num_y, double cell_size_m, double origin_x_m,
                         double origin_y_m)
    : num_x_(num_x),
      num_y_(num_y),
      cell_size_m_(cell_size_m),
      origin_x_m_(origin_x_m),
      origin_y_m_(origin_y_m),
      heights_(static_cast<size_t>(num_x) * num_y, 0.0f) {
  CV_Assert(num_x >= 2 && num_y >= 2 && cell_size_m > 0.0);
}

bool Heightfield::Contains(double x, double y) const {
  return x >= origin_x_m_ && x <= max_x_m() && y >= origin_y_m_ && y <= max_y_m();
}

double Heightfield::Height(double x, double y) const {
  const double u = std::clamp((x - origin_x_m_) / cell_size_m_, 0.0, num_x_ - 1.0);
  const double v = std::clamp((y - origin_y_m_) / cell_size_m_, 0.0, num_y_ - 1.0);
  const int ix = std::min(static_cast<int>(u), num_x_ - 2);
  const int iy = std::min(static_cast<int>(v), num_y_ - 2);
  const double fu = u - ix;
  const double fv = v - iy;
  const double h0 = At(ix, iy) + fu * (At(ix + 1, iy) - At(ix, iy));
  const double h1 = At(ix, iy + 1) + fu * (At(ix + 1, iy + 1) - At(ix, iy + 1));
  return h0 + fv * (h1 - h0);
}

double Obstacle::BoundingRadius() const {
  switch (type) {
    case ObstacleType::kRocks:
    case ObstacleType::kVegetation:
      return 0.5 * length_m;
    case ObstacleType::kPad:
      return 0.5 * std::hypot(length_m, width_m) + kPadBlendM;
    case ObstacleType::kBox:
    case ObstacleType::kTable:
    case ObstacleType::kRamp:
      return 0.5 * std::hypot(length_m, width_m);
  }
  return 0.0;
}

std::vector<Obstacle> PlaceObstacles(const SceneConfig& config, uint64_t seed) {
  const ObstacleConfig& c = config.obstacles;
  Placer placer(config, seed);
  std::mt19937_64& rng = placer.rng();
  std::vector<Obstacle> obstacles;
  const auto rectangle = [&](ObstacleType type, int count, const std::vector<double>& side,
                             const std::vector<double>& height) {
    for (int k = 0; k < count; ++k) {
      Obstacle o;
      o.type = type;
      o.length_m = Uniform(rng, side);
      o.width_m = Uniform(rng, side);
      o.height_m = Uniform(rng, height);
      o.yaw_rad = Uniform(rng, 0.0, kPi);
      o.seed = rng();
      placer.Place(o, &obstacles);
    }
  };
  rectangle(ObstacleType::kBox, c.num_boxes, c.box_side_m, c.box_height_m);
  rectangle(ObstacleType::kTable, c.num_tables, c.table_side_m, c.table_height_m);
  for (int k = 0; k < c.num_ramps; ++k) {
    Obstacle o;
    o.type = ObstacleType::kRamp;
    o.length_m = Uniform(rng, c.ramp_length_m);
    o.width_m = Uniform(rng, c.ramp_width_m);
    o.slope_deg = Uniform(rng, c.ramp_slope_deg);
    o.yaw_rad = Uniform(rng, 0.0, 2.0 * kPi);
    placer.Place(o, &obstacles);
  }
  const auto disk = [&](ObstacleType type, int count, const std::vector<double>& radius,
                        const std::vector<double>& height) {
    for (int k = 0; k < count; ++k) {
      Obstacle o;
      o.type = type;
      o.length_m = o.width_m = 2.0 * Uniform(rng, radius);
      o.height_m = Uniform(rng, height);
      o.seed = rng();
      placer.Place(o, &obstacles);
    }
  };
  disk(ObstacleType::kRocks, c.num_rock_patches, c.rock_patch_radius_m, c.rock_height_m);
  disk(ObstacleType::kVegetation, c.num_vegetation_patches, c.vegetation_radius_m,
       c.vegetation_height_m);
  for (int k = 0; k < c.num_pads; ++k) {
    Obstacle o;
    o.type = ObstacleType::kPad;
    o.length_m = o.width_m = Uniform(rng, c.pad_side_m);
    o.yaw_rad = Uniform(rng, 0.0, 0.5 * kPi);
    placer.Place(o, &obstacles);
  }
  AddExplicit(c, &obstacles);
  return obstacles;
}

Scene BuildScene(const SceneConfig& config, uint64_t seed) {
  return BuildScene(config, PlaceObstacles(config, seed), seed);
}

Scene BuildScene(const SceneConfig& config, const std::vector<Obstacle>& obstacles, uint64_t seed) {
  const TerrainConfig& t = config.terrain;
  const int num_x = static_cast<int>(std::lround(t.size_x_m / t.cell_size_m)) + 1;
  const int num_y = static_cast<int>(std::lround(t.size_y_m / t.cell_size_m)) + 1;
  Scene scene;
  scene.terrain = Heightfield(num_x, num_y, t.cell_size_m, -0.5 * (num_x - 1) * t.cell_size_m,
                              -0.5 * (num_y - 1) * t.cell_size_m);
  AddBaseRelief(t, Mix(seed ^ 1), &scene.terrain);
  for (const Obstacle& o : obstacles) AddObstacle(o, &scene.terrain);
  scene.obstacles = obstacles;
  scene.texture = BuildTexture(config.texture, scene.terrain, obstacles, Mix(seed ^ 4));
  const auto [lo, hi] =
      std::minmax_element(scene.terrain.heights().begin(), scene.terrain.heights().end());
  scene.min_height_m = *lo;
  scene.max_height_m = *hi;
  return scene;
}

}  // namespace perch::sim
