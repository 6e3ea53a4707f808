#include "backend/keyframe_graph.h"

#include <ceres/covariance.h>
#include <ceres/solver.h>
#include <glog/logging.h>

#include <cmath>
#include <iterator>
#include <limits>
#include <sstream>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/time.h"
#include "factors/imu_factor.h"
#include "factors/marginalization.h"
#include "factors/prior_factors.h"
#include "factors/robust_loss.h"

namespace perch::backend {
namespace {

using RowMajorMatrix6d = Eigen::Matrix<double, 6, 6, Eigen::RowMajor>;

template <class Container>
bool AllFinite(const Container& values) {
  for (double value : values) {
    if (!std::isfinite(value)) return false;
  }
  return true;
}

std::string Format(double value) {
  std::ostringstream out;
  out.precision(3);
  out << value;
  return out.str();
}

std::unique_ptr<ceres::LossFunction> MakeLossPtr(const factors::RobustLossConfig& config) {
  return std::unique_ptr<ceres::LossFunction>(factors::MakeLoss(config));
}

ceres::LinearSolverType CeresSolverType(SolverType type) {
  switch (type) {
    case SolverType::kDenseSchur:
      return ceres::DENSE_SCHUR;
    case SolverType::kSparseSchur:
      return ceres::SPARSE_SCHUR;
    case SolverType::kSparseNormalCholesky:
      return ceres::SPARSE_NORMAL_CHOLESKY;
    case SolverType::kDenseNormalCholesky:
      return ceres::DENSE_NORMAL_CHOLESKY;
    case SolverType::kWindowSchur:
      break;  // not a Ceres solver
  }
  return ceres::DENSE_SCHUR;
}

// The prior of `result` re-expressed around the frozen values x_f of its blocks: with
// r(x) = J Minus(x, x0) + r0 linearized at the current x0, r'(x) = J Minus(x, x_f) + r0'
// with r0' = r0 - J Minus(x0, x_f) agrees with it at x0, and its Jacobian evaluated at the
// frozen values (what FejCostFunction asks for) is exactly J in the pose tangent. Anchored
// at x0 instead, the Jacobian at x_f would carry the rotation Jacobian of
// Log(q_f q0^-1) and break the null space by the distance between the two points.
std::unique_ptr<factors::MarginalizationPrior> AnchorAtFrozenValues(
    const factors::MarginalizationPrior& prior, const std::vector<double*>& blocks,
    const FactorGraph& graph) {
  std::vector<factors::LinearizationPoint> points = prior.kept();
  Eigen::VectorXd delta(prior.jacobian().cols());
  int offset = 0;
  for (size_t k = 0; k < points.size(); ++k) {
    factors::LinearizationPoint& point = points[k];
    const double* frozen = graph.FrozenValue(blocks[k]);
    CHECK(frozen != nullptr);
    const Eigen::VectorXd x0 = point.x0;
    point.x0 = Eigen::Map<const Eigen::VectorXd>(frozen, point.AmbientSize());
    if (point.kind == factors::BlockKind::kPose) {
      delta.segment<6>(offset) = factors::PoseMinus(x0.data(), frozen);
    } else {
      delta.segment(offset, point.AmbientSize()) = x0 - point.x0;
    }
    offset += point.TangentSize();
  }
  const Eigen::VectorXd residual = prior.residual_at_linearization() - prior.jacobian() * delta;
  return std::make_unique<factors::MarginalizationPrior>(std::move(points), prior.jacobian(),
                                                         residual);
}

}  // namespace

KeyframeGraph::KeyframeGraph(const BackendConfig& config, const core::StereoRigCalibration& rig)
    : config_(config),
      rig_(rig),
      poses_(this),
      landmarks_(config.factors.visual, rig, &poses_, &graph_, &counters_) {
  config_.Validate();
  time_offset_[0] = config_.factors.time_offset.initial_s;
  graph_.SetSourceEnabled(FactorSource::kVisual, config_.factors.visual.enabled);
  graph_.SetSourceEnabled(FactorSource::kImu, config_.factors.imu.enabled);
  for (const PoseConstraintKind& kind : PoseConstraintKinds()) {
    pose_constraints_.push_back(kind.make(config_.factors, &graph_, &counters_));
  }
}

Rejection KeyframeGraph::AddKeyframe(const KeyframeInput& input,
                                     const std::optional<KeyframeState>& initial) {
  if (!keyframes_.empty() && input.t_ns <= Newest().t_ns) {
    return {RejectionKind::kTimeNotIncreasing, "keyframe time " + std::to_string(input.t_ns) +
                                                   " ns is not after the newest (" +
                                                   std::to_string(Newest().t_ns) + " ns)"};
  }
  KeyframeRecord* previous = keyframes_.empty() ? nullptr : &keyframes_.rbegin()->second;
  std::unique_ptr<ceres::CostFunction> imu_factor;
  std::unique_ptr<factors::ImuPreintegration> imu = Preintegrate(input, previous, &imu_factor);
  KeyframeRecord& keyframe = keyframes_[input.t_ns];
  keyframe.state = initial.has_value() ? *initial : InitialState(input, previous, imu.get());
  keyframe.state.t_ns = input.t_ns;
  keyframe.imu = std::move(imu);
  AddStateBlocks(&keyframe.state);
  if (uses_time_offset() && !time_offset_in_problem_) AddTimeOffsetBlock();
  keyframe.imu_time_offset_s = core::NsToSeconds(input.imu_time_offset_ns);
  if (imu_factor != nullptr) AddImuFactor(previous, &keyframe, std::move(imu_factor));
  AddPriors(&keyframe, previous == nullptr);
  landmarks_.AddKeyframe(input);
  for (const auto& builder : pose_constraints_) builder->AddFactors(input, poses_, &graph_);
  ++counters_.keyframes_added;
  return {};
}

std::unique_ptr<factors::ImuPreintegration> KeyframeGraph::Preintegrate(
    const KeyframeInput& input, const KeyframeRecord* previous,
    std::unique_ptr<ceres::CostFunction>* factor) {
  if (!uses_imu() || !input.imu.has_value() || previous == nullptr) return nullptr;
  const core::ImuSegment& segment = *input.imu;
  const int64_t offset_ns = uses_time_offset() ? input.imu_time_offset_ns : 0;
  if (segment.t0_ns != previous->state.t_ns - offset_ns ||
      segment.t1_ns != input.t_ns - offset_ns) {
    ++counters_.rejected_imu_segments;
    return nullptr;
  }
  try {
    auto preintegration = std::make_unique<factors::ImuPreintegration>(
        segment, rig_.imu, config_.factors.imu.preintegration, previous->state.gyro_bias_vector(),
        previous->state.accel_bias_vector());
    *factor = ImuCost(*preintegration, core::NsToSeconds(offset_ns));
    return preintegration;
  } catch (const core::DegenerateInputError&) {
    // Unusable samples, or a covariance that is not positive definite.
    ++counters_.rejected_imu_segments;
    return nullptr;
  }
}

KeyframeState KeyframeGraph::InitialState(const KeyframeInput& input,
                                          const KeyframeRecord* previous,
                                          const factors::ImuPreintegration* imu) const {
  KeyframeState state;
  if (previous != nullptr) state = previous->state;
  state.t_ns = input.t_ns;
  if (previous != nullptr && imu != nullptr) {
    const factors::BodyState predicted =
        imu->Predict({previous->state.T_world_body(), previous->state.v_world()},
                     previous->state.gyro_bias_vector(), previous->state.accel_bias_vector());
    state.SetPose(predicted.T_world_body);
    state.SetVelocity(predicted.v_world);
  }
  if (input.T_world_body_guess.has_value() && input.T_world_body_guess->allFinite()) {
    state.SetPose(*input.T_world_body_guess);
  }
  return state;
}

void KeyframeGraph::AddStateBlocks(KeyframeState* state) {
  graph_.AddPoseBlock(state->pose.data());
  if (!uses_imu()) return;
  graph_.AddVectorBlock(state->velocity.data(), 3);
  graph_.AddVectorBlock(state->gyro_bias.data(), 3);
  graph_.AddVectorBlock(state->accel_bias.data(), 3);
}

void KeyframeGraph::AddPriors(KeyframeRecord* keyframe, bool first) {
  const PriorFactorConfig& priors = config_.factors.priors;
  KeyframeState& state = keyframe->state;
  if (first && priors.enabled && priors.pose) {
    core::Vector6d inverse_sigmas;
    inverse_sigmas << Eigen::Vector3d::Constant(1.0 / priors.position_sigma_m),
        1.0 / priors.roll_pitch_sigma_rad, 1.0 / priors.roll_pitch_sigma_rad,
        1.0 / priors.yaw_sigma_rad;
    graph_.AddFactor(FactorSource::kPrior,
                     std::unique_ptr<ceres::CostFunction>(factors::PosePriorFactor::Create(
                         state.T_world_body(), inverse_sigmas.asDiagonal())),
                     nullptr, {state.pose.data()});
  }
  if (!uses_imu()) return;
  // Without an IMU link the velocity and biases of a later keyframe would be free.
  const bool unlinked = !first && !keyframe->imu_factor.has_value();
  const bool velocity_prior = unlinked || (first && priors.enabled && priors.velocity);
  const bool bias_priors = unlinked || (first && priors.enabled && priors.biases);
  const auto add_prior = [&](std::array<double, 3>& block, double sigma) {
    graph_.AddFactor(FactorSource::kPrior,
                     std::unique_ptr<ceres::CostFunction>(factors::Vector3PriorFactor::Create(
                         Eigen::Vector3d(block.data()), Eigen::Matrix3d::Identity() / sigma)),
                     nullptr, {block.data()});
  };
  if (velocity_prior) add_prior(state.velocity, priors.velocity_sigma_m_s);
  if (bias_priors) {
    add_prior(state.gyro_bias, priors.gyro_bias_sigma_rad_s);
    add_prior(state.accel_bias, priors.accel_bias_sigma_m_s2);
  }
}

std::unique_ptr<ceres::CostFunction> KeyframeGraph::ImuCost(const factors::ImuPreintegration& imu,
                                                            double time_offset_s) const {
  return std::unique_ptr<ceres::CostFunction>(
      uses_time_offset() ? factors::ImuFactor::CreateWithTimeOffset(imu, time_offset_s)
                         : factors::ImuFactor::Create(imu));
}

void KeyframeGraph::AddTimeOffsetBlock() {
  graph_.AddVectorBlock(time_offset_.data(), 1);
  const TimeOffsetConfig& td = config_.factors.time_offset;
  graph_.AddFactor(FactorSource::kPrior,
                   std::unique_ptr<ceres::CostFunction>(
                       factors::ScalarPriorFactor::Create(td.initial_s, td.prior_sigma_s)),
                   nullptr, {time_offset_.data()});
  time_offset_in_problem_ = true;
}

void KeyframeGraph::AddImuFactor(KeyframeRecord* previous, KeyframeRecord* keyframe,
                                 std::unique_ptr<ceres::CostFunction> factor) {
  KeyframeState& i = previous->state;
  KeyframeState& j = keyframe->state;
  std::vector<double*> blocks = {i.pose.data(),       i.velocity.data(),  i.gyro_bias.data(),
                                 i.accel_bias.data(), j.pose.data(),      j.velocity.data(),
                                 j.gyro_bias.data(),  j.accel_bias.data()};
  if (uses_time_offset()) blocks.push_back(time_offset_.data());
  keyframe->imu_factor = graph_.AddFactor(FactorSource::kImu, std::move(factor),
                                          MakeLossPtr(config_.factors.imu.loss), blocks);
}

std::vector<double*> KeyframeGraph::KeyframeBlocks(int64_t t_ns) {
  KeyframeState& state = keyframes_.at(t_ns).state;
  std::vector<double*> blocks = {state.pose.data()};
  if (uses_imu()) {
    blocks.push_back(state.velocity.data());
    blocks.push_back(state.gyro_bias.data());
    blocks.push_back(state.accel_bias.data());
  }
  return blocks;
}

void KeyframeGraph::RemoveKeyframeBlocks(KeyframeRecord* keyframe) {
  for (double* block : KeyframeBlocks(keyframe->state.t_ns)) graph_.RemoveBlock(block);
}

KeyframeState KeyframeGraph::RemoveOldestKeyframe(bool marginalize, bool first_estimate_jacobians) {
  CHECK(!keyframes_.empty());
  auto oldest = keyframes_.begin();
  const int64_t t_ns = oldest->first;
  KeyframeRecord& keyframe = oldest->second;
  const std::vector<double*> anchored = landmarks_.BeginOldestRemoval(t_ns);
  std::vector<double*> marginalized = KeyframeBlocks(t_ns);
  marginalized.insert(marginalized.end(), anchored.begin(), anchored.end());
  factors::MarginalizationResult result;
  if (marginalize) {
    result = factors::Marginalize(graph_.problem(), marginalized);
    ++counters_.marginalizations;
    counters_.marginalization_failed_residuals += result.num_failed_residuals;
  }

  landmarks_.FinishOldestRemoval(t_ns);
  const KeyframeState removed = keyframe.state;
  RemoveKeyframeBlocks(&keyframe);
  keyframes_.erase(oldest);
  if (keyframes_.empty()) return removed;
  // The IMU factor into the new oldest keyframe went with the removed blocks.
  KeyframeRecord& new_oldest = keyframes_.begin()->second;
  new_oldest.imu_factor.reset();
  new_oldest.imu.reset();

  if (!marginalize) {
    graph_.SetBlockConstant(new_oldest.state.pose.data(), true);
    return removed;
  }
  if (result.prior == nullptr) return removed;
  std::unique_ptr<factors::MarginalizationPrior> prior = std::move(result.prior);
  if (first_estimate_jacobians) {
    graph_.FreezeLinearizationPoints(result.kept_blocks);
    prior = AnchorAtFrozenValues(*prior, result.kept_blocks, graph_);
  }
  graph_.AddFactor(FactorSource::kMarginalization, std::move(prior), nullptr, result.kept_blocks);
  return removed;
}

void KeyframeGraph::RemoveNewestKeyframe() {
  CHECK(!keyframes_.empty());
  auto newest = std::prev(keyframes_.end());
  KeyframeRecord& keyframe = newest->second;
  landmarks_.RemoveNewest(keyframe.state.t_ns);
  RemoveKeyframeBlocks(&keyframe);
  keyframes_.erase(newest);
}

Rejection KeyframeGraph::SolveAndCheck(const SolverConfig& solver, SolveSummary* summary) {
  *summary = solver.type == SolverType::kWindowSchur
                 ? SolveWindow(&graph_.problem(), landmarks_.Blocks(),
                               {solver.max_iterations, solver.function_tolerance,
                                solver.initial_trust_region_radius})
                 : SolveWithCeres(solver);
  if (!summary->usable) {
    ++counters_.failed_solves;
    return {RejectionKind::kSolverFailed, "solver failed: " + summary->message};
  }
  return CheckStates();
}

SolveSummary KeyframeGraph::SolveWithCeres(const SolverConfig& solver) {
  ceres::Solver::Options options;
  options.linear_solver_type = CeresSolverType(solver.type);
  options.max_num_iterations = solver.max_iterations;
  options.num_threads = solver.EffectiveThreads();
  options.function_tolerance = solver.function_tolerance;
  options.initial_trust_region_radius = solver.initial_trust_region_radius;
  options.logging_type = ceres::SILENT;
  // Levenberg-Marquardt's diag(J^T J) regularizer already makes its steps invariant to
  // column scaling, and Cholesky's accuracy hardly depends on it (van der Sluis), so
  // rescaling the Jacobian in every iteration only costs time (3% of a window update).
  options.jacobi_scaling = false;
  // The elimination order is left to Ceres: its automatic Schur ordering picks an
  // independent set by ascending degree, stable in the problem's (deterministic) block
  // order, which takes the landmarks (and a few velocity blocks). An explicit
  // ParameterBlockOrdering orders each group by block address, so equal runs would round
  // differently.
  const bool schur = options.linear_solver_type == ceres::DENSE_SCHUR ||
                     options.linear_solver_type == ceres::SPARSE_SCHUR;
  if (schur && landmarks_.NumStates() == 0) {
    // Nothing worth eliminating (IMU-only): the normal equations are as small.
    options.linear_solver_type = options.linear_solver_type == ceres::DENSE_SCHUR
                                     ? ceres::DENSE_NORMAL_CHOLESKY
                                     : ceres::SPARSE_NORMAL_CHOLESKY;
  }
  ceres::Solver::Summary ceres_summary;
  ceres::Solve(options, &graph_.problem(), &ceres_summary);
  SolveSummary summary;
  summary.usable = ceres_summary.IsSolutionUsable();
  summary.message = ceres_summary.message;
  summary.iterations = std::max(0, static_cast<int>(ceres_summary.iterations.size()) - 1);
  summary.initial_cost = ceres_summary.initial_cost;
  summary.final_cost = ceres_summary.final_cost;
  summary.jacobian_s = ceres_summary.jacobian_evaluation_time_in_seconds;
  summary.residual_s = ceres_summary.residual_evaluation_time_in_seconds;
  summary.linear_solver_s = ceres_summary.linear_solver_time_in_seconds;
  summary.report = ceres_summary.FullReport();
  return summary;
}

Rejection KeyframeGraph::CheckStates() {
  const HealthConfig& health = config_.health;
  for (const auto& [t_ns, keyframe] : keyframes_) {
    const KeyframeState& s = keyframe.state;
    if (!AllFinite(s.pose) || !AllFinite(s.velocity) || !AllFinite(s.gyro_bias) ||
        !AllFinite(s.accel_bias)) {
      ++counters_.non_finite_states;
      return {RejectionKind::kNonFiniteState,
              "non-finite state at keyframe " + std::to_string(t_ns) + " ns"};
    }
    const double gyro_bias = s.gyro_bias_vector().norm();
    const double accel_bias = s.accel_bias_vector().norm();
    if (gyro_bias > health.max_gyro_bias_rad_s || accel_bias > health.max_accel_bias_m_s2) {
      ++counters_.bias_limit_exceeded;
      return {RejectionKind::kBiasLimit, "bias beyond limits at keyframe " + std::to_string(t_ns) +
                                             " ns: |b_g| " + Format(gyro_bias) + " rad/s (limit " +
                                             Format(health.max_gyro_bias_rad_s) + "), |b_a| " +
                                             Format(accel_bias) + " m/s^2 (limit " +
                                             Format(health.max_accel_bias_m_s2) + ")"};
    }
    const double speed = s.v_world().norm();
    if (speed > health.max_speed_m_s) {
      ++counters_.speed_limit_exceeded;
      return {RejectionKind::kSpeedLimit, "speed " + Format(speed) + " m/s beyond the limit " +
                                              Format(health.max_speed_m_s) + " at keyframe " +
                                              std::to_string(t_ns) + " ns"};
    }
  }
  if (const std::optional<uint64_t> id = landmarks_.FirstNonFinite()) {
    ++counters_.non_finite_states;
    return {RejectionKind::kNonFiniteState, "non-finite landmark " + std::to_string(*id)};
  }
  return {};
}

void KeyframeGraph::ReintegrateImu() {
  for (auto it = keyframes_.begin(); it != keyframes_.end(); ++it) {
    KeyframeRecord& keyframe = it->second;
    if (keyframe.imu == nullptr || !keyframe.imu_factor.has_value() || it == keyframes_.begin()) {
      continue;
    }
    const KeyframeState& previous = std::prev(it)->second.state;
    const Eigen::Vector3d gyro_bias = previous.gyro_bias_vector();
    const Eigen::Vector3d accel_bias = previous.accel_bias_vector();
    if (!keyframe.imu->NeedsReintegration(gyro_bias, accel_bias)) continue;
    keyframe.imu->Reintegrate(gyro_bias, accel_bias);
    try {
      graph_.ReplaceCostFunction(*keyframe.imu_factor,
                                 ImuCost(*keyframe.imu, keyframe.imu_time_offset_s));
      ++counters_.imu_reintegrations;
    } catch (const core::DegenerateInputError&) {
      // The old factor stays: its first-order bias correction is still a valid model.
    }
  }
}

KeyframeGraph::Snapshot KeyframeGraph::TakeSnapshot() {
  Snapshot snapshot;
  const auto save = [&](double* block, size_t size) {
    snapshot.blocks.emplace_back(block, std::vector<double>(block, block + size));
  };
  for (auto& [t_ns, keyframe] : keyframes_) {
    KeyframeState& s = keyframe.state;
    save(s.pose.data(), s.pose.size());
    save(s.velocity.data(), 3);
    save(s.gyro_bias.data(), 3);
    save(s.accel_bias.data(), 3);
  }
  for (double* landmark : landmarks_.AllBlocks()) save(landmark, 3);
  save(time_offset_.data(), 1);
  return snapshot;
}

void KeyframeGraph::Restore(const Snapshot& snapshot) {
  for (const auto& [block, values] : snapshot.blocks) {
    std::copy(values.begin(), values.end(), block);
  }
}

std::optional<factors::Matrix9d> KeyframeGraph::StateCovariance(int64_t t_ns) {
  KeyframeState& state = keyframes_.at(t_ns).state;
  double* pose = state.pose.data();
  double* velocity = state.velocity.data();
  std::vector<std::pair<const double*, const double*>> blocks = {{pose, pose}};
  if (uses_imu()) blocks.insert(blocks.end(), {{pose, velocity}, {velocity, velocity}});
  ceres::Covariance::Options options;
  options.num_threads = 1;
  ceres::Covariance covariance(options);
  if (!covariance.Compute(blocks, &graph_.problem())) return std::nullopt;
  RowMajorMatrix6d pose_pose;
  if (!covariance.GetCovarianceBlockInTangentSpace(pose, pose, pose_pose.data())) {
    return std::nullopt;
  }
  factors::Matrix9d result = factors::Matrix9d::Constant(std::numeric_limits<double>::quiet_NaN());
  // Ceres' quaternion tangent rotates by twice its value (factors/pose_manifold.h).
  core::Vector6d scale;
  scale << 1, 1, 1, 2, 2, 2;
  result.topLeftCorner<6, 6>() = scale.asDiagonal() * pose_pose * scale.asDiagonal();
  if (!uses_imu()) return result;
  Eigen::Matrix<double, 6, 3, Eigen::RowMajor> pose_velocity;
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> velocity_velocity;
  if (!covariance.GetCovarianceBlockInTangentSpace(pose, velocity, pose_velocity.data()) ||
      !covariance.GetCovarianceBlock(velocity, velocity, velocity_velocity.data())) {
    return std::nullopt;
  }
  result.topRightCorner<6, 3>() = scale.asDiagonal() * pose_velocity;
  result.bottomLeftCorner<3, 6>() = result.topRightCorner<6, 3>().transpose();
  result.bottomRightCorner<3, 3>() = velocity_velocity;
  return result;
}

void KeyframeGraph::SetSourceEnabled(FactorSource source, bool enabled) {
  graph_.SetSourceEnabled(source, enabled);
  if (enabled) return;
  if (source == FactorSource::kVisual) landmarks_.SourceDisabled();
  if (source == FactorSource::kImu) {
    for (auto& [t_ns, keyframe] : keyframes_) keyframe.imu_factor.reset();
  }
}

std::vector<KeyframeState> KeyframeGraph::Keyframes() const {
  std::vector<KeyframeState> states;
  states.reserve(keyframes_.size());
  for (const auto& [t_ns, keyframe] : keyframes_) states.push_back(keyframe.state);
  return states;
}

}  // namespace perch::backend
