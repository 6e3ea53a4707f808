// The unobservable directions of VIO (global x, y, z translation and yaw about world z)
// must stay in the null space of the window's Hessian after marginalization, as in
// Basalt's test_vio null-space test. Without first-estimate Jacobians the prior and the
// re-linearized factors disagree and the directions become falsely observable; the same
// check shows that (so it can fail).

#include <gtest/gtest.h>

#include <ceres/crs_matrix.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "backend/sliding_window_smoother.h"
#include "tests/backend/synthetic_vio.h"
#include "tests/support/synthetic_motion.h"

namespace perch::backend {
namespace {

struct NullSpaceResult {
  double worst_ratio = 0.0;      // max over the 4 directions of |H n| / (|H| |n|)
  double yaw_information = 0.0;  // n^T H n for a yaw of 1 rad [1/rad^2]
  int num_marginalization_factors = 0;
  int num_frozen_poses = 0;
};

enum class BlockKind { kPose, kVelocity, kBias, kLandmark };

// The four gauge directions (columns: x, y, z translation, yaw about world z by 1 rad) in
// the solver's tangent of `blocks`. Ceres' pose tangent is [dp, d] with q <- Exp(2 d) q
// (factors/pose_manifold.h), so a yaw by a is d = a e_z / 2. The directions are taken at
// the values the Jacobians use: the frozen first estimates where frozen, else the current.
Eigen::MatrixXd GaugeDirections(const FactorGraph& graph, const std::vector<double*>& blocks,
                                const std::vector<BlockKind>& kinds) {
  int size = 0;
  for (double* block : blocks) size += graph.problem().ParameterBlockTangentSize(block);
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(size, 4);
  const Eigen::Vector3d e_z = Eigen::Vector3d::UnitZ();
  int offset = 0;
  for (size_t b = 0; b < blocks.size(); ++b) {
    const double* value =
        graph.FrozenValue(blocks[b]) != nullptr ? graph.FrozenValue(blocks[b]) : blocks[b];
    const Eigen::Vector3d x(value[0], value[1], value[2]);
    switch (kinds[b]) {
      case BlockKind::kPose:
        N.block<3, 3>(offset, 0).setIdentity();
        N.block<3, 1>(offset, 3) = e_z.cross(x);
        N.block<3, 1>(offset + 3, 3) = 0.5 * e_z;
        break;
      case BlockKind::kVelocity:
        N.block<3, 1>(offset, 3) = e_z.cross(x);
        break;
      case BlockKind::kBias:
        break;
      case BlockKind::kLandmark:
        N.block<3, 3>(offset, 0).setIdentity();
        N.block<3, 1>(offset, 3) = e_z.cross(x);
        break;
    }
    offset += graph.problem().ParameterBlockTangentSize(blocks[b]);
  }
  return N;
}

// H = J^T J of the whole window (prior and factors), with the Jacobians the solver uses.
Eigen::MatrixXd WindowHessian(ceres::Problem& problem, const std::vector<double*>& blocks) {
  ceres::Problem::EvaluateOptions evaluate;
  evaluate.parameter_blocks = blocks;
  evaluate.num_threads = 1;
  ceres::CRSMatrix crs;
  EXPECT_TRUE(problem.Evaluate(evaluate, nullptr, nullptr, nullptr, &crs));
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int row = 0; row < crs.num_rows; ++row) {
    for (int k = crs.rows[row]; k < crs.rows[row + 1]; ++k) J(row, crs.cols[k]) = crs.values[k];
  }
  return J.transpose() * J;
}

NullSpaceResult RunWindowAndCheckNullSpace(bool first_estimate_jacobians) {
  test::SyntheticVioOptions options;
  options.duration_s = 1.5;
  options.seed = 3;
  options.biases.gyro = Eigen::Vector3d(0.004, -0.003, 0.002);
  options.biases.accel = Eigen::Vector3d(0.05, -0.04, 0.03);
  const test::SyntheticVio flight =
      test::MakeSyntheticVio(test::SyntheticMotion::Figure8(), options);

  BackendConfig config;
  config.window.size = 5;
  config.window.first_estimate_jacobians = first_estimate_jacobians;
  // No absolute pose or velocity prior: the gauge must stay free. Bias priors are
  // gauge-invariant (biases live in the IMU frame).
  config.factors.priors.pose = false;
  config.factors.priors.velocity = false;
  SlidingWindowSmoother smoother(config, flight.rig);
  smoother.SetInitialState(test::PerturbedFirstState(flight.truth.front(), 3));
  for (const KeyframeInput& input : flight.inputs) {
    const UpdateReport report = smoother.AddKeyframe(input);
    EXPECT_TRUE(report.accepted) << report.rejection.message;
  }

  KeyframeGraph& graph = smoother.graph();
  NullSpaceResult result;
  std::vector<double*> blocks;
  std::vector<BlockKind> kinds;
  for (const KeyframeState& state : graph.Keyframes()) {
    const std::vector<double*> keyframe_blocks = graph.KeyframeBlocks(state.t_ns);
    result.num_frozen_poses += graph.graph().IsFrozen(keyframe_blocks[0]) ? 1 : 0;
    blocks.insert(blocks.end(), keyframe_blocks.begin(), keyframe_blocks.end());
    kinds.insert(kinds.end(),
                 {BlockKind::kPose, BlockKind::kVelocity, BlockKind::kBias, BlockKind::kBias});
  }
  for (double* landmark : graph.LandmarkBlocks()) {
    blocks.push_back(landmark);
    kinds.push_back(BlockKind::kLandmark);
  }

  const Eigen::MatrixXd H = WindowHessian(graph.graph().problem(), blocks);
  const Eigen::MatrixXd N = GaugeDirections(graph.graph(), blocks, kinds);
  const double H_norm = H.norm();
  for (int d = 0; d < 4; ++d) {
    const double ratio = (H * N.col(d)).norm() / (H_norm * N.col(d).norm());
    result.worst_ratio = std::max(result.worst_ratio, ratio);
    std::printf("%s: direction %d: |H n| / (|H| |n|) = %.3g\n",
                first_estimate_jacobians ? "FEJ" : "no FEJ", d, ratio);
  }
  result.yaw_information = N.col(3).dot(H * N.col(3));
  std::printf("%s: information on global yaw %.3g / rad^2\n",
              first_estimate_jacobians ? "FEJ" : "no FEJ", result.yaw_information);
  result.num_marginalization_factors = smoother.factor_counts()[FactorSource::kMarginalization];
  return result;
}

TEST(MarginalizationNullSpaceTest, GaugeDirectionsStayUnobservableOnlyWithFej) {
  const NullSpaceResult fej = RunWindowAndCheckNullSpace(true);
  EXPECT_EQ(fej.num_marginalization_factors, 1);
  EXPECT_GT(fej.num_frozen_poses, 0);
  EXPECT_LT(fej.worst_ratio, 1e-12);
  // Rounding only: a yaw standard deviation of more than 10 rad.
  EXPECT_LT(std::abs(fej.yaw_information), 1e-2);

  // Without FEJ the window claims to know its global yaw to a few degrees.
  const NullSpaceResult plain = RunWindowAndCheckNullSpace(false);
  EXPECT_EQ(plain.num_frozen_poses, 0);
  EXPECT_GT(plain.worst_ratio, 1e3 * fej.worst_ratio);
  EXPECT_GT(plain.yaw_information, 1e2);
}

}  // namespace
}  // namespace perch::backend
