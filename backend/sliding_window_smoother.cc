#include "backend/sliding_window_smoother.h"

#include <chrono>

#include "core/stopwatch.h"

namespace perch::backend {
namespace {

using core::SecondsSince;

}  // namespace

SlidingWindowSmoother::SlidingWindowSmoother(const BackendConfig& config,
                                             const core::StereoRigCalibration& rig)
    : config_(config), graph_(config, rig) {}

UpdateReport SlidingWindowSmoother::AddKeyframe(const KeyframeInput& input,
                                                const std::optional<KeyframeState>& initial) {
  UpdateReport report;
  const bool first = graph_.NumKeyframes() == 0;
  Rejection not_added = graph_.AddKeyframe(input, initial ? initial
                                                  : first ? initial_state_
                                                          : std::nullopt);
  if (not_added) {
    ++graph_.counters().keyframes_rejected;
    report.rejection = std::move(not_added);
    return report;
  }

  const auto solve_start = std::chrono::steady_clock::now();
  const KeyframeGraph::Snapshot before = graph_.TakeSnapshot();
  SolveSummary summary;
  Rejection unhealthy = graph_.SolveAndCheck(config_.solver, &summary);
  report.solve_time_s = SecondsSince(solve_start);
  report.iterations = summary.iterations;
  report.initial_cost = summary.initial_cost;
  report.final_cost = summary.final_cost;
  if (unhealthy) {
    graph_.Restore(before);
    graph_.RemoveNewestKeyframe();
    ++graph_.counters().keyframes_rejected;
    report.rejection = std::move(unhealthy);
    return report;
  }
  report.accepted = true;
  graph_.ReintegrateImu();

  if (static_cast<int>(graph_.NumKeyframes()) > config_.window.size) {
    if (config_.window.covariance) {
      report.marginalized_covariance = graph_.StateCovariance(graph_.Oldest().t_ns);
    }
    const auto marginalization_start = std::chrono::steady_clock::now();
    report.marginalized = graph_.RemoveOldestKeyframe(config_.window.marginalization,
                                                      config_.window.first_estimate_jacobians);
    report.marginalization_time_s = SecondsSince(marginalization_start);
    report.new_oldest = graph_.Oldest();
  }
  return report;
}

}  // namespace perch::backend
