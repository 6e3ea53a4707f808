#include "tools/keyframe_nees.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/lie.h"

namespace perch::tools {
namespace {

constexpr int64_t kStepNs = 100'000'000;

// Truth at 10 Hz along x with a constant yaw rate; the estimate's world is the truth's
// turned by 30 deg of yaw and moved, then perturbed by `error` at keyframe 2.
struct Case {
  std::vector<core::GroundTruthState> truth;
  std::map<int64_t, backend::KeyframeState> states;
  std::map<int64_t, factors::Matrix9d> covariances;
  core::SE3d T_est_true;
};

Case MakeCase(const Eigen::Matrix<double, 9, 1>& error, const Eigen::Quaterniond& q_world) {
  Case c;
  c.T_est_true = core::SE3d(q_world, Eigen::Vector3d(4, -2, 1));
  const core::SE3d& T_est_true = c.T_est_true;
  for (int k = 0; k < 4; ++k) {
    core::GroundTruthState row;
    row.t_ns = k * kStepNs;
    row.T_world_body =
        core::SE3d(Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * k, Eigen::Vector3d::UnitZ())),
                   Eigen::Vector3d(0.5 * k, 0, 2));
    row.v_world = Eigen::Vector3d(5, 0, 0);
    c.truth.push_back(row);
    backend::KeyframeState state;
    state.t_ns = row.t_ns;
    core::SE3d T = T_est_true * row.T_world_body;
    Eigen::Vector3d v = q_world * row.v_world;
    if (k == 2) {
      T = core::SE3d(core::ExpSO3(Eigen::Vector3d(error.segment<3>(3))) * T.quaternion(),
                     T.translation() + error.head<3>());
      v += error.tail<3>();
    }
    state.SetPose(T);
    state.SetVelocity(v);
    c.states[row.t_ns] = state;
    c.covariances[row.t_ns] = factors::Matrix9d::Identity() * 0.01;
  }
  return c;
}

TEST(KeyframeNeesTest, YawAndOffsetOfTheWorldAreTiedAtTheFirstKeyframe) {
  Eigen::Matrix<double, 9, 1> error;
  error << 0.1, 0, 0, 0, 0.05, 0, 0, 0, 0.2;
  const Case c =
      MakeCase(error, Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ())));
  const std::vector<KeyframeNees> nees =
      KeyframeNeesAgainstTruth(c.states, c.covariances, c.truth, NeesOptions());
  ASSERT_EQ(nees.size(), 3u);  // the first keyframe ties the worlds
  EXPECT_NEAR(nees[0].pose, 0.0, 1e-9);
  EXPECT_EQ(nees[1].t_ns, 2 * kStepNs);
  EXPECT_NEAR(nees[1].position, 0.1 * 0.1 / 0.01, 1e-6);
  EXPECT_NEAR(nees[1].rotation, 0.05 * 0.05 / 0.01, 1e-6);
  EXPECT_NEAR(nees[1].pose, nees[1].position + nees[1].rotation, 1e-9);
  EXPECT_NEAR(nees[1].velocity, 0.2 * 0.2 / 0.01, 1e-6);
  EXPECT_NEAR(nees[1].tilt_error_deg, 0.05 * 180.0 / M_PI, 1e-6);
  EXPECT_NEAR(nees[1].tilt_sigma_deg, 0.1 * 180.0 / M_PI, 1e-9);
  EXPECT_NEAR(nees[2].pose, 0.0, 1e-9);
  const NeesSummary summary = SummarizeNees(nees);
  EXPECT_NEAR(summary.mean_velocity, 4.0 / 3, 1e-6);
}

// A tilted world is an error when gravity fixes roll and pitch, and part of the gauge when
// only vision is used.
TEST(KeyframeNeesTest, TiltOfTheWorldCountsOnlyWhenGravityAligned) {
  const Eigen::Quaterniond tilted(Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitX()));
  const Case c = MakeCase(Eigen::Matrix<double, 9, 1>::Zero(), tilted);
  const std::vector<KeyframeNees> inertial =
      KeyframeNeesAgainstTruth(c.states, c.covariances, c.truth, NeesOptions());
  EXPECT_NEAR(inertial[0].tilt_error_deg, 0.02 * 180.0 / M_PI, 1e-6);
  NeesOptions visual;
  visual.gravity_aligned = false;
  for (const KeyframeNees& n : KeyframeNeesAgainstTruth(c.states, c.covariances, c.truth, visual)) {
    EXPECT_NEAR(n.pose, 0.0, 1e-9);
    EXPECT_NEAR(n.velocity, 0.0, 1e-9);
  }
}

TEST(KeyframeNeesTest, KeyframesBetweenTruthRowsAreInterpolatedAndGapsSkipped) {
  Case c = MakeCase(Eigen::Matrix<double, 9, 1>::Zero(), Eigen::Quaterniond::Identity());
  // Keyframe 2 moves half way to keyframe 3 on the truth's own path; keyframe 3's truth
  // rows are removed, so it has none within the allowed gap.
  const core::SE3d halfway =
      core::InterpolatePose(c.truth[2].t_ns, c.truth[2].T_world_body, c.truth[3].t_ns,
                            c.truth[3].T_world_body, 2 * kStepNs + kStepNs / 2);
  backend::KeyframeState moved = c.states.at(2 * kStepNs);
  moved.t_ns = 2 * kStepNs + kStepNs / 2;
  moved.SetPose(c.T_est_true * halfway);
  c.states.erase(2 * kStepNs);
  c.covariances.erase(2 * kStepNs);
  c.states[moved.t_ns] = moved;
  c.covariances[moved.t_ns] = factors::Matrix9d::Identity() * 0.01;
  NeesOptions options;
  options.max_truth_gap_ns = kStepNs;
  const std::vector<KeyframeNees> nees =
      KeyframeNeesAgainstTruth(c.states, c.covariances, c.truth, options);
  ASSERT_EQ(nees.size(), 3u);
  EXPECT_EQ(nees[1].t_ns, moved.t_ns);
  EXPECT_NEAR(nees[1].pose, 0.0, 1e-9);
  options.max_truth_gap_ns = kStepNs / 4;
  EXPECT_EQ(KeyframeNeesAgainstTruth(c.states, c.covariances, c.truth, options).size(), 2u);
}

TEST(KeyframeNeesTest, TruthWithoutOrientationIsRefused) {
  Case c = MakeCase(Eigen::Matrix<double, 9, 1>::Zero(), Eigen::Quaterniond::Identity());
  for (core::GroundTruthState& row : c.truth) row.has_rotation = false;
  EXPECT_THROW(KeyframeNeesAgainstTruth(c.states, c.covariances, c.truth, NeesOptions()),
               core::InputError);
}

}  // namespace
}  // namespace perch::tools
