#pragma once
// The per-frame tracker role of a pipeline (DESIGN.md: frontend roles): exactly one per
// pipeline (the visual frontend today), it gives every frame a pose and a tracking status,
// proposes keyframes, and on keyframes emits the landmark observations (core/measurements.h)
// the backend turns into factors. After each backend step the caller returns the refined
// keyframe poses and landmark positions through UpdateFromBackend. Per-keyframe
// measurement producers (ICP, ...) are the other role (frontend/measurement_producer.h).
//
// The header is free of OpenCV and of any sensor library: sensor payloads are
// forward-declared structs that each frontend family defines in its own header (stereo
// images: frontend/visual/stereo_images.h). A tracker throws core::InputError when the
// payload it needs is missing or unusable.
//
// Frames: body is the rig's body frame (EuRoC: the IMU), world the tracker's map frame,
// fixed by the pose of the first frame (identity unless SetInitialPose said otherwise).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/measurements.h"
#include "core/se3.h"

namespace perch::frontend {

struct StereoImages;  // frontend/visual/stereo_images.h

struct FrameInput {
  int64_t t_ns = 0;
  // Body rotation from the previous frame to this one, R_prev_cur (p_prev = R_prev_cur p_cur),
  // integrated from the gyro by the caller; nullopt when there is no IMU.
  std::optional<Eigen::Quaterniond> gyro_rotation_prior;
  // Stereo pair for image frontends; not owned, must outlive the ProcessFrame call.
  const StereoImages* stereo = nullptr;
};

enum class TrackingStatus {
  kInitialized,    // first keyframe of a map made from this frame (start of the run)
  kTracking,       // tracked against the map
  kRelocalized,    // tracking was lost and recovered against a recent keyframe
  kReinitialized,  // tracking was lost and a new map was started at this frame: the pose is
                   // the prediction (last pose + gyro), not a measurement, and landmarks of the
                   // old map are no longer observed, so visual constraints do not bridge it
  kLost,           // nothing usable in this frame (no map could be made either); pose predicted
};

inline const char* TrackingStatusName(TrackingStatus status) {
  switch (status) {
    case TrackingStatus::kInitialized:
      return "initialized";
    case TrackingStatus::kTracking:
      return "tracking";
    case TrackingStatus::kRelocalized:
      return "relocalized";
    case TrackingStatus::kReinitialized:
      return "reinitialized";
    case TrackingStatus::kLost:
      return "lost";
  }
  return "unknown";
}

// What happened in one frame, for monitoring and run reports.
struct FrameCounters {
  int tracked_features = 0;         // features measured in this frame (before outlier rejection)
  int inlier_features = 0;          // features kept after pose refinement
  int new_landmarks = 0;            // landmarks created in this frame (keyframes only)
  int culled_landmarks = 0;         // landmarks dropped as unreliable in this frame
  double alignment_residual = 0.0;  // frontend-specific quality (visual: mean |intensity error|)
  int alignment_iterations = 0;
};

// Wall time of one stage of a frame [ms], named for the run report.
struct StageTime {
  std::string stage;
  double ms = 0.0;
};

struct FrameResult {
  int64_t t_ns = 0;
  core::SE3d T_world_body;
  bool is_keyframe = false;
  std::string keyframe_reason = "none";  // why this frame is a keyframe (tracker-specific)
  TrackingStatus status = TrackingStatus::kTracking;
  // Keyframes only: the observations made at this keyframe (new and old landmarks).
  std::optional<core::KeyframeObservations> observations;
  // Keyframes only: landmarks first observed here; each is announced before (or in the same
  // result as) its first observation.
  std::vector<core::NewLandmark> new_landmarks;
  FrameCounters counters;
  std::vector<StageTime> timings;  // the tracker's stages, in its order
};

// The backend's estimates after an optimization. Keyframes are named by their t_ns (as in
// FrameResult), landmarks by their id; entries the frontend does not know are ignored.
struct BackendUpdate {
  std::map<int64_t, core::SE3d> T_world_body_by_t_ns;
  std::unordered_map<uint64_t, Eigen::Vector3d> p_world_by_landmark_id;
};

class Tracker {
 public:
  virtual ~Tracker() = default;

  // Short name for reports, e.g. "visual".
  virtual std::string name() const = 0;
  // Pose of the first frame in the world frame; call before the first ProcessFrame (e.g.
  // with the gravity-aligned attitude from the IMU).
  virtual void SetInitialPose(const core::SE3d& T_world_body) = 0;
  // Frames must come in strictly increasing t_ns.
  virtual FrameResult ProcessFrame(const FrameInput& input) = 0;
  // Moves the tracker's keyframes and landmarks onto the backend's estimates; the poses of
  // later frames and keyframes (an update may arrive a few frames late, see
  // tools/pipeline.h) follow the correction of the newest updated keyframe, so they do not
  // jump.
  virtual void UpdateFromBackend(const BackendUpdate& update) = 0;
  // The tracker's current pose of each of its keyframes, by t_ns.
  virtual std::map<int64_t, core::SE3d> KeyframePoses() const = 0;
};

}  // namespace perch::frontend
