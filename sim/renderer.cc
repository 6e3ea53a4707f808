#include "sim/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

#include "core/camera_model.h"

// The packet code below is inlined into one function per lane count, and on x86-64 the
// 8-lane one is compiled for AVX2 (picked at run time). Its helpers take and return 8-lane
// vectors, which would change the baseline calling convention; being inlined, none crosses
// a call.
#pragma GCC diagnostic ignored "-Wpsabi"
#define PACKET_INLINE [[gnu::always_inline]] inline
#if defined(__x86_64__) && defined(__GNUC__)
#define PERCH_RENDERER_AVX2 1
#endif

namespace perch::sim {
namespace {

constexpr float kInfinity = std::numeric_limits<float>::infinity();
// Replaces a zero ray component, so 1 / d stays finite and keeps a sign the walk can use.
constexpr float kTiny = 1e-30f;
// Widening of the terrain's height range [m], far above float rounding of heights: a ray
// must not end exactly on a level surface at the bottom of the range (flat ground).
constexpr float kSlabMargin = 1e-3f;
// Pixels of a row that start from the same guess: one 8-lane packet or two 4-lane ones, so
// that both trace every pixel alike.
constexpr int kGuessGroup = 8;
// Cells a packet walks before its lanes continue alone, and cells the scalar traversal tests
// before it goes back to the pyramid.
constexpr int kPacketCells = 3;
constexpr int kWalkCells = 4;
constexpr int kNumLevels = HeightPyramid::kNumLevels;

// N lanes of float, int32 and uint8 (GCC and Clang vector extensions). Comparisons give int
// lanes of -1 (true) or 0, and `mask ? a : b` selects per lane.
template <int N>
struct Lanes {
  typedef float F __attribute__((vector_size(4 * N)));
  typedef int32_t I __attribute__((vector_size(4 * N)));
  typedef uint8_t Bytes __attribute__((vector_size(N)));
};
// The int lanes that go with float lanes F (what comparing two F gives).
template <class F>
using IntLanes = decltype(F{} < F{});

template <class V, class T>
PACKET_INLINE V Splat(T x) {
  return V{} + x;
}
template <class V>
PACKET_INLINE V Load(const float* p) {
  V v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}
template <class To, class From>
PACKET_INLINE To BitCast(From from) {
  To to;
  std::memcpy(&to, &from, sizeof(to));
  return to;
}
template <class To, class From>
PACKET_INLINE To Convert(From from) {  // float to int truncates, as static_cast does
  return __builtin_convertvector(from, To);
}
template <class V>
PACKET_INLINE V Min(V a, V b) {
  return a < b ? a : b;
}
template <class V>
PACKET_INLINE V Max(V a, V b) {
  return a > b ? a : b;
}
template <class F>
PACKET_INLINE F Abs(F a) {
  return a < 0.0f ? -a : a;
}
// mask ? x : 0 in one instruction.
template <class F>
PACKET_INLINE F Select(IntLanes<F> mask, F x) {
  return BitCast<F>(mask & BitCast<IntLanes<F>>(x));
}
template <class I>
PACKET_INLINE bool Any(I mask) {
  uint64_t words[sizeof(I) / 8];
  std::memcpy(words, &mask, sizeof(words));
  uint64_t any = 0;
  for (const uint64_t word : words) any |= word;
  return any != 0;
}
// A loop over std::sqrt would keep its errno check and stay scalar.
template <class F>
PACKET_INLINE F Sqrt(F x) {
#if defined(__SSE__)
  for (size_t k = 0; k < sizeof(F) / sizeof(__m128); ++k) {
    __m128 part;
    std::memcpy(&part, reinterpret_cast<const char*>(&x) + k * sizeof(part), sizeof(part));
    part = _mm_sqrt_ps(part);
    std::memcpy(reinterpret_cast<char*>(&x) + k * sizeof(part), &part, sizeof(part));
  }
#else
  for (size_t k = 0; k < sizeof(F) / sizeof(float); ++k) x[k] = std::sqrt(x[k]);
#endif
  return x;
}

uint64_t Mix(uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Approximately N(0, 1): the sum of four 16-bit uniforms of `bits`, centred and scaled.
PACKET_INLINE float GaussianFromBits(uint64_t bits) {
  const uint32_t sum =
      static_cast<uint32_t>(bits & 0xffff) + static_cast<uint32_t>((bits >> 16) & 0xffff) +
      static_cast<uint32_t>((bits >> 32) & 0xffff) + static_cast<uint32_t>(bits >> 48);
  // Each uniform (k + 0.5) / 65536 has mean 1/2 and variance 1/12, the sum variance 1/3.
  constexpr float kScale = 1.7320508f / 65536.0f;
  return (static_cast<float>(sum) + 2.0f - 2.0f * 65536.0f) * kScale;
}

// log2(x) for x > 0 within 1e-4: exponent bits plus a polynomial in the mantissa. Mip
// level selection needs no more.
template <class F>
PACKET_INLINE F FastLog2(F x) {
  using I = IntLanes<F>;
  const I bits = BitCast<I>(x);
  const F exponent = Convert<F>(((bits >> 23) & 0xff) - 127);
  const F m = BitCast<F>((bits & 0x007fffff) | 0x3f800000);  // mantissa in [1, 2)
  // ln(m) by a quartic fit on [1, 2), converted to log2.
  const F ln_m =
      -1.7417939f + (2.8212026f + (-1.4699568f + (0.44717955f - 0.056570851f * m) * m) * m) * m;
  return exponent + 1.44269504f * ln_m;
}

// First root s > 0 of A s^2 + B s + C for C > 0, +inf if there is none. The smallest positive
// root is 2 C / (sqrt(D) - B) whenever that denominator is positive, for either sign of A and
// B (the other root is negative or larger); this form is also exact when A -> 0.
float FirstRoot(float A, float B, float C) {
  const float discriminant = B * B - 4.0f * A * C;
  if (discriminant < 0.0f) return kInfinity;
  const float denominator = std::sqrt(discriminant) - B;
  return denominator > 0.0f ? 2.0f * C / denominator : kInfinity;
}
template <class F>
PACKET_INLINE F FirstRoot(F A, F B, F C) {
  const F discriminant = B * B - 4.0f * A * C;
  const F denominator = Sqrt(Max(discriminant, Splat<F>(0.0f))) - B;
  return (discriminant >= 0.0f) & (denominator > 0.0f) ? 2.0f * C / denominator
                                                       : Splat<F>(kInfinity);
}

// Per-frame constants of Render and the scene data the traversal reads.
struct Frame {
  const Heightfield* terrain;
  const HeightPyramid* pyramid;
  const Texture* texture;
  int num_cells_x, num_cells_y;
  float min_height, max_height;  // of the terrain, widened by kSlabMargin
  float rx[3], ry[3], rz[3];     // rows of R_world_cam; x and y in cells
  float ox, oy, oz;              // camera centre, in Ray units
  // Texture: level-0 texel coordinates of the camera centre, texels per cell, 1 / texel.
  float tex_u, tex_v, texels_per_cell, inv_texel;
  int coarsest_level;
  uint64_t noise_key;
  float gain, sigma;
  uint8_t background;
  float ground_below_camera;  // terrain height at the camera's (x, y) [m]
  int width, row_stride;
  const float* rays_x;
  const float* rays_y;
  const float* pixel_scales;
};

// A ray in cell units: position (ox + t dx, oy + t dy) in cells from the terrain origin and
// height oz + t dz in metres, for t the depth along the camera's z axis.
struct Ray {
  float ox, oy, oz;
  float dx, dy, dz;
  float inv_dx, inv_dy;  // of the components, zeros replaced by kTiny
  float inv_down;        // 1 / -dz for a descending ray, +inf otherwise
  float inv_speed;       // depth per cell travelled along the faster of x and y
};

// Tests up to kWalkCells cells along the ray from *t, each with the exact bilinear root. On a
// miss *t is where the walk stopped, +inf when the ray left the terrain.
bool WalkCells(const Frame& frame, const Ray& ray, float t_end, float* t, float* t_hit) {
  const int stride = frame.terrain->num_x();
  const int step_i = ray.inv_dx > 0.0f ? 1 : -1;
  const int step_j = ray.inv_dy > 0.0f ? 1 : -1;
  // Truncation equals floor here: the clamp maps negative arguments to cell 0 either way.
  int ci = std::clamp(static_cast<int>(ray.ox + *t * ray.dx), 0, frame.num_cells_x - 1);
  int cj = std::clamp(static_cast<int>(ray.oy + *t * ray.dy), 0, frame.num_cells_y - 1);
  float t_next_i = (static_cast<float>(ci + (step_i > 0)) - ray.ox) * ray.inv_dx;
  float t_next_j = (static_cast<float>(cj + (step_j > 0)) - ray.oy) * ray.inv_dy;
  float t_enter = *t;
  int walked = 0;
  while (true) {
    const float t_exit = std::min(std::min(t_next_i, t_next_j), t_end);
    // A ray starting on a cell border may see an empty first cell.
    if (t_exit > t_enter) {
      ++walked;
      const float* row0 = &frame.terrain->heights()[static_cast<size_t>(cj) * stride + ci];
      const float* row1 = row0 + stride;
      const float h00 = row0[0], h10 = row0[1], h01 = row1[0], h11 = row1[1];
      const float z_enter = ray.oz + t_enter * ray.dz;
      // The patch lies below its highest corner: a ray above it on the whole segment misses.
      if (std::min(z_enter, ray.oz + t_exit * ray.dz) <=
          std::max(std::max(h00, h10), std::max(h01, h11))) {
        // h = h00 + b u + c v + e u v in cell coordinates u, v in [0, 1]; along the ray
        // u = ua + dx s, v = va + dy s with s = t - t_enter, so z - h = A s^2 + B s + C.
        const float ua = ray.ox + t_enter * ray.dx - static_cast<float>(ci);
        const float va = ray.oy + t_enter * ray.dy - static_cast<float>(cj);
        const float b = h10 - h00;
        const float c = h01 - h00;
        const float e = h00 - h10 - h01 + h11;
        const float C = z_enter - h00 - b * ua - c * va - e * ua * va;
        // C <= 0: already at or below the surface on entry, which happens when the crossing
        // lies within rounding of the cell border.
        if (C <= 0.0f) {
          *t_hit = t_enter;
          return true;
        }
        const float B = ray.dz - b * ray.dx - c * ray.dy - e * (ua * ray.dy + va * ray.dx);
        const float s = FirstRoot(-e * ray.dx * ray.dy, B, C);
        if (s <= t_exit - t_enter) {
          *t_hit = t_enter + s;
          return true;
        }
      }
    }
    t_enter = t_exit;
    if (t_exit >= t_end) break;
    if (t_next_i < t_next_j) {
      ci += step_i;
      t_next_i += std::abs(ray.inv_dx);
    } else {
      cj += step_j;
      t_next_j += std::abs(ray.inv_dy);
    }
    // Stepping off the grid is leaving the terrain (its rectangle bounds t_end up to rounding).
    if (ci < 0 || ci >= frame.num_cells_x || cj < 0 || cj >= frame.num_cells_y) break;
    if (walked == kWalkCells) {
      *t = t_enter;
      return false;
    }
  }
  *t = kInfinity;
  return false;
}

// Continues a traversal from depth t at pyramid `level` (-1: at the cells).
bool Intersect(const Frame& frame, const Ray& ray, float t, float t_end, int level, float* t_hit) {
  while (t <= t_end) {
    if (level < 0) {
      if (WalkCells(frame, ray, t_end, &t, t_hit)) return true;
      level = 0;
      continue;
    }
    const HeightPyramid::Level& l = frame.pyramid->level(level);
    const float x = std::max(ray.ox + t * ray.dx, 0.0f);
    const float y = std::max(ray.oy + t * ray.dy, 0.0f);
    const int i = std::min(static_cast<int>(x * l.inv_node_cells), l.width - 1);
    const int j = std::min(static_cast<int>(y * l.inv_node_cells), l.height - 1);
    const float top = l.top[static_cast<size_t>(j) * l.width + i];
    const float z = ray.oz + t * ray.dz;
    if (z > top) {
      // Everything within one node of the ray's node lies below `top`: the ray is clear
      // until it descends to `top` or travels one node sideways.
      const float t_side = l.node_cells * ray.inv_speed;
      const float t_down = (z - top) * ray.inv_down;
      if (t_side < t_down) {
        t += t_side;
        level = std::min(level + 1, kNumLevels - 1);
        continue;
      }
      t += t_down;
    }
    --level;
  }
  return false;
}

// Narrows [t0, t1] to where o + t d lies in [lo, hi] (inv_d = 1 / d, finite).
template <class F>
PACKET_INLINE void Clip(F o, F inv_d, float lo, float hi, F* t0, F* t1) {
  const F ta = (lo - o) * inv_d;
  const F tb = (hi - o) * inv_d;
  *t0 = Max(*t0, Min(ta, tb));
  *t1 = Min(*t1, Max(ta, tb));
}

// data[j[k] * width + i[k]] per lane; neighbouring rays often share the node, and then one
// load does.
template <class F>
PACKET_INLINE F Gather(const float* data, int width, IntLanes<F> i, IntLanes<F> j) {
  if (!Any((i != i[0]) | (j != j[0]))) {
    return Splat<F>(data[static_cast<size_t>(j[0]) * width + i[0]]);
  }
  F value;
  for (size_t k = 0; k < sizeof(F) / sizeof(float); ++k) {
    value[k] = data[static_cast<size_t>(j[k]) * width + i[k]];
  }
  return value;
}

// The traversal of one packet's rays (directions dx, dy, dz in Ray units) in lanes:
// clipping to the terrain's box, the skip towards the guessed hit, and the first
// kPacketCells cells; lanes that leave this path finish with the scalar Intersect from
// where they stopped. Returns the hit depths, 0 where a ray misses. Each lane's result
// depends on its own ray and t_guess only.
//
// The skip: the hit depth t_guess of a pixel to the left is a hint, used only as far as it
// is provable. At level l every point within reach_l = node_cells / speed of depth from the
// lane's guessed hit point (its ray at t_guess) lies in the 3 x 3 nodes around the guess's
// node, so the ray is clear wherever it is also above their top. Going from coarse to fine,
// each level extends the clear part [.., t) while its reach still covers t. A level whose
// finer neighbour reaches back as well is passed over: the finer top is nearly always the
// tighter bound, and the lookup costs more than the rare gain.
template <class F>
PACKET_INLINE F TracePacket(const Frame& frame, F dx, F dy, F dz, float t_guess) {
  using I = IntLanes<F>;
  constexpr int kN = sizeof(F) / sizeof(float);
  const F inv_dx = 1.0f / (dx != 0.0f ? dx : Splat<F>(kTiny));
  const F inv_dy = 1.0f / (dy != 0.0f ? dy : Splat<F>(kTiny));
  const F inv_down = dz < 0.0f ? -1.0f / dz : Splat<F>(kInfinity);
  const F inv_speed = Min(Abs(inv_dx), Abs(inv_dy));
  const F ox = Splat<F>(frame.ox);
  const F oy = Splat<F>(frame.oy);
  const F oz = Splat<F>(frame.oz);
  F t = Splat<F>(0.0f);
  F t_end = Splat<F>(kInfinity);
  Clip(ox, inv_dx, 0.0f, static_cast<float>(frame.num_cells_x), &t, &t_end);
  Clip(oy, inv_dy, 0.0f, static_cast<float>(frame.num_cells_y), &t, &t_end);
  Clip(oz, 1.0f / (dz != 0.0f ? dz : Splat<F>(kTiny)), frame.min_height, frame.max_height, &t,
       &t_end);
  const I enters = t <= t_end;
  I level = Splat<I>(kNumLevels - 1);  // where a lane that leaves the common path continues
  I active = enters & (dz < 0.0f) & (t_guess > t);
  if (Any(active)) {
    const F gx = Max(ox + t_guess * dx, Splat<F>(0.0f));
    const F gy = Max(oy + t_guess * dy, Splat<F>(0.0f));
    for (int l = kNumLevels - 1; l >= 0 && Any(active); --l) {
      const HeightPyramid::Level& lv = frame.pyramid->level(l);
      I uses = active;
      if (l > 0) uses &= t_guess - frame.pyramid->level(l - 1).node_cells * inv_speed > t;
      if (!Any(uses)) continue;
      const F reach = lv.node_cells * inv_speed;
      const I stops = uses & (t_guess - reach > t);
      level = stops ? Splat<I>(l) : level;
      active &= ~stops;
      uses &= ~stops;
      // Clamped in float: far outside the grid the conversion to int would overflow.
      const I i = Convert<I>(Min(gx * lv.inv_node_cells, Splat<F>(lv.width - 1.0f)));
      const I j = Convert<I>(Min(gy * lv.inv_node_cells, Splat<F>(lv.height - 1.0f)));
      const F top = Gather<F>(lv.top.data(), lv.width, i, j);
      t = uses ? Max(t, Min((oz - top) * inv_down, t_guess + reach)) : t;
    }
  }
  F t_hit = Splat<F>(0.0f);
  I resolved = ~enters;
  if (Any(active)) {
    // The first cells, as in WalkCells, with the cell indices kept as floats.
    const float* heights = frame.terrain->heights().data();
    const int stride = frame.terrain->num_x();
    const F last_i = Splat<F>(static_cast<float>(frame.num_cells_x - 1));
    const F last_j = Splat<F>(static_cast<float>(frame.num_cells_y - 1));
    const F step_i = inv_dx > 0.0f ? Splat<F>(1.0f) : Splat<F>(-1.0f);
    const F step_j = inv_dy > 0.0f ? Splat<F>(1.0f) : Splat<F>(-1.0f);
    F ci = Convert<F>(Convert<I>(Max(Min(ox + t * dx, last_i), Splat<F>(0.0f))));
    F cj = Convert<F>(Convert<I>(Max(Min(oy + t * dy, last_j), Splat<F>(0.0f))));
    F t_next_i = (ci + Max(step_i, Splat<F>(0.0f)) - ox) * inv_dx;
    F t_next_j = (cj + Max(step_j, Splat<F>(0.0f)) - oy) * inv_dy;
    for (int n = 0; n < kPacketCells && Any(active); ++n) {
      const F t_exit = Min(Min(t_next_i, t_next_j), t_end);
      const I cell = Convert<I>(cj) * stride + Convert<I>(ci);
      F h00, h10, h01, h11;
      for (int k = 0; k < kN; ++k) {
        const float* corner = heights + cell[k];
        h00[k] = corner[0];
        h10[k] = corner[1];
        h01[k] = corner[stride];
        h11[k] = corner[stride + 1];
      }
      const F ua = ox + t * dx - ci;
      const F va = oy + t * dy - cj;
      const F b = h10 - h00;
      const F c = h01 - h00;
      const F e = h00 - h10 - h01 + h11;
      const F C = oz + t * dz - h00 - b * ua - c * va - e * ua * va;
      const F B = dz - b * dx - c * dy - e * (ua * dy + va * dx);
      const F s = C > 0.0f ? FirstRoot(-e * dx * dy, B, C) : Splat<F>(0.0f);
      const I hit = active & (t_exit > t) & (s <= t_exit - t);
      t_hit = hit ? t + s : t_hit;
      // Lanes that reach the end of the terrain miss.
      const I leaves = active & ~hit & (t_exit >= t_end);
      resolved |= hit | leaves;
      active &= ~(hit | leaves);
      const I along_i = active & (t_next_i < t_next_j);
      const I along_j = active & ~along_i;
      // The clamp only matters within rounding of the terrain's border.
      ci = Max(Min(ci + Select(along_i, step_i), last_i), Splat<F>(0.0f));
      cj = Max(Min(cj + Select(along_j, step_j), last_j), Splat<F>(0.0f));
      t_next_i += Select(along_i, Abs(inv_dx));
      t_next_j += Select(along_j, Abs(inv_dy));
      t = active ? t_exit : t;
    }
    level = active ? Splat<I>(-1) : level;
  }
  for (int k = 0; k < kN; ++k) {
    if (resolved[k]) continue;
    const Ray ray{frame.ox, frame.oy,  frame.oz,  dx[k],       dy[k],
                  dz[k],    inv_dx[k], inv_dy[k], inv_down[k], inv_speed[k]};
    float t_lane;
    t_hit[k] = Intersect(frame, ray, t[k], t_end[k], level[k], &t_lane) ? t_lane : 0.0f;
  }
  return t_hit;
}

// Bilinear samples of texture level `level` at (u[k], v[k]) (texels of that level, centres
// at integers), clamped to the border texels as Texture::SampleLevel does.
template <class F>
PACKET_INLINE F SampleLevel(const Texture& texture, int level, F u, F v) {
  using I = IntLanes<F>;
  const int w = texture.width(level);
  const int h = texture.height(level);
  // Written so that NaN maps to 0, like Texture's clamp.
  u = u > 0.0f ? Min(u, Splat<F>(static_cast<float>(w - 1))) : Splat<F>(0.0f);
  v = v > 0.0f ? Min(v, Splat<F>(static_cast<float>(h - 1))) : Splat<F>(0.0f);
  const I i0 = Convert<I>(u);
  const I j0 = Convert<I>(v);
  const I i1 = Min(i0 + 1, Splat<I>(w - 1));
  const I j1 = Min(j0 + 1, Splat<I>(h - 1));
  F p00, p10, p01, p11;
  for (size_t k = 0; k < sizeof(F) / sizeof(float); ++k) {
    p00[k] = texture.Texel(level, i0[k], j0[k]);
    p10[k] = texture.Texel(level, i1[k], j0[k]);
    p01[k] = texture.Texel(level, i0[k], j1[k]);
    p11[k] = texture.Texel(level, i1[k], j1[k]);
  }
  const F fu = u - Convert<F>(i0);
  const F fv = v - Convert<F>(j0);
  const F top = p00 + fu * (p10 - p00);
  const F bottom = p01 + fu * (p11 - p01);
  return top + fv * (bottom - top);
}

// Trilinear samples between levels l0 and l0 + 1, with weight f[k] of the coarser one, at
// (u[k], v[k]) in level-0 texels from the texture origin.
template <class F>
PACKET_INLINE F SampleTrilinear(const Texture& texture, int l0, F f, F u, F v) {
  const float scale = BitCast<float>(static_cast<uint32_t>(127 - l0) << 23);  // 2^-l0
  const F fine = SampleLevel(texture, l0, u * scale - 0.5f, v * scale - 0.5f);
  if (l0 == texture.num_levels() - 1) return fine;
  const F coarse = SampleLevel(texture, l0 + 1, 0.5f * scale * u - 0.5f, 0.5f * scale * v - 0.5f);
  return fine + f * (coarse - fine);
}

// As above with a level per lane. Neighbouring pixels nearly always share their levels;
// otherwise each lane is sampled alone.
template <class F>
PACKET_INLINE F SampleTrilinear(const Texture& texture, IntLanes<F> l0, F f, F u, F v) {
  if (!Any(l0 != l0[0])) return SampleTrilinear(texture, l0[0], f, u, v);
  F value;
  for (size_t k = 0; k < sizeof(F) / sizeof(float); ++k) {
    value[k] = SampleTrilinear(texture, l0[k], Splat<F>(f[k]), Splat<F>(u[k]), Splat<F>(v[k]))[0];
  }
  return value;
}

// Stores the first `count` lanes of `values` at out[0..count).
template <class V, class T>
PACKET_INLINE void StoreLanes(const V& values, int count, T* out) {
  if (count * sizeof(T) == sizeof(V)) {
    std::memcpy(out, &values, sizeof(V));
  } else {  // the row's last packet, partly padding
    for (int lane = 0; lane < count; ++lane) out[lane] = values[lane];
  }
}

// Renders row v in packets of N pixels: into `out`, or, when `out_intensity` is given, the
// noiseless intensity gain * texture (background for a miss) into it instead.
template <int N>
PACKET_INLINE void RenderRow(const Frame& frame, int v, uint8_t* out, float* out_depth,
                             float* out_intensity) {
  using F = typename Lanes<N>::F;
  using I = typename Lanes<N>::I;
  float guess = 0.0f;     // hit depth of the pixel left of the current guess group
  float last_hit = 0.0f;  // of the previous packet's last pixel
  for (int u0 = 0; u0 < frame.width; u0 += N) {
    const size_t k = static_cast<size_t>(v) * frame.row_stride + u0;
    const F x = Load<F>(&frame.rays_x[k]);
    const F y = Load<F>(&frame.rays_y[k]);
    const F dx = frame.rx[0] * x + frame.rx[1] * y + frame.rx[2];
    const F dy = frame.ry[0] * x + frame.ry[1] * y + frame.ry[2];
    const F dz = frame.rz[0] * x + frame.rz[1] * y + frame.rz[2];
    if (u0 == 0) {
      // No pixel to the left: where the first ray meets the level of the ground below the
      // camera, which is near the hit over gentle relief. Any guess is only a hint.
      guess = dz[0] < 0.0f ? (frame.oz - frame.ground_below_camera) / -dz[0] : 0.0f;
    } else if (u0 % kGuessGroup == 0) {
      guess = last_hit;
    }
    const F t = TracePacket(frame, dx, dy, dz, guess);
    last_hit = t[N - 1];
    // Footprint on level ground: depth * sqrt(pixel area on z = 1 / |dz|) (see header).
    const F raw_level =
        FastLog2(t * Load<F>(&frame.pixel_scales[k]) * frame.inv_texel) - 0.5f * FastLog2(Abs(dz));
    // Also maps NaN (a degenerate footprint) to the finest level.
    const F level = raw_level > 0.0f
                        ? Min(raw_level, Splat<F>(static_cast<float>(frame.coarsest_level)))
                        : Splat<F>(0.0f);
    const I l0 = Min(Convert<I>(level), Splat<I>(std::max(frame.coarsest_level - 1, 0)));
    const F tu = frame.tex_u + t * dx * frame.texels_per_cell;
    const F tv = frame.tex_v + t * dy * frame.texels_per_cell;
    F value = frame.gain * SampleTrilinear(*frame.texture, l0, level - Convert<F>(l0), tu, tv);
    const int count = std::min(N, frame.width - u0);
    if (out_depth != nullptr) StoreLanes(t, count, out_depth + u0);
    if (out_intensity != nullptr) {
      const F miss = Splat<F>(static_cast<float>(frame.background));
      StoreLanes(F(t > 0.0f ? value : miss), count, out_intensity + u0);
      continue;
    }
    if (frame.sigma > 0.0f) {
      F noise;
      for (int lane = 0; lane < N; ++lane) {
        const uint64_t pixel = static_cast<uint64_t>(v) * frame.width + u0 + lane;
        noise[lane] = GaussianFromBits(Mix(frame.noise_key + pixel));
      }
      value += frame.sigma * noise;
    }
    const I gray = t > 0.0f ? Convert<I>(Min(Max(value, Splat<F>(0.0f)), Splat<F>(255.0f)) + 0.5f)
                            : Splat<I>(static_cast<int32_t>(frame.background));
    StoreLanes(Convert<typename Lanes<N>::Bytes>(gray), count, out + u0);
  }
}

// The rows of `image`, `depth` and `intensity` that RenderRow writes (null when absent).
struct RowOutputs {
  cv::Mat* image;
  cv::Mat* depth;
  cv::Mat* intensity;

  uint8_t* Image(int v) const { return image != nullptr ? image->ptr<uint8_t>(v) : nullptr; }
  float* Depth(int v) const { return depth != nullptr ? depth->ptr<float>(v) : nullptr; }
  float* Intensity(int v) const {
    return intensity != nullptr ? intensity->ptr<float>(v) : nullptr;
  }
};

void RenderRows4(const Frame& frame, const cv::Range& rows, const RowOutputs& out) {
  for (int v = rows.start; v < rows.end; ++v) {
    RenderRow<4>(frame, v, out.Image(v), out.Depth(v), out.Intensity(v));
  }
}

#if PERCH_RENDERER_AVX2
__attribute__((target("avx2"))) void RenderRows8(const Frame& frame, const cv::Range& rows,
                                                 const RowOutputs& out) {
  for (int v = rows.start; v < rows.end; ++v) {
    RenderRow<8>(frame, v, out.Image(v), out.Depth(v), out.Intensity(v));
  }
}
#endif

uint64_t NoiseKey(const RenderOptions& options) {
  return Mix(options.noise_seed ^ Mix(static_cast<uint64_t>(options.frame_index)));
}

bool CpuHasAvx2() {
#if PERCH_RENDERER_AVX2
  return __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}

}  // namespace

Renderer::Renderer(const Scene& scene, const core::CameraCalibration& calibration, Lanes lanes)
    : scene_(scene), pyramid_(scene.terrain), eight_lanes_(lanes == Lanes::kAuto && CpuHasAvx2()) {
  const core::CameraModel camera(calibration);
  width_ = camera.width();
  height_ = camera.height();
  row_stride_ = (width_ + kGuessGroup - 1) / kGuessGroup * kGuessGroup;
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
  const size_t num_padded = static_cast<size_t>(row_stride_) * height_;
  rays_x_.resize(num_padded);
  rays_y_.resize(num_padded);
  pixel_scales_.resize(num_padded);
  const auto at = [&](int u, int v) {
    return &xn[2 * (static_cast<size_t>(v + 1) * grid_w + u + 1)];
  };
  for (int v = 0; v < height_; ++v) {
    for (int padded_u = 0; padded_u < row_stride_; ++padded_u) {
      const int u = std::min(padded_u, width_ - 1);
      const size_t k = static_cast<size_t>(v) * row_stride_ + padded_u;
      rays_x_[k] = static_cast<float>(at(u, v)[0]);
      rays_y_[k] = static_cast<float>(at(u, v)[1]);
      const int u0 = std::max(u - 1, 0), u1 = std::min(u + 1, width_ - 1);
      const int v0 = std::max(v - 1, 0), v1 = std::min(v + 1, height_ - 1);
      const double du_x = (at(u1, v)[0] - at(u0, v)[0]) / (u1 - u0);
      const double du_y = (at(u1, v)[1] - at(u0, v)[1]) / (u1 - u0);
      const double dv_x = (at(u, v1)[0] - at(u, v0)[0]) / (v1 - v0);
      const double dv_y = (at(u, v1)[1] - at(u, v0)[1]) / (v1 - v0);
      pixel_scales_[k] = static_cast<float>(std::sqrt(std::abs(du_x * dv_y - du_y * dv_x)));
    }
  }
}

void Renderer::Render(const core::SE3d& T_world_cam, const RenderOptions& options, cv::Mat* image,
                      cv::Mat* depth) const {
  image->create(height_, width_, CV_8UC1);
  RenderPass(T_world_cam, options, image, depth, nullptr);
}

void Renderer::RenderExposure(const std::vector<core::SE3d>& T_world_cam_exposure,
                              const RenderOptions& options, cv::Mat* image, cv::Mat* depth) const {
  const size_t count = T_world_cam_exposure.size();
  const size_t middle = count / 2;
  if (count == 1) return Render(T_world_cam_exposure[middle], options, image, depth);
  cv::Mat sum(height_, width_, CV_32FC1), intensity(height_, width_, CV_32FC1);
  cv::Mat middle_depth(height_, width_, CV_32FC1);
  for (size_t k = 0; k < count; ++k) {
    RenderPass(T_world_cam_exposure[k], options, nullptr, k == middle ? &middle_depth : nullptr,
               k == 0 ? &sum : &intensity);
    if (k > 0) sum += intensity;
  }
  // Noise and rounding as RenderRow does, once, on the mean.
  const uint64_t noise_key = NoiseKey(options);
  const float sigma = static_cast<float>(options.noise_sigma_gray);
  const float inv_count = 1.0f / static_cast<float>(count);
  image->create(height_, width_, CV_8UC1);
  cv::parallel_for_(cv::Range(0, height_), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      const float* mean = sum.ptr<float>(v);
      const float* z = middle_depth.ptr<float>(v);
      uint8_t* out = image->ptr<uint8_t>(v);
      for (int u = 0; u < width_; ++u) {
        if (!(z[u] > 0.0f)) {
          out[u] = options.background;
          continue;
        }
        const uint64_t pixel = static_cast<uint64_t>(v) * width_ + u;
        float value = mean[u] * inv_count;
        if (sigma > 0.0f) value += sigma * GaussianFromBits(Mix(noise_key + pixel));
        out[u] = static_cast<uint8_t>(std::min(std::max(value, 0.0f), 255.0f) + 0.5f);
      }
    }
  });
  if (depth != nullptr) *depth = middle_depth;
}

