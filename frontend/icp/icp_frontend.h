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
// residual above max_rms_m (or, with the photometric term, its RMS above
// max_intensity_rms gray levels: texture that does not match), or a result farther from the initial
// estimate than max_correction_m / max_correction_deg (the estimate is good to a few cm between
// keyframes, so a larger jump is a wrong local minimum, not a correction).
//
// Loop closures (loop_max_distance_m > 0): flat ground gives the sequential alignments
// height, roll and pitch only, and their errors add up along the flight like the visual
// odometry's. Every keyframe's downsampled cloud is kept with its final estimate once it
// leaves the window (SetFinalPose). CloseLoop then aligns the new keyframe's cloud to the
// archived keyframe whose cloud centroid lies nearest to the new one's (horizontally,
// within loop_max_distance_m, and at least loop_min_age_s older), with that keyframe and
// its loop_target_keyframes - 1 neighbours in time as the target, all placed with their
// final estimates. With intensities (registration.intensity_weight_m > 0) the ground
// texture constrains x, y and yaw as well, so a revisit pins the drift that accumulated
// since. The measurement carries the old keyframe's final pose as T_world_from, at which
// the window holds it. The gates are those of the sequential alignment.
//
// The sequential alignments leave the texture out unless sequential_photometric is set:
// the visual frontend already tracks the same texture between consecutive keyframes, and
// adding it there made the estimate worse. Loop closures need it: without texture they
// tie only height and attitude to the older estimate (docs/mapping.md: In `perch run`).
//
// Memory: the archive holds every keyframe's cloud at registration.voxel_size_m, so it
// grows linearly with the flight (docs/mapping.md: In `perch run`).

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
  double max_intensity_rms = 0.0;  // gray levels, photometric alignments; 0 = no gate
  double max_correction_m = 0.3;
  double max_correction_deg = 3.0;
  double loop_max_distance_m = 0.0;  // loop closures (above); 0 = off
  double loop_min_age_s = 20.0;
  int loop_target_keyframes = 3;
  // With registration.intensity_weight_m > 0, loop closures align texture too; so do the
  // sequential alignments only if this is set (above: why it is off).
  bool sequential_photometric = false;
  mapping::RegistrationConfig registration;

  template <class V>
  void Visit(V& v) {
    v("enabled", enabled);
    v("target_keyframes", target_keyframes);
    v("min_constrained_directions", min_constrained_directions);
    v("max_rms_m", max_rms_m);
    v("max_intensity_rms", max_intensity_rms);
    v("max_correction_m", max_correction_m);
    v("max_correction_deg", max_correction_deg);
    v("loop_max_distance_m", loop_max_distance_m);
    v("loop_min_age_s", loop_min_age_s);
    v("loop_target_keyframes", loop_target_keyframes);
    v("sequential_photometric", sequential_photometric);
    v("registration", registration);
  }
  void Validate() const;
};

// What happened to one keyframe's alignment.
enum class IcpOutcome {
  kAccepted,
  kNoTarget,  // first keyframe, or no earlier keyframe with an estimate (or none near)
  kNotConverged,
  kDegenerate,
  kHighResidual,
  kLargeCorrection,
};
const char* IcpOutcomeName(IcpOutcome outcome);

struct IcpResult {
  IcpOutcome outcome = IcpOutcome::kNoTarget;
  int64_t t_target_ns = 0;  // the keyframe aligned to (when attempted)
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
  // `intensities`: empty, or one gray level per point for the photometric term.
  IcpResult ProcessKeyframe(int64_t t_ns, const mapping::PointCloud& cloud_cam,
                            const std::map<int64_t, core::SE3d>& T_world_body,
                            const mapping::Intensities& intensities = {});
  // Aligns the cloud of keyframe t_ns (processed last) to the archived keyframes near it
  // (loop closures, above), starting from its estimate in `T_world_body`. kNoTarget when
  // loop closures are off or no archived keyframe qualifies.
  IcpResult CloseLoop(int64_t t_ns, const std::map<int64_t, core::SE3d>& T_world_body);
  // The final estimate of a keyframe that left the window: it may now close loops.
  void SetFinalPose(int64_t t_ns, const core::SE3d& T_world_body);
  bool closes_loops() const { return config_.loop_max_distance_m > 0.0; }
  // Forgets a keyframe (e.g. one the backend rejected), so it is never a target.
  void RemoveKeyframe(int64_t t_ns);

 private:
  struct Cloud {
    mapping::PointCloud points_cam;  // downsampled
    mapping::Intensities intensities;
  };
  struct Archived {
    Cloud cloud;
    std::optional<core::SE3d> T_world_body;  // final estimate
    Eigen::Vector3d centroid_world = Eigen::Vector3d::Zero();
  };

  std::optional<Cloud> Target(const std::map<int64_t, core::SE3d>& T_world_body,
                              int64_t* t_target_ns) const;
  // Appends `cloud`, moved by T_target_cloud, to `target`, with its intensities if
  // `photometric` (the target keeps intensities only while every cloud in it has them).
  static void AppendCloud(const Cloud& cloud, const core::SE3d& T_target_cloud, bool photometric,
                          Cloud* target);
  // The archived keyframe nearest to `centroid_world`, or none.
  std::optional<int64_t> LoopCandidate(int64_t t_ns, const Eigen::Vector3d& centroid_world) const;
  // Aligns `cloud` (keyframe t_ns, estimate T_world_bj) to `target` in the camera frame of
  // keyframe t_target_ns at T_world_bi, with their intensities if `photometric`, and gates
  // the result.
  IcpResult AlignTo(const Cloud& target, int64_t t_target_ns, const core::SE3d& T_world_bi,
                    int64_t t_ns, const core::SE3d& T_world_bj, const Cloud& cloud,
                    bool photometric);
  IcpOutcome Gate(const mapping::RegistrationResult& registration, const core::SE3d& guess,
                  IcpResult* result) const;

  IcpConfig config_;
  core::SE3d T_body_cam_;
  std::unique_ptr<mapping::CloudRegistration> registration_;
  // The last target_keyframes keyframes' clouds, downsampled, oldest first.
  std::deque<std::pair<int64_t, Cloud>> recent_;
  std::map<int64_t, Archived> archive_;  // every keyframe's, with loop closures on
};

}  // namespace perch::frontend
