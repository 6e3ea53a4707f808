#pragma once
// ICP frontend: turns dense stereo clouds of keyframes into relative-pose measurements.
//
// For each new keyframe j the caller passes its dense cloud (rectified left camera frame,
// mapping::DenseStereo) and the current pose estimates; the frontend aligns the cloud to
// a target made of the clouds of the last target_keyframes earlier keyframes, expressed
// in the newest of them, i, with those estimates (a local map; 1 = just keyframe i).
// The alignment starts from the estimates, T_ci_cj = (T_world_bi T_body_cam)^-1
// (T_world_bj T_body_cam), and its result becomes the measurement
//   T_bi_bj = T_body_cam * T_ci_cj * T_body_cam^-1,
// with the registration's information restricted to the well-constrained directions
// (mapping/degeneracy.h) and moved from the camera to the body tangent with the adjoint
// of T_body_cam (a right perturbation Exp(d_c) of T_ci_cj is Exp(Ad(T_body_cam) d_c) of
// T_bi_bj).
//
// Gating (the measurement is dropped, with the reason counted): registration not
// converged, fewer than min_constrained_directions well-constrained directions, RMS
// residual above max_rms_m, or a result farther from the initial estimate than
// max_correction_m / max_correction_deg (the estimate is good to a few cm between
// keyframes, so a larger jump is a wrong local minimum, not a correction).

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "core/config.h"
#include "core/measurements.h"
#include "core/se3.h"
#include "mapping/point_cloud.h"
#include "mapping/registration.h"

namespace perch::frontend {

struct IcpConfig {
  bool enabled = false;
  int target_keyframes = 1;  // earlier keyframes whose clouds form the target
  int min_constrained_directions = 3;
  double max_rms_m = 0.1;
  double max_correction_m = 0.3;
  double max_correction_deg = 3.0;
  mapping::RegistrationConfig registration;

  template <class V>
  void Visit(V& v) {
    v("enabled", enabled);
    v("target_keyframes", target_keyframes);
    v("min_constrained_directions", min_constrained_directions);
    v("max_rms_m", max_rms_m);
    v("max_correction_m", max_correction_m);
    v("max_correction_deg", max_correction_deg);
    v("registration", registration);
  }
  void Validate() const;
};

// What happened to one keyframe's alignment.
enum class IcpOutcome {
  kAccepted,
  kNoTarget,  // first keyframe, or no earlier keyframe with an estimate
  kNotConverged,
  kDegenerate,
  kHighResidual,
  kLargeCorrection,
};
const char* IcpOutcomeName(IcpOutcome outcome);

struct IcpResult {
  IcpOutcome outcome = IcpOutcome::kNoTarget;
  std::optional<core::RelativePoseMeasurement> measurement;  // when accepted
  mapping::RegistrationResult registration;                  // when attempted
  double correction_m = 0.0;  // result vs initial estimate (when converged)
  double correction_deg = 0.0;
};

class IcpFrontend {
 public:
  // `config` must be Validate()d; T_body_cam is the frame of the clouds.
  IcpFrontend(const IcpConfig& config, const core::SE3d& T_body_cam);
  ~IcpFrontend();

  // Aligns keyframe t_ns's cloud to the earlier keyframes' clouds and keeps it as a target
  // for later keyframes. `T_world_body` holds the current estimates: t_ns's initial one
  // and the earlier keyframes' (those without an estimate are left out of the target).
  IcpResult ProcessKeyframe(int64_t t_ns, mapping::PointCloud cloud_cam,
                            const std::map<int64_t, core::SE3d>& T_world_body);
  // Forgets a keyframe (e.g. one the backend rejected), so it is never a target.
  void RemoveKeyframe(int64_t t_ns);

 private:
  std::optional<mapping::PointCloud> Target(const std::map<int64_t, core::SE3d>& T_world_body,
                                            int64_t* t_target_ns) const;
  IcpOutcome Gate(const mapping::RegistrationResult& registration, const core::SE3d& guess,
                  IcpResult* result) const;

  IcpConfig config_;
  core::SE3d T_body_cam_;
  std::unique_ptr<mapping::CloudRegistration> registration_;
  // The last target_keyframes keyframes' clouds, downsampled, oldest first.
  std::deque<std::pair<int64_t, mapping::PointCloud>> recent_;
};

}  // namespace perch::frontend
