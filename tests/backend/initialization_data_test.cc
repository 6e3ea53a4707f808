// The moving-start alignment (AlignVisualInertial) on the real IMU of EuRoC V1_01_easy (the
// whole 145 s in ../shared/data), with the ground-truth poses as the visual input: a window
// every 1 s of the flight, keyframes at 4 Hz, the visual frame the ground-truth world tilted,
// yawed and shifted by a known transform. Compares the gravity direction (the estimated world
// z against the true one) and both biases (against the ground truth's mean over the window)
// with the ground truth.
//
// What the numbers say (2 s windows, 136 of them from take-off to landing, none fails):
// gravity error median 0.71 deg, p90 1.17, max 2.0 (the linear solution alone, accel bias 0:
// 0.96 / 1.24 / 1.47); gyro bias error median 0.0016 rad/s (of 0.08), max 0.004; accel bias
// error median 0.115 m/s^2, p90 0.19, max 0.33 (an estimate of 0 is 0.17 off: the ground
// truth's bias is about (-0.02, 0.15, 0.07)). The 0.5 deg holds for the windows that
// turn by 30 deg or more (37 of 136: median 0.55, p90 0.77), not for the 63 that turn by less
// than 15 deg (median 0.88): a bias across gravity then looks like a tilt (0.17 m/s^2 is
// 1 deg), the motion cannot tell them apart and the prior holds the bias near 0 (the
// posterior accel-bias sigma, near the prior's 0.2, says so). Longer windows turn more: 4 s
// gives a median of 0.46 deg, 8 s 0.29 deg (p90 0.60) and an accel bias error median of
// 0.04 m/s^2. Even over 8 s the estimated up leans 0.2 deg toward the true world's x on
// average: the ground truth's frame and biases are estimates too (its specific force is
// 0.04 m/s^2 off even at rest, tests/factors/imu_preintegration_data_test.cc), so about
// 0.2 deg of each error is the ground truth's. With the positions halved and the scale
// estimated, 6 windows fail for too little acceleration (0.11-0.19 m/s^2 < 0.2); the scale
// error has a median of 1.6 % (7.3 % from the linear solution alone), p90 5.2 %, max 19 %,
// and gravity is as without scale. The bounds below sit 15-30 % above the measured values.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "backend/initialization.h"
#include "core/euroc_streams.h"
#include "core/imu_segment.h"
#include "core/lie.h"
#include "core/sensor_yaml.h"
#include "core/time.h"
#include "tests/support/test_data.h"

