#include "tools/pipeline.h"

#include <algorithm>
#include <optional>
#include <string>
#include <utility>

#include "backend/initialization.h"
#include "core/error.h"
#include "core/lie.h"
#include "core/stereo_rectifier.h"
#include "core/stopwatch.h"
#include "core/time.h"
#include "mapping/dense_stereo.h"

namespace perch::tools {
namespace {

using Clock = core::SteadyClock;

using core::MsSince;

// The rig the backend models observations with: the frontend's rectified cameras.
core::StereoRigCalibration RectifiedRig(const core::StereoRigCalibration& rig,
                                        const core::StereoRectifier& rectifier) {
  core::StereoRigCalibration rectified = rig;
  rectified.left = rectifier.rectified_left();
  rectified.right = rectifier.rectified_right();
  return rectified;
}

frontend::BackendUpdate MakeUpdate(const backend::SlidingWindowSmoother& window) {
  frontend::BackendUpdate update;
  for (const backend::KeyframeState& k : window.WindowKeyframes()) {
    update.T_world_body_by_t_ns[k.t_ns] = k.T_world_body();
  }
  for (const backend::LandmarkState& l : window.Landmarks()) {
    update.p_world_by_landmark_id[l.id] = l.position();
  }
  return update;
}

// The tracker's pose of its newest keyframe, which is `t_ns` right after ProcessFrame.
std::optional<core::SE3d> NewestKeyframePose(const frontend::Tracker& tracker, int64_t t_ns) {
  const std::map<int64_t, core::SE3d> keyframes = tracker.KeyframePoses();
  if (keyframes.empty() || keyframes.rbegin()->first != t_ns) return std::nullopt;
  return keyframes.rbegin()->second;
}

}  // namespace

// The window of an IMU pipeline before its visual-inertial start: visual factors only.
backend::BackendConfig VisualStartConfig(backend::BackendConfig config) {
  config.factors.imu.enabled = false;
  config.factors.time_offset.enabled = false;
  return config;
}

Pipeline::Pipeline(const PipelineConfig& config, const core::StereoRigCalibration& rig,
                   std::vector<core::ImuSample> imu)
    : Pipeline(config, rig, std::move(imu), FrontendParts{}) {}

Pipeline::Pipeline(const PipelineConfig& config, const core::StereoRigCalibration& rig,
                   std::vector<core::ImuSample> imu, FrontendParts parts)
    : config_(config),
      rig_(rig),
      imu_(std::move(imu), rig.imu),
      rectifier_(std::make_unique<core::StereoRectifier>(rig)),
      T_body_cam_(rectifier_->rectified_left().T_body_cam),
      jobs_(config.run.backend_lag_frames) {
  // The config's frontends need the rectified camera, so they are built here.
  if (!parts.tracker) parts = MakeFrontends(config_, rig_, T_body_cam_);
  tracker_ = std::move(parts.tracker);
  producers_ = std::move(parts.producers);
  bool dense_cloud = config_.run.build_map;
  for (const auto& producer : producers_) {
    dense_cloud = dense_cloud || producer->needs_dense_cloud();
    producer_logs_.push_back({producer->name(), producer->log_header(), {}});
  }
  if (dense_cloud) {
    dense_stereo_ = std::make_unique<mapping::DenseStereo>(
        config_.mapping.dense_stereo,
        mapping::RectifiedStereoCamera{rectifier_->fx(), rectifier_->fy(), rectifier_->cx(),
                                       rectifier_->cy(), rectifier_->baseline_m()});
  }
  if (config_.uses_imu() && imu_.samples().size() < 2) {
    throw core::DegenerateInputError(
        "the pipeline uses the IMU (backend.factors.imu.enabled or run.gyro_rotation_prior) "
        "but the flight has " +
        std::to_string(imu_.samples().size()) + " IMU samples");
  }
  const bool inertial = config_.backend.factors.imu.enabled;
  window_ = std::make_unique<backend::SlidingWindowSmoother>(
      inertial ? VisualStartConfig(config_.backend) : config_.backend,
      RectifiedRig(rig, *rectifier_));
  initialization_.done = !inertial;
  if (config_.backend.factors.time_offset.enabled) {
    imu_.SetTimeOffset(core::SecondsToNs(config_.backend.factors.time_offset.initial_s));
  }
}

Pipeline::~Pipeline() = default;

core::StereoRigCalibration Pipeline::backend_rig() const { return RectifiedRig(rig_, *rectifier_); }

void Pipeline::TryInitialize(bool keyframe) {
  if (initialization_.done || window_->empty() || jobs_.pending()) return;
  std::vector<backend::AlignmentFrame> keyframes;
  for (const backend::KeyframeState& k : window_->WindowKeyframes()) {
    keyframes.push_back({k.t_ns, k.T_world_body()});
  }
  std::vector<backend::AlignmentFrame> frames;
  for (const core::StampedPose& frame : frames_) {
    if (frame.t_ns >= keyframes.front().t_ns) frames.push_back({frame.t_ns, frame.T_world_body});
  }
  backend::InertialStart start;
  try {
    start = backend::InitializeInertial(keyframes, frames, imu_.samples(), imu_.calibration(),
                                        config_.backend.initialization,
                                        config_.backend.factors.imu.preintegration);
  } catch (const core::DegenerateInputError& e) {
    start.reason = e.what();
  }
  if (start.ok) {
    StartInertial(start);
    return;
  }
  if (!keyframe) return;
  ++initialization_.failed_attempts;
  constexpr size_t kMaxLoggedFailures = 20;
  if (initialization_.failures.size() < kMaxLoggedFailures) {
    initialization_.failures.push_back(std::to_string(frames.back().t_ns) + ": " + start.reason);
  }
}

void Pipeline::StartInertial(const backend::InertialStart& start) {
  const core::SE3d T_world_visual(start.q_world_visual, Eigen::Vector3d::Zero());
  const Eigen::Matrix3d R_world_visual = start.q_world_visual.toRotationMatrix();
  // The keyframes' new landmarks seed the new window, at the visual window's estimates
  // where it has them; landmarks it re-declared join their new anchor's input.
  std::map<uint64_t, backend::LandmarkState> refined;
  for (const backend::LandmarkState& landmark : window_->Landmarks())
    refined[landmark.id] = landmark;
  for (auto& [t_ns, input] : visual_inputs_) {
    for (core::NewLandmark& landmark : input.new_landmarks) {
      const auto it = refined.find(landmark.id);
      if (it != refined.end() && it->second.anchor_t_ns == t_ns) {
        landmark.p_world_initial = it->second.position();
        refined.erase(it);
      }
    }
  }
  for (const auto& [id, landmark] : refined) {
    const auto input = visual_inputs_.find(landmark.anchor_t_ns);
    if (input == visual_inputs_.end()) continue;
    input->second.new_landmarks.push_back({id, landmark.position(), Eigen::Matrix3d::Identity()});
  }
  auto inertial = std::make_unique<backend::SlidingWindowSmoother>(config_.backend,
                                                                   RectifiedRig(rig_, *rectifier_));
  for (const backend::KeyframeState& state : start.states) {
    backend::KeyframeInput input = visual_inputs_.at(state.t_ns);
    for (core::NewLandmark& landmark : input.new_landmarks) {
      landmark.p_world_initial = T_world_visual * landmark.p_world_initial;
      landmark.covariance = R_world_visual * landmark.covariance * R_world_visual.transpose();
    }
    input.T_world_body_guess = state.T_world_body();
    for (core::RelativePoseMeasurement& relative : input.relative_poses) {
      if (relative.T_world_from) relative.T_world_from = T_world_visual * *relative.T_world_from;
    }
    const backend::UpdateReport report = inertial->AddKeyframe(input, state);
    RecordMarginalized(report);
  }
  visual_start_health_ = window_->counters();
  window_ = std::move(inertial);
  visual_inputs_.clear();

  // Everything delivered so far moves into the world frame.
  for (core::StampedPose& frame : frames_) frame.T_world_body = T_world_visual * frame.T_world_body;
  for (auto& [t_ns, estimate] : estimates_) {
    estimate.SetPose(T_world_visual * estimate.T_world_body());
    for (const auto& producer : producers_) producer->KeyframeFinal(t_ns, estimate.T_world_body());
  }
  for (auto& [t_ns, anchor] : anchors_) anchor.T_world_body = T_world_visual * anchor.T_world_body;
  // The visual window has no velocities: only the pose block turns.
  Eigen::Matrix<double, 6, 6> rotate = Eigen::Matrix<double, 6, 6>::Zero();
  rotate.topLeftCorner<3, 3>() = rotate.bottomRightCorner<3, 3>() = R_world_visual;
  for (auto& [t_ns, covariance] : covariances_) {
    covariance.topLeftCorner<6, 6>() =
        rotate * covariance.topLeftCorner<6, 6>() * rotate.transpose();
  }
  for (backend::KeyframeInput& input : accepted_inputs_) {
    if (input.T_world_body_guess)
      input.T_world_body_guess = T_world_visual * *input.T_world_body_guess;
    for (core::NewLandmark& landmark : input.new_landmarks) {
      landmark.p_world_initial = T_world_visual * landmark.p_world_initial;
      landmark.covariance = R_world_visual * landmark.covariance * R_world_visual.transpose();
    }
  }
  frontend::BackendUpdate update = MakeUpdate(*window_);
  for (const auto& [t_ns, T_world_body] : tracker_->KeyframePoses()) {
    update.T_world_body_by_t_ns.emplace(t_ns, T_world_visual * T_world_body);
  }
  tracker_->UpdateFromBackend(update);
  newest_state_ = window_->Latest();

  initialization_.done = true;
  initialization_.mode = start.mode;
  initialization_.t_ns = frames_.back().t_ns;
  initialization_.keyframes = static_cast<int64_t>(start.states.size());
  initialization_.state = start.states.back();
  initialization_.first_keyframe_t_ns = start.states.front().t_ns;
  initialization_.tilt_deg =
      core::AngleBetween(start.q_world_visual, Eigen::Quaterniond::Identity()) * 180.0 / M_PI;
}

std::optional<factors::ImuPreintegration> Pipeline::Preintegrate(
    int64_t t0_ns, int64_t t1_ns, const backend::KeyframeState& state) const {
  std::optional<core::ImuSegment> segment = imu_.CutCameraInterval(t0_ns, t1_ns);
  if (!segment) return std::nullopt;
  try {  // the segment may still be unusable (non-finite samples)
    return factors::ImuPreintegration(std::move(*segment), imu_.calibration(),
                                      config_.backend.factors.imu.preintegration,
                                      state.gyro_bias_vector(), state.accel_bias_vector());
  } catch (const core::DegenerateInputError&) {
    return std::nullopt;
  }
}

void Pipeline::ProcessFrame(int64_t t_ns, const frontend::StereoImages& images) {
  const frontend::StereoImages rectified = Rectify(images);
  if (jobs_.Tick()) JoinKeyframeJob();
  double tracker_ms = 0.0;
  const frontend::FrameResult result = Track(t_ns, rectified, &tracker_ms);
  RecordFrame(result, tracker_ms);
  if (result.is_keyframe && result.observations) AddKeyframe(result, rectified);
  TryInitialize(false);
}

frontend::StereoImages Pipeline::Rectify(const frontend::StereoImages& images) {
  frontend::StereoImages rectified;
  rectified.rectified = true;
  if (images.rectified) {
    rectified.left = images.left;
    rectified.right = images.right;
    return rectified;
  }
  const Clock::time_point start = Clock::now();
  rectifier_->Rectify(images.left, images.right, &rectified.left, &rectified.right);
  timings_.Add("rectification", MsSince(start));
  return rectified;
}

frontend::FrameResult Pipeline::Track(int64_t t_ns, const frontend::StereoImages& rectified,
                                      double* tracker_ms) {
  frontend::FrameInput input;
  input.t_ns = t_ns;
  input.stereo = &rectified;
  if (config_.run.gyro_rotation_prior && last_frame_t_ns_) {
    input.gyro_rotation_prior = imu_.GyroRotation(
        *last_frame_t_ns_, t_ns,
        newest_state_ ? newest_state_->gyro_bias_vector() : Eigen::Vector3d::Zero());
    if (!input.gyro_rotation_prior) ++counters_.frames_without_gyro_prior;
  }
  const Clock::time_point start = Clock::now();
  frontend::FrameResult result = tracker_->ProcessFrame(input);
  *tracker_ms = MsSince(start);
  timings_.Add("frontend", *tracker_ms);
  for (const frontend::StageTime& stage : result.timings) {
    timings_.Add("frontend: " + stage.stage, stage.ms);
  }
  last_frame_t_ns_ = t_ns;
  return result;
}

void Pipeline::RecordFrame(const frontend::FrameResult& result, double tracker_ms) {
  ++counters_.frames;
  ++counters_.tracking_status[frontend::TrackingStatusName(result.status)];
  std::string pose_source = "visual";
  if (result.status == frontend::TrackingStatus::kLost ||
      result.status == frontend::TrackingStatus::kReinitialized) {
    ++counters_.frames_without_visual_pose;
    pose_source = "none";
    if (const std::optional<core::SE3d> pose = DeadReckon(result.t_ns)) {
      ++counters_.frames_dead_reckoned;
      dead_reckoned_frames_.push_back({result.t_ns, *pose});
      pose_source = "imu";
    }
  } else {
    frames_.push_back({result.t_ns, result.T_world_body});
  }
  frame_log_.push_back({result.t_ns, frontend::TrackingStatusName(result.status), pose_source,
                        result.keyframe_reason, result.counters, tracker_ms});
}

void Pipeline::AddKeyframe(const frontend::FrameResult& result,
                           const frontend::StereoImages& rectified) {
  // The window takes keyframes in order. A job still pending (this keyframe came within
  // backend_lag_frames of the last) moves the frontend's map when it is applied, so the
  // keyframe's guess and new landmarks move with it, as the frontend's copies did.
  const std::optional<core::SE3d> before = NewestKeyframePose(*tracker_, result.t_ns);
  JoinKeyframeJob();
  const std::optional<core::SE3d> after = NewestKeyframePose(*tracker_, result.t_ns);
  const core::SE3d correction =
      before && after ? *after * before->inverse() : core::SE3d();  // identity
  ++counters_.keyframes;
  ++counters_.keyframe_reasons[frame_log_.back().keyframe_reason];
  backend::KeyframeInput input;
  input.t_ns = result.t_ns;
  input.observations = *result.observations;
  input.new_landmarks = result.new_landmarks;
  const Eigen::Matrix3d R = correction.rotationMatrix();
  for (core::NewLandmark& landmark : input.new_landmarks) {
    landmark.p_world_initial = correction * landmark.p_world_initial;
    landmark.covariance = R * landmark.covariance * R.transpose();
  }
  input.T_world_body_guess = correction * result.T_world_body;
  if (config_.backend.factors.imu.enabled && last_keyframe_t_ns_) {
    input.imu = imu_.CutCameraInterval(*last_keyframe_t_ns_, result.t_ns);
    if (input.imu) {
      input.imu_time_offset_ns = imu_.time_offset_ns();
    } else {
      ++counters_.keyframes_without_imu_segment;
    }
  }
  // A lagged job owns its images: the caller may reuse the buffers of pre-rectified input.
  frontend::StereoImages own;
  own.rectified = true;
  own.left = jobs_.lagged() ? rectified.left.clone() : rectified.left;
  own.right = jobs_.lagged() ? rectified.right.clone() : rectified.right;
  jobs_.Start([this, input = std::move(input), own = std::move(own)]() mutable {
    return RunKeyframeJob(std::move(input), std::move(own));
  });
  if (!jobs_.lagged()) JoinKeyframeJob();
}

Pipeline::KeyframeJob Pipeline::RunKeyframeJob(backend::KeyframeInput input,
                                               frontend::StereoImages rectified) {
  KeyframeJob job;
  job.input = std::move(input);
  if (dense_stereo_) {
    const Clock::time_point stereo_start = Clock::now();
    mapping::DenseStereoResult stereo = dense_stereo_->Compute(rectified.left, rectified.right);
    job.cloud_cam = std::move(stereo.cloud_rect0);
    job.intensity_cam = std::move(stereo.intensity_rect0);
    job.gated_cam = std::move(stereo.gated_rect0);
    job.gated_points = stereo.num_points_gated;
    job.timings.emplace_back("dense stereo", MsSince(stereo_start));
  }
  if (!producers_.empty()) ProduceMeasurements(&job);
  const Clock::time_point start = Clock::now();
  job.report = window_->AddKeyframe(job.input);
  job.timings.emplace_back("backend: window update", 1e3 * job.report.solve_time_s);
  if (job.report.marginalized) {
    job.timings.emplace_back("backend: marginalization", 1e3 * job.report.marginalization_time_s);
  }
  if (job.report.accepted) job.update = MakeUpdate(*window_);
  for (const auto& producer : producers_) {
    if (!job.report.accepted) producer->KeyframeRejected(job.input.t_ns);
    if (job.report.marginalized) {
      producer->KeyframeFinal(job.report.marginalized->t_ns,
                              job.report.marginalized->T_world_body());
    }
  }
  if (!window_->empty()) job.newest = window_->Latest();
  job.time_offset_s = window_->time_offset_s();
  job.timings.emplace_back("backend", MsSince(start));
  return job;
}

void Pipeline::ProduceMeasurements(KeyframeJob* job) {
  std::map<int64_t, core::SE3d> T_world_body;
  for (const backend::KeyframeState& k : window_->WindowKeyframes()) {
    T_world_body[k.t_ns] = k.T_world_body();
  }
  backend::KeyframeInput& input = job->input;
  T_world_body[input.t_ns] = *input.T_world_body_guess;
  frontend::KeyframeData data;
  data.t_ns = input.t_ns;
  data.T_world_body = &T_world_body;
  if (dense_stereo_) {
    data.cloud_cam = &job->cloud_cam;
    data.intensity_cam = &job->intensity_cam;
  }
  for (const auto& producer : producers_) {
    frontend::ProducedMeasurements produced = producer->Produce(data);
    for (const frontend::StageTime& stage : produced.timings) {
      job->timings.emplace_back(
          stage.stage.empty() ? producer->name() : producer->name() + ": " + stage.stage, stage.ms);
    }
    for (core::RelativePoseMeasurement& relative : produced.relative_poses) {
      input.relative_poses.push_back(std::move(relative));
    }
    produced.relative_poses.clear();
    job->produced.push_back(std::move(produced));
  }
}

void Pipeline::ApplyKeyframeJob(KeyframeJob job) {
  for (const auto& [stage, ms] : job.timings) timings_.Add(stage, ms);
  if (job.gated_points >= 0) {
    ++counters_.residual_gate_keyframes;
    counters_.residual_gate_points += job.gated_points;
  }
  for (size_t i = 0; i < job.produced.size(); ++i) {
    ProducerLog& log = producer_logs_[i];
    for (const std::string& outcome : job.produced[i].outcomes) {
      ++counters_.producer_outcomes[log.name][outcome];
    }
    for (std::string& row : job.produced[i].log_rows) log.rows.push_back(std::move(row));
  }
  if (job.report.marginalized) {
    RecordMarginalized(job.report);
    visual_inputs_.erase(job.report.marginalized->t_ns);
  }
  if (job.newest) newest_state_ = job.newest;
  if (config_.backend.factors.time_offset.enabled && initialization_.done) {
    imu_.SetTimeOffset(core::SecondsToNs(job.time_offset_s));
  }
  if (!job.report.accepted) {
    counters_.backend_rejections.push_back(std::to_string(job.input.t_ns) + ": " +
                                           job.report.rejection.message);
    return;
  }
  last_keyframe_t_ns_ = job.input.t_ns;
  if (config_.run.build_map) {
    clouds_[job.input.t_ns] = {std::move(job.cloud_cam), std::move(job.gated_cam)};
  }
  tracker_->UpdateFromBackend(job.update);
  if (!initialization_.done) visual_inputs_[job.input.t_ns] = job.input;
  if (config_.backend.batch.enabled || config_.run.record_measurements) {
    accepted_inputs_.push_back(std::move(job.input));
  }
  TryInitialize(true);
}

void Pipeline::JoinKeyframeJob() {
  const Clock::time_point start = Clock::now();
  std::optional<KeyframeJob> job = jobs_.Join();
  if (!job) return;
  if (jobs_.lagged()) timings_.Add("wait for keyframe job", MsSince(start));
  ApplyKeyframeJob(std::move(*job));
}

std::optional<core::SE3d> Pipeline::DeadReckon(int64_t t_ns) const {
  if (!config_.backend.factors.imu.enabled || !initialization_.done || !newest_state_ ||
      t_ns <= newest_state_->t_ns) {
    return std::nullopt;
  }
  const backend::KeyframeState& state = *newest_state_;
  const auto preintegration = Preintegrate(state.t_ns, t_ns, state);
  if (!preintegration) return std::nullopt;
  return preintegration
      ->Predict({state.T_world_body(), state.v_world()}, state.gyro_bias_vector(),
                state.accel_bias_vector())
      .T_world_body;
}

void Pipeline::DeadReckonBackwards() {
  if (!config_.backend.factors.imu.enabled || !initialization_.done) return;
  const auto first = estimates_.lower_bound(initialization_.first_keyframe_t_ns);
  for (FrameLog& frame : frame_log_) {
    if (frame.pose_source != "none") continue;
    const auto after = estimates_.lower_bound(std::max(frame.t_ns, first->first));
    if (after == estimates_.end()) continue;
    const backend::KeyframeState& state = after->second;
    const auto preintegration = Preintegrate(frame.t_ns, state.t_ns, state);
    if (!preintegration) continue;  // the IMU does not cover it: the frame keeps no pose
    const factors::BodyState start =
        preintegration->PredictStart({state.T_world_body(), state.v_world()},
                                     state.gyro_bias_vector(), state.accel_bias_vector());
    dead_reckoned_frames_.push_back({frame.t_ns, start.T_world_body});
    frame.pose_source = "imu";
    ++counters_.frames_dead_reckoned;
  }
  std::sort(dead_reckoned_frames_.begin(), dead_reckoned_frames_.end(),
            [](const core::StampedPose& a, const core::StampedPose& b) { return a.t_ns < b.t_ns; });
}

void Pipeline::RecordEstimate(const backend::KeyframeState& state,
                              const std::optional<factors::Matrix9d>& covariance) {
  estimates_[state.t_ns] = state;
  if (covariance) covariances_[state.t_ns] = *covariance;
}

void Pipeline::RecordMarginalized(const backend::UpdateReport& report) {
  if (!report.marginalized) return;
  RecordEstimate(*report.marginalized, report.marginalized_covariance);
  if (report.new_oldest) {
    anchors_[report.marginalized->t_ns] = {report.new_oldest->t_ns,
                                           report.new_oldest->T_world_body()};
  }
}

void Pipeline::LevelPastKeyframes() {
  const auto gauge = estimates_.lower_bound(initialization_.first_keyframe_t_ns);
  if (gauge == estimates_.end()) return;
  window_estimates_ = estimates_;
  std::map<int64_t, core::SE3d> poses;
  for (const auto& [t_ns, state] : estimates_) poses[t_ns] = state.T_world_body();
  const std::map<int64_t, core::SE3d> leveling =
      LevelingCorrections(poses, anchors_, gauge->second.T_world_body().translation());
  for (auto& [t_ns, state] : estimates_) {
    const core::SE3d& correction = leveling.at(t_ns);
    state.SetPose(correction * state.T_world_body());
    state.SetVelocity(correction.quaternion() * state.v_world());
  }
}

void Pipeline::Finish() {
  JoinKeyframeJob();
  for (const backend::KeyframeState& k : window_->WindowKeyframes()) {
    RecordEstimate(
        k, config_.backend.window.covariance ? window_->StateCovariance(k.t_ns) : std::nullopt);
  }
  if (config_.backend.factors.time_offset.enabled && initialization_.done) {
    imu_.SetTimeOffset(core::SecondsToNs(window_->time_offset_s()));
  }
  if (config_.run.level_past_keyframes && initialization_.done) LevelPastKeyframes();
  if (config_.run.record_measurements) batch_seeds_ = estimates_;
  if (config_.backend.batch.enabled) RunBatch();
  DeadReckonBackwards();
  // Outputs in the IMU's clock (the header comment).
  keyframes_.clear();
  for (const auto& [t_ns, state] : estimates_) {
    keyframes_.push_back({t_ns - imu_.time_offset_ns(), state.T_world_body()});
  }
  for (core::Trajectory* trajectory : {&frames_, &dead_reckoned_frames_}) {
    for (core::StampedPose& pose : *trajectory) pose.t_ns -= imu_.time_offset_ns();
  }
  if (config_.run.build_map) {
    std::map<int64_t, core::SE3d> T_world_cam;
    for (const auto& [t_ns, state] : estimates_)
      T_world_cam[t_ns] = state.T_world_body() * T_body_cam_;
    map_ = FuseKeyframeClouds(clouds_, T_world_cam, config_.mapping, config_.landing, &timings_);
  }
}

void Pipeline::RunBatch() {
  const Clock::time_point start = Clock::now();
  backend::BatchSmoother batch(config_.backend, RectifiedRig(rig_, *rectifier_));
  for (const backend::KeyframeInput& input : accepted_inputs_) {
    const auto estimate = estimates_.find(input.t_ns);
    batch.AddKeyframe(input, estimate == estimates_.end()
                                 ? std::nullopt
                                 : std::optional<backend::KeyframeState>(estimate->second));
  }
  batch_report_ = batch.Optimize();
  timings_.Add("batch smoothing", MsSince(start));
  if (!batch_report_->ok) return;  // keep the window's estimates
  if (config_.backend.factors.time_offset.enabled) {
    imu_.SetTimeOffset(core::SecondsToNs(batch.time_offset_s()));
  }

  // Move each frame by the correction of the keyframe before it.
  std::map<int64_t, core::SE3d> correction;
  for (const backend::KeyframeState& k : batch.Keyframes()) {
    const auto window_estimate = estimates_.find(k.t_ns);
    if (window_estimate == estimates_.end()) continue;
    correction[k.t_ns] = k.T_world_body() * window_estimate->second.T_world_body().inverse();
    estimates_[k.t_ns] = k;
  }
  if (correction.empty()) return;
  for (core::StampedPose& frame : frames_) {
    auto after = correction.upper_bound(frame.t_ns);
    const auto& delta = after == correction.begin() ? after->second : std::prev(after)->second;
    frame.T_world_body = delta * frame.T_world_body;
  }
}

}  // namespace perch::tools
