// Bad inputs and diverged solves never reach the outputs: rejected measurements are
// counted, an unhealthy solve restores the window and drops the newest keyframe.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "backend/sliding_window_smoother.h"
#include "tests/backend/synthetic_vio.h"
#include "tests/support/synthetic_motion.h"

namespace perch::backend {
namespace {

test::SyntheticVio MakeFlight() {
  test::SyntheticVioOptions options;
  options.duration_s = 1.5;
  options.seed = 21;
  options.biases.accel = Eigen::Vector3d(0.05, -0.04, 0.03);
  return test::MakeSyntheticVio(test::SyntheticMotion::Figure8(), options);
}

BackendConfig WindowConfig() {
  BackendConfig config;
  config.window.size = 5;
  return config;
}

bool AllFinite(const std::vector<KeyframeState>& states) {
  for (const KeyframeState& s : states) {
    for (double v : s.pose) {
      if (!std::isfinite(v)) return false;
    }
    if (!s.v_world().allFinite() || !s.gyro_bias_vector().allFinite() ||
        !s.accel_bias_vector().allFinite()) {
      return false;
    }
  }
  return true;
}

void ExpectSameStates(const std::vector<KeyframeState>& a, const std::vector<KeyframeState>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].t_ns, b[k].t_ns);
    EXPECT_EQ(a[k].pose, b[k].pose);
    EXPECT_EQ(a[k].velocity, b[k].velocity);
    EXPECT_EQ(a[k].accel_bias, b[k].accel_bias);
  }
}

double LatestPositionError(const SlidingWindowSmoother& smoother,
                           const test::SyntheticVio& flight) {
  const KeyframeState& latest = smoother.Latest();
  for (const KeyframeState& truth : flight.truth) {
    if (truth.t_ns == latest.t_ns) {
      return (latest.T_world_body().translation() - truth.T_world_body().translation()).norm();
    }
  }
  return std::numeric_limits<double>::infinity();
}

TEST(HealthTest, NonFiniteMeasurementsAreRejectedAndCounted) {
  test::SyntheticVio flight = MakeFlight();
  flight.inputs[3].observations.observations[0].uv_px.x() = std::nan("");
  flight.inputs[4].observations.observations[1].sigma_px = 0.0;
  flight.inputs[5].imu->samples[3].accel.y() = std::numeric_limits<double>::infinity();
  flight.inputs[6].relative_poses.push_back({});  // from = to = 0: no such keyframes
  SlidingWindowSmoother smoother(WindowConfig(), flight.rig);
  smoother.SetInitialState(flight.truth.front());
  for (const KeyframeInput& input : flight.inputs) {
    EXPECT_TRUE(smoother.AddKeyframe(input).accepted);
  }
  const HealthCounters& counters = smoother.counters();
  EXPECT_EQ(counters.rejected_observations, 2);
  EXPECT_EQ(counters.rejected_imu_segments, 1);
  EXPECT_EQ(counters.pose_constraints.at("rejected_relative_poses"), 1);
  EXPECT_EQ(counters.keyframes_rejected, 0);
  EXPECT_TRUE(AllFinite(smoother.WindowKeyframes()));
  EXPECT_LT(LatestPositionError(smoother, flight), 0.05);
}

// A loop closure to a keyframe that left the window holds that keyframe at the pose it
// came with: a pose shifted by 10 cm (with a strong measurement) pulls the newest keyframe
// with it; without the pose, or not flagged as a loop closure, it is rejected.
TEST(HealthTest, LoopClosureToAMarginalizedKeyframeHoldsItFixed) {
  test::SyntheticVio flight = MakeFlight();
  ASSERT_GT(flight.inputs.size(), 10u);
  const size_t last = flight.inputs.size() - 1;
  const KeyframeState& from = flight.truth[1];
  const KeyframeState& to = flight.truth[last];
  core::RelativePoseMeasurement loop;
  loop.t_from_ns = from.t_ns;
  loop.t_to_ns = to.t_ns;
  loop.T_from_to = from.T_world_body().inverse() * to.T_world_body();
  loop.information = 1e6 * core::Matrix6d::Identity();
  loop.loop_closure = true;
  const Eigen::Vector3d shift(0.1, 0.0, 0.0);
  loop.T_world_from =
      core::SE3d(from.T_world_body().quaternion(), from.T_world_body().translation() + shift);
  flight.inputs[last].relative_poses.push_back(loop);
  loop.T_world_from.reset();
  flight.inputs[last].relative_poses.push_back(loop);  // no T_world_from: rejected
  loop.loop_closure = false;
  flight.inputs[last].relative_poses.push_back(loop);  // `from` left the window: rejected
  BackendConfig config = WindowConfig();
  config.factors.icp.loss.type = factors::RobustLossType::kNone;  // trust it fully
  SlidingWindowSmoother smoother(config, flight.rig);
  smoother.SetInitialState(flight.truth.front());
  for (const KeyframeInput& input : flight.inputs) {
    EXPECT_TRUE(smoother.AddKeyframe(input).accepted);
  }
  EXPECT_EQ(smoother.counters().pose_constraints.at("fixed_from_relative_poses"), 1);
  EXPECT_EQ(smoother.counters().pose_constraints.at("rejected_relative_poses"), 2);
  const Eigen::Vector3d error =
      smoother.Latest().T_world_body().translation() - to.T_world_body().translation();
  EXPECT_NEAR(error.x(), shift.x(), 0.01) << error.transpose();
}