namespace perch::backend {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;
constexpr int64_t kWindowStepNs = 1'000'000'000;
constexpr int64_t kKeyframeStepNs = 250'000'000;  // 4 Hz
// The MAV flies from the first to the last ground-truth state faster than this (before and
// after, it sits on the ground, where the static start applies).
constexpr double kFlyingSpeedM_s = 0.2;
// A window whose attitude turns less than this leaves the accel bias across gravity to its
// prior (for the failure breakdown).
constexpr double kLittleRotationDeg = 15.0;

struct EurocFlight {
  core::ImuCalibration imu;
  std::vector<core::ImuSample> samples;
  std::vector<core::GroundTruthState> truth;
};

EurocFlight LoadFlight(const std::filesystem::path& dir) {
  EurocFlight flight;
  flight.imu = core::ReadImuYaml(dir / "mav0/imu0/sensor.yaml");
  core::ImuCsvReader imu_reader(dir / "mav0/imu0/data.csv");
  for (core::ImuSample sample; imu_reader.Next(&sample);) flight.samples.push_back(sample);
  core::GroundTruthCsvReader gt_reader(dir / "mav0/state_groundtruth_estimate0/data.csv");
  for (core::GroundTruthState state; gt_reader.Next(&state);) flight.truth.push_back(state);
  return flight;
}

// The ground-truth state at or just after t_ns (the ground truth is at 20 Hz, the keyframe
// times fall on its samples).
const core::GroundTruthState& TruthAt(const EurocFlight& flight, int64_t t_ns) {
  const auto it = std::lower_bound(
      flight.truth.begin(), flight.truth.end(), t_ns,
      [](const core::GroundTruthState& state, int64_t t) { return state.t_ns < t; });
  return it == flight.truth.end() ? flight.truth.back() : *it;
}

struct WindowResult {
  double t_s = 0.0;  // window start since the first ground-truth state
  bool ok = false;
  std::string reason;
  double rotation_deg = 0.0;  // largest attitude change from the first keyframe
  double gravity_error_deg = 0.0;
  Eigen::Vector2d up_error_deg = Eigen::Vector2d::Zero();  // estimated up, true x and y
  double gyro_bias_error_rad_s = 0.0;
  double accel_bias_error_m_s2 = 0.0;
  double accel_bias_sigma_m_s2 = 0.0;
  double scale_error = 0.0;  // relative
};

// The visual frame: the ground-truth world tilted, yawed and shifted.
const core::SE3d& VisualFromWorld() {
  static const core::SE3d T_visual_world(core::ExpSO3(Eigen::Vector3d(0.2, -0.3, 1.9)),
                                         Eigen::Vector3d(3.0, -1.0, 2.0));
  return T_visual_world;
}

// Keyframes every kKeyframeStepNs over [t0_ns, t0_ns + window_ns], positions in the visual
// frame multiplied by position_scale.
WindowResult AlignWindow(const EurocFlight& flight, int64_t t0_ns, int64_t window_ns,
                         const AlignmentConfig& config, double position_scale) {
  const core::SE3d& T_visual_world = VisualFromWorld();
  std::vector<AlignmentFrame> frames;
  std::vector<core::ImuSegment> segments;
  Eigen::Vector3d gyro_bias_truth = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias_truth = Eigen::Vector3d::Zero();
  WindowResult result;
  result.t_s = core::NsToSeconds(t0_ns - flight.truth.front().t_ns);
  const Eigen::Quaterniond& q_world_body_first = TruthAt(flight, t0_ns).T_world_body.quaternion();
  for (int64_t t_ns = t0_ns; t_ns <= t0_ns + window_ns; t_ns += kKeyframeStepNs) {
    const core::GroundTruthState& truth = TruthAt(flight, t_ns);
    core::SE3d T_visual_body = T_visual_world * truth.T_world_body;
    T_visual_body.translation() *= position_scale;
    if (!frames.empty()) {
      segments.push_back(core::CutImuSegment(flight.samples, frames.back().t_ns, truth.t_ns));
    }
    frames.push_back({truth.t_ns, T_visual_body});
    gyro_bias_truth += truth.gyro_bias;
    accel_bias_truth += truth.accel_bias;
    result.rotation_deg = std::max(
        result.rotation_deg,
        core::AngleBetween(q_world_body_first, truth.T_world_body.quaternion()) * kRadToDeg);
  }
  gyro_bias_truth /= static_cast<double>(frames.size());
  accel_bias_truth /= static_cast<double>(frames.size());

  const VisualInertialAlignment alignment =
      AlignVisualInertial(frames, segments, flight.imu, config, factors::ImuPreintegrationConfig());
  result.ok = alignment.ok;
  result.reason = alignment.reason;
  if (!alignment.ok) return result;
  const Eigen::Matrix3d R_world_true_world =
      alignment.q_world_visual.toRotationMatrix() * T_visual_world.rotationMatrix();
  const Eigen::Vector3d up_true_world = R_world_true_world.transpose() * Eigen::Vector3d::UnitZ();
  result.gravity_error_deg = std::acos(std::min(1.0, up_true_world.z())) * kRadToDeg;
  result.up_error_deg = up_true_world.head<2>() * kRadToDeg;
  result.gyro_bias_error_rad_s = (alignment.gyro_bias - gyro_bias_truth).norm();
  result.accel_bias_error_m_s2 = (alignment.accel_bias - accel_bias_truth).norm();
  result.accel_bias_sigma_m_s2 = alignment.accel_bias_sigma_m_s2;
  result.scale_error = std::abs(alignment.scale * position_scale - 1.0);
  return result;
}

// Windows every kWindowStepNs over the flying part of the flight.
std::vector<WindowResult> AlignFlight(const EurocFlight& flight, int64_t window_ns,
                                      const AlignmentConfig& config, double position_scale) {
  const auto flying = [](const core::GroundTruthState& state) {
    return state.v_world.norm() > kFlyingSpeedM_s;
  };
  const int64_t takeoff_ns = std::find_if(flight.truth.begin(), flight.truth.end(), flying)->t_ns;
  const int64_t landing_ns = std::find_if(flight.truth.rbegin(), flight.truth.rend(), flying)->t_ns;
  std::vector<WindowResult> results;
  for (int64_t t0_ns = takeoff_ns; t0_ns + window_ns <= landing_ns; t0_ns += kWindowStepNs) {
    results.push_back(AlignWindow(flight, t0_ns, window_ns, config, position_scale));
  }
  return results;
}

struct Distribution {
  int count = 0;
  double median = 0.0;
  double p90 = 0.0;
  double max = 0.0;
};

// Over the windows that aligned, and pass `keep`.
template <class Keep>
Distribution Summarize(const std::vector<WindowResult>& results, double WindowResult::*field,
                       Keep keep) {
  std::vector<double> values;
  for (const WindowResult& result : results) {
    if (result.ok && keep(result)) values.push_back(result.*field);
  }
  if (values.empty()) return {};
  std::sort(values.begin(), values.end());
  const auto at = [&](double fraction) {
    return values[static_cast<size_t>(std::ceil(fraction * values.size())) - 1];
  };
  return {static_cast<int>(values.size()), at(0.5), at(0.9), values.back()};
}

Distribution Summarize(const std::vector<WindowResult>& results, double WindowResult::*field) {
  return Summarize(results, field, [](const WindowResult&) { return true; });
}

int CountFailed(const std::vector<WindowResult>& results) {
  return static_cast<int>(std::count_if(results.begin(), results.end(),
                                        [](const WindowResult& result) { return !result.ok; }));
}

void PrintRow(const char* what, const Distribution& d, int digits) {
  std::printf("  %-27s %3d windows", what, d.count);
  if (d.count > 0) {
    std::printf("  median %.*f  p90 %.*f  max %.*f", digits, d.median, digits, d.p90, digits,
                d.max);
  }
  std::printf("\n");
}

// The distributions, why windows failed, and how the gravity error depends on the rotation.
void Print(const std::string& name, const std::vector<WindowResult>& results, bool scale) {
  std::printf("%s: %zu windows, %d failed\n", name.c_str(), results.size(), CountFailed(results));
  std::map<std::string, int> reasons;
  for (const WindowResult& result : results) {
    if (!result.ok) ++reasons[result.reason];
  }
  for (const auto& [reason, count] : reasons) std::printf("    %d x %s\n", count, reason.c_str());
  PrintRow("gravity error [deg]", Summarize(results, &WindowResult::gravity_error_deg), 3);
  PrintRow("gyro bias error [rad/s]", Summarize(results, &WindowResult::gyro_bias_error_rad_s), 5);
  PrintRow("accel bias error [m/s^2]", Summarize(results, &WindowResult::accel_bias_error_m_s2), 3);
  if (scale) PrintRow("scale error (relative)", Summarize(results, &WindowResult::scale_error), 4);
  const auto little = [](const WindowResult& r) { return r.rotation_deg < kLittleRotationDeg; };
  const auto turning = [](const WindowResult& r) {
    return r.rotation_deg >= 2 * kLittleRotationDeg;
  };
  int above = 0;
  int above_little = 0;
  for (const WindowResult& r : results) {
    if (!r.ok || r.gravity_error_deg <= 0.5) continue;
    ++above;
    if (little(r)) ++above_little;
  }
  std::printf("  %d windows above 0.5 deg, %d of them turning less than %.0f deg\n", above,
              above_little, kLittleRotationDeg);
  PrintRow("gravity, turning < 15 deg",
           Summarize(results, &WindowResult::gravity_error_deg, little), 3);
  PrintRow("gravity, turning >= 30 deg",
           Summarize(results, &WindowResult::gravity_error_deg, turning), 3);
}

class InitializationDataTest : public ::testing::Test {
 protected:
  void SetUp() override {
    PERCH_REQUIRE_SHARED_DATA(dir, "euroc/V1_01_easy_micro");
    flight_ = LoadFlight(dir);
    ASSERT_GT(flight_.samples.size(), 20000u);
    ASSERT_GT(flight_.truth.size(), 2000u);
  }

