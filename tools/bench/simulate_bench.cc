// Costs of the simulator's flight side: trajectory evaluation, IMU simulation, and PNG
// encoding of one rendered frame (the part of `perch simulate` besides rendering).

#include <benchmark/benchmark.h>

#include <filesystem>

#include "sim/dataset_writer.h"
#include "sim/imu_simulator.h"
#include "sim/renderer.h"
#include "sim/terrain.h"
#include "sim/trajectory.h"

namespace perch::sim {
namespace {

void BM_TrajectoryAt(benchmark::State& state) {
  const FlightTrajectory trajectory = PlanFlight(FlightConfig{});
  int64_t t_ns = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(trajectory.At(t_ns));
    t_ns = (t_ns + 5'000'000) % trajectory.duration_ns();
  }
}
BENCHMARK(BM_TrajectoryAt);

void BM_SimulateImuSurvey(benchmark::State& state) {
  const FlightTrajectory trajectory = PlanFlight(FlightConfig{});
  ImuSimulatorOptions options;
  options.calibration = SensorConfig{}.Imu();
  for (auto _ : state) {
    Random random(1);
    benchmark::DoNotOptimize(SimulateImu(trajectory, options, &random));
  }
}
BENCHMARK(BM_SimulateImuSurvey)->Unit(benchmark::kMillisecond);

// Encoding one 752x480 frame of the default scene at PNG compression `range(0)`.
void BM_EncodeFrame(benchmark::State& state) {
  SceneConfig scene_config;
  scene_config.terrain.size_x_m = scene_config.terrain.size_y_m = 30.0;
  const Scene scene = BuildScene(scene_config, 1);
  const core::CameraCalibration camera = SensorConfig{}.Camera(0);
  const Renderer renderer(scene, camera);
  const core::SE3d T_world_body(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 10));
  RenderOptions options;
  options.noise_sigma_gray = 2.0;
  cv::Mat image;
  renderer.Render(T_world_body * camera.T_body_cam, options, &image);
  const DatasetWriter writer(std::filesystem::temp_directory_path() / "perch_simulate_bench",
                             static_cast<int>(state.range(0)), false);
  size_t bytes = 0;
  for (auto _ : state) bytes = writer.EncodeImage(image).size();
  state.counters["png_bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_EncodeFrame)->Arg(0)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace perch::sim

BENCHMARK_MAIN();
