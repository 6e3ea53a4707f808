// The autodiff factor (zero at the truth, whitening, Jacobians, failures) and the analytic
// cost function against it (residual and tangent Jacobians, mono and stereo, with and
// without frozen values; its first-estimate copy against the generic FejCostFunction).

#include "factors/reprojection_factor.h"

#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <array>
#include <memory>
#include <random>
#include <vector>

#include "core/calibration.h"
#include "core/camera_model.h"
#include "core/lie.h"
#include "factors/fej_cost_function.h"
#include "factors/pose_manifold.h"
#include "tests/support/downward_stereo_rig.h"
#include "tests/support/factor_checks.h"

namespace perch::factors {
namespace {

using test::CheckerOptions;
using test::RandomPose;
using test::RandomVector;

core::CameraModel EurocLikeCamera(double fx, const std::vector<double>& distortion) {
  core::CameraCalibration calibration;
  calibration.width = 752;
  calibration.height = 480;
  calibration.fx = fx;
  calibration.fy = fx - 1.3;
  calibration.cx = 367.2;
  calibration.cy = 248.4;
  calibration.distortion_model = core::DistortionModel::kRadialTangential;
  calibration.distortion = distortion;
  return core::CameraModel(calibration);
}

// A stereo rig like EuRoC's: cameras looking along body x, 11 cm baseline.
struct Rig {
  core::CameraModel left = EurocLikeCamera(458.7, {-0.283, 0.074, 1.9e-4, 1.8e-5});
  core::CameraModel right = EurocLikeCamera(457.6, {-0.284, 0.073, -1.0e-4, -5.3e-5});
  core::SE3d T_body_left{core::ExpSO3(Eigen::Vector3d(1.2, -1.2, 1.2)),
                         Eigen::Vector3d(-0.02, -0.06, 0.01)};
  core::SE3d T_body_right =
      T_body_left * core::SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.11, 0.0, 0.0));

  std::array<ReprojectionCamera, 1> Mono() const { return {ReprojectionCamera(left, T_body_left)}; }
  std::array<ReprojectionCamera, 2> Stereo() const {
    return {ReprojectionCamera(left, T_body_left), ReprojectionCamera(right, T_body_right)};
  }
};

Eigen::Vector2d Project(const core::CameraModel& camera, const core::SE3d& T_world_cam,
                        const Eigen::Vector3d& p_world) {
  Eigen::Vector2d uv;
  EXPECT_TRUE(camera.Project(T_world_cam.inverse() * p_world, &uv));
  return uv;
}

// A world point at depth 1-10 m inside the left camera's view.
Eigen::Vector3d PointInView(const Rig& rig, const core::SE3d& T_world_body, std::mt19937* rng) {
  std::uniform_real_distribution<double> depth(1.0, 10.0);
  const double z = depth(*rng);
  const Eigen::Vector3d p_left(0.3 * z * RandomVector(1.0, rng).x(),
                               0.2 * z * RandomVector(1.0, rng).y(), z);
  return T_world_body * rig.T_body_left * p_left;
}

struct Evaluation {
  bool ok = false;
  Eigen::VectorXd residual;
};

Evaluation Evaluate(const ceres::CostFunction& cost, const core::SE3d& T_world_body,
                    const Eigen::Vector3d& p_world) {
  const std::array<double, kPoseSize> pose = PoseToArray(T_world_body);
  const double* parameters[] = {pose.data(), p_world.data()};
  Evaluation evaluation;
  evaluation.residual.resize(cost.num_residuals());
  evaluation.ok = cost.Evaluate(parameters, evaluation.residual.data(), nullptr);
  return evaluation;
}