TEST(HealthTest, AbsurdImuSegmentTriggersTheFallback) {
  test::SyntheticVio flight = MakeFlight();
  constexpr size_t kBad = 7;
  for (core::ImuSample& sample : flight.inputs[kBad].imu->samples) sample.accel.x() += 1e4;
  SlidingWindowSmoother smoother(WindowConfig(), flight.rig);
  smoother.SetInitialState(flight.truth.front());
  for (size_t k = 0; k < flight.inputs.size(); ++k) {
    const std::vector<KeyframeState> before = smoother.WindowKeyframes();
    const UpdateReport report = smoother.AddKeyframe(flight.inputs[k]);
    if (k != kBad) {
      EXPECT_TRUE(report.accepted) << k << ": " << report.rejection.message;
      continue;
    }
    EXPECT_FALSE(report.accepted);
    EXPECT_EQ(report.rejection.kind, RejectionKind::kSpeedLimit) << report.rejection.message;
    EXPECT_EQ(report.rejection.message.substr(0, 6), "speed ") << report.rejection.message;
    ExpectSameStates(smoother.WindowKeyframes(), before);
  }
  const HealthCounters& counters = smoother.counters();
  EXPECT_EQ(counters.speed_limit_exceeded, 1);
  EXPECT_EQ(counters.keyframes_rejected, 1);
  // The next segment starts at the dropped keyframe: it has nothing to attach to.
  EXPECT_EQ(counters.rejected_imu_segments, 1);
  EXPECT_TRUE(AllFinite(smoother.WindowKeyframes()));
  EXPECT_LT(LatestPositionError(smoother, flight), 0.05);
}

TEST(HealthTest, BiasBeyondTheLimitNeverReachesTheOutputs) {
  const test::SyntheticVio flight = MakeFlight();
  BackendConfig config = WindowConfig();
  config.health.max_accel_bias_m_s2 = 0.01;  // the true bias is 0.07
  SlidingWindowSmoother smoother(config, flight.rig);
  KeyframeState first = flight.truth.front();
  first.SetAccelBias(Eigen::Vector3d::Zero());
  smoother.SetInitialState(first);
  std::string first_reason;
  for (const KeyframeInput& input : flight.inputs) {
    const UpdateReport report = smoother.AddKeyframe(input);
    EXPECT_EQ(report.accepted, !report.rejection);
    if (!report.accepted) {
      EXPECT_EQ(report.rejection.kind, RejectionKind::kBiasLimit);
    }
    if (!report.accepted && first_reason.empty()) first_reason = report.rejection.message;
    for (const KeyframeState& state : smoother.WindowKeyframes()) {
      EXPECT_LE(state.accel_bias_vector().norm(), 0.01);
    }
  }
  const HealthCounters& counters = smoother.counters();
  EXPECT_GE(counters.bias_limit_exceeded, 1);
  EXPECT_EQ(counters.keyframes_rejected, counters.bias_limit_exceeded);
  EXPECT_EQ(first_reason.substr(0, 31), "bias beyond limits at keyframe ") << first_reason;
  EXPECT_NE(first_reason.find("(limit 0.01)"), std::string::npos) << first_reason;
  EXPECT_TRUE(AllFinite(smoother.WindowKeyframes()));
}

TEST(HealthTest, VisitListsEveryCounterOnce) {
  std::set<std::string> names;
  HealthCounters counters;
  counters.marginalizations = 3;
  int64_t marginalizations = -1;
  counters.Visit([&](const char* name, int64_t value) {
    EXPECT_TRUE(names.insert(name).second) << name;
    if (std::string(name) == "marginalizations") marginalizations = value;
  });
  // Every field but the map of named counters is an int64_t counter: a field left out of
  // Visit shows in the size.
  EXPECT_EQ(names.size() * sizeof(int64_t) + sizeof(counters.pose_constraints),
            sizeof(HealthCounters));
  EXPECT_EQ(marginalizations, 3);
}

}  // namespace
}  // namespace perch::backend
