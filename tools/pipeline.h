#pragma once
// The online estimator of `perch run`: the tracker (frontend/tracker.h; the visual frontend
// unless a test plugs in another) tracks every frame, and each keyframe's measurements
// (observations, new landmarks, the IMU segment since the last keyframe, and what each
// measurement producer (frontend/measurement_producer.h; ICP) adds) go to the
// sliding-window smoother, whose refined poses and landmarks go back to the tracker.
// Finish() optionally re-optimizes all keyframes with the batch smoother. The tracker and
// the producers come from tools/frontend_factory.h, or are passed in.
//
// Frames: the world frame is the backend's, z up. Visual-only pipelines start at the
// identity. With the IMU factors on, the pipeline starts visual-only (a window without IMU
// factors, in the frontend's visual frame) and initializes from what the data shows
// (backend/initialization.h InitializeInertial): a static start once the frames have stood
// still for static_start.window_s with a still IMU, else a moving start by visual-inertial
// alignment of the window's keyframes once there are moving_start.min_keyframes. It tries
// after every keyframe (and the static test after every frame); failed attempts are
// counted with their reasons. On success the world frame is the visual frame tilted onto
// gravity: the visual window's keyframes and landmarks seed a visual-inertial window with
// the initialization's states, and every pose delivered so far (frames, finished
// keyframes, the frontend's map) is moved into the world frame.
//
// IMU: frontend/imu/imu_frontend.h cuts the keyframes' IMU segments and gives the visual
// frontend its gyro rotation prior (with the window's newest gyro bias).
//
// Time offset (backend.factors.time_offset): IMU segments are cut at the keyframe stamps
// minus the newest estimate of td, and every output is stamped in the IMU's clock, the
// camera stamp minus the final estimate (the batch's, with batch smoothing).
//
// Trajectories: `frames` holds the frontend's pose of every frame as it was delivered
// online; `keyframes` the smoother's final estimate of every keyframe (the window's at
// marginalization, or the batch solution). With batch smoothing, frame poses are moved by
// the correction of the keyframe before them (batch estimate times window estimate^-1).
//
// The backend models observations with the rectified cameras (the frontend measures in
// rectified images; frontend/visual/visual_frontend.h). The pipeline rectifies each pair
// once, for the visual frontend and for dense stereo.
//
// Dense stereo (when the map or a producer needs it) runs on keyframes only. Each producer
// gets the keyframe's cloud and the window's estimates with the tracker's pose of the new
// keyframe, and its measurements go into the same window update as the keyframe's other
// factors (ICP: the keyframe's cloud aligned to the earlier keyframes',
// frontend/icp/icp_producer.h).
// With run.build_map, Finish() fuses the accepted keyframes' clouds with the final
// keyframe poses (tools/map_fusion.h) and evaluates landing on the result.
//
// Threads. With run.backend_lag_frames = L > 0, a keyframe's job (dense stereo, ICP, the
// window update and marginalization) runs on a second thread while the frontend tracks
// the next L frames with its own estimates; the job's result (the window's poses and
// landmarks, the gyro bias of the rotation prior) is applied before frame L + 1, or
// before the next keyframe if that comes first. The main thread waits there if the job
// is not done, so every output depends on L but not on thread timing. A keyframe that
// comes while a job is pending gets that job's correction on its pose guess and new
// landmarks, as the frontend's own copies do. The job alone uses the window, dense stereo
// and the producers; all bookkeeping happens on the main thread (tools/lagged_job.h).
//
// A frame's step: Rectify, join a due job, Track, RecordFrame, AddKeyframe (keyframes),
// TryInitialize.

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "backend/batch_smoother.h"
#include "backend/initialization.h"
#include "backend/sliding_window_smoother.h"
#include "core/calibration.h"
#include "core/sensor_types.h"
#include "core/trajectory.h"
#include "factors/imu_preintegration.h"
#include "frontend/imu/imu_frontend.h"
#include "frontend/measurement_producer.h"
#include "frontend/tracker.h"
#include "frontend/visual/stereo_images.h"
#include "mapping/point_cloud.h"
#include "tools/frontend_factory.h"
#include "tools/keyframe_leveling.h"
#include "tools/lagged_job.h"
#include "tools/map_fusion.h"
#include "tools/pipeline_config.h"
#include "tools/stage_timings.h"

