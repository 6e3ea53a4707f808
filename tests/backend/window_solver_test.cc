// backend/window_solver.h: the same Levenberg-Marquardt iterates as Ceres on a small
// visual-inertial-shaped problem (every block kind, loss and elimination case), and safe
// behaviour when residual blocks fail.

#include "backend/window_solver.h"

#include <gtest/gtest.h>

#include <ceres/autodiff_cost_function.h>
#include <ceres/loss_function.h>
#include <ceres/solver.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "core/lie.h"
#include "factors/pose_manifold.h"

namespace perch::backend {
namespace {

using Pose = std::array<double, factors::kPoseSize>;

// A landmark seen from a pose by kCameras pinhole cameras (unit focal length) offset along
// the body x axis: 2 kCameras rows, like the window's mono and stereo reprojections.
template <int kCameras>
struct Projection {
  Eigen::Matrix<double, 2 * kCameras, 1> uv;

  template <typename T>
  bool operator()(const T* pose, const T* point, T* residual) const {
    const Eigen::Matrix<T, 3, 1> p_body =
        factors::PoseQuaternion(pose).conjugate() *
        (Eigen::Map<const Eigen::Matrix<T, 3, 1>>(point) - factors::PosePosition(pose));
    for (int c = 0; c < kCameras; ++c) {
      const Eigen::Matrix<T, 3, 1> p_cam = p_body - Eigen::Vector3d(0.1 * c, 0.0, 0.0).cast<T>();
      if (p_cam.z() < T(0.1)) return false;
      residual[2 * c] = p_cam.x() / p_cam.z() - uv(2 * c);
      residual[2 * c + 1] = p_cam.y() / p_cam.z() - uv(2 * c + 1);
    }
    return true;
  }
};

// Consecutive poses and a 3-vector block between them (an IMU factor's shape).
struct Motion {
  template <typename T>
  bool operator()(const T* pose_a, const T* velocity, const T* pose_b, T* residual) const {
    Eigen::Map<Eigen::Matrix<T, 6, 1>> r(residual);
    r.template head<3>() = factors::PosePosition(pose_b) - factors::PosePosition(pose_a) -
                           Eigen::Map<const Eigen::Matrix<T, 3, 1>>(velocity);
    const Eigen::Quaternion<T> dq =
        factors::PoseQuaternion(pose_a).conjugate() * factors::PoseQuaternion(pose_b);
    r.template tail<3>() = T(2.0) * dq.vec();
    return true;
  }
};

// A pose prior (a marginalization prior's shape: one dense block).
struct PosePrior {
  Pose prior;

  template <typename T>
  bool operator()(const T* pose, T* residual) const {
    for (int i = 0; i < factors::kPoseSize; ++i) residual[i] = T(10.0) * (pose[i] - prior[i]);
    return true;
  }
};

// Known distance between two landmarks: the only residual block touching two landmarks,
// so both must stay dense variables.
struct Distance {
  double distance;

  template <typename T>
  bool operator()(const T* a, const T* b, T* residual) const {
    residual[0] =
        (Eigen::Map<const Eigen::Matrix<T, 3, 1>>(a) - Eigen::Map<const Eigen::Matrix<T, 3, 1>>(b))
            .norm() -
        T(distance);
    return true;
  }
};

// rho(s) = s + a s^2: convex (rho'' > 0), the branch of the robust correction that Huber
// and Cauchy never reach.
class ConvexLoss final : public ceres::LossFunction {
 public:
  void Evaluate(double s, double rho[3]) const override {
    rho[0] = s + kA * s * s;
    rho[1] = 1.0 + 2.0 * kA * s;
    rho[2] = 2.0 * kA;
  }

 private:
  static constexpr double kA = 0.3;
};

enum class Loss { kNone, kHuber, kCauchy, kConvex };

ceres::LossFunction* MakeLoss(Loss loss) {
  switch (loss) {
    case Loss::kNone:
      return nullptr;
    case Loss::kHuber:
      return new ceres::HuberLoss(0.01);
    case Loss::kCauchy:
      return new ceres::CauchyLoss(0.01);
    case Loss::kConvex:
      return new ConvexLoss;
  }
  return nullptr;
}

// Four poses looking along +z at 40 landmarks 4-6 m ahead, with pixel noise and a few
// gross outliers; states start perturbed. Landmark 0 is constant, landmarks 1 and 2 are
// tied by a distance.
struct Scene {
  std::vector<Pose> poses;
  std::vector<Eigen::Vector3d> velocities;
  std::vector<Eigen::Vector3d> landmarks;
  std::unique_ptr<ceres::Problem> problem;

