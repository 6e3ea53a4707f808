#pragma once
// Sliding-window smoother: each keyframe is added with its measurements, the window is
// optimized, and when it holds more than window.size keyframes the oldest is marginalized
// into a prior with the landmarks it anchors (backend/keyframe_graph.h), so memory and
// time per update stay bounded over any flight length.
//
// Marginalization and first-estimate Jacobians (window.first_estimate_jacobians): the
// states the new prior touches get their linearization point frozen at that moment, and
// every factor on them takes its Jacobians there (factors/fej_cost_function.h); the prior
// itself is anchored at the frozen values. The Hessian of the window then keeps the four
// unobservable directions of VIO (x, y, z, yaw) in its null space
// (tests/backend/marginalization_null_space_test.cc).
//
// Health: after each solve the window is checked (usable solver result, finite states,
// |b_g| and |b_a| within the health limits). An unhealthy solve never reaches the outputs:
// the states are restored to their values before the solve and the newest keyframe is
// dropped with everything it brought; UpdateReport says why and HealthCounters count it.
// The next keyframe then has no IMU link (its segment starts at the dropped keyframe)
// and gets velocity and bias priors instead.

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

struct UpdateReport {
  bool accepted = false;
  Rejection rejection;  // why the keyframe was dropped (none when accepted)
  int iterations = 0;   // solver iterations (successful and unsuccessful steps)
  double initial_cost = 0.0;
  double final_cost = 0.0;
  double solve_time_s = 0.0;
  double marginalization_time_s = 0.0;
  // The keyframe that left the window in this update, with its final estimate, and with
  // backend.window.covariance its marginal covariance just before it left (see
  // KeyframeGraph::StateCovariance).
  std::optional<KeyframeState> marginalized;
  std::optional<factors::Matrix9d> marginalized_covariance;
  // The oldest keyframe left in the window right after that, at its estimate then.
  std::optional<KeyframeState> new_oldest;
};

class SlidingWindowSmoother {
 public:
  // Throws core::InputError for unusable camera calibrations.
  SlidingWindowSmoother(const BackendConfig& config, const core::StereoRigCalibration& rig);

  // The first keyframe's state (from backend/initialization.h); its t_ns is ignored. Call
  // before the first AddKeyframe; without it the first keyframe starts at the pose guess
  // (or identity) at rest with zero biases.
  void SetInitialState(const KeyframeState& state) { initial_state_ = state; }

  // `initial` overrides the keyframe's initial value (its t_ns is ignored), e.g. the
  // states of an initialization.
  UpdateReport AddKeyframe(const KeyframeInput& input,
                           const std::optional<KeyframeState>& initial = std::nullopt);

  std::vector<KeyframeState> WindowKeyframes() const { return graph_.Keyframes(); }
  // The newest keyframe; the window must not be empty.
  const KeyframeState& Latest() const { return graph_.Newest(); }
  bool empty() const { return graph_.NumKeyframes() == 0; }
  std::vector<LandmarkState> Landmarks() const { return graph_.Landmarks(); }
  // Marginal covariance of a window keyframe's pose and velocity, tangent [dp, dtheta, dv]
  // (see KeyframeGraph::StateCovariance).
  std::optional<factors::Matrix9d> StateCovariance(int64_t t_ns) {
    return graph_.StateCovariance(t_ns);
  }

  const HealthCounters& counters() const { return graph_.counters(); }
  // The camera-IMU time offset estimate [s] (backend.factors.time_offset).
  double time_offset_s() const { return graph_.time_offset_s(); }
  FactorCounts factor_counts() const { return graph_.graph().Counts(); }
  void SetSourceEnabled(FactorSource source, bool enabled) {
    graph_.SetSourceEnabled(source, enabled);
  }

  // The graph behind the window, for diagnostics and tests.
  KeyframeGraph& graph() { return graph_; }

 private:
  BackendConfig config_;
  KeyframeGraph graph_;
  std::optional<KeyframeState> initial_state_;
};

}  // namespace perch::backend
