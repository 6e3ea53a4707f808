#include "mapping/registration.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <random>

#include "core/config.h"
#include "core/error.h"
#include "core/lie.h"
#include "mapping/plane_target.h"

namespace perch::mapping {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

// Points sampled uniformly on axis-aligned rectangles, with Gaussian noise.
class SceneSampler {
 public:
  explicit SceneSampler(uint32_t seed, double noise_m) : rng_(seed), noise_(0.0, noise_m) {}

  // The rectangle spans [lo, hi] on the two axes other than `normal_axis`, at `offset`.
  void AddRectangle(int normal_axis, double offset, const Eigen::Vector2d& lo,
                    const Eigen::Vector2d& hi, int count, PointCloud* cloud) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < count; ++i) {
      Eigen::Vector3d p;
      const int a = (normal_axis + 1) % 3, b = (normal_axis + 2) % 3;
      p[normal_axis] = offset + noise_(rng_);
      p[a] = lo.x() + (hi.x() - lo.x()) * u(rng_);
      p[b] = lo.y() + (hi.y() - lo.y()) * u(rng_);
      cloud->push_back(p.cast<float>());
    }
  }

  // Ground z = 0 over [-6, 6]^2 with two boxes and a wall: every direction constrained.
  PointCloud Structured(int ground_points) {
    PointCloud cloud;
    AddRectangle(2, 0.0, {-6, -6}, {6, 6}, ground_points, &cloud);
    // Box 1: x in [1, 2.5], y in [-1, 0.5], height 1.2.
    AddRectangle(0, 1.0, {-1.0, 0.0}, {0.5, 1.2}, ground_points / 20, &cloud);
    AddRectangle(0, 2.5, {-1.0, 0.0}, {0.5, 1.2}, ground_points / 20, &cloud);
    AddRectangle(1, -1.0, {0.0, 1.0}, {1.2, 2.5}, ground_points / 20, &cloud);
    AddRectangle(1, 0.5, {0.0, 1.0}, {1.2, 2.5}, ground_points / 20, &cloud);
    AddRectangle(2, 1.2, {1.0, -1.0}, {2.5, 0.5}, ground_points / 40, &cloud);
    // Box 2 (faces along y only): y in [2, 3], x in [-4, -1], height 0.8.
    AddRectangle(1, 2.0, {0.0, -4.0}, {0.8, -1.0}, ground_points / 20, &cloud);
    AddRectangle(1, 3.0, {0.0, -4.0}, {0.8, -1.0}, ground_points / 20, &cloud);
    // Wall at x = -5.
    AddRectangle(0, -5.0, {-5.0, 0.0}, {5.0, 2.0}, ground_points / 8, &cloud);
    return cloud;
  }

 private:
  std::mt19937 rng_;
  std::normal_distribution<double> noise_;
};