  std::vector<double*> LandmarkBlocks() {
    std::vector<double*> blocks;
    for (Eigen::Vector3d& landmark : landmarks) blocks.push_back(landmark.data());
    return blocks;
  }
};

std::unique_ptr<Scene> MakeScene(Loss loss) {
  auto scene = std::make_unique<Scene>();
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::vector<core::SE3d> truth;
  for (int k = 0; k < 4; ++k) {
    truth.emplace_back(core::ExpSO3(Eigen::Vector3d(0.02 * k, -0.01 * k, 0.05 * k)),
                       Eigen::Vector3d(0.3 * k, 0.05 * k, 0.0));
    const core::SE3d guess(
        core::ExpSO3(Eigen::Vector3d(noise(rng), noise(rng), noise(rng)) * 0.01) *
            truth.back().rotationMatrix(),
        truth.back().translation() + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)) * 0.03);
    scene->poses.push_back(factors::PoseToArray(guess));
  }
  std::vector<Eigen::Vector3d> true_landmarks;
  for (int i = 0; i < 40; ++i) {
    true_landmarks.emplace_back(2.0 * uniform(rng), 1.5 * uniform(rng), 5.0 + uniform(rng));
    scene->landmarks.push_back(true_landmarks.back() +
                               Eigen::Vector3d(noise(rng), noise(rng), noise(rng)) * 0.1);
  }
  for (size_t k = 0; k + 1 < truth.size(); ++k) {
    scene->velocities.push_back(truth[k + 1].translation() - truth[k].translation() +
                                Eigen::Vector3d(noise(rng), noise(rng), noise(rng)) * 0.01);
  }

  ceres::Problem::Options options;
  options.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  scene->problem = std::make_unique<ceres::Problem>(options);
  ceres::Problem& problem = *scene->problem;
  for (Pose& pose : scene->poses) {
    problem.AddParameterBlock(pose.data(), factors::kPoseSize,
                              factors::MakePoseManifold().release());
  }
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PosePrior, 7, 7>(
                               new PosePrior{factors::PoseToArray(truth[0])}),
                           nullptr, scene->poses[0].data());
  for (size_t k = 0; k + 1 < scene->poses.size(); ++k) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Motion, 6, 7, 3, 7>(new Motion),
                             nullptr, scene->poses[k].data(), scene->velocities[k].data(),
                             scene->poses[k + 1].data());
  }
  for (size_t i = 0; i < true_landmarks.size(); ++i) {
    for (size_t k = 0; k < truth.size(); ++k) {
      const Eigen::Vector3d p_body = truth[k].inverse() * true_landmarks[i];
      const bool stereo = (i + k) % 3 != 0;
      const bool outlier = (i * 7 + k) % 41 == 0;
      const auto observe = [&](int c) {
        const Eigen::Vector3d p_cam = p_body - Eigen::Vector3d(0.1 * c, 0.0, 0.0);
        Eigen::Vector2d uv = p_cam.head<2>() / p_cam.z();
        uv += Eigen::Vector2d(noise(rng), noise(rng)) * (outlier ? 0.05 : 0.002);
        return uv;
      };
      double* landmark = scene->landmarks[i].data();
      if (stereo) {
        auto* cost = new Projection<2>;
        cost->uv << observe(0), observe(1);
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Projection<2>, 4, 7, 3>(cost),
                                 MakeLoss(loss), scene->poses[k].data(), landmark);
      } else {
        auto* cost = new Projection<1>;
        cost->uv = observe(0);
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Projection<1>, 2, 7, 3>(cost),
                                 MakeLoss(loss), scene->poses[k].data(), landmark);
      }
    }
  }
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Distance, 1, 3, 3>(
                               new Distance{(true_landmarks[1] - true_landmarks[2]).norm()}),
                           nullptr, scene->landmarks[1].data(), scene->landmarks[2].data());
  problem.SetParameterBlockConstant(scene->landmarks[0].data());
  return scene;
}

