#include "backend/batch_smoother.h"

#include <chrono>

namespace perch::backend {

BatchSmoother::BatchSmoother(const BackendConfig& config, const core::StereoRigCalibration& rig)
    : config_(config), graph_(config, rig) {}

Rejection BatchSmoother::AddKeyframe(const KeyframeInput& input,
                                     const std::optional<KeyframeState>& initial) {
  const bool first = graph_.NumKeyframes() == 0;
  Rejection not_added = graph_.AddKeyframe(input, initial);
  if (not_added) return not_added;
  const PriorFactorConfig& priors = config_.factors.priors;
  if (first && !(priors.enabled && priors.pose)) {
    graph_.graph().SetBlockConstant(graph_.MutableKeyframe(input.t_ns).pose.data(), true);
  }
  return {};
}

BatchReport BatchSmoother::Optimize() {
  BatchReport report;
  if (graph_.NumKeyframes() == 0) {
    report.failure = {RejectionKind::kNoKeyframes, "no keyframes"};
    return report;
  }
  const auto start = std::chrono::steady_clock::now();
  const KeyframeGraph::Snapshot before = graph_.TakeSnapshot();
  SolveSummary summary;
  report.failure = graph_.SolveAndCheck(config_.batch.solver, &summary);
  report.solve_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  report.iterations = summary.iterations;
  report.initial_cost = summary.initial_cost;
  report.final_cost = summary.final_cost;
  report.solver_summary = summary.report;
  report.ok = !report.failure;
  if (!report.ok) graph_.Restore(before);
  return report;
}

}  // namespace perch::backend
