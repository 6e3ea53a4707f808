// InitializeInertial (backend/initialization.h): static or moving, from what the frames and
// the IMU show.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "backend/initialization.h"
#include "core/lie.h"
#include "core/time.h"
#include "tests/support/synthetic_motion.h"

namespace perch::backend {
namespace {

using test::ScalarProfile;
using test::SyntheticMotion;

constexpr double kFrameRateHz = 20.0;
constexpr double kImuRateHz = 200.0;

core::ImuCalibration Imu() { return test::EurocImuCalibration(kImuRateHz); }

InitializationConfig Config() {
  InitializationConfig config;
  config.static_start.max_accel_std_m_s2 = 0.3;
  config.moving_start.min_keyframes = 5;
  return config;
}

factors::ImuPreintegrationConfig Preintegration() {
  factors::ImuPreintegrationConfig config;
  config.gravity_m_s2 = test::kSyntheticGravity;
  return config;
}

// A body hovering (velocity zero) or flying straight at `velocity`, tilted and yawed, with
// no rotation.
SyntheticMotion Straight(const Eigen::Vector3d& velocity) {
  std::array<ScalarProfile, 3> position;
  for (int axis = 0; axis < 3; ++axis) position[axis].c1 = velocity(axis);
  const Eigen::Matrix3d R0 = core::ExpSO3Matrix(Eigen::Vector3d(0.05, -0.08, 0.7));
  return SyntheticMotion(R0, {}, position);
}

// The frames (every frame up to `duration_s`) and keyframes (every `keyframe_step`-th frame)
// in a visual frame whose origin is the first pose and which is yawed against the world.
struct Visual {
  std::vector<AlignmentFrame> frames;
  std::vector<AlignmentFrame> keyframes;
  std::vector<core::ImuSample> imu;
};

Visual Observe(const SyntheticMotion& motion, double duration_s, int keyframe_step) {
  const core::SE3d T_visual_world =
      core::SE3d(core::ExpSO3(Eigen::Vector3d(0.0, 0.0, 0.4)), Eigen::Vector3d::Zero()) *
      motion.StateAt(0.0).T_world_body().inverse();
  Visual visual;
  const int frames = static_cast<int>(duration_s * kFrameRateHz);
  for (int k = 0; k <= frames; ++k) {
    const int64_t t_ns = core::SecondsToNs(k / kFrameRateHz);
    const AlignmentFrame frame{t_ns,
                               T_visual_world * motion.StateAt(k / kFrameRateHz).T_world_body()};
    visual.frames.push_back(frame);
    if (k % keyframe_step == 0) visual.keyframes.push_back(frame);
  }
  visual.imu = motion.ImuSamples(0, visual.frames.back().t_ns, kImuRateHz);
  return visual;
}

// Angle between the estimated and the true "up" in the body frame [deg].
double GravityErrorDeg(const KeyframeState& state, const test::MotionState& truth) {
  const Eigen::Vector3d up_est =
      state.T_world_body().quaternion().conjugate() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_true = truth.R_world_body.transpose() * Eigen::Vector3d::UnitZ();
  return std::atan2(up_est.cross(up_true).norm(), up_est.dot(up_true)) * 180.0 / M_PI;
}

TEST(InertialStartTest, StillFramesAndStillImuStartStatic) {
  const SyntheticMotion hover = Straight(Eigen::Vector3d::Zero());
  const Visual visual = Observe(hover, 1.2, 100);
  const InertialStart start = InitializeInertial(visual.keyframes, visual.frames, visual.imu, Imu(),
                                                 Config(), Preintegration());
  ASSERT_TRUE(start.ok) << start.reason;
  EXPECT_EQ(start.mode, "static");
  ASSERT_EQ(start.states.size(), 1u);
  EXPECT_LT(GravityErrorDeg(start.states[0], hover.StateAt(0.0)), 1e-6);
  EXPECT_TRUE(start.states[0].v_world().isZero(0.0));
}

TEST(InertialStartTest, TooShortAStillSpanWaits) {
  const Visual visual = Observe(Straight(Eigen::Vector3d::Zero()), 0.5, 100);
  const InertialStart start = InitializeInertial(visual.keyframes, visual.frames, visual.imu, Imu(),
                                                 Config(), Preintegration());
  EXPECT_FALSE(start.ok);
  EXPECT_EQ(start.reason, "still for 0.50 of static_start.window_s 1.00 s");
}

// The accelerometer of a body at constant velocity reads gravity as at rest: only the
// frames tell the two apart, and the velocity comes from the alignment.
TEST(InertialStartTest, ConstantVelocityIsAMovingStart) {
  const SyntheticMotion cruise = Straight(Eigen::Vector3d(2.5, -0.4, 0.1));
  const Visual few = Observe(cruise, 0.5, 5);
  InertialStart start =
      InitializeInertial(few.keyframes, few.frames, few.imu, Imu(), Config(), Preintegration());
  EXPECT_FALSE(start.ok);
  EXPECT_EQ(start.reason.rfind("moving (", 0), 0u) << start.reason;
  EXPECT_NE(start.reason.find("need 5 keyframes, have 3"), std::string::npos) << start.reason;

  const Visual visual = Observe(cruise, 1.2, 5);
  start = InitializeInertial(visual.keyframes, visual.frames, visual.imu, Imu(), Config(),
                             Preintegration());
  ASSERT_TRUE(start.ok) << start.reason;
  EXPECT_EQ(start.mode, "moving");
  ASSERT_EQ(start.states.size(), visual.keyframes.size());
  const KeyframeState& last = start.states.back();
  const test::MotionState truth = cruise.StateAt(core::NsToSeconds(last.t_ns));
  EXPECT_LT(GravityErrorDeg(last, truth), 0.01);
  // Velocities compared in the body frame (the world's yaw is free).
  const Eigen::Vector3d v_body = last.T_world_body().quaternion().conjugate() * last.v_world();
  EXPECT_LT((v_body - truth.R_world_body.transpose() * truth.v_world).norm(), 1e-3);
}

TEST(InertialStartTest, Figure8StartsMoving) {
  const SyntheticMotion figure8 = SyntheticMotion::Figure8();
  const Visual visual = Observe(figure8, 1.5, 5);
  const InertialStart start = InitializeInertial(visual.keyframes, visual.frames, visual.imu, Imu(),
                                                 Config(), Preintegration());
  ASSERT_TRUE(start.ok) << start.reason;
  EXPECT_EQ(start.mode, "moving");
  const KeyframeState& last = start.states.back();
  const test::MotionState truth = figure8.StateAt(core::NsToSeconds(last.t_ns));
  EXPECT_LT(GravityErrorDeg(last, truth), 0.05);
  const Eigen::Vector3d v_body = last.T_world_body().quaternion().conjugate() * last.v_world();
  EXPECT_LT((v_body - truth.R_world_body.transpose() * truth.v_world).norm(), 0.01);
}

}  // namespace
}  // namespace perch::backend
