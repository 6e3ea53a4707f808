#pragma once
// Ray-casting renderer of a Scene for one camera.
//
// Each pixel's ray (bearing from core::CameraModel::Unproject of the pixel centre,
// precomputed once) is intersected with the bilinear heightfield surface. Empty space is
// skipped with a HeightPyramid of neighbourhood maxima: a ray above a node's top is clear
// until it descends to it or travels one node sideways, so it steps without visiting nodes
// one by one; where it is not clear it tries the next finer level, and below the finest it
// tests the bilinear cells one at a time (exact quadratic root).
//
// Coherence: each ray starts from the hit depth of the pixel left of its group of eight
// (the row's first group: the depth at which its first ray meets the height of the ground
// below the camera), used only as far as the maxima around the guessed hit point prove the
// ray clear (a shortcut, never an approximation; see renderer.cc). Guesses stay within a
// row, so the output does not depend on how rows are split between threads.
//
// Packets: neighbouring pixels of a row are traced and shaded together in vector lanes (GCC
// and Clang vector extensions): eight on x86-64 CPUs with AVX2, chosen at run time, four
// elsewhere. Every lane computes the same IEEE operations either way (AVX2 brings no FMA), so
// the images are identical. A lane that leaves the common path (no guess, an obstacle edge
// nearby, more than a few cells to test) finishes alone with the scalar traversal from where
// it stopped.
//
// The hit point's intensity is the trilinear mip-mapped texture sample at its (x, y) for
// the pixel's footprint on level ground, depth * sqrt(A / |d_z|) with A the pixel's area on
// the camera's z = 1 plane (distortion included) and d_z the world z of the ray (x, y, 1):
// the geometric mean of the footprint's axes, so texture does not alias at altitude. The
// texture is a planar (x, y) mapping, so vertical walls show it stretched.
//
// Speed (tools/bench/render_bench.cc: default scene, 752x480, noise on, 2-core 2.1 GHz
// EPYC shared with other work): at load average 1.3, 64 stereo pairs/s at 10 m, 70 at 2 m,
// 46 at 15 m (29 at 10 m under load 3.8). One core casts a ray in 42-47 ns with the AVX2
// lanes (57-66 ns with four lanes); about a third of that is the texture lookup (eight
// Texture::Texel reads per pixel), most of the rest the gathers of pyramid tops and corner
// heights, and a tenth the lanes that finish alone. The scalar double-precision DDA over
// 8 x 8 tiles that this replaced took 130-160 ns per ray (18-23 pairs/s on an idle machine).
//
// Precision: rays are traced in float, in cells from the terrain origin, which moves a hit
// by a few micrometres at most; a ray that grazes the surface within that distance may count
// as touching it.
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
#include "sim/height_pyramid.h"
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
  // Packet width: kAuto takes eight lanes where the CPU has AVX2 and four elsewhere. Images
  // are the same either way; kFour exists so that tests can check this.
  enum class Lanes { kAuto, kFour };

  // Keeps a reference to `scene`, which must outlive the renderer. Throws core::InputError
  // for an unusable calibration (see core::CameraModel).
  Renderer(const Scene& scene, const core::CameraCalibration& calibration,
           Lanes lanes = Lanes::kAuto);

  // Renders the camera at T_world_cam into `image` (CV_8UC1, width x height) and, if
  // `depth` is given, the z coordinate in the camera frame of each pixel's hit into it
  // (CV_32FC1; 0 where the ray misses).
  void Render(const core::SE3d& T_world_cam, const RenderOptions& options, cv::Mat* image,
              cv::Mat* depth = nullptr) const;

  // Motion blur: the mean of the noiseless renders at the poses of `T_world_cam_exposure`
  // (non-empty, spread over the exposure), then noise and rounding once, as Render does.
  // The middle pose (index size / 2) gives `depth` and the pixels that miss the terrain
  // (`background`). One pose is Render; each further pose costs about one more render.
  void RenderExposure(const std::vector<core::SE3d>& T_world_cam_exposure,
                      const RenderOptions& options, cv::Mat* image, cv::Mat* depth = nullptr) const;

  int width() const { return width_; }
  int height() const { return height_; }

 private:
  // Render into `image` (CV_8UC1, allocated by the caller), or into `intensity` (noiseless
  // gain * texture, CV_32FC1) when that is given; `depth` and `intensity` may be null.
  void RenderPass(const core::SE3d& T_world_cam, const RenderOptions& options, cv::Mat* image,
                  cv::Mat* depth, cv::Mat* intensity) const;

  const Scene& scene_;
  int width_ = 0;
  int height_ = 0;
  // Per pixel, in rows padded to whole packets (padding repeats the row's last pixel): the
  // ray direction in the camera frame scaled to z = 1 (x, y), and the square root of the
  // area that the pixel covers on the z = 1 plane (its footprint per unit depth, distortion
  // included).
  int row_stride_ = 0;
  std::vector<float> rays_x_;
  std::vector<float> rays_y_;
  std::vector<float> pixel_scales_;
  HeightPyramid pyramid_;
  bool eight_lanes_ = false;
};

}  // namespace perch::sim