core::SE3d Pose(double roll_deg, double pitch_deg, double yaw_deg, const Eigen::Vector3d& t) {
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(yaw_deg * kDegToRad, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(pitch_deg * kDegToRad, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(roll_deg * kDegToRad, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  return core::SE3d(R, t);
}

double RotationErrorDeg(const core::SE3d& a, const core::SE3d& b) {
  return Eigen::AngleAxisd((a.inverse() * b).quaternion()).angle() / kDegToRad;
}

RegistrationConfig Config(RegistrationMethod method) {
  RegistrationConfig config;
  config.method = method;
  config.Validate();
  return config;
}

struct MethodCase {
  RegistrationMethod method;
  double max_translation_error_m;
  double max_rotation_error_deg;
};

class RegistrationMethodTest : public ::testing::TestWithParam<MethodCase> {};

TEST_P(RegistrationMethodTest, RecoversAKnownMotionOnAStructuredScene) {
  SceneSampler sampler(3, 0.003);
  const PointCloud target = sampler.Structured(20000);
  // The source sees the same scene (sampled anew) from a pose T_target_source.
  const core::SE3d T_target_source = Pose(2.0, -1.5, 4.0, {0.25, -0.15, 0.08});
  const PointCloud source = TransformCloud(T_target_source.inverse(), sampler.Structured(20000));
  RegistrationConfig config = Config(GetParam().method);
  config.voxel_size_m = 0.2;  // keeps the PCL baselines fast
  const RegistrationResult result = RegisterClouds(target, source, core::SE3d(), config);
  ASSERT_TRUE(result.converged) << result.failure;
  EXPECT_LT((result.T_target_source.translation() - T_target_source.translation()).norm(),
            GetParam().max_translation_error_m);
  EXPECT_LT(RotationErrorDeg(result.T_target_source, T_target_source),
            GetParam().max_rotation_error_deg);
  EXPECT_GT(result.inlier_fraction, 0.9);
  EXPECT_LT(result.rms_residual_m, 0.03);
  EXPECT_TRUE(result.failure.empty());
  // The information is evaluated with the final (tight) kernel, so an alignment as far
  // off as the LM-ICP one loses most of the wall residuals that fix yaw.
  if (GetParam().method != RegistrationMethod::kPclNonLinearIcp) {
    EXPECT_EQ(result.degeneracy.rank, 6);
    EXPECT_EQ(result.degeneracy.ConstrainedAxes(), "x y z roll pitch yaw");
  }
}

// Point-to-point LM-ICP is biased by the independent sampling of the two clouds.
INSTANTIATE_TEST_SUITE_P(
    Methods, RegistrationMethodTest,
    ::testing::Values(MethodCase{RegistrationMethod::kPointToPlane, 0.01, 0.1},
                      MethodCase{RegistrationMethod::kPclNonLinearIcp, 0.05, 1.5},
                      MethodCase{RegistrationMethod::kPclGicp, 0.01, 0.1}),
    [](const auto& info) { return RegistrationMethodName(info.param.method); });

// Flat ground observes only height, roll and pitch: those are recovered, the others keep
// the guess, and the projected information has rank 3 along z, roll and pitch.
TEST(RegistrationTest, FlatGroundKeepsOnlyHeightRollAndPitch) {
  SceneSampler sampler(5, 0.005);
  PointCloud target, ground;
  sampler.AddRectangle(2, 0.0, {-8, -8}, {8, 8}, 30000, &target);
  sampler.AddRectangle(2, 0.0, {-8, -8}, {8, 8}, 30000, &ground);
  // Nearly level, so that the source frame's x, y and yaw are the unobservable directions.
  const core::SE3d T_target_source = Pose(0.3, -0.2, 6.0, {0.3, 0.2, 0.1});
  const PointCloud source = TransformCloud(T_target_source.inverse(), ground);
  const RegistrationResult result =
      RegisterClouds(target, source, core::SE3d(), Config(RegistrationMethod::kPointToPlane));
  ASSERT_TRUE(result.converged) << result.failure;
  EXPECT_EQ(result.degeneracy.rank, 3);
  EXPECT_EQ(result.degeneracy.ConstrainedAxes(), "z roll pitch");
  // The ground normal in the source frame and the height above the ground are
  // recovered...
  const core::SE3d& T = result.T_target_source;
  EXPECT_LT((T.rotationMatrix().row(2) - T_target_source.rotationMatrix().row(2)).norm(),
            0.02 * kDegToRad);
  EXPECT_NEAR(T.translation().z(), T_target_source.translation().z(), 0.005);
  // ...while sliding and yaw stay at the guess (identity).
  EXPECT_NEAR(T.translation().x(), 0.0, 0.01);
  EXPECT_NEAR(T.translation().y(), 0.0, 0.01);
  EXPECT_NEAR(std::atan2(T.rotationMatrix()(1, 0), T.rotationMatrix()(0, 0)), 0.0, 0.2 * kDegToRad);
  // Projected information: rank 3, zero along x, y and yaw of the source frame.
  const core::Matrix6d& P = result.degeneracy.projected_information;
  Eigen::SelfAdjointEigenSolver<core::Matrix6d> solver(P);
  EXPECT_LT(solver.eigenvalues()[2], 1e-6 * solver.eigenvalues()[5]);
  EXPECT_GT(solver.eigenvalues()[3], 1e-3 * solver.eigenvalues()[5]);
  for (const int axis : {0, 1, 5}) {
    EXPECT_LT(P(axis, axis), 1e-2 * P(2, 2)) << kTangentAxisNames[axis];
  }
  // Along the kept directions it equals the full information.
  const Eigen::Vector3d z_in_source = T.rotationMatrix().transpose() * Eigen::Vector3d::UnitZ();
  core::Vector6d height;
  height << z_in_source, Eigen::Vector3d::Zero();
  EXPECT_NEAR(height.dot(P * height), height.dot(result.information * height),
              1e-6 * height.dot(result.information * height));
}

// Gray levels of a texture on the ground: a few sinusoids of 0.4-1.5 m wavelength.
Intensities GroundTexture(const PointCloud& points_world) {
  Intensities out;
  for (const Eigen::Vector3f& p : points_world) {
    out.push_back(128.0f + 40.0f * std::sin(4.3f * p.x() + 1.0f) +
                  30.0f * std::sin(3.1f * p.y() - 0.4f * p.x()) +
                  20.0f * std::cos(11.0f * p.x() + 7.0f * p.y()));
  }
  return out;
}

// With the photometric term, textured flat ground constrains every direction: the
// sliding and yaw that geometry alone leaves at the guess are recovered as well.
TEST(RegistrationTest, TexturedFlatGroundIsAlignedInEveryDirection) {
  SceneSampler sampler(5, 0.005);
  PointCloud target, ground;
  sampler.AddRectangle(2, 0.0, {-4, -4}, {4, 4}, 30000, &target);
  sampler.AddRectangle(2, 0.0, {-4, -4}, {4, 4}, 30000, &ground);
  const core::SE3d T_target_source = Pose(0.3, -0.2, 1.0, {0.06, -0.04, 0.1});
  const PointCloud source = TransformCloud(T_target_source.inverse(), ground);
  RegistrationConfig config = Config(RegistrationMethod::kPointToPlane);
  config.intensity_weight_m = 0.002;
  const RegistrationResult result = RegisterClouds(target, source, core::SE3d(), config,
                                                   GroundTexture(target), GroundTexture(ground));
  ASSERT_TRUE(result.converged) << result.failure;
  EXPECT_GT(result.num_photometric, 1000);
  EXPECT_EQ(result.degeneracy.rank, 6);
  EXPECT_EQ(result.degeneracy.ConstrainedAxes(), "x y z roll pitch yaw");
  EXPECT_LT((result.T_target_source.translation() - T_target_source.translation()).norm(), 0.005);
  EXPECT_LT(RotationErrorDeg(result.T_target_source, T_target_source), 0.05);
  // Without intensities the same clouds keep x, y and yaw at the guess.
  const RegistrationResult geometric = RegisterClouds(target, source, core::SE3d(), config);
  EXPECT_EQ(geometric.degeneracy.rank, 3);
  EXPECT_EQ(geometric.num_photometric, 0);
  // The PCL methods align geometry only, and are evaluated so.
  config.method = RegistrationMethod::kPclGicp;
  const RegistrationResult gicp = RegisterClouds(target, source, core::SE3d(), config,
                                                 GroundTexture(target), GroundTexture(ground));
  EXPECT_EQ(gicp.num_photometric, 0);
  EXPECT_LE(gicp.degeneracy.rank, 3);
}

TEST(RegistrationTest, IntensityCountsMustMatchThePoints) {
  SceneSampler sampler(5, 0.005);
  PointCloud cloud;
  sampler.AddRectangle(2, 0.0, {-2, -2}, {2, 2}, 2000, &cloud);
  RegistrationConfig config = Config(RegistrationMethod::kPointToPlane);
  config.intensity_weight_m = 0.01;
  CloudRegistration registration(config);
  EXPECT_THROW(registration.SetTarget(cloud, Intensities(10, 1.0f)), core::InputError);
  registration.SetTarget(cloud, GroundTexture(cloud));
  EXPECT_THROW(registration.Align(cloud, core::SE3d(), Intensities(10, 1.0f)), core::InputError);
  EXPECT_THROW(PlaneTarget(cloud, 10, 1.0, Intensities(3, 1.0f)), core::InputError);
  // One cloud without intensities: geometry alone, no error.
  EXPECT_EQ(registration.Align(cloud, core::SE3d()).num_photometric, 0);
}

// Gray levels of a smooth pattern over the scene (periods of tens of metres, so that the
// linear model of plane_target.h jumps little where a match changes).
Intensities Shade(const PointCloud& points) {
  Intensities out;
  for (const Eigen::Vector3f& p : points) {
    out.push_back(120.0f + 60.0f * std::sin(0.35f * p.x()) * std::cos(0.25f * p.y()) +
                  10.0f * p.z());
  }
  return out;
}

// `gradient` (of the geometric or photometric sums) matches numeric derivatives of
// 0.5 * sum r^2 of those residuals under the right perturbation T * (Exp(dtheta), dp).
void ExpectGradientIsDerivative(PlaneTarget* target, const PointCloud& source,
                                const Intensities& intensities, const core::SE3d& T,
                                const PointToPlaneOptions& options, const core::Vector6d& gradient,
                                bool photometric = false) {
  constexpr double kStep = 1e-5;
  for (int k = 0; k < 6; ++k) {
    core::Vector6d delta = core::Vector6d::Zero();
    delta[k] = kStep;
    const auto cost = [&](const core::Vector6d& d) {
      const core::SE3d perturbed =
          T * core::SE3d(core::ExpSO3(Eigen::Vector3d(d.tail<3>())), d.head<3>());
      const PointToPlaneSystem system = target->Linearize(source, intensities, perturbed, options);
      return 0.5 * (photometric ? system.photometric : system.geometric).residual_sq_sum;
    };
    const double numeric = (cost(delta) - cost(-delta)) / (2 * kStep);
    EXPECT_NEAR(gradient[k], numeric, 0.02 * gradient.norm()) << kTangentAxisNames[k];
  }
}

// The gradient of PlaneTarget matches numeric derivatives of 0.5 * sum r^2 under the right
// perturbation T * (Exp(dtheta), dp), tangent order [dp, dtheta].
TEST(RegistrationTest, PointToPlaneGradientIsTheRightPerturbationDerivative) {
  SceneSampler sampler(11, 0.0);
  const PointCloud target_points = sampler.Structured(40000);
  PlaneTarget target(target_points, 10, 1.0);
  PointCloud source;
  for (size_t i = 0; i < target_points.size(); i += 40) source.push_back(target_points[i]);
  // A pose off the alignment, so that residuals are not zero; T_target_source rotated by
  // 20 deg to tell right from left perturbations apart.
  const core::SE3d T_true = Pose(3.0, -2.0, 20.0, {0.4, -0.3, 0.2});
  source = TransformCloud(T_true.inverse(), source);
  const core::SE3d T = T_true * Pose(0.3, 0.2, -0.4, {0.02, -0.01, 0.015});
  const PointToPlaneOptions options{5.0, 0.0};  // no kernel: the plain sum of squares
  const PointToPlaneSystem at_T = target.Linearize(source, {}, T, options);
  ASSERT_GT(at_T.num_inliers, 900);
  EXPECT_EQ(at_T.photometric.count, 0);
  ExpectGradientIsDerivative(&target, source, {}, T, options, at_T.gradient());
}

// The same for the photometric residuals, on a smooth intensity field over the scene.
TEST(RegistrationTest, PhotometricGradientIsTheRightPerturbationDerivative) {
  SceneSampler sampler(11, 0.0);
  const PointCloud target_points = sampler.Structured(40000);
  PlaneTarget target(target_points, 10, 1.0, Shade(target_points));
  PointCloud source;
  for (size_t i = 0; i < target_points.size(); i += 40) source.push_back(target_points[i]);
  const Intensities source_intensities = Shade(source);
  const core::SE3d T_true = Pose(3.0, -2.0, 20.0, {0.4, -0.3, 0.2});
  source = TransformCloud(T_true.inverse(), source);
  const core::SE3d T = T_true * Pose(0.3, 0.2, -0.4, {0.02, -0.01, 0.015});
  const PointToPlaneOptions options{5.0, 0.0, 0.01};
  const PointToPlaneSystem at_T = target.Linearize(source, source_intensities, T, options);
  ASSERT_GT(at_T.photometric.count, 800);
  ExpectGradientIsDerivative(&target, source, source_intensities, T, options,
                             at_T.photometric.gradient, /*photometric=*/true);
}

TEST(RegistrationTest, BadCloudsFailWithAReason) {
  SceneSampler sampler(1, 0.002);
  const PointCloud good = sampler.Structured(5000);
  const RegistrationConfig config = Config(RegistrationMethod::kPointToPlane);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const PointCloud nans(500, Eigen::Vector3f(nan, 0.0f, nan));
  const PointCloud empty;
  const PointCloud few(20, Eigen::Vector3f(1.0f, 2.0f, 3.0f));
  const PointCloud far_away = TransformCloud(
      core::SE3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(100.0, 0.0, 0.0)), good);
  struct Case {
    const PointCloud* target;
    const PointCloud* source;
    std::string failure;
  };
  const std::vector<Case> cases = {
      {&good, &empty, "source has 0 finite points (min_points 50)"},
      {&empty, &good, "target has 0 finite points (min_points 50)"},
      {&nans, &good, "target has 0 finite points (min_points 50)"},
      {&good, &nans, "source has 0 finite points (min_points 50)"},
      {&good, &few, "source has 1 finite points (min_points 50)"},
      {&good, &far_away, "only 0 correspondences at iteration 1 (min_inliers 50)"},
  };
  for (const Case& c : cases) {
    for (const RegistrationMethod method :
         {RegistrationMethod::kPointToPlane, RegistrationMethod::kPclGicp}) {
      if (method != RegistrationMethod::kPointToPlane && c.source == &far_away) continue;
      const RegistrationResult result =
          RegisterClouds(*c.target, *c.source, core::SE3d(), Config(method));
      EXPECT_FALSE(result.converged);
      EXPECT_EQ(result.failure, c.failure) << RegistrationMethodName(method);
      EXPECT_TRUE(result.information.isZero());
    }
  }
  // NaN points mixed into good clouds are dropped, not fatal.
  PointCloud mixed = good;
  mixed.insert(mixed.end(), nans.begin(), nans.end());
  const RegistrationResult result = RegisterClouds(mixed, mixed, core::SE3d(), config);
  EXPECT_TRUE(result.converged) << result.failure;
  EXPECT_EQ(result.num_target_points,
            RegisterClouds(good, good, core::SE3d(), config).num_target_points);
}

TEST(RegistrationTest, ConfigValidationNamesTheKey) {
  RegistrationConfig config;
  config.degeneracy.min_eigenvalue_ratio = 1.5;
  try {
    config.Validate();
    FAIL() << "expected a ConfigValueError";
  } catch (const core::ConfigValueError& e) {
    EXPECT_EQ(e.key(), "degeneracy.min_eigenvalue_ratio");
  }
  config = RegistrationConfig();
  config.normal_neighbors = 2;
  EXPECT_THROW(config.Validate(), core::ConfigValueError);
}

}  // namespace
}  // namespace perch::mapping
