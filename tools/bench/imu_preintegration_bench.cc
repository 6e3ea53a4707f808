// IMU preintegration (target: at most 0.5 us per sample) and IMU factor evaluation.
// Run: build/bench/imu_preintegration_bench

#include <benchmark/benchmark.h>
#include <ceres/ceres.h>

#include <array>
#include <cmath>
#include <memory>
#include <vector>

#include "core/calibration.h"
#include "core/imu_segment.h"
#include "factors/imu_factor.h"
#include "factors/imu_preintegration.h"

namespace perch::factors {
namespace {

constexpr double kRateHz = 200.0;

// One second of a hovering IMU with wobbling rates and specific force.
core::ImuSegment OneSecondSegment() {
  core::ImuSegment segment;
  segment.t0_ns = 0;
  segment.t1_ns = 1'000'000'000;
  for (int k = 0; k <= static_cast<int>(kRateHz); ++k) {
    const double t = k / kRateHz;
    core::ImuSample sample;
    sample.t_ns = static_cast<int64_t>(k) * 5'000'000;
    sample.gyro = Eigen::Vector3d(0.3 * std::sin(2.0 * t), 0.2 * std::cos(3.0 * t), 0.5);
    sample.accel = Eigen::Vector3d(0.5 * std::sin(t), 0.4 * std::cos(2.0 * t), 9.81);
    segment.samples.push_back(sample);
  }
  return segment;
}

core::ImuCalibration EurocImu() {
  core::ImuCalibration imu;
  imu.rate_hz = kRateHz;
  imu.gyro_noise_density = 1.6968e-04;
  imu.gyro_random_walk = 1.9393e-05;
  imu.accel_noise_density = 2.0e-3;
  imu.accel_random_walk = 3.0e-3;
  return imu;
}

void BM_PreintegrateOneSecond(benchmark::State& state) {
  ImuPreintegration preintegration(OneSecondSegment(), EurocImu(), ImuPreintegrationConfig(),
                                   Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  const Eigen::Vector3d gyro_bias(0.001, -0.002, 0.003);
  for (auto _ : state) {
    preintegration.Reintegrate(gyro_bias, Eigen::Vector3d::Zero());
    benchmark::DoNotOptimize(preintegration.preintegrated().covariance(8, 8));
  }
  const double steps = static_cast<double>(preintegration.segment().samples.size() - 1);
  state.counters["time_per_sample"] = benchmark::Counter(
      steps, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_PreintegrateOneSecond);

struct FactorFixture {
  FactorFixture()
      : preintegration(OneSecondSegment(), EurocImu(), ImuPreintegrationConfig(),
                       Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()),
        cost(ImuFactor::Create(preintegration)) {
    const BodyState start;
    const BodyState end =
        preintegration.Predict(start, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    const Eigen::Quaterniond& q = end.T_world_body.quaternion();
    const Eigen::Vector3d& p = end.T_world_body.translation();
    pose_j = {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
    v_j = {end.v_world.x(), end.v_world.y(), end.v_world.z()};
    parameters = {pose_i.data(), v_i.data(), bias.data(), bias.data(),
                  pose_j.data(), v_j.data(), bias.data(), bias.data()};
    for (size_t k = 0; k < jacobian_storage.size(); ++k) {
      jacobian_storage[k].resize(15 * cost->parameter_block_sizes()[k]);
      jacobians[k] = jacobian_storage[k].data();
    }
  }

  ImuPreintegration preintegration;
  std::unique_ptr<ceres::CostFunction> cost;
  std::array<double, 7> pose_i = {0, 0, 0, 0, 0, 0, 1};
  std::array<double, 3> v_i = {0, 0, 0};
  std::array<double, 3> bias = {0, 0, 0};
  std::array<double, 7> pose_j{};
  std::array<double, 3> v_j{};
  std::array<const double*, 8> parameters{};
  std::array<std::vector<double>, 8> jacobian_storage;
  std::array<double*, 8> jacobians{};
  std::array<double, 15> residuals{};
};

void BM_ImuFactorResidual(benchmark::State& state) {
  FactorFixture f;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.cost->Evaluate(f.parameters.data(), f.residuals.data(), nullptr));
  }
}
BENCHMARK(BM_ImuFactorResidual);

void BM_ImuFactorResidualAndJacobians(benchmark::State& state) {
  FactorFixture f;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        f.cost->Evaluate(f.parameters.data(), f.residuals.data(), f.jacobians.data()));
  }
}
BENCHMARK(BM_ImuFactorResidualAndJacobians);

}  // namespace
}  // namespace perch::factors

BENCHMARK_MAIN();
