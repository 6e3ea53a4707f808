// The IMU residual of the real EuRoC V1_01 flight (../shared/data/euroc/V1_01_easy_micro).

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/time.h"
#include "sim/imu_residual.h"
#include "tests/support/test_data.h"

namespace perch::sim {
namespace {

struct AxisStats {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d std = Eigen::Vector3d::Zero();
};

// Per-axis mean and std of gyro (first) and accel over samples at [from_s, to_s) after the
// first residual sample.
std::pair<AxisStats, AxisStats> Stats(const std::vector<core::ImuSample>& residual, double from_s,
                                      double to_s) {
  Eigen::Vector3d sum_g = Eigen::Vector3d::Zero(), sq_g = sum_g, sum_a = sum_g, sq_a = sum_g;
  double n = 0.0;
  for (const core::ImuSample& r : residual) {
    const double t_s = core::NsToSeconds(r.t_ns - residual.front().t_ns);
    if (t_s < from_s || t_s >= to_s) continue;
    sum_g += r.gyro;
    sq_g += r.gyro.cwiseAbs2();
    sum_a += r.accel;
    sq_a += r.accel.cwiseAbs2();
    n += 1.0;
  }
  const auto stats = [n](const Eigen::Vector3d& sum, const Eigen::Vector3d& sq) {
    AxisStats s;
    s.mean = sum / n;
    s.std = (sq / n - s.mean.cwiseAbs2()).cwiseSqrt();
    return s;
  };
  return {stats(sum_g, sq_g), stats(sum_a, sq_a)};
}

TEST(ImuResidualDataTest, EurocResidualIsRotorVibrationSized) {
  PERCH_REQUIRE_SHARED_DATA(dir, "euroc/V1_01_easy_micro");
  const std::vector<core::ImuSample> residual = ComputeEurocImuResidual(dir);
  // 145 s at 200 Hz less 0.3 s at either end of the ground truth.
  EXPECT_GT(residual.size(), 28'000u);
  // In flight (15 s on), measured: gyro std 0.022 0.050 0.038 rad/s, accel std 1.09 0.51
  // 0.85 m/s^2, means below 0.02; EuRoC's white-noise densities alone give 0.0024 rad/s and
  // 0.028 m/s^2 per axis, so almost all of it is vibration and unmodelled error.
  const auto [gyro, accel] = Stats(residual, 15.0, 140.0);
  for (int axis = 0; axis < 3; ++axis) {
    EXPECT_GT(gyro.std[axis], 0.01) << axis;
    EXPECT_LT(gyro.std[axis], 0.1) << axis;
    EXPECT_GT(accel.std[axis], 0.3) << axis;
    EXPECT_LT(accel.std[axis], 2.0) << axis;
    // Bias-free: the ground-truth biases are subtracted.
    EXPECT_LT(std::abs(gyro.mean[axis]), 0.005) << axis;
    EXPECT_LT(std::abs(accel.mean[axis]), 0.05) << axis;
  }
  // The same residual through the simulator's loader.
  EXPECT_EQ(LoadImuResidual(dir).size(), residual.size());
}

}  // namespace
}  // namespace perch::sim
