// Preintegrates the real IMU of EuRoC V1_01_easy (micro cut in ../shared/data) between
// ground-truth states 0.5 s apart, every 2 s of the flight, with the ground-truth biases, and
// compares the error with the propagated covariance (NEES of the 9-dim [r_rot, r_v, r_p]).
//
// What the numbers say (73 windows): with the noise densities of imu0/sensor.yaml the mean
// NEES is about 490 (median 440), not 9: the errors are ~7x the propagated sigmas. Even
// while the MAV sits still with its motors on (first 4 s), the mean specific force differs
// from the ground truth's gravity and accel bias by ~0.04 m/s^2 (0.02 m/s over 0.5 s) and
// the gyro by ~1e-3 rad/s, and vibration puts the sample spread at 0.1-0.9 m/s^2 instead of
// the 0.028 m/s^2 of the datasheet density. Gravity 9.81 vs 9.8067 changes nothing; a 5 ms
// time shift raises the mean to ~600-800; ignoring the biases to ~1e5. (EuRoC configs of
// VINS-Mono inflate these densities 24-40x for the same reason; at 10x the mean is ~4.7.)
// So the test bounds the mean NEES between 9 (smaller would mean a covariance larger than
// even these errors) and 1000, and checks that the errors are uniform over the flight: with
// one scale fitted to make the mean 9, at least 95 % of windows are under the chi2(9)
// 99.9 % bound (one window of 73 is just above it).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "core/euroc_streams.h"
#include "core/imu_segment.h"
#include "core/sensor_yaml.h"
#include "factors/imu_factor.h"
#include "factors/imu_preintegration.h"
#include "factors/noise_model.h"
#include "tests/support/test_data.h"

namespace perch::factors {
namespace {

using Vector9d = Eigen::Matrix<double, 9, 1>;
using Vector15d = Eigen::Matrix<double, 15, 1>;

constexpr int64_t kWindowNs = 500'000'000;       // 0.5 s between the two states
constexpr int64_t kSpacingNs = 2'000'000'000;    // a window every 2 s
constexpr double kChi2Dof9Quantile999 = 27.877;  // chi^2 with 9 dof, 99.9 %

std::array<double, 7> PoseBlock(const core::SE3d& T) {
  const Eigen::Quaterniond& q = T.quaternion();
  const Eigen::Vector3d& p = T.translation();
  return {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
}

// [r_rot, r_v, r_p] of the IMU factor between two ground-truth states, with the ground-truth
// biases of the first.
Vector9d PreintegrationError(const ImuPreintegration& preintegration,
                             const core::GroundTruthState& gt_i,
                             const core::GroundTruthState& gt_j) {
  const ImuFactor factor(preintegration.preintegrated(), Matrix15d::Identity(),
                         preintegration.calibration().T_body_imu, preintegration.gravity_world());
  const auto pose_i = PoseBlock(gt_i.T_world_body);
  const auto pose_j = PoseBlock(gt_j.T_world_body);
  Vector15d raw;
  EXPECT_TRUE(factor.RawResidual(pose_i.data(), gt_i.v_world.data(), gt_i.gyro_bias.data(),
                                 gt_i.accel_bias.data(), pose_j.data(), gt_j.v_world.data(),
                                 gt_i.gyro_bias.data(), gt_i.accel_bias.data(), &raw));
  return raw.head<9>();
}

double Mean(const std::vector<double>& values) {
  double sum = 0.0;
  for (double v : values) sum += v;
  return sum / static_cast<double>(values.size());
}

double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

TEST(ImuPreintegrationDataTest, EurocRelativeMotionIsConsistentWithTheCovariance) {
  PERCH_REQUIRE_SHARED_DATA(dir, "euroc/V1_01_easy_micro");
  const core::ImuCalibration imu = core::ReadImuYaml(dir / "mav0/imu0/sensor.yaml");
  std::vector<core::ImuSample> samples;
  core::ImuCsvReader imu_reader(dir / "mav0/imu0/data.csv");
  for (core::ImuSample sample; imu_reader.Next(&sample);) samples.push_back(sample);
  std::vector<core::GroundTruthState> states;
  core::GroundTruthCsvReader gt_reader(dir / "mav0/state_groundtruth_estimate0/data.csv");
  for (core::GroundTruthState state; gt_reader.Next(&state);) states.push_back(state);
  ASSERT_GT(samples.size(), 20000u);
  ASSERT_GT(states.size(), 2000u);

  std::vector<double> nees;
  std::vector<double> nees_rotation;
  std::vector<double> nees_velocity;
  std::vector<double> nees_position;
  int64_t next_start_ns = std::max(states.front().t_ns, samples.front().t_ns);
  for (size_t i = 0; i < states.size(); ++i) {
    if (states[i].t_ns < next_start_ns) continue;
    const auto j = std::lower_bound(
        states.begin() + i, states.end(), states[i].t_ns + kWindowNs,
        [](const core::GroundTruthState& s, int64_t t_ns) { return s.t_ns < t_ns; });
    if (j == states.end() || j->t_ns > samples.back().t_ns) break;
    next_start_ns = states[i].t_ns + kSpacingNs;

    const ImuPreintegration preintegration(core::CutImuSegment(samples, states[i].t_ns, j->t_ns),
                                           imu, ImuPreintegrationConfig(), states[i].gyro_bias,
                                           states[i].accel_bias);
    const Vector9d error = PreintegrationError(preintegration, states[i], *j);
    const Matrix9d covariance = preintegration.preintegrated().covariance.topLeftCorner<9, 9>();
    nees.push_back(MahalanobisSquared(covariance, error));
    nees_rotation.push_back(MahalanobisSquared(covariance.block<3, 3>(0, 0), error.segment<3>(0)));
    nees_velocity.push_back(MahalanobisSquared(covariance.block<3, 3>(3, 3), error.segment<3>(3)));
    nees_position.push_back(MahalanobisSquared(covariance.block<3, 3>(6, 6), error.segment<3>(6)));
  }
  ASSERT_GE(nees.size(), 60u);
  const double mean_nees = Mean(nees);
  const double scale = mean_nees / 9.0;
  const double fraction_below =
      static_cast<double>(std::count_if(
          nees.begin(), nees.end(), [&](double v) { return v / scale < kChi2Dof9Quantile999; })) /
      static_cast<double>(nees.size());
  std::printf(
      "EuRoC V1_01 IMU NEES over %zu windows of 0.5 s: mean %.1f, median %.1f, max %.1f; "
      "mean per block (3 dof): rotation %.1f, velocity %.1f, position %.1f; covariance scale "
      "for a mean of 9: %.1f (sigma x%.1f), then %.1f %% of windows below the chi2(9) 99.9 %% "
      "bound\n",
      nees.size(), mean_nees, Median(nees), *std::max_element(nees.begin(), nees.end()),
      Mean(nees_rotation), Mean(nees_velocity), Mean(nees_position), scale, std::sqrt(scale),
      100.0 * fraction_below);
  EXPECT_GT(mean_nees, 9.0);
  EXPECT_LT(mean_nees, 1000.0);
  EXPECT_GE(fraction_below, 0.95);
}

}  // namespace
}  // namespace perch::factors