namespace perch::core {
class StereoRectifier;
}
namespace perch::mapping {
class DenseStereo;
}

namespace perch::tools {

struct PipelineCounters {
  int64_t frames = 0;
  int64_t keyframes = 0;                            // chosen by the frontend
  std::map<std::string, int64_t> keyframe_reasons;  // keyframes per KeyframeReason name
  std::map<std::string, int64_t> tracking_status;   // frames per frontend::TrackingStatus name
  int64_t keyframes_without_imu_segment = 0;        // the IMU did not cover the interval
  int64_t frames_without_gyro_prior = 0;            // idem, between frames (gyro prior on)
  int64_t frames_without_visual_pose = 0;       // lost or reinitialized: the pose is a prediction
  int64_t frames_dead_reckoned = 0;             // of those, dead-reckoned with the IMU
  std::vector<std::string> backend_rejections;  // "t_ns: reason" of dropped keyframes
  // Per producer name: its keyframes' outcomes (ICP: frontend::IcpOutcome names, loop
  // closures attempted as "loop_<name>").
  std::map<std::string, std::map<std::string, int64_t>> producer_outcomes;
  // Dense stereo's residual gate (mapping/dense_stereo.h): keyframe pairs it applied to and
  // the points it dropped from them.
  int64_t residual_gate_keyframes = 0;
  int64_t residual_gate_points = 0;
};

// One line of the run's per-frame log.
struct FrameLog {
  int64_t t_ns = 0;
  std::string status;  // frontend::TrackingStatus name
  // "visual" (tracked), "imu" (no visual estimate, dead-reckoned from the window's newest
  // keyframe) or "none" (no visual estimate and no IMU state to dead-reckon from).
  std::string pose_source;
  std::string keyframe_reason;  // "none" for other frames
  frontend::FrameCounters counters;
  double frontend_ms = 0.0;
};

// A producer's log, for the run's <name>.csv (frontend::MeasurementProducer).
struct ProducerLog {
  std::string name;
  std::string header;  // empty: no log
  std::vector<std::string> rows;
};

// The visual-inertial start of an IMU pipeline.
struct InitializationLog {
  bool done = false;
  std::string mode;                 // "static" or "moving" when done
  int64_t t_ns = 0;                 // the frame at which it succeeded
  int64_t first_keyframe_t_ns = 0;  // the oldest keyframe with visual-inertial states
  int64_t keyframes = 0;            // the window's keyframes it used
  int failed_attempts = 0;
  std::vector<std::string> failures;  // "t_ns: reason" of the first failed attempts
  double tilt_deg = 0.0;              // rotation of the visual frame onto gravity
  backend::KeyframeState state;       // the newest keyframe's state from the initialization
};

class Pipeline {
 public:
  // `imu` holds the flight's samples in time order (may be empty for visual-only pipelines).
  // Throws core::DegenerateInputError when the config needs an IMU the flight lacks,
  // core::InputError for unusable calibrations.
  Pipeline(const PipelineConfig& config, const core::StereoRigCalibration& rig,
           std::vector<core::ImuSample> imu);
  // With these frontends instead of the config's (the config's frontend and icp sections
  // are then unused); parts without a tracker stand for the config's frontends.
  Pipeline(const PipelineConfig& config, const core::StereoRigCalibration& rig,
           std::vector<core::ImuSample> imu, FrontendParts parts);
  ~Pipeline();

  // Frames in strictly increasing time; raw (unrectified) images.
  void ProcessFrame(int64_t t_ns, const frontend::StereoImages& images);
  // Collects the final keyframe estimates, runs the batch smoother when enabled, and
  // fuses the map when run.build_map.
  void Finish();

