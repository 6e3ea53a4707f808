// The sliding window and the batch smoother on a synthetic visual-inertial flight
// (tests/backend/synthetic_vio.h): convergence from perturbed states, batch at least as
// accurate as the window, and NEES of the final pose against ceres::Covariance.

#include <gtest/gtest.h>

#include <cstdio>

#include "backend/batch_smoother.h"
#include "backend/sliding_window_smoother.h"
#include "core/config.h"
#include "factors/noise_model.h"
#include "factors/pose_manifold.h"
#include "tests/backend/synthetic_vio.h"
#include "tests/support/synthetic_motion.h"
#include "tests/support/test_data.h"

namespace perch::backend {
namespace {

test::SyntheticVio MakeFlight(uint32_t seed, double duration_s = 3.0) {
  test::SyntheticVioOptions options;
  options.seed = seed;
  options.duration_s = duration_s;
  options.biases.gyro = Eigen::Vector3d(0.004, -0.003, 0.002);
  options.biases.accel = Eigen::Vector3d(0.05, -0.04, 0.03);
  return test::MakeSyntheticVio(test::SyntheticMotion::Figure8(), options);
}

struct WindowRun {
  std::vector<KeyframeState> estimates;  // each keyframe's last estimate
  std::unique_ptr<SlidingWindowSmoother> smoother;
};

// Runs the window over the flight from a first state perturbed within the prior sigmas
// (seeded), or from the true one (seed 0).
WindowRun RunWindow(const test::SyntheticVio& flight, const BackendConfig& config, uint32_t seed) {
  WindowRun run;
  run.smoother = std::make_unique<SlidingWindowSmoother>(config, flight.rig);
  run.smoother->SetInitialState(seed == 0 ? flight.truth.front()
                                          : test::PerturbedFirstState(flight.truth.front(), seed));
  for (const KeyframeInput& input : flight.inputs) {
    const UpdateReport report = run.smoother->AddKeyframe(input);
    EXPECT_TRUE(report.accepted) << report.rejection.message;
    if (report.marginalized) run.estimates.push_back(*report.marginalized);
  }
  for (const KeyframeState& state : run.smoother->WindowKeyframes()) {
    run.estimates.push_back(state);
  }
  return run;
}

TEST(SlidingWindowSmootherTest, ConvergesFromPerturbedStatesAndBatchIsAtLeastAsGood) {
  const test::SyntheticVio flight = MakeFlight(1);
  const BackendConfig config;
  WindowRun window = RunWindow(flight, config, 1);
  ASSERT_EQ(window.estimates.size(), flight.truth.size());
  EXPECT_EQ(window.smoother->WindowKeyframes().size(), static_cast<size_t>(config.window.size));
  const HealthCounters& counters = window.smoother->counters();
  EXPECT_EQ(counters.keyframes_rejected, 0);
  EXPECT_EQ(counters.marginalizations, static_cast<int64_t>(flight.truth.size()) - 10);
  const FactorCounts counts = window.smoother->factor_counts();
  EXPECT_EQ(counts[FactorSource::kMarginalization], 1);
  EXPECT_EQ(counts[FactorSource::kImu], config.window.size - 1);
  EXPECT_GT(counts[FactorSource::kVisual], 100);

  std::vector<KeyframeState> guesses;
  for (const KeyframeInput& input : flight.inputs) {
    KeyframeState guess;
    guess.t_ns = input.t_ns;
    guess.SetPose(*input.T_world_body_guess);
    guesses.push_back(guess);
  }
  const double guess_ate = test::AlignedPositionRmse(guesses, flight.truth);
  const double window_ate = test::AlignedPositionRmse(window.estimates, flight.truth);

  BatchSmoother batch(config, flight.rig);
  for (size_t k = 0; k < flight.inputs.size(); ++k) {
    batch.AddKeyframe(flight.inputs[k], window.estimates[k]);
  }
  const BatchReport report = batch.Optimize();
  ASSERT_TRUE(report.ok) << report.failure.message;
  const double batch_ate = test::AlignedPositionRmse(batch.Keyframes(), flight.truth);
  std::printf(
      "ATE (position + yaw aligned): pose guesses %.4f m, window %.4f m, batch %.4f m "
      "(%d iterations)\n",
      guess_ate, window_ate, batch_ate, report.iterations);
  EXPECT_LT(window_ate, 0.5 * guess_ate);
  EXPECT_LE(batch_ate, window_ate);

  const KeyframeState& last = window.smoother->Latest();
  const Eigen::Vector3d gyro_bias_error =
      last.gyro_bias_vector() - flight.truth.back().gyro_bias_vector();
  std::printf("final gyro bias error %.2e rad/s\n", gyro_bias_error.norm());
  EXPECT_LT(gyro_bias_error.norm(), 1e-3);  // from 5e-3 at the start
}

TEST(SlidingWindowSmootherTest, ShippedPipelinesRun) {
  const test::SyntheticVio flight = MakeFlight(2, 1.5);
  for (const char* name : {"vo.yaml", "vio.yaml", "imu_only.yaml"}) {
    const BackendConfig config =
        core::LoadConfigSection<BackendConfig>(test::SourceDir() / "configs" / name, "backend");
    WindowRun window = RunWindow(flight, config, 0);
    const FactorCounts counts = window.smoother->factor_counts();
    EXPECT_EQ(counts[FactorSource::kImu] > 0, config.factors.imu.enabled) << name;
    EXPECT_EQ(counts[FactorSource::kVisual] > 0, config.factors.visual.enabled) << name;
    EXPECT_EQ(window.smoother->Landmarks().empty(), !config.factors.visual.enabled) << name;
    const double ate = test::PositionRmse(window.estimates, flight.truth);
    std::printf("%s: position RMSE %.4f m\n", name, ate);
    // IMU-only dead reckoning drifts; the visual pipelines stay at centimetres.
    EXPECT_LT(ate, config.factors.visual.enabled ? 0.02 : 0.05) << name;
  }
}

TEST(SlidingWindowSmootherTest, VisualFactorsCanBeSwitchedOffInFlight) {
  const test::SyntheticVio flight = MakeFlight(3, 1.5);
  SlidingWindowSmoother smoother(BackendConfig(), flight.rig);
  smoother.SetInitialState(flight.truth.front());
  for (size_t k = 0; k < flight.inputs.size(); ++k) {
    if (k == 8) {
      ASSERT_GT(smoother.factor_counts()[FactorSource::kVisual], 0);
      smoother.SetSourceEnabled(FactorSource::kVisual, false);
      EXPECT_EQ(smoother.factor_counts()[FactorSource::kVisual], 0);
      EXPECT_TRUE(smoother.Landmarks().empty());
    }
    EXPECT_TRUE(smoother.AddKeyframe(flight.inputs[k]).accepted) << k;
  }
  EXPECT_EQ(smoother.factor_counts()[FactorSource::kVisual], 0);
  EXPECT_GT(smoother.factor_counts()[FactorSource::kImu], 0);
}

// The flight's tracks keep their ids as long as the landmark stays in view, so tracks
// outlive their anchor keyframe's stay in the window: the window re-declares them instead
// of dropping their later observations.
TEST(SlidingWindowSmootherTest, LongTracksAreRedeclaredPastTheirAnchor) {
  const test::SyntheticVio flight = MakeFlight(3);
  const WindowRun window = RunWindow(flight, BackendConfig(), 0);
  const HealthCounters& counters = window.smoother->counters();
  EXPECT_GT(counters.redeclared_landmarks, 20);
  EXPECT_EQ(counters.unknown_landmark_observations, 0);
  EXPECT_LT(test::AlignedPositionRmse(window.estimates, flight.truth), 0.01);
}

TEST(SlidingWindowSmootherTest, DeterministicModeRepeatsBitForBit) {
  const test::SyntheticVio flight = MakeFlight(4, 1.5);
  const auto run = [&] { return RunWindow(flight, BackendConfig(), 4).estimates; };
  const std::vector<KeyframeState> first = run();
  const std::vector<KeyframeState> second = run();
  ASSERT_EQ(first.size(), second.size());
  for (size_t k = 0; k < first.size(); ++k) {
    EXPECT_EQ(first[k].pose, second[k].pose);
    EXPECT_EQ(first[k].velocity, second[k].velocity);
    EXPECT_EQ(first[k].accel_bias, second[k].accel_bias);
  }
}

TEST(SlidingWindowSmootherTest, FinalPoseAndVelocityNeesAreConsistent) {
  const BackendConfig config;
  constexpr int kRuns = 5;
  double pose_nees_sum = 0.0;
  double velocity_nees_sum = 0.0;
  for (uint32_t seed = 11; seed < 11 + kRuns; ++seed) {
    const test::SyntheticVio flight = MakeFlight(seed, 2.0);
    WindowRun window = RunWindow(flight, config, seed);
    const KeyframeState& estimate = window.smoother->Latest();
    const std::optional<factors::Matrix9d> covariance =
        window.smoother->StateCovariance(estimate.t_ns);
    ASSERT_TRUE(covariance.has_value());
    // Error in the pose tangent: truth = (p + dp, Exp(dtheta) q).
    const core::Vector6d pose_error =
        factors::PoseMinus(flight.truth.back().pose.data(), estimate.pose.data());
    const Eigen::Vector3d velocity_error = flight.truth.back().v_world() - estimate.v_world();
    const double pose_nees =
        factors::MahalanobisSquared(covariance->topLeftCorner<6, 6>(), pose_error);
    const double velocity_nees =
        factors::MahalanobisSquared(covariance->bottomRightCorner<3, 3>(), velocity_error);
    std::printf("seed %u: NEES pose %.2f, velocity %.2f\n", seed, pose_nees, velocity_nees);
    pose_nees_sum += pose_nees;
    velocity_nees_sum += velocity_nees;
  }
  const double pose_mean = pose_nees_sum / kRuns;
  const double velocity_mean = velocity_nees_sum / kRuns;
  std::printf(
      "mean NEES of the final state over %d runs: pose %.2f (ideal 6), velocity %.2f "
      "(ideal 3)\n",
      kRuns, pose_mean, velocity_mean);
  EXPECT_LT(pose_mean, 3.0 * 6.0);
  EXPECT_LT(velocity_mean, 3.0 * 3.0);
}

}  // namespace
}  // namespace perch::backend
