// Simulator rendering speed: stereo pairs per second at 752x480 over the default scene.
// Target (issue "Synthetic flights"): 50 pairs/s at 10 m altitude on 2 cores.

#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>

#include "sim/landing_truth.h"
#include "sim/renderer.h"

namespace perch::sim {
namespace {

constexpr int kWidth = 752;
constexpr int kHeight = 480;

const Scene& DefaultScene() {
  static const Scene scene = BuildScene(SceneConfig(), 1);
  return scene;
}

// EuRoC cam0 intrinsics and distortion.
core::CameraCalibration Camera() {
  core::CameraCalibration c;
  c.width = kWidth;
  c.height = kHeight;
  c.fx = 458.654;
  c.fy = 457.296;
  c.cx = 367.215;
  c.cy = 248.375;
  c.distortion_model = core::DistortionModel::kRadialTangential;
  c.distortion = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  return c;
}

// Looking down, tilted 10 deg, flying along x at `altitude_m` above the origin's ground.
core::SE3d Pose(double altitude_m, int frame) {
  const Eigen::Matrix3d R_world_cam =
      Eigen::Matrix3d(Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal()) *
      Eigen::AngleAxisd(10.0 * 3.14159265358979323846 / 180.0, Eigen::Vector3d::UnitX())
          .toRotationMatrix();
  const double x = -10.0 + 0.05 * (frame % 400);
  const double ground = DefaultScene().terrain.Height(x, 0.0);
  return core::SE3d(R_world_cam, Eigen::Vector3d(x, 0.0, ground + altitude_m));
}

void BM_RenderStereoPair(benchmark::State& state) {
  const Scene& scene = DefaultScene();
  const Renderer left(scene, Camera());
  const Renderer right(scene, Camera());
  const core::SE3d T_left_right(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.11, 0.0, 0.0));
  const double altitude_m = static_cast<double>(state.range(0));
  RenderOptions options;
  options.noise_sigma_gray = 2.0;
  cv::Mat left_image, right_image;
  int frame = 0;
  for (auto _ : state) {
    const core::SE3d T_world_left = Pose(altitude_m, frame);
    options.frame_index = 2 * frame;
    left.Render(T_world_left, options, &left_image);
    options.frame_index = 2 * frame + 1;
    right.Render(T_world_left * T_left_right, options, &right_image);
    benchmark::DoNotOptimize(right_image.data);
    ++frame;
  }
  state.counters["pairs_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["Mrays_per_s"] =
      benchmark::Counter(2e-6 * kWidth * kHeight * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderStereoPair)
    ->Arg(2)
    ->Arg(10)
    ->Arg(15)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The cost per ray on one core at `range(0)` m, which a loaded machine distorts less than the
// two-thread rate above; range(1) = 1 forces the four-lane packets of CPUs without AVX2.
void BM_RenderOneThread(benchmark::State& state) {
  const Renderer renderer(DefaultScene(), Camera(),
                          state.range(1) == 1 ? Renderer::Lanes::kFour : Renderer::Lanes::kAuto);
  const double altitude_m = static_cast<double>(state.range(0));
  RenderOptions options;
  options.noise_sigma_gray = 2.0;
  const int previous_threads = cv::getNumThreads();
  cv::setNumThreads(1);
  cv::Mat image;
  int frame = 0;
  for (auto _ : state) {
    options.frame_index = frame;
    renderer.Render(Pose(altitude_m, frame++), options, &image);
    benchmark::DoNotOptimize(image.data);
  }
  cv::setNumThreads(previous_threads);
  state.counters["s_per_ray"] = benchmark::Counter(
      static_cast<double>(kWidth) * kHeight * static_cast<double>(state.iterations()),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_RenderOneThread)
    ->Args({10, 0})
    ->Args({10, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_RenderWithDepth(benchmark::State& state) {
  const Renderer renderer(DefaultScene(), Camera());
  cv::Mat image, depth;
  int frame = 0;
  for (auto _ : state) {
    renderer.Render(Pose(10.0, frame++), RenderOptions(), &image, &depth);
    benchmark::DoNotOptimize(depth.data);
  }
}
BENCHMARK(BM_RenderWithDepth)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_BuildDefaultScene(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(BuildScene(SceneConfig(), 2).max_height_m);
}
BENCHMARK(BM_BuildDefaultScene)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_LandingTruth(benchmark::State& state) {
  for (auto _ : state) {
    benchmark::DoNotOptimize(ComputeLandingTruth(DefaultScene(), LandingTruthConfig()).safe.data());
  }
}
BENCHMARK(BM_LandingTruth)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace perch::sim

BENCHMARK_MAIN();