TEST(ReprojectionFactorTest, ZeroAtTheTruthMonoAndStereo) {
  std::mt19937 rng(1);
  const Rig rig;
  for (int trial = 0; trial < 5; ++trial) {
    const core::SE3d T_world_body = RandomPose(&rng);
    const Eigen::Vector3d p_world = PointInView(rig, T_world_body, &rng);
    const Eigen::Vector2d uv_left = Project(rig.left, T_world_body * rig.T_body_left, p_world);
    const Eigen::Vector2d uv_right = Project(rig.right, T_world_body * rig.T_body_right, p_world);

    const std::unique_ptr<ceres::CostFunction> mono(MonoReprojectionFactor::Create(
        rig.Mono(), uv_left, MonoReprojectionFactor::SqrtInformation::Identity()));
    const Evaluation mono_result = Evaluate(*mono, T_world_body, p_world);
    ASSERT_TRUE(mono_result.ok);
    EXPECT_LT(mono_result.residual.norm(), 1e-9);

    const Eigen::Vector4d uv_stereo(uv_left.x(), uv_left.y(), uv_right.x(), uv_right.y());
    const std::unique_ptr<ceres::CostFunction> stereo(StereoReprojectionFactor::Create(
        rig.Stereo(), uv_stereo, StereoReprojectionFactor::SqrtInformation::Identity()));
    const Evaluation stereo_result = Evaluate(*stereo, T_world_body, p_world);
    ASSERT_TRUE(stereo_result.ok);
    EXPECT_LT(stereo_result.residual.norm(), 1e-9);
  }
}

TEST(ReprojectionFactorTest, WhitensThePixelError) {
  std::mt19937 rng(2);
  const Rig rig;
  const core::SE3d T_world_body = RandomPose(&rng);
  const Eigen::Vector3d p_world = PointInView(rig, T_world_body, &rng);
  const Eigen::Vector2d uv_left = Project(rig.left, T_world_body * rig.T_body_left, p_world);
  const Eigen::Vector2d uv_right = Project(rig.right, T_world_body * rig.T_body_right, p_world);
  const Eigen::Vector4d offset_px(1.5, -2.0, 0.5, 3.0);
  const Eigen::Vector4d observed =
      Eigen::Vector4d(uv_left.x(), uv_left.y(), uv_right.x(), uv_right.y()) + offset_px;

  // Isotropic sigma per camera, and a full upper-triangular S.
  const Eigen::Vector4d sigmas_px(0.5, 0.5, 2.0, 2.0);
  StereoReprojectionFactor::SqrtInformation S = sigmas_px.cwiseInverse().asDiagonal();
  std::unique_ptr<ceres::CostFunction> cost(
      StereoReprojectionFactor::Create(rig.Stereo(), observed, S));
  Evaluation result = Evaluate(*cost, T_world_body, p_world);
  ASSERT_TRUE(result.ok);
  EXPECT_TRUE(result.residual.isApprox(-offset_px.cwiseQuotient(sigmas_px), 1e-9));

  S(0, 1) = 0.3;
  S(1, 3) = -0.7;
  S(2, 3) = 0.2;
  cost.reset(StereoReprojectionFactor::Create(rig.Stereo(), observed, S));
  result = Evaluate(*cost, T_world_body, p_world);
  ASSERT_TRUE(result.ok);
  EXPECT_TRUE(result.residual.isApprox(-S * offset_px, 1e-9));
}

TEST(ReprojectionFactorTest, JacobiansMatchNumericOnTheManifold) {
  std::mt19937 rng(3);
  const Rig rig;
  const PoseManifold pose_manifold;
  const std::vector<const ceres::Manifold*> manifolds = {&pose_manifold, nullptr};
  std::uniform_real_distribution<double> pixel_noise(-3.0, 3.0);
  for (int trial = 0; trial < 12; ++trial) {
    const core::SE3d T_world_body = RandomPose(&rng);
    const Eigen::Vector3d p_world = PointInView(rig, T_world_body, &rng);
    Eigen::Vector4d observed;
    observed << Project(rig.left, T_world_body * rig.T_body_left, p_world),
        Project(rig.right, T_world_body * rig.T_body_right, p_world);
    for (int i = 0; i < 4; ++i) observed(i) += pixel_noise(rng);
    const std::array<double, kPoseSize> pose = PoseToArray(T_world_body);
    const double* parameters[] = {pose.data(), p_world.data()};

    const std::unique_ptr<ceres::CostFunction> stereo(StereoReprojectionFactor::Create(
        rig.Stereo(), observed, StereoReprojectionFactor::SqrtInformation::Identity() / 1.5));
    const ceres::GradientChecker stereo_checker(stereo.get(), &manifolds, CheckerOptions());
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(stereo_checker.Probe(parameters, 1e-6, &results)) << results.error_log;

    const std::unique_ptr<ceres::CostFunction> mono(MonoReprojectionFactor::Create(
        rig.Mono(), observed.head<2>(), MonoReprojectionFactor::SqrtInformation::Identity()));
    const ceres::GradientChecker mono_checker(mono.get(), &manifolds, CheckerOptions());
    EXPECT_TRUE(mono_checker.Probe(parameters, 1e-6, &results)) << results.error_log;
  }
}

