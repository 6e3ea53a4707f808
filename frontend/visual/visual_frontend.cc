#include "frontend/visual/visual_frontend.h"

#include <algorithm>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/stopwatch.h"
#include "core/time.h"
#include "frontend/visual/map_maintenance.h"

namespace perch::frontend {
namespace {

using Clock = core::SteadyClock;

using core::MsSince;

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

const VisualFrontendConfig& Validated(const VisualFrontendConfig& config) {
  config.Validate();
  return config;
}

}  // namespace

VisualFrontend::VisualFrontend(const VisualFrontendConfig& config,
                               const core::StereoRigCalibration& rig)
    : VisualFrontend(config, std::make_unique<core::StereoRectifier>(rig), std::nullopt) {}

VisualFrontend::VisualFrontend(const VisualFrontendConfig& config, const StereoCamera& camera)
    : VisualFrontend(config, nullptr, camera) {}

VisualFrontend::VisualFrontend(const VisualFrontendConfig& config,
                               std::unique_ptr<core::StereoRectifier> rectifier,
                               const std::optional<StereoCamera>& camera)
    : config_(Validated(config)),
      rectifier_(std::move(rectifier)),
      camera_(camera ? *camera : StereoCamera::FromRectifier(*rectifier_)),
      tracker_(config_, camera_),
      keyframe_builder_(config_, camera_),
      keyframe_selector_(config_.keyframe),
      relocalizer_(config_, camera_) {}

void VisualFrontend::SetInitialPose(const core::SE3d& T_world_body) {
  T_world_body_initial_ = T_world_body;
}

void VisualFrontend::PrepareImages(const FrameInput& input, cv::Mat* left, cv::Mat* right) {
  const std::string frame = "visual frontend: frame " + std::to_string(input.t_ns) + ": ";
  if (input.stereo == nullptr) throw core::InputError(frame + "no stereo images");
  const StereoImages& images = *input.stereo;
  for (const cv::Mat* image : {&images.left, &images.right}) {
    if (image->type() != CV_8UC1 || image->cols != camera_.width() ||
        image->rows != camera_.height()) {
      throw core::InputError(
          frame + "expected 8-bit grey images of " + std::to_string(camera_.width()) + "x" +
          std::to_string(camera_.height()) + " pixels, got " + std::to_string(image->cols) + "x" +
          std::to_string(image->rows) + " of OpenCV type " + std::to_string(image->type()));
    }
  }
  if (has_last_ && input.t_ns <= last_.t_ns) {
    throw core::InputError(frame + "not after the previous frame " + std::to_string(last_.t_ns));
  }
  if (images.rectified) {
    // The left image lives on in the keyframes and the previous frame; the caller may reuse
    // its buffer for the next frame.
    *left = images.left.clone();
    *right = images.right;
    return;
  }
  if (rectifier_ == nullptr) {
    throw core::InputError(frame +
                           "raw images, but the frontend was built without a rig "
                           "calibration to rectify them");
  }
  const auto start = Clock::now();
  rectifier_->Rectify(images.left, images.right, left, right);
  timings_.rectify_ms = MsSince(start);
}

core::SE3d VisualFrontend::MotionPrior(const FrameInput& input) const {
  core::SE3d prior = config_.tracking.constant_velocity ? last_motion_ : core::SE3d();
  if (input.gyro_rotation_prior) {
    // R_prevcam_curcam = R_cam_body R_prev_cur R_body_cam; the prior is its inverse.
    const Eigen::Quaterniond q_body_cam = camera_.T_body_cam().quaternion();
    const Eigen::Quaterniond q_prev_cur =
        q_body_cam.conjugate() * *input.gyro_rotation_prior * q_body_cam;
    prior.setQuaternion(q_prev_cur.conjugate());
  }
  return prior;
}

FrameResult VisualFrontend::ProcessFrame(const FrameInput& input) {
  const auto start = Clock::now();
  timings_ = VisualFrameTimings{};
  last_keyframe_reason_ = KeyframeReason::kNone;
  cv::Mat left, right;
  PrepareImages(input, &left, &right);
  Frame frame;
  frame.t_ns = input.t_ns;
  auto stage = Clock::now();
  frame.pyramid = BuildPyramid(left, config_.pyramid_levels);
  timings_.pyramid_ms = MsSince(stage);
  FrameResult result;
  result.t_ns = input.t_ns;
  const core::SE3d T_cur_last_prior = MotionPrior(input);
  if (map_.keyframes().empty()) {
    frame.T_world_cam = has_last_ ? last_.T_world_cam * T_cur_last_prior.inverse()
                                  : T_world_body_initial_ * camera_.T_body_cam();
    StartMap(&frame, right,
             has_last_ ? TrackingStatus::kReinitialized : TrackingStatus::kInitialized, &result);
  } else {
    Track(&frame, right, T_cur_last_prior, &result);
  }
  last_motion_ = result.status == TrackingStatus::kTracking
                     ? frame.T_world_cam.inverse() * last_.T_world_cam
                     : core::SE3d();
  last_ = std::move(frame);
  has_last_ = true;
  result.T_world_body = last_.T_world_cam * camera_.T_cam_body();
  timings_.total_ms = MsSince(start);
  result.keyframe_reason = result.is_keyframe ? KeyframeReasonName(last_keyframe_reason_) : "none";
  result.timings = {{"sparse alignment", timings_.sparse_alignment_ms},
                    {"feature alignment", timings_.feature_alignment_ms},
                    {"pose refinement", timings_.pose_refinement_ms}};
  if (result.is_keyframe) result.timings.push_back({"keyframe", timings_.keyframe_ms});
  return result;
}

std::map<int64_t, core::SE3d> VisualFrontend::KeyframePoses() const {
  std::map<int64_t, core::SE3d> poses;
  for (const auto& keyframe : map_.keyframes()) {
    poses[keyframe.t_ns] = keyframe.T_world_cam * camera_.T_cam_body();
  }
  return poses;
}

void VisualFrontend::StartMap(Frame* frame, const cv::Mat& right, TrackingStatus status,
                              FrameResult* result) {
  map_.Clear();
  frame->features.clear();
  result->status = status;
  MakeKeyframe(frame, right, result);
  if (static_cast<int>(result->new_landmarks.size()) >= config_.tracking.min_inliers) return;
  // Too little structure to track: no map, nothing announced, try again next frame.
  map_.Clear();
  frame->features.clear();
  result->status = TrackingStatus::kLost;
  result->is_keyframe = false;
  result->observations.reset();
  result->new_landmarks.clear();
  result->counters.new_landmarks = 0;
}

void VisualFrontend::RecordOutcome(const TrackingOutcome& outcome, FrameResult* result) {
  timings_.sparse_alignment_ms += outcome.sparse_ms;
  timings_.feature_alignment_ms += outcome.feature_ms;
  timings_.pose_refinement_ms += outcome.refine_ms;
  result->counters.tracked_features = outcome.aligned;
  result->counters.inlier_features = outcome.inliers;
  result->counters.alignment_residual = outcome.sparse.mean_abs_residual;
  result->counters.alignment_iterations = outcome.sparse.iterations;
}

bool VisualFrontend::Recover(Frame* frame, TrackingOutcome* outcome) {
  const auto start = Clock::now();
  const RelocalizationResult relocalized = relocalizer_.Relocalize(frame->pyramid, map_);
  bool recovered = false;
  if (relocalized.ok) {
    TrackingOutcome retried =
        tracker_.TrackFromPose(relocalized.T_world_cam, frame->pyramid, &map_);
    if (retried.inliers >= config_.tracking.min_inliers) {
      *outcome = std::move(retried);
      recovered = true;
    }
  }
  timings_.relocalization_ms = MsSince(start);
  return recovered;
}

void VisualFrontend::Track(Frame* frame, const cv::Mat& right, const core::SE3d& T_cur_last_prior,
                           FrameResult* result) {
  TrackingOutcome outcome = tracker_.Track(last_, T_cur_last_prior, frame->pyramid, &map_);
  RecordOutcome(outcome, result);
  result->status = TrackingStatus::kTracking;
  if (outcome.inliers < config_.tracking.min_inliers) {
    if (!Recover(frame, &outcome)) {
      frame->T_world_cam = last_.T_world_cam * T_cur_last_prior.inverse();
      StartMap(frame, right, TrackingStatus::kReinitialized, result);
      return;
    }
    result->status = TrackingStatus::kRelocalized;
    result->counters.inlier_features = outcome.inliers;
  }
  frame->T_world_cam = outcome.T_world_cam;
  frame->features = std::move(outcome.features);
  const auto start = Clock::now();
  UpdateDepthFilters(camera_, config_.depth_filter, *frame, &map_);
  result->counters.culled_landmarks = CullLandmarks(config_.tracking, config_.depth_filter, &map_);
  auto& features = frame->features;
  features.erase(std::remove_if(features.begin(), features.end(),
                                [&](const TrackedFeature& f) {
                                  return map_.FindLandmark(f.landmark_id) == nullptr;
                                }),
                 features.end());
  timings_.map_update_ms = MsSince(start);
  last_keyframe_reason_ = keyframe_selector_.Decide(Criteria(*frame));
  if (last_keyframe_reason_ != KeyframeReason::kNone) MakeKeyframe(frame, right, result);
}

void VisualFrontend::MakeKeyframe(Frame* frame, const cv::Mat& right, FrameResult* result) {
  const auto start = Clock::now();
  const ImagePyramid right_pyramid = BuildPyramid(right, config_.pyramid_levels);
  KeyframeOutput output = keyframe_builder_.Build(*frame, right_pyramid, next_keyframe_id_++,
                                                  &next_landmark_id_, &map_);
  while (static_cast<int>(map_.keyframes().size()) > config_.keyframe.window) {
    map_.RemoveOldestKeyframe();
  }
  // The next frame aligns against everything this keyframe holds.
  frame->features = map_.keyframes().back().features;
  result->is_keyframe = true;
  result->counters.new_landmarks = static_cast<int>(output.new_landmarks.size());
  result->observations = std::move(output.observations);
  result->new_landmarks = std::move(output.new_landmarks);
  timings_.keyframe_ms = MsSince(start);
}

KeyframeCriteria VisualFrontend::Criteria(const Frame& frame) const {
  const Keyframe& keyframe = map_.keyframes().back();
  KeyframeCriteria criteria;
  criteria.seconds_since_keyframe = core::NsToSeconds(frame.t_ns - keyframe.t_ns);
  criteria.tracked_features = static_cast<int>(frame.features.size());
  criteria.keyframe_features = static_cast<int>(keyframe.features.size());
  criteria.translation_m =
      (frame.T_world_cam.translation() - keyframe.T_world_cam.translation()).norm();
  std::map<uint64_t, Eigen::Vector2d> keyframe_uv;
  for (const TrackedFeature& f : keyframe.features) keyframe_uv[f.landmark_id] = f.feature.uv_px;
  const core::SE3d T_cam_world = frame.T_world_cam.inverse();
  const Eigen::Matrix3d R_cur_keyframe = (T_cam_world * keyframe.T_world_cam).rotationMatrix();
  std::vector<double> depths, parallax;
  for (const TrackedFeature& f : frame.features) {
    depths.push_back((T_cam_world * map_.FindLandmark(f.landmark_id)->p_world).z());
    const auto it = keyframe_uv.find(f.landmark_id);
    if (it == keyframe_uv.end()) continue;
    ++criteria.tracked_from_keyframe;
    const Eigen::Vector2d rotated = camera_.Project(R_cur_keyframe * camera_.Bearing(it->second));
    parallax.push_back((f.feature.uv_px - rotated).norm());
  }
  criteria.median_depth_m = Median(depths);
  criteria.median_parallax_px = Median(parallax);
  return criteria;
}

void VisualFrontend::UpdateFromBackend(const BackendUpdate& update) {
  bool moved = false;
  core::SE3d correction;  // of the newest updated keyframe: T_world_new * T_world_old^-1
  for (Keyframe& keyframe : map_.keyframes()) {  // oldest first
    const auto it = update.T_world_body_by_t_ns.find(keyframe.t_ns);
    if (it != update.T_world_body_by_t_ns.end()) {
      const core::SE3d T_world_cam = it->second * camera_.T_body_cam();
      correction = T_world_cam * keyframe.T_world_cam.inverse();
      keyframe.T_world_cam = T_world_cam;
      moved = true;
    } else if (moved && keyframe.t_ns > update.T_world_body_by_t_ns.rbegin()->first) {
      // Taken after the update's keyframes (a late update): tracked against them, so it
      // moves with the newest.
      keyframe.T_world_cam = correction * keyframe.T_world_cam;
    }
  }
  for (auto& [id, landmark] : map_.landmarks()) {
    const auto it = update.p_world_by_landmark_id.find(id);
    // Landmarks the backend did not refine follow their anchor keyframe.
    if (it == update.p_world_by_landmark_id.end() || !map_.SetPosition(it->second, &landmark)) {
      map_.UpdatePosition(&landmark);
    }
  }
  if (moved && has_last_) last_.T_world_cam = correction * last_.T_world_cam;
}

}  // namespace perch::frontend