  const PipelineConfig& config() const { return config_; }
  // Frames with a visual estimate; frames without one are in dead_reckoned_frames() when the
  // IMU could bridge them, never here.
  const core::Trajectory& frames() const { return frames_; }
  const core::Trajectory& dead_reckoned_frames() const { return dead_reckoned_frames_; }
  const core::Trajectory& keyframes() const { return keyframes_; }
  // After Finish(): every keyframe's final state (velocity and biases stay at their
  // initial values in visual-only pipelines).
  const std::map<int64_t, backend::KeyframeState>& keyframe_states() const { return estimates_; }
  // With backend.window.covariance: each keyframe's marginal covariance [dp, dtheta, dv] at
  // its final window estimate, by camera stamp (see keyframe_states()).
  const std::map<int64_t, factors::Matrix9d>& keyframe_covariances() const { return covariances_; }
  // The window's estimates as they left it (what the covariances belong to), before
  // run.level_past_keyframes.
  const std::map<int64_t, backend::KeyframeState>& window_keyframe_states() const {
    return window_estimates_.empty() ? estimates_ : window_estimates_;
  }
  // With run.record_measurements or batch smoothing: every keyframe the window accepted,
  // as the batch smoother takes it (in the world frame), and after Finish() the estimates
  // the batch starts from (the window's, leveled), by camera stamp.
  const std::vector<backend::KeyframeInput>& accepted_inputs() const { return accepted_inputs_; }
  const std::map<int64_t, backend::KeyframeState>& batch_seeds() const { return batch_seeds_; }
  // The rig the backend models observations with: the rectified cameras.
  core::StereoRigCalibration backend_rig() const;
  const std::vector<FrameLog>& frame_log() const { return frame_log_; }
  // One per producer, in their order.
  const std::vector<ProducerLog>& producer_logs() const { return producer_logs_; }
  const PipelineCounters& counters() const { return counters_; }
  // The final camera-IMU time offset estimate [ns] the outputs are shifted by (0 without
  // backend.factors.time_offset); valid after Finish().
  int64_t time_offset_ns() const { return imu_.time_offset_ns(); }
  const backend::HealthCounters& window_health() const { return window_->counters(); }
  // The visual-only window's counters before the visual-inertial start (IMU pipelines).
  const std::optional<backend::HealthCounters>& visual_start_health() const {
    return visual_start_health_;
  }
  const std::optional<backend::BatchReport>& batch_report() const { return batch_report_; }
  const StageTimings& timings() const { return timings_; }
  // How the visual-inertial start went (IMU pipelines only).
  const InitializationLog& initialization() const { return initialization_; }
  // Accepted keyframes' dense clouds in the rectified left camera frame (run.build_map).
  const std::map<int64_t, KeyframeCloud>& keyframe_clouds() const { return clouds_; }
  // The camera frame of the clouds.
  const core::SE3d& T_body_cam() const { return T_body_cam_; }
  // The rectified stereo pair the clouds come from.
  const core::StereoRectifier& rectifier() const { return *rectifier_; }
  // After Finish() with run.build_map: the map fused with the final keyframe poses.
  const std::optional<FusedMap>& map() const { return map_; }

 private:
  // Tries the visual-inertial start; `keyframe`: a keyframe was just applied (else only
  // the static test runs, and a failure is not counted).
  void TryInitialize(bool keyframe);
  void StartInertial(const backend::InertialStart& start);
  // The IMU between two camera stamps preintegrated around `state`'s biases; nullopt when
  // the IMU does not cover it.
  std::optional<factors::ImuPreintegration> Preintegrate(int64_t t0_ns, int64_t t1_ns,
                                                         const backend::KeyframeState& state) const;
  // The pair rectified (a shallow copy when it already is).
  frontend::StereoImages Rectify(const frontend::StereoImages& images);
  // The tracker's result for the frame, with the gyro prior since the last frame.
  frontend::FrameResult Track(int64_t t_ns, const frontend::StereoImages& rectified,
                              double* tracker_ms);
  // Counters, the frame's trajectory entry (or dead reckoning) and its log line.
  void RecordFrame(const frontend::FrameResult& result, double tracker_ms);
  void AddKeyframe(const frontend::FrameResult& result, const frontend::StereoImages& rectified);