TEST(ReprojectionFactorTest, ReturnsFalseBehindTheCamera) {
  std::mt19937 rng(4);
  const Rig rig;
  const core::SE3d T_world_body = RandomPose(&rng);
  const core::SE3d T_world_left = T_world_body * rig.T_body_left;
  const std::unique_ptr<ceres::CostFunction> mono(
      MonoReprojectionFactor::Create(rig.Mono(), Eigen::Vector2d(300.0, 200.0),
                                     MonoReprojectionFactor::SqrtInformation::Identity()));
  EXPECT_FALSE(Evaluate(*mono, T_world_body, T_world_left * Eigen::Vector3d(0.1, 0.2, -3.0)).ok);
  EXPECT_FALSE(Evaluate(*mono, T_world_body, T_world_left * Eigen::Vector3d(0.1, 0.2, 0.0)).ok);
  EXPECT_TRUE(Evaluate(*mono, T_world_body, T_world_left * Eigen::Vector3d(0.1, 0.2, 3.0)).ok);
}

// A stereo factor fails when the point is behind either camera: here the right camera of a
// (contrived) rig looks backwards, so a point in front of the left one is behind it.
TEST(ReprojectionFactorTest, StereoReturnsFalseWhenBehindEitherCamera) {
  std::mt19937 rng(5);
  Rig rig;
  const core::SE3d T_world_body = RandomPose(&rng);
  const Eigen::Vector3d p_world = PointInView(rig, T_world_body, &rng);
  const core::SE3d T_left_right(core::ExpSO3(Eigen::Vector3d(0.0, M_PI, 0.0)),
                                Eigen::Vector3d(0.11, 0.0, 0.0));
  const std::array<ReprojectionCamera, 2> cameras = {
      ReprojectionCamera(rig.left, rig.T_body_left),
      ReprojectionCamera(rig.right, rig.T_body_left * T_left_right)};
  const std::unique_ptr<ceres::CostFunction> stereo(
      StereoReprojectionFactor::Create(cameras, Eigen::Vector4d(300.0, 200.0, 300.0, 200.0),
                                       StereoReprojectionFactor::SqrtInformation::Identity()));
  EXPECT_FALSE(Evaluate(*stereo, T_world_body, p_world).ok);
  const std::unique_ptr<ceres::CostFunction> stereo_swapped(StereoReprojectionFactor::Create(
      {cameras[1], cameras[0]}, Eigen::Vector4d(300.0, 200.0, 300.0, 200.0),
      StereoReprojectionFactor::SqrtInformation::Identity()));
  EXPECT_FALSE(Evaluate(*stereo_swapped, T_world_body, p_world).ok);
}

// ReprojectionCostFunction, on the downward rig of the synthetic flights with a strong
// radial-tangential distortion.

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

core::StereoRigCalibration DistortedRig() {
  core::StereoRigCalibration rig = test::DownwardStereoRig();
  for (core::CameraCalibration* camera : {&rig.left, &rig.right}) {
    camera->distortion_model = core::DistortionModel::kRadialTangential;
    camera->distortion = {-0.28, 0.07, 2e-4, -1e-4};
  }
  return rig;
}

// Residual and Jacobians (the pose's in the solver tangent) of a cost at (pose, p_world).
struct Linearization {
  bool ok = false;
  Eigen::VectorXd residual;
  RowMajorMatrix pose_tangent;  // residual x 6
  RowMajorMatrix landmark;      // residual x 3
};