void Renderer::RenderPass(const core::SE3d& T_world_cam, const RenderOptions& options,
                          cv::Mat* image, cv::Mat* depth, cv::Mat* intensity) const {
  if (depth != nullptr) depth->create(height_, width_, CV_32FC1);
  if (intensity != nullptr) intensity->create(height_, width_, CV_32FC1);
  const RowOutputs out{intensity != nullptr ? nullptr : image, depth, intensity};
  const Heightfield& terrain = scene_.terrain;
  const Texture& texture = scene_.texture;
  const double inv_cell = 1.0 / terrain.cell_size_m();
  const Eigen::Matrix3d R_world_cam = T_world_cam.rotationMatrix();
  const Eigen::Vector3d& p = T_world_cam.translation();
  Frame frame;
  frame.terrain = &terrain;
  frame.pyramid = &pyramid_;
  frame.texture = &texture;
  frame.num_cells_x = terrain.num_x() - 1;
  frame.num_cells_y = terrain.num_y() - 1;
  frame.min_height = scene_.min_height_m - kSlabMargin;
  frame.max_height = scene_.max_height_m + kSlabMargin;
  for (int c = 0; c < 3; ++c) {
    frame.rx[c] = static_cast<float>(R_world_cam(0, c) * inv_cell);
    frame.ry[c] = static_cast<float>(R_world_cam(1, c) * inv_cell);
    frame.rz[c] = static_cast<float>(R_world_cam(2, c));
  }
  frame.ox = static_cast<float>((p.x() - terrain.origin_x_m()) * inv_cell);
  frame.oy = static_cast<float>((p.y() - terrain.origin_y_m()) * inv_cell);
  frame.oz = static_cast<float>(p.z());
  const double inv_texel = 1.0 / texture.texel_size_m();
  frame.tex_u = static_cast<float>((p.x() - texture.origin_x_m()) * inv_texel);
  frame.tex_v = static_cast<float>((p.y() - texture.origin_y_m()) * inv_texel);
  frame.texels_per_cell = static_cast<float>(terrain.cell_size_m() * inv_texel);
  frame.inv_texel = static_cast<float>(inv_texel);
  frame.coarsest_level = texture.num_levels() - 1;
  frame.noise_key = NoiseKey(options);
  frame.gain = static_cast<float>(options.gain);
  frame.sigma = static_cast<float>(options.noise_sigma_gray);
  frame.background = options.background;
  frame.ground_below_camera = static_cast<float>(terrain.Height(p.x(), p.y()));
  frame.width = width_;
  frame.row_stride = row_stride_;
  frame.rays_x = rays_x_.data();
  frame.rays_y = rays_y_.data();
  frame.pixel_scales = pixel_scales_.data();
  cv::parallel_for_(cv::Range(0, height_), [&](const cv::Range& rows) {
#if PERCH_RENDERER_AVX2
    if (eight_lanes_) return RenderRows8(frame, rows, out);
#endif
    RenderRows4(frame, rows, out);
  });
}

}  // namespace perch::sim