// Ceres' Levenberg-Marquardt with the options perch's window used (no Jacobi scaling).
double SolveWithCeres(Scene* scene, int max_iterations, double initial_radius) {
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = max_iterations;
  options.initial_trust_region_radius = initial_radius;
  options.function_tolerance = 1e-4;
  options.jacobi_scaling = false;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, scene->problem.get(), &summary);
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.message;
  return summary.final_cost;
}

double MaxStateDifference(const Scene& a, const Scene& b) {
  double max = 0.0;
  for (size_t k = 0; k < a.poses.size(); ++k) {
    for (int i = 0; i < factors::kPoseSize; ++i) {
      max = std::max(max, std::abs(a.poses[k][i] - b.poses[k][i]));
    }
  }
  for (size_t k = 0; k < a.velocities.size(); ++k) {
    max = std::max(max, (a.velocities[k] - b.velocities[k]).cwiseAbs().maxCoeff());
  }
  for (size_t i = 0; i < a.landmarks.size(); ++i) {
    max = std::max(max, (a.landmarks[i] - b.landmarks[i]).cwiseAbs().maxCoeff());
  }
  return max;
}

class WindowSolverLossTest : public ::testing::TestWithParam<Loss> {};

TEST_P(WindowSolverLossTest, IteratesMatchCeresLevenbergMarquardt) {
  // Ceres' default first radius, where the damping shapes the first steps, and perch's
  // window default, close to Gauss-Newton.
  for (const double radius : {1e4, 1e12}) {
    for (const int iterations : {1, 2, 3, 8}) {
      SCOPED_TRACE("radius " + std::to_string(radius) + ", max_iterations " +
                   std::to_string(iterations));
      const std::unique_ptr<Scene> ceres_scene = MakeScene(GetParam());
      const std::unique_ptr<Scene> scene = MakeScene(GetParam());
      const double ceres_cost = SolveWithCeres(ceres_scene.get(), iterations, radius);
      const SolveSummary summary =
          SolveWindow(scene->problem.get(), scene->LandmarkBlocks(), {iterations, 1e-4, radius});
      ASSERT_TRUE(summary.usable) << summary.message;
      EXPECT_LE(summary.iterations, iterations);
      EXPECT_LT(summary.final_cost, summary.initial_cost);
      EXPECT_NEAR(summary.final_cost, ceres_cost, 1e-9 * ceres_cost);
      EXPECT_LT(MaxStateDifference(*scene, *ceres_scene), 1e-9);
      EXPECT_EQ(scene->landmarks[0], ceres_scene->landmarks[0]);  // constant
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Losses, WindowSolverLossTest,
                         ::testing::Values(Loss::kNone, Loss::kHuber, Loss::kCauchy,
                                           Loss::kConvex));

// x is valid only below 1; the Gauss-Newton step from 0 lands at 2.
struct ValidBelowOne {
  template <typename T>
  bool operator()(const T* x, T* residual) const {
    if (x[0] >= T(1.0)) return false;
    residual[0] = x[0] - T(2.0);
    return true;
  }
};

// Solves the one-residual ValidBelowOne problem from *x in place.
SolveSummary SolveValidBelowOne(double* x, const WindowSolverOptions& options) {
  ceres::Problem problem;
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ValidBelowOne, 1, 1>(new ValidBelowOne),
                           nullptr, x);
  return SolveWindow(&problem, {}, options);
}

TEST(WindowSolverTest, RejectsStepsIntoStatesWhereResidualsFail) {
  double x = 0.0;
  const SolveSummary summary = SolveValidBelowOne(&x, {20, 1e-12});
  ASSERT_TRUE(summary.usable) << summary.message;
  EXPECT_GT(x, 0.5);
  EXPECT_LT(x, 1.0);
  EXPECT_LT(summary.final_cost, summary.initial_cost);
}

TEST(WindowSolverTest, FailingInitialEvaluationIsNotUsable) {
  double x = 1.5;
  const SolveSummary summary = SolveValidBelowOne(&x, {8, 1e-4});
  EXPECT_FALSE(summary.usable);
  EXPECT_NE(summary.message.find("initial"), std::string::npos) << summary.message;
  EXPECT_EQ(x, 1.5);
}

}  // namespace
}  // namespace perch::backend