Linearization Linearize(const ceres::CostFunction& cost, const std::array<double, 7>& pose,
                        const Eigen::Vector3d& p_world) {
  const int rows = cost.num_residuals();
  Linearization e;
  e.residual.resize(rows);
  RowMajorMatrix pose_ambient(rows, 7);
  e.landmark.resize(rows, 3);
  const double* parameters[] = {pose.data(), p_world.data()};
  double* jacobians[] = {pose_ambient.data(), e.landmark.data()};
  e.ok = cost.Evaluate(parameters, e.residual.data(), jacobians);
  RowMajorMatrix P(7, 6);
  PoseManifold().PlusJacobian(pose.data(), P.data());
  e.pose_tangent = pose_ambient * P;
  return e;
}

// The analytic form's linearization a against the autodiff one b.
void ExpectAnalyticMatchesAutodiff(const Linearization& a, const Linearization& b, int trial) {
  EXPECT_LT((a.residual - b.residual).norm(), 1e-9 * (1.0 + b.residual.norm())) << trial;
  EXPECT_LT((a.pose_tangent - b.pose_tangent).norm(), 1e-8 * b.pose_tangent.norm()) << trial;
  EXPECT_LT((a.landmark - b.landmark).norm(), 1e-8 * b.landmark.norm()) << trial;
}

// A body pose about 1.5 m above the ground, tilted by about 0.2 rad, any yaw.
core::SE3d HoverPose(std::mt19937* rng, std::normal_distribution<double>* normal) {
  const auto n = [&] { return (*normal)(*rng); };
  return core::SE3d(core::ExpSO3(Eigen::Vector3d(0.2 * n(), 0.2 * n(), n())),
                    Eigen::Vector3d(n(), n(), 1.5 + 0.2 * n()));
}

// A ground point 1.5 m below the body, in view of the downward rig.
Eigen::Vector3d PointBelow(const core::SE3d& T_world_body, std::mt19937* rng,
                           std::normal_distribution<double>* normal) {
  const auto n = [&] { return (*normal)(*rng); };
  return T_world_body.translation() + Eigen::Vector3d(0.4 * n(), 0.4 * n(), -1.5);
}

template <int N>
void CompareAtRandomPoints(const std::array<const ReprojectionCamera*, N>& cameras,
                           const std::array<ReprojectionCamera, N>& autodiff_cameras) {
  std::mt19937 rng(4);
  std::normal_distribution<double> normal(0.0, 1.0);
  int compared = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const core::SE3d T_world_body = HoverPose(&rng, &normal);
    const Eigen::Vector3d p_world = PointBelow(T_world_body, &rng, &normal);
    Eigen::Matrix<double, 2 * N, 1> uv;
    for (int i = 0; i < 2 * N; ++i) uv(i) = 320.0 + 50.0 * normal(rng);
    Eigen::Matrix<double, 2 * N, 2 * N> S = Eigen::Matrix<double, 2 * N, 2 * N>::Identity();
    S(0, 1) = 0.3;  // a non-diagonal whitening
    const ReprojectionCostFunction<N> analytic(cameras, uv, S);
    const std::unique_ptr<ceres::CostFunction> autodiff(
        ReprojectionFactor<N>::Create(autodiff_cameras, uv, S));
    const std::array<double, 7> pose = PoseToArray(T_world_body);
    const Linearization a = Linearize(analytic, pose, p_world);
    const Linearization b = Linearize(*autodiff, pose, p_world);
    ASSERT_EQ(a.ok, b.ok) << trial;
    if (!a.ok) continue;
    ++compared;
    ExpectAnalyticMatchesAutodiff(a, b, trial);
  }
  EXPECT_GE(compared, 30);
}

TEST(ReprojectionCostFunctionTest, MatchesTheAutodiffFactor) {
  const core::StereoRigCalibration rig = DistortedRig();
  const ReprojectionCamera left(rig.left);
  const ReprojectionCamera right(rig.right);
  CompareAtRandomPoints<1>({&right}, {right});
  CompareAtRandomPoints<2>({&left, &right}, {left, right});
}

