#include "frontend/icp/icp_frontend.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "core/config.h"
#include "core/lie.h"

namespace perch::frontend {
namespace {

constexpr double kDegToRad = M_PI / 180.0;
constexpr int64_t kT0 = 1'000'000'000;
constexpr int64_t kT1 = 1'500'000'000;

// Ground height in the world (z up): flat, or rolling hills, whose slopes face every way
// and so constrain every direction (boxes seen from above would not: their walls are
// not sampled).
double Height(double x, double y, bool structured) {
  return structured ? 0.3 * std::sin(1.3 * x) + 0.3 * std::cos(1.1 * y + 0.5 * x) : 0.0;
}

// A camera 4 m above the ground looking straight down; the body is the camera turned by
// 90 deg about its optical axis and shifted, so body and camera axes differ.
const core::SE3d& TBodyCam() {
  static const core::SE3d T(core::ExpSO3(Eigen::Vector3d(0.0, 0.0, M_PI / 2)),
                            Eigen::Vector3d(0.1, -0.05, 0.02));
  return T;
}

core::SE3d TWorldBody(const Eigen::Vector3d& position, double yaw_rad) {
  // Camera z (forward) along world -z, camera x along world x: R = diag(1, -1, -1).
  const Eigen::Matrix3d R_world_cam = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  const core::SE3d T_world_cam(
      core::ExpSO3(Eigen::Vector3d(0.0, 0.0, yaw_rad)) * Eigen::Quaterniond(R_world_cam), position);
  return T_world_cam * TBodyCam().inverse();
}

// The ground under the camera within 4 m, sampled on a grid shifted by `offset_m` (so two
// clouds never share points), with noise, in the camera frame.
mapping::PointCloud CloudSeenFrom(const core::SE3d& T_world_body, bool structured, double offset_m,
                                  uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.003);
  const core::SE3d T_cam_world = (T_world_body * TBodyCam()).inverse();
  const Eigen::Vector3d centre = T_world_body.translation();
  mapping::PointCloud cloud;
  for (double x = -4.0 + offset_m; x < 4.0; x += 0.05) {
    for (double y = -4.0 + offset_m; y < 4.0; y += 0.05) {
      const double wx = centre.x() + x, wy = centre.y() + y;
      const Eigen::Vector3d p(wx, wy, Height(wx, wy, structured) + noise(rng));
      cloud.push_back((T_cam_world * p).cast<float>());
    }
  }
  return cloud;
}

IcpConfig Config() {
  IcpConfig config;
  config.enabled = true;
  config.Validate();
  return config;
}

struct Flight {
  core::SE3d T_world_b0 = TWorldBody(Eigen::Vector3d(0.0, 0.0, 4.0), 0.0);
  core::SE3d T_world_b1 = TWorldBody(Eigen::Vector3d(0.6, 0.3, 4.1), 5.0 * kDegToRad);
  // The estimate of keyframe 1 the alignment starts from: 4 cm and 0.8 deg off.
  core::SE3d T_world_b1_guess =
      T_world_b1 * core::SE3d(core::ExpSO3(Eigen::Vector3d(0.005, -0.01, 0.01)),
                              Eigen::Vector3d(0.03, -0.02, 0.02));
};

IcpResult AlignPair(IcpFrontend* icp, const Flight& f, bool structured) {
  const IcpResult first = icp->ProcessKeyframe(kT0, CloudSeenFrom(f.T_world_b0, structured, 0.0, 1),
                                               {{kT0, f.T_world_b0}});
  EXPECT_EQ(first.outcome, IcpOutcome::kNoTarget);
  EXPECT_FALSE(first.measurement);
  return icp->ProcessKeyframe(kT1, CloudSeenFrom(f.T_world_b1, structured, 0.025, 2),
                              {{kT0, f.T_world_b0}, {kT1, f.T_world_b1_guess}});
}

double RotationErrorDeg(const core::SE3d& a, const core::SE3d& b) {
  return core::LogSO3((a.inverse() * b).quaternion()).norm() / kDegToRad;
}

TEST(IcpFrontendTest, StructuredGroundGivesTheTrueBodyRelativePoseWithFullInformation) {
  const Flight f;
  IcpFrontend icp(Config(), TBodyCam());
  const IcpResult result = AlignPair(&icp, f, true);
  ASSERT_EQ(result.outcome, IcpOutcome::kAccepted) << result.registration.failure;
  ASSERT_TRUE(result.measurement);
  const core::RelativePoseMeasurement& m = *result.measurement;
  EXPECT_EQ(m.t_from_ns, kT0);
  EXPECT_EQ(m.t_to_ns, kT1);
  EXPECT_EQ(m.producer, core::Producer::kIcp);
  EXPECT_FALSE(m.loop_closure);
  const core::SE3d truth = f.T_world_b0.inverse() * f.T_world_b1;
  // The guess is 4 cm and 0.8 deg off; 0.1 m voxel centroids on curved ground limit the
  // accuracy to a few mm (0.03 m voxels reach 3 mm).
  EXPECT_LT((m.T_from_to.translation() - truth.translation()).norm(), 0.01);
  EXPECT_LT(RotationErrorDeg(m.T_from_to, truth), 0.1);
  EXPECT_GT(result.correction_m, 0.02);  // it moved away from the guess
  EXPECT_EQ(result.registration.degeneracy.rank, 6);
  const Eigen::SelfAdjointEigenSolver<core::Matrix6d> eigen(m.information);
  EXPECT_GT(eigen.eigenvalues().minCoeff(), 0.0);
}

TEST(IcpFrontendTest, FlatGroundConstrainsOnlyHeightRollAndPitchInTheBodyFrame) {
  const Flight f;
  IcpFrontend icp(Config(), TBodyCam());
  const IcpResult result = AlignPair(&icp, f, false);
  ASSERT_EQ(result.outcome, IcpOutcome::kAccepted) << result.registration.failure;
  EXPECT_EQ(result.registration.degeneracy.rank, 3);
  const core::Matrix6d& info = result.measurement->information;
  // Body j's frame: a translation along world x or y, or a yaw about world z, is
  // unobservable. Express those world directions in body j's tangent [dp, dtheta].
  const Eigen::Matrix3d R_b1_world = f.T_world_b1.rotationMatrix().transpose();
  for (int axis = 0; axis < 2; ++axis) {
    core::Vector6d slide = core::Vector6d::Zero();
    slide.head<3>() = R_b1_world.col(axis);
    EXPECT_LT(slide.dot(info * slide), 1e-6 * info.trace());
  }
  // Nor a turn about the vertical, wherever its axis: flat ground looks the same.
  core::Vector6d yaw = core::Vector6d::Zero();
  yaw.tail<3>() = R_b1_world * Eigen::Vector3d::UnitZ();
  EXPECT_LT(yaw.dot(info * yaw), 1e-6 * info.trace());
  core::Vector6d up = core::Vector6d::Zero();
  up.head<3>() = R_b1_world * Eigen::Vector3d::UnitZ();
  EXPECT_GT(up.dot(info * up), 1e-2 * info.trace());
  // The height is corrected despite the degenerate directions.
  const core::SE3d truth = f.T_world_b0.inverse() * f.T_world_b1;
  const Eigen::Vector3d error_world =
      f.T_world_b0.rotationMatrix() *
      (result.measurement->T_from_to.translation() - truth.translation());
  EXPECT_LT(std::abs(error_world.z()), 0.005);
}

TEST(IcpFrontendTest, GatesCountTheRejectionReason) {
  const Flight f;
  IcpConfig config = Config();
  config.min_constrained_directions = 4;
  {
    IcpFrontend icp(config, TBodyCam());
    EXPECT_EQ(AlignPair(&icp, f, false).outcome, IcpOutcome::kDegenerate);
  }
  config = Config();
  config.max_correction_m = 0.01;
  {
    IcpFrontend icp(config, TBodyCam());
    const IcpResult result = AlignPair(&icp, f, true);
    EXPECT_EQ(result.outcome, IcpOutcome::kLargeCorrection);
    EXPECT_FALSE(result.measurement);
  }
  config = Config();
  config.max_rms_m = 1e-4;
  {
    IcpFrontend icp(config, TBodyCam());
    EXPECT_EQ(AlignPair(&icp, f, true).outcome, IcpOutcome::kHighResidual);
  }
}

TEST(IcpFrontendTest, EmptyAndNonFiniteCloudsAreRejectedWithoutThrowing) {
  const Flight f;
  IcpFrontend icp(Config(), TBodyCam());
  icp.ProcessKeyframe(kT0, CloudSeenFrom(f.T_world_b0, true, 0.0, 1), {{kT0, f.T_world_b0}});
  const std::map<int64_t, core::SE3d> estimates = {{kT0, f.T_world_b0}, {kT1, f.T_world_b1}};
  EXPECT_EQ(icp.ProcessKeyframe(kT1, {}, estimates).outcome, IcpOutcome::kNotConverged);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const mapping::PointCloud nans(5000, Eigen::Vector3f(nan, nan, nan));
  EXPECT_EQ(
      icp.ProcessKeyframe(kT1 + 1, nans, {{kT1, f.T_world_b1}, {kT1 + 1, f.T_world_b1}}).outcome,
      IcpOutcome::kNotConverged);
}

TEST(IcpFrontendTest, RemovedOrUnestimatedKeyframesAreNoTarget) {
  const Flight f;
  IcpFrontend icp(Config(), TBodyCam());
  icp.ProcessKeyframe(kT0, CloudSeenFrom(f.T_world_b0, true, 0.0, 1), {{kT0, f.T_world_b0}});
  icp.RemoveKeyframe(kT0);
  EXPECT_EQ(icp.ProcessKeyframe(kT1, CloudSeenFrom(f.T_world_b1, true, 0.025, 2),
                                {{kT0, f.T_world_b0}, {kT1, f.T_world_b1}})
                .outcome,
            IcpOutcome::kNoTarget);
  // Keyframe kT1 is kept, but without an estimate it cannot be a target.
  EXPECT_EQ(icp.ProcessKeyframe(kT1 + 1, CloudSeenFrom(f.T_world_b1, true, 0.0, 3),
                                {{kT1 + 1, f.T_world_b1}})
                .outcome,
            IcpOutcome::kNoTarget);
}

TEST(IcpFrontendTest, LocalMapTargetUsesSeveralKeyframes) {
  const Flight f;
  IcpConfig config = Config();
  config.target_keyframes = 2;
  IcpFrontend icp(config, TBodyCam());
  const core::SE3d T_world_b2 = TWorldBody(Eigen::Vector3d(1.2, 0.5, 4.0), 8.0 * kDegToRad);
  icp.ProcessKeyframe(kT0, CloudSeenFrom(f.T_world_b0, true, 0.0, 1), {{kT0, f.T_world_b0}});
  icp.ProcessKeyframe(kT1, CloudSeenFrom(f.T_world_b1, true, 0.025, 2),
                      {{kT0, f.T_world_b0}, {kT1, f.T_world_b1}});
  const int64_t t2 = kT1 + 500'000'000;
  const IcpResult result =
      icp.ProcessKeyframe(t2, CloudSeenFrom(T_world_b2, true, 0.0125, 3),
                          {{kT0, f.T_world_b0}, {kT1, f.T_world_b1}, {t2, T_world_b2}});
  ASSERT_EQ(result.outcome, IcpOutcome::kAccepted) << result.registration.failure;
  EXPECT_EQ(result.measurement->t_from_ns, kT1);  // the newest target keyframe
  // Two overlapping clouds of the same ground: more target points than one cloud's.
  IcpFrontend single(Config(), TBodyCam());
  single.ProcessKeyframe(kT1, CloudSeenFrom(f.T_world_b1, true, 0.025, 2), {{kT1, f.T_world_b1}});
  const IcpResult one = single.ProcessKeyframe(t2, CloudSeenFrom(T_world_b2, true, 0.0125, 3),
                                               {{kT1, f.T_world_b1}, {t2, T_world_b2}});
  EXPECT_GT(result.registration.num_target_points, one.registration.num_target_points);
}

// Gray levels of a texture on the ground (wavelengths of 0.5-1.5 m), for the clouds'
// points placed in the world with T_world_body.
mapping::Intensities GroundTexture(const mapping::PointCloud& cloud_cam,
                                   const core::SE3d& T_world_body) {
  mapping::Intensities out;
  for (const Eigen::Vector3f& p : mapping::TransformCloud(T_world_body * TBodyCam(), cloud_cam)) {
    out.push_back(128.0f + 40.0f * std::sin(4.3f * p.x() + 1.0f) +
                  30.0f * std::sin(3.1f * p.y() - 0.4f * p.x()) +
                  20.0f * std::cos(9.0f * p.x() + 6.0f * p.y()));
  }
  return out;
}

// A keyframe back over flat textured ground seen 60 s earlier: the loop closure aligns it
// to the archived keyframe's cloud, recovers the drift of its estimate in every
// direction, and hands over the old keyframe's final pose.
TEST(IcpFrontendTest, LoopClosureOverTexturedGroundRecoversTheDrift) {
  IcpConfig config = Config();
  config.loop_max_distance_m = 2.0;
  config.loop_min_age_s = 20.0;
  config.registration.intensity_weight_m = 0.002;
  config.Validate();
  IcpFrontend icp(config, TBodyCam());
  const core::SE3d T_world_b0 = TWorldBody(Eigen::Vector3d(0.0, 0.0, 4.0), 0.0);
  const core::SE3d T_world_b1 = TWorldBody(Eigen::Vector3d(0.5, -0.4, 4.1), 40.0 * kDegToRad);
  const core::SE3d T_world_b1_guess =
      T_world_b1 * core::SE3d(core::ExpSO3(Eigen::Vector3d(0.003, -0.004, 0.01)),
                              Eigen::Vector3d(0.04, -0.03, 0.01));
  const mapping::PointCloud cloud0 = CloudSeenFrom(T_world_b0, false, 0.0, 1);
  icp.ProcessKeyframe(kT0, cloud0, {{kT0, T_world_b0}}, GroundTexture(cloud0, T_world_b0));
  const int64_t t1 = kT0 + 60'000'000'000;
  const mapping::PointCloud cloud1 = CloudSeenFrom(T_world_b1, false, 0.025, 2);
  const std::map<int64_t, core::SE3d> estimates = {{t1, T_world_b1_guess}};
  icp.ProcessKeyframe(t1, cloud1, estimates, GroundTexture(cloud1, T_world_b1));
  // Keyframe 0 has not left the window yet: no candidate.
  EXPECT_EQ(icp.CloseLoop(t1, estimates).outcome, IcpOutcome::kNoTarget);
  icp.SetFinalPose(kT0, T_world_b0);
  const IcpResult loop = icp.CloseLoop(t1, estimates);
  ASSERT_EQ(loop.outcome, IcpOutcome::kAccepted) << loop.registration.failure;
  EXPECT_EQ(loop.t_target_ns, kT0);
  EXPECT_EQ(loop.registration.degeneracy.rank, 6);
  const core::RelativePoseMeasurement& m = *loop.measurement;
  EXPECT_EQ(m.t_from_ns, kT0);
  EXPECT_EQ(m.t_to_ns, t1);
  EXPECT_TRUE(m.loop_closure);
  ASSERT_TRUE(m.T_world_from.has_value());
  EXPECT_LT((m.T_world_from->translation() - T_world_b0.translation()).norm(), 1e-9);
  const core::SE3d T_b0_b1 = T_world_b0.inverse() * T_world_b1;
  EXPECT_LT((m.T_from_to.translation() - T_b0_b1.translation()).norm(), 0.005);
  EXPECT_LT(RotationErrorDeg(m.T_from_to, T_b0_b1), 0.05);
  // Too young, too far, or a forgotten keyframe: no candidate.
  IcpConfig young = config;
  young.loop_min_age_s = 61.0;
  IcpFrontend strict(young, TBodyCam());
  strict.ProcessKeyframe(kT0, cloud0, {{kT0, T_world_b0}}, GroundTexture(cloud0, T_world_b0));
  strict.ProcessKeyframe(t1, cloud1, estimates, GroundTexture(cloud1, T_world_b1));
  strict.SetFinalPose(kT0, T_world_b0);
  EXPECT_EQ(strict.CloseLoop(t1, estimates).outcome, IcpOutcome::kNoTarget);
  const std::map<int64_t, core::SE3d> far = {
      {t1, core::SE3d(T_world_b1_guess.quaternion(), Eigen::Vector3d(5.0, 0.0, 4.0))}};
  EXPECT_EQ(icp.CloseLoop(t1, far).outcome, IcpOutcome::kNoTarget);
  icp.RemoveKeyframe(kT0);
  EXPECT_EQ(icp.CloseLoop(t1, estimates).outcome, IcpOutcome::kNoTarget);
}

// The loop target is the nearest archived keyframe with its neighbours in time, and a
// loop whose texture does not match is gated out.
TEST(IcpFrontendTest, LoopTargetTakesNeighboursAndTextureMustMatch) {
  IcpConfig config = Config();
  config.loop_max_distance_m = 2.0;
  config.loop_target_keyframes = 3;
  config.max_intensity_rms = 10.0;
  config.registration.intensity_weight_m = 0.01;
  config.Validate();
  const auto run = [&](const IcpConfig& c, bool scramble) {
    IcpFrontend icp(c, TBodyCam());
    // Four keyframes 0.6 m apart along x, all left the window.
    for (int64_t k = 0; k < 4; ++k) {
      const int64_t t = kT0 + k * 1'000'000'000;
      const core::SE3d T = TWorldBody(Eigen::Vector3d(0.6 * k, 0.0, 4.0), 0.0);
      const mapping::PointCloud cloud = CloudSeenFrom(T, false, 0.01 * k, 1 + k);
      icp.ProcessKeyframe(t, cloud, {{t, T}}, GroundTexture(cloud, T));
      icp.SetFinalPose(t, T);
    }
    // Back over keyframe 2 a minute later.
    const int64_t t = kT0 + 60'000'000'000;
    const core::SE3d T = TWorldBody(Eigen::Vector3d(1.25, 0.1, 4.0), 30.0 * kDegToRad);
    const mapping::PointCloud cloud = CloudSeenFrom(T, false, 0.025, 9);
    mapping::Intensities shades = GroundTexture(cloud, T);
    if (scramble) std::reverse(shades.begin(), shades.end());
    const std::map<int64_t, core::SE3d> estimates = {{t, T}};
    icp.ProcessKeyframe(t, cloud, estimates, shades);
    return icp.CloseLoop(t, estimates);
  };
  const IcpResult three = run(config, false);
  ASSERT_EQ(three.outcome, IcpOutcome::kAccepted) << three.registration.failure;
  EXPECT_EQ(three.t_target_ns, kT0 + 2'000'000'000);  // the nearest
  IcpConfig single = config;
  single.loop_target_keyframes = 1;
  const IcpResult one = run(single, false);
  ASSERT_EQ(one.outcome, IcpOutcome::kAccepted) << one.registration.failure;
  EXPECT_GT(three.registration.num_target_points, 1.1 * one.registration.num_target_points);
  EXPECT_LT(three.registration.rms_intensity, config.max_intensity_rms);
  const IcpResult scrambled = run(config, true);
  EXPECT_EQ(scrambled.outcome, IcpOutcome::kHighResidual);
  EXPECT_GT(scrambled.registration.rms_intensity, config.max_intensity_rms);
}

// Sequential alignments align texture only with sequential_photometric.
TEST(IcpFrontendTest, SequentialAlignmentsUseTextureOnlyWhenAsked) {
  const Flight f;
  for (const bool sequential_photometric : {false, true}) {
    IcpConfig config = Config();
    config.registration.intensity_weight_m = 0.002;
    config.sequential_photometric = sequential_photometric;
    IcpFrontend icp(config, TBodyCam());
    const mapping::PointCloud cloud0 = CloudSeenFrom(f.T_world_b0, false, 0.0, 1);
    const mapping::PointCloud cloud1 = CloudSeenFrom(f.T_world_b1, false, 0.025, 2);
    icp.ProcessKeyframe(kT0, cloud0, {{kT0, f.T_world_b0}}, GroundTexture(cloud0, f.T_world_b0));
    const IcpResult result =
        icp.ProcessKeyframe(kT1, cloud1, {{kT0, f.T_world_b0}, {kT1, f.T_world_b1_guess}},
                            GroundTexture(cloud1, f.T_world_b1));
    ASSERT_EQ(result.outcome, IcpOutcome::kAccepted) << result.registration.failure;
    EXPECT_EQ(result.registration.num_photometric > 0, sequential_photometric);
    EXPECT_EQ(result.registration.degeneracy.rank, sequential_photometric ? 6 : 3);
  }
}

TEST(IcpConfigTest, BadValuesAreErrorsWithTheirKey) {
  IcpConfig config;
  EXPECT_THROW(core::ApplyConfigYaml("target_keyframes: 0\n", "test.yaml", &config),
               core::ConfigError);
  config = IcpConfig();
  EXPECT_THROW(core::ApplyConfigYaml("min_constrained_directions: 7\n", "test.yaml", &config),
               core::ConfigError);
  config = IcpConfig();
  try {
    core::ApplyConfigYaml("registration:\n  degeneracy:\n    min_eigenvalue: -1\n", "test.yaml",
                          &config);
    FAIL() << "expected a ConfigError";
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("registration.degeneracy.min_eigenvalue"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace perch::frontend
