#pragma once
// Why the backend refused a keyframe or discarded a solution: a kind to count and branch
// on, and a message with the values, for logs and reports. A default Rejection means none.

#include <string>

namespace perch::backend {

enum class RejectionKind {
  kNone,
  kTimeNotIncreasing,  // a keyframe not after the newest one
  kNoKeyframes,        // nothing to optimize
  kSolverFailed,       // the solver's result is not usable
  kNonFiniteState,     // a keyframe or landmark state became NaN or infinite
  kBiasLimit,          // |b_g| or |b_a| beyond the health limits
  kSpeedLimit,         // |v| beyond the health limit
};

inline const char* RejectionKindName(RejectionKind kind) {
  switch (kind) {
    case RejectionKind::kNone:
      return "none";
    case RejectionKind::kTimeNotIncreasing:
      return "time_not_increasing";
    case RejectionKind::kNoKeyframes:
      return "no_keyframes";
    case RejectionKind::kSolverFailed:
      return "solver_failed";
    case RejectionKind::kNonFiniteState:
      return "non_finite_state";
    case RejectionKind::kBiasLimit:
      return "bias_limit";
    case RejectionKind::kSpeedLimit:
      return "speed_limit";
  }
  return "unknown";
}

struct Rejection {
  RejectionKind kind = RejectionKind::kNone;
  std::string message;  // empty when kind is kNone

  // True when something was rejected.
  explicit operator bool() const { return kind != RejectionKind::kNone; }
};

}  // namespace perch::backend