// Frozen pose, frozen landmark or both, each at a perturbed copy of the current value. The
// analytic copy agrees with FejCostFunction around the analytic cost (same arithmetic,
// tight bounds) and around the autodiff factor (bounds of MatchesTheAutodiffFactor).
template <int N>
void CompareFrozenAtRandomPoints(const std::array<const ReprojectionCamera*, N>& cameras,
                                 const std::array<ReprojectionCamera, N>& autodiff_cameras) {
  const PoseManifold pose_manifold;
  std::mt19937 rng(5);
  std::normal_distribution<double> normal(0.0, 1.0);
  int compared = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const core::SE3d T_world_body = HoverPose(&rng, &normal);
    const core::SE3d T_frozen =
        T_world_body * core::SE3d(core::ExpSO3(Eigen::Vector3d(0.02 * normal(rng), 0.0, 0.05)),
                                  Eigen::Vector3d(0.03 * normal(rng), 0.02, 0.0));
    const Eigen::Vector3d p_world = PointBelow(T_world_body, &rng, &normal);
    const Eigen::Vector3d p_world_frozen = p_world + Eigen::Vector3d(0.02, -0.01, 0.03);
    const std::array<double, 7> pose = PoseToArray(T_world_body);
    const std::array<double, 7> pose_frozen = PoseToArray(T_frozen);
    const Eigen::Vector4d uv_stereo(300.0 + 20.0 * normal(rng), 250.0, 280.0, 250.0);
    const Eigen::Matrix<double, 2 * N, 1> uv = uv_stereo.head<2 * N>();
    const Eigen::Matrix<double, 2 * N, 2 * N> S = Eigen::Matrix<double, 2 * N, 2 * N>::Identity();
    const ReprojectionCostFunction<N> cost(cameras, uv, S);
    const std::unique_ptr<ceres::CostFunction> autodiff(
        ReprojectionFactor<N>::Create(autodiff_cameras, uv, S));
    const std::vector<std::vector<const double*>> frozen_sets = {
        {pose_frozen.data(), nullptr},
        {nullptr, p_world_frozen.data()},
        {pose_frozen.data(), p_world_frozen.data()}};
    for (const std::vector<const double*>& frozen : frozen_sets) {
      const std::unique_ptr<ceres::CostFunction> native = cost.WithFrozenValues(frozen);
      const FejCostFunction generic(&cost, frozen, {&pose_manifold, nullptr});
      const FejCostFunction generic_autodiff(autodiff.get(), frozen, {&pose_manifold, nullptr});
      const Linearization a = Linearize(*native, pose, p_world);
      const Linearization b = Linearize(generic, pose, p_world);
      const Linearization c = Linearize(generic_autodiff, pose, p_world);
      ASSERT_EQ(a.ok, b.ok) << trial;
      ASSERT_EQ(a.ok, c.ok) << trial;
      if (!a.ok) continue;
      ++compared;
      EXPECT_EQ(a.residual, b.residual) << trial;
      EXPECT_LT((a.pose_tangent - b.pose_tangent).norm(), 1e-10 * b.pose_tangent.norm()) << trial;
      EXPECT_LT((a.landmark - b.landmark).norm(), 1e-10 * b.landmark.norm()) << trial;
      ExpectAnalyticMatchesAutodiff(a, c, trial);
    }
  }
  EXPECT_GE(compared, 60);
}

TEST(ReprojectionCostFunctionTest, FrozenCopyMatchesTheGenericDecorator) {
  const core::StereoRigCalibration rig = DistortedRig();
  const ReprojectionCamera left(rig.left);
  const ReprojectionCamera right(rig.right);
  CompareFrozenAtRandomPoints<2>({&left, &right}, {left, right});
  CompareFrozenAtRandomPoints<1>({&left}, {left});
}

TEST(ReprojectionCostFunctionTest, FailsBehindTheCamera) {
  const core::StereoRigCalibration rig = test::DownwardStereoRig();
  const ReprojectionCamera left(rig.left);
  const ReprojectionCostFunction<1> cost({&left}, Eigen::Vector2d(320, 240),
                                         Eigen::Matrix2d::Identity());
  const std::array<double, 7> pose = PoseToArray(core::SE3d());
  const Eigen::Vector3d above(0.0, 0.0, 1.0);  // the camera looks down
  EXPECT_FALSE(Linearize(cost, pose, above).ok);
  EXPECT_TRUE(Linearize(cost, pose, Eigen::Vector3d(0.0, 0.0, -1.0)).ok);
}

}  // namespace
}  // namespace perch::factors
