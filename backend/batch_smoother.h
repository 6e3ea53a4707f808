#pragma once
// Batch smoother: all keyframes and factors of a flight in one problem, optimized at once
// with a sparse solver (batch.solver: sparse_schur or sparse_normal_cholesky through
// SuiteSparse), for offline smoothing. Same factor types and config as the window, no
// marginalization.
//
// Gauge: the first keyframe carries the pose prior of factors.priors (position, roll and
// pitch, yaw sigmas), as in the window. With that prior switched off the first pose is
// held constant instead, so the problem never has a free gauge.

#include <optional>
#include <string>
#include <vector>

#include "backend/backend_config.h"
#include "backend/keyframe_graph.h"
#include "backend/keyframe_input.h"
#include "backend/rejection.h"
#include "backend/states.h"
#include "core/calibration.h"

namespace perch::backend {

struct BatchReport {
  bool ok = false;
  Rejection failure;   // why the solution was discarded (states are then unchanged)
  int iterations = 0;  // solver iterations (successful and unsuccessful steps)
  double initial_cost = 0.0;
  double final_cost = 0.0;
  double solve_time_s = 0.0;
  std::string solver_summary;  // the solver's report (Ceres': timings per stage)
};

class BatchSmoother {
 public:
  // Throws core::InputError for unusable camera calibrations.
  BatchSmoother(const BackendConfig& config, const core::StereoRigCalibration& rig);

  // Adds a keyframe with its measurements; `initial` seeds its state (e.g. the window's
  // estimate; its t_ns is ignored). Returns why it was not added, or no rejection.
  Rejection AddKeyframe(const KeyframeInput& input,
                        const std::optional<KeyframeState>& initial = std::nullopt);

  // Optimizes everything. An unhealthy result (see SlidingWindowSmoother) is discarded.
  BatchReport Optimize();

  std::vector<KeyframeState> Keyframes() const { return graph_.Keyframes(); }
  std::vector<LandmarkState> Landmarks() const { return graph_.Landmarks(); }
  const HealthCounters& counters() const { return graph_.counters(); }
  double time_offset_s() const { return graph_.time_offset_s(); }
  FactorCounts factor_counts() const { return graph_.graph().Counts(); }
  KeyframeGraph& graph() { return graph_; }

 private:
  BackendConfig config_;
  KeyframeGraph graph_;
};

}  // namespace perch::backend