  // What a keyframe's job produced, for the main thread to apply.
  struct KeyframeJob {
    backend::KeyframeInput input;
    backend::UpdateReport report;
    mapping::PointCloud cloud_cam;
    mapping::Intensities intensity_cam;
    mapping::PointCloud gated_cam;
    int gated_points = -1;                                 // DenseStereoResult::num_points_gated
    std::vector<frontend::ProducedMeasurements> produced;  // one per producer
    frontend::BackendUpdate update;                        // when accepted
    std::optional<backend::KeyframeState> newest;          // the window's newest keyframe after it
    double time_offset_s = 0.0;                            // the window's estimate after it
    std::vector<std::pair<std::string, double>> timings;   // stage, ms
  };
  // Runs on the job thread (or inline with backend_lag_frames 0).
  KeyframeJob RunKeyframeJob(backend::KeyframeInput input, frontend::StereoImages rectified);
  // The producers' measurements of the keyframe go into `job->input`.
  void ProduceMeasurements(KeyframeJob* job);
  void ApplyKeyframeJob(KeyframeJob job);
  void JoinKeyframeJob();
  void RecordEstimate(const backend::KeyframeState& state,
                      const std::optional<factors::Matrix9d>& covariance);
  // A marginalization's keyframe and its covariance (UpdateReport).
  void RecordMarginalized(const backend::UpdateReport& report);
  // run.level_past_keyframes (tools/keyframe_leveling.h).
  void LevelPastKeyframes();
  // The body pose at t_ns predicted with the IMU from the window's newest keyframe, when the
  // visual-inertial window runs and the IMU covers the interval.
  std::optional<core::SE3d> DeadReckon(int64_t t_ns) const;
  // At the end: frames still without a pose (before the visual-inertial start, e.g. a
  // take-off over ground too close to track) dead-reckoned backwards from the first
  // visual-inertial keyframe after them.
  void DeadReckonBackwards();
  void RunBatch();

  PipelineConfig config_;
  core::StereoRigCalibration rig_;
  // The flight's IMU and the newest estimate of the camera-IMU time offset (cuts the IMU
  // segments); after Finish() the final one.
  frontend::ImuFrontend imu_;
  std::unique_ptr<core::StereoRectifier> rectifier_;
  core::SE3d T_body_cam_;  // rectified left camera
  std::unique_ptr<frontend::Tracker> tracker_;
  std::vector<std::unique_ptr<frontend::MeasurementProducer>> producers_;
  std::unique_ptr<mapping::DenseStereo> dense_stereo_;  // when needed
  std::map<int64_t, KeyframeCloud> clouds_;             // run.build_map
  std::optional<FusedMap> map_;
  std::unique_ptr<backend::SlidingWindowSmoother> window_;
  // IMU pipelines before the start: the visual window's inputs (visual frame).
  std::map<int64_t, backend::KeyframeInput> visual_inputs_;
  InitializationLog initialization_;
  std::optional<backend::HealthCounters> visual_start_health_;

  LaggedJob<KeyframeJob> jobs_;  // run.backend_lag_frames
  // The newest window estimate, for the rotation prior's gyro bias and dead reckoning (read
  // without the job).
  std::optional<backend::KeyframeState> newest_state_;

  std::optional<int64_t> last_frame_t_ns_;
  std::optional<int64_t> last_keyframe_t_ns_;              // last keyframe the window accepted
  std::vector<backend::KeyframeInput> accepted_inputs_;    // for the batch smoother, recording
  std::map<int64_t, backend::KeyframeState> batch_seeds_;  // run.record_measurements
  std::map<int64_t, backend::KeyframeState> estimates_;    // final window estimate per keyframe
  std::map<int64_t, factors::Matrix9d> covariances_;       // and its covariance, when asked for
  // The online estimates, when LevelPastKeyframes changed estimates_ (for the NEES).
  std::map<int64_t, backend::KeyframeState> window_estimates_;
  std::map<int64_t, LevelingAnchor> anchors_;  // by marginalized keyframe

  core::Trajectory frames_;
  core::Trajectory dead_reckoned_frames_;
  core::Trajectory keyframes_;
  std::vector<FrameLog> frame_log_;
  std::vector<ProducerLog> producer_logs_;
  PipelineCounters counters_;
  std::optional<backend::BatchReport> batch_report_;
  StageTimings timings_;
};

}  // namespace perch::tools