  EurocFlight flight_;
};

TEST_F(InitializationDataTest, TwoSecondWindowsOfFlight) {
  const int64_t window_ns = core::SecondsToNs(2.0);
  AlignmentConfig linear;
  linear.refinement_iterations = 0;
  const std::vector<WindowResult> unrefined = AlignFlight(flight_, window_ns, linear, 1.0);
  Print("2 s windows, linear solution only (accel bias 0)", unrefined, false);
  const std::vector<WindowResult> results = AlignFlight(flight_, window_ns, AlignmentConfig(), 1.0);
  Print("2 s windows, with the inertial refinement", results, false);

  ASSERT_GE(results.size(), 130u);
  EXPECT_EQ(CountFailed(results), 0);
  const Distribution gravity = Summarize(results, &WindowResult::gravity_error_deg);
  const Distribution gyro = Summarize(results, &WindowResult::gyro_bias_error_rad_s);
  const Distribution accel = Summarize(results, &WindowResult::accel_bias_error_m_s2);
  EXPECT_LT(gravity.median, 0.85);
  EXPECT_LT(gravity.p90, 1.4);
  EXPECT_LT(gravity.max, 2.5);
  EXPECT_LT(gyro.median, 0.002);
  EXPECT_LT(gyro.max, 0.005);
  EXPECT_LT(accel.median, 0.14);
  EXPECT_LT(accel.p90, 0.23);
  EXPECT_LT(accel.max, 0.4);
  // The refinement is what estimates the accel bias and takes its tilt out of gravity.
  EXPECT_LT(gravity.median, Summarize(unrefined, &WindowResult::gravity_error_deg).median - 0.15);
  EXPECT_LT(accel.median, Summarize(unrefined, &WindowResult::accel_bias_error_m_s2).median - 0.03);
}

TEST_F(InitializationDataTest, LongerWindowsObserveTheAccelBias) {
  std::vector<WindowResult> results;
  for (const double window_s : {4.0, 8.0}) {
    results = AlignFlight(flight_, core::SecondsToNs(window_s), AlignmentConfig(), 1.0);
    char name[64];
    std::snprintf(name, sizeof(name), "%.0f s windows", window_s);
    Print(name, results, false);
  }
  // What is left over 8 s: the ground truth's z against the gravity its IMU implies.
  Eigen::Vector2d mean_up_error_deg = Eigen::Vector2d::Zero();
  for (const WindowResult& result : results) mean_up_error_deg += result.up_error_deg;
  mean_up_error_deg /= static_cast<double>(results.size());
  std::printf("  mean estimated up in the true world's x, y: %.3f, %.3f deg\n",
              mean_up_error_deg.x(), mean_up_error_deg.y());

  EXPECT_EQ(CountFailed(results), 0);
  const Distribution gravity = Summarize(results, &WindowResult::gravity_error_deg);
  const Distribution accel = Summarize(results, &WindowResult::accel_bias_error_m_s2);
  EXPECT_LT(gravity.median, 0.35);
  EXPECT_LT(gravity.p90, 0.75);
  EXPECT_LT(accel.median, 0.05);
  EXPECT_LT(accel.p90, 0.12);
}

TEST_F(InitializationDataTest, TwoSecondWindowsWithScale) {
  const int64_t window_ns = core::SecondsToNs(2.0);
  AlignmentConfig mono;
  mono.estimate_scale = true;
  AlignmentConfig linear = mono;
  linear.refinement_iterations = 0;
  const std::vector<WindowResult> unrefined = AlignFlight(flight_, window_ns, linear, 0.5);
  Print("2 s windows, positions halved, scale estimated, linear solution only", unrefined, true);
  const std::vector<WindowResult> results = AlignFlight(flight_, window_ns, mono, 0.5);
  Print("2 s windows, positions halved, scale estimated, with the refinement", results, true);

  ASSERT_GE(results.size(), 130u);
  for (const WindowResult& result : results) {
    if (!result.ok) {
      EXPECT_EQ(result.reason.substr(0, 19), "not enough motion: ") << result.t_s;
    }
  }
  EXPECT_LE(CountFailed(results), 8);
  const Distribution scale = Summarize(results, &WindowResult::scale_error);
  const Distribution gravity = Summarize(results, &WindowResult::gravity_error_deg);
  EXPECT_LT(scale.median, 0.02);
  EXPECT_LT(scale.p90, 0.065);
  EXPECT_LT(scale.median, 0.5 * Summarize(unrefined, &WindowResult::scale_error).median);
  EXPECT_LT(gravity.median, 0.9);
}

}  // namespace
}  // namespace perch::backend
