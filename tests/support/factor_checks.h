#pragma once
// Shared helpers for factor tests: random states and ceres::GradientChecker settings.

#include <ceres/numeric_diff_options.h>

#include <Eigen/Core>
#include <random>

#include "core/lie.h"
#include "core/se3.h"

namespace perch::test {

// The checker differentiates with Ridders' method, whose default first step (1e-2 of each
// value) moves quaternion components far enough to cost digits (or leave a camera's
// domain); 1e-4 keeps the probe local.
inline ceres::NumericDiffOptions CheckerOptions() {
  ceres::NumericDiffOptions options;
  options.ridders_relative_initial_step_size = 1e-4;
  return options;
}

// Each component uniform in [-scale, scale].
inline Eigen::Vector3d RandomVector(double scale, std::mt19937* rng) {
  std::uniform_real_distribution<double> uniform(-scale, scale);
  return Eigen::Vector3d(uniform(*rng), uniform(*rng), uniform(*rng));
}

// Rotation angle up to about 170 deg, translation within 5 m per axis.
inline core::SE3d RandomPose(std::mt19937* rng) {
  return core::SE3d(core::ExpSO3(RandomVector(1.7, rng)), RandomVector(5.0, rng));
}

}  // namespace perch::test
