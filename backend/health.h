#pragma once
// Event counters of the backend: rejected inputs, failed or diverged solves and the
// fallbacks they caused. Reports show them; tests assert them.

#include <cstdint>
#include <map>
#include <string>

namespace perch::backend {

struct HealthCounters {
  int64_t keyframes_added = 0;
  int64_t keyframes_rejected = 0;  // dropped by the fallback after an unhealthy solve
  // Causes of unhealthy solves (one solve can count in several).
  int64_t failed_solves = 0;         // Ceres reported no usable solution
  int64_t non_finite_states = 0;     // a state became NaN or infinite
  int64_t bias_limit_exceeded = 0;   // |b_g| or |b_a| beyond the health limits
  int64_t speed_limit_exceeded = 0;  // |v| beyond the health limit
  // Rejected inputs (the rest of the keyframe is used).
  int64_t rejected_observations = 0;          // non-finite pixel or sigma, bad camera, duplicate
  int64_t unknown_landmark_observations = 0;  // landmark never declared or already retired
  int64_t rejected_new_landmarks = 0;         // non-finite position or duplicate id
  int64_t rejected_imu_segments = 0;          // unusable samples or times not matching
  // Normal operation.
  int64_t imu_reintegrations = 0;
  int64_t marginalizations = 0;
  int64_t redeclared_landmarks = 0;  // long tracks continued past their anchor's removal
  int64_t marginalization_failed_residuals = 0;  // residuals that did not evaluate, left out
  // Counters of the pose-constraint kinds (backend/pose_constraints.h), by name; each
  // builder declares its own at 0.
  std::map<std::string, int64_t> pose_constraints;

  // Calls visit(name, value) for every counter, for reports: a new counter is listed here
  // only (or declared by its builder).
  template <class Visitor>
  void Visit(Visitor&& visit) const {
    visit("keyframes_added", keyframes_added);
    visit("keyframes_rejected", keyframes_rejected);
    visit("failed_solves", failed_solves);
    visit("non_finite_states", non_finite_states);
    visit("bias_limit_exceeded", bias_limit_exceeded);
    visit("speed_limit_exceeded", speed_limit_exceeded);
    visit("rejected_observations", rejected_observations);
    visit("unknown_landmark_observations", unknown_landmark_observations);
    visit("rejected_new_landmarks", rejected_new_landmarks);
    visit("rejected_imu_segments", rejected_imu_segments);
    visit("imu_reintegrations", imu_reintegrations);
    visit("marginalizations", marginalizations);
    visit("redeclared_landmarks", redeclared_landmarks);
    visit("marginalization_failed_residuals", marginalization_failed_residuals);
    for (const auto& [name, value] : pose_constraints) visit(name.c_str(), value);
  }
};

}  // namespace perch::backend
