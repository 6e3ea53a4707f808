#pragma once
// The online estimator of `perch run`: the visual frontend tracks every frame, and each
// keyframe's measurements (observations, new landmarks, the IMU segment since the last
// keyframe) go to the sliding-window smoother, whose refined poses and landmarks go back
// to the frontend. Finish() optionally re-optimizes all keyframes with the batch smoother.
//
// Frames: the world frame is the backend's, z up. With the IMU factors on, the window
// starts from a static initialization (backend/initialization.h) over the first
// static_start.window_s seconds of IMU: the samples just before the first frame when the
// IMU covers them, else the first samples of the flight (the replay is offline, so it may
// read ahead; a body that is still over that time has the same attitude at the first
// frame). Visual-only pipelines start at the identity.
//
// Trajectories: `frames` holds the frontend's pose of every frame as it was delivered
// online; `keyframes` the smoother's final estimate of every keyframe (the window's at
// marginalization, or the batch solution). With batch smoothing, frame poses are moved by
// the correction of the keyframe before them (batch estimate times window estimate^-1).
//
// The backend models observations with the rectified cameras (the frontend measures in
// rectified images; frontend/visual/visual_frontend.h).

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "backend/batch_smoother.h"
#include "backend/sliding_window_smoother.h"
#include "core/calibration.h"
#include "core/sensor_types.h"
#include "core/trajectory.h"
#include "frontend/visual/stereo_images.h"
#include "frontend/visual/visual_frontend.h"
#include "tools/pipeline_config.h"
#include "tools/stage_timings.h"

namespace perch::tools {

struct PipelineCounters {
  int64_t frames = 0;
  int64_t keyframes = 0;                            // chosen by the frontend
  std::map<std::string, int64_t> keyframe_reasons;  // keyframes per KeyframeReason name
  std::map<std::string, int64_t> tracking_status;   // frames per frontend::TrackingStatus name
  int64_t keyframes_without_imu_segment = 0;        // the IMU did not cover the interval
  int64_t frames_without_gyro_prior = 0;            // idem, between frames (gyro prior on)
  std::vector<std::string> backend_rejections;      // "t_ns: reason" of dropped keyframes
};

// One line of the run's per-frame log.
struct FrameLog {
  int64_t t_ns = 0;
  std::string status;           // frontend::TrackingStatus name
  std::string keyframe_reason;  // "none" for other frames
  frontend::FrameCounters counters;
  double frontend_ms = 0.0;
};

class Pipeline {
 public:
  // `imu` holds the flight's samples in time order (may be empty for visual-only pipelines).
  // Throws core::DegenerateInputError when the config needs an IMU the flight lacks or the
  // window cannot initialize, core::InputError for unusable calibrations.
  Pipeline(const PipelineConfig& config, const core::StereoRigCalibration& rig,
           std::vector<core::ImuSample> imu, int64_t first_frame_t_ns);

  // Frames in strictly increasing time; raw (unrectified) images.
  void ProcessFrame(int64_t t_ns, const frontend::StereoImages& images);
  // Collects the final keyframe estimates and runs the batch smoother when enabled.
  void Finish();

  const core::Trajectory& frames() const { return frames_; }
  const core::Trajectory& keyframes() const { return keyframes_; }
  const std::vector<FrameLog>& frame_log() const { return frame_log_; }
  const PipelineCounters& counters() const { return counters_; }
  const backend::HealthCounters& window_health() const { return window_.counters(); }
  const std::optional<backend::BatchReport>& batch_report() const { return batch_report_; }
  const StageTimings& timings() const { return timings_; }
  // The static initialization's state (IMU pipelines only).
  const std::optional<backend::KeyframeState>& initial_state() const { return initial_state_; }

 private:
  void Initialize(int64_t first_frame_t_ns);
  std::optional<Eigen::Quaterniond> GyroRotation(int64_t t0_ns, int64_t t1_ns);
  void AddKeyframe(const frontend::FrameResult& result);
  void RecordEstimate(const backend::KeyframeState& state);
  void RunBatch();

  PipelineConfig config_;
  core::StereoRigCalibration rig_;
  std::vector<core::ImuSample> imu_;
  frontend::VisualFrontend frontend_;
  backend::SlidingWindowSmoother window_;
  std::optional<backend::KeyframeState> initial_state_;

  std::optional<int64_t> last_frame_t_ns_;
  std::optional<int64_t> last_keyframe_t_ns_;            // last keyframe the window accepted
  std::vector<backend::KeyframeInput> accepted_inputs_;  // for the batch smoother
  std::map<int64_t, backend::KeyframeState> estimates_;  // final window estimate per keyframe

  core::Trajectory frames_;
  core::Trajectory keyframes_;
  std::vector<FrameLog> frame_log_;
  PipelineCounters counters_;
  std::optional<backend::BatchReport> batch_report_;
  StageTimings timings_;
};

}  // namespace perch::tools
