#include "frontend/visual/frame_tracker.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/stopwatch.h"

namespace perch::frontend {
namespace {

using core::MsSince;

}  // namespace

FrameTracker::FrameTracker(const VisualFrontendConfig& config, const StereoCamera& camera)
    : config_(config),
      camera_(camera),
      sparse_alignment_(config.sparse_alignment, camera),
      feature_aligner_(config.feature_alignment, camera),
      pose_refiner_(config.pose_refinement, camera),
      grid_cols_((camera.width() + config.detector.grid_cell_px - 1) /
                 config.detector.grid_cell_px),
      grid_rows_((camera.height() + config.detector.grid_cell_px - 1) /
                 config.detector.grid_cell_px) {}

std::vector<Eigen::Vector3d> FrameTracker::AlignmentPoints(const Frame& last,
                                                           const LocalMap& map) const {
  const core::SE3d T_cam_world = last.T_world_cam.inverse();
  std::vector<Eigen::Vector3d> points;
  points.reserve(last.features.size());
  for (const TrackedFeature& tracked : last.features) {
    const Landmark* landmark = map.FindLandmark(tracked.landmark_id);
    if (landmark == nullptr) continue;
    const double distance = (T_cam_world * landmark->p_world).norm();
    points.push_back(camera_.Bearing(tracked.feature.uv_px) * distance);
  }
  // An even stride through the features, which come ordered by grid cell, keeps the
  // points spread over the image.
  const size_t max_points = static_cast<size_t>(config_.sparse_alignment.max_points);
  if (max_points == 0 || points.size() <= max_points) return points;
  std::vector<Eigen::Vector3d> spread(max_points);
  for (size_t k = 0; k < max_points; ++k) spread[k] = points[k * points.size() / max_points];
  return spread;
}

std::vector<std::vector<uint64_t>> FrameTracker::ProjectMap(const core::SE3d& T_cam_world,
                                                            const LocalMap& map) const {
  const double border = 0.5 * config_.feature_alignment.patch_size_px + 2.0;
  const int cell_px = config_.detector.grid_cell_px;
  std::vector<std::vector<uint64_t>> cells(static_cast<size_t>(grid_cols_ * grid_rows_));
  for (const auto& [id, landmark] : map.landmarks()) {
    const Eigen::Vector3d p_cam = T_cam_world * landmark.p_world;
    if (p_cam.z() <= 0.0) continue;
    const Eigen::Vector2d uv = camera_.Project(p_cam);
    if (!camera_.IsInImage(uv, border)) continue;
    cells[static_cast<int>(uv.y()) / cell_px * grid_cols_ + static_cast<int>(uv.x()) / cell_px]
        .push_back(id);
  }
  for (auto& cell : cells) {
    std::stable_sort(cell.begin(), cell.end(), [&](uint64_t a, uint64_t b) {
      return map.FindLandmark(a)->successes > map.FindLandmark(b)->successes;
    });
  }
  return cells;
}

const Keyframe* FrameTracker::ReferenceKeyframe(const Landmark& landmark,
                                                const core::SE3d& T_world_cam,
                                                const LocalMap& map) const {
  const Eigen::Vector3d ray_cur = (landmark.p_world - T_world_cam.translation()).normalized();
  const double min_cos = std::cos(config_.feature_alignment.max_view_angle_deg * M_PI / 180.0);
  const Keyframe* best = nullptr;
  double best_cos = min_cos;
  for (const uint64_t id : landmark.keyframe_ids) {
    const Keyframe* keyframe = map.FindKeyframe(id);
    if (keyframe == nullptr) continue;
    const Eigen::Vector3d ray =
        (landmark.p_world - keyframe->T_world_cam.translation()).normalized();
    const double cos_angle = ray.dot(ray_cur);
    if (cos_angle >= best_cos) {
      best_cos = cos_angle;
      best = keyframe;
    }
  }
  return best;
}

bool FrameTracker::AlignLandmark(const Landmark& landmark, const core::SE3d& T_world_cam,
                                 const ImagePyramid& cur, const LocalMap& map,
                                 AlignedFeature* aligned) const {
  const Keyframe* reference = ReferenceKeyframe(landmark, T_world_cam, map);
  if (reference == nullptr) return false;
  const auto it =
      std::find_if(reference->features.begin(), reference->features.end(),
                   [&](const TrackedFeature& f) { return f.landmark_id == landmark.id; });
  if (it == reference->features.end()) return false;
  const core::SE3d T_ref_world = reference->T_world_cam.inverse();
  const core::SE3d T_cur_ref = T_world_cam.inverse() * reference->T_world_cam;
  const Eigen::Vector2d uv_predicted = camera_.Project(T_world_cam.inverse() * landmark.p_world);
  return feature_aligner_.Align(reference->pyramid, it->feature, T_ref_world * landmark.p_world,
                                T_cur_ref, cur, uv_predicted, aligned);
}

std::vector<FrameTracker::Aligned> FrameTracker::AlignFeatures(const core::SE3d& T_world_cam,
                                                               const ImagePyramid& cur,
                                                               LocalMap* map,
                                                               TrackingOutcome* outcome) const {
  constexpr size_t kTriesPerCell = 3;
  std::vector<std::vector<uint64_t>> cells = ProjectMap(T_world_cam.inverse(), *map);
  cells.erase(std::remove_if(cells.begin(), cells.end(), [](const auto& c) { return c.empty(); }),
              cells.end());
  // Beyond the cap, an even stride through the cells (row-major) keeps the whole image.
  const size_t cap = static_cast<size_t>(config_.tracking.max_reprojected_features);
  const size_t tried = std::min(cells.size(), cap);
  std::vector<Aligned> aligned;
  for (size_t c = 0; c < tried; ++c) {
    const std::vector<uint64_t>& cell = cells[c * cells.size() / tried];
    ++outcome->reprojected;
    for (size_t i = 0; i < std::min(cell.size(), kTriesPerCell); ++i) {
      Landmark* landmark = map->FindLandmark(cell[i]);
      AlignedFeature feature;
      if (AlignLandmark(*landmark, T_world_cam, cur, *map, &feature)) {
        aligned.push_back({landmark->id, feature});
        break;
      }
      ++landmark->consecutive_failures;
    }
  }
  outcome->aligned = static_cast<int>(aligned.size());
  return aligned;
}

void FrameTracker::RefinePose(const std::vector<Aligned>& aligned, LocalMap* map,
                              TrackingOutcome* outcome) const {
  std::vector<PoseObservation> observations;
  observations.reserve(aligned.size());
  for (const Aligned& a : aligned) {
    const Landmark* landmark = map->FindLandmark(a.landmark_id);
    PoseObservation observation;
    observation.p_world = landmark->p_world;
    observation.uv_px = a.feature.uv_px;
    observation.is_edgelet = landmark->type == FeatureType::kEdgelet;
    observation.grad_dir = a.feature.grad_dir;
    const double sigma = observation.is_edgelet ? config_.pose_refinement.edgelet_sigma_px
                                                : config_.pose_refinement.corner_sigma_px;
    observation.sigma_px = sigma * (1 << a.feature.level);
    observations.push_back(observation);
  }
  core::SE3d T_cam_world = outcome->T_world_cam.inverse();
  const PoseRefinementResult result = pose_refiner_.Refine(observations, &T_cam_world);
  if (!result.converged) return;
  outcome->T_world_cam = T_cam_world.inverse();
  outcome->inliers = result.num_inliers;
  outcome->rms_inlier_sigmas = result.rms_inlier_sigmas;
  for (size_t i = 0; i < aligned.size(); ++i) {
    Landmark* landmark = map->FindLandmark(aligned[i].landmark_id);
    if (!result.inliers[i]) {
      ++landmark->consecutive_failures;
      continue;
    }
    ++landmark->successes;
    landmark->consecutive_failures = 0;
    TrackedFeature tracked;
    tracked.landmark_id = landmark->id;
    tracked.feature.uv_px = aligned[i].feature.uv_px;
    tracked.feature.level = aligned[i].feature.level;
    tracked.feature.type = landmark->type;
    tracked.feature.grad_dir = aligned[i].feature.grad_dir;
    outcome->features.push_back(tracked);
  }
}

TrackingOutcome FrameTracker::Track(const Frame& last, const core::SE3d& T_cur_last_prior,
                                    const ImagePyramid& cur, LocalMap* map) const {
  const auto start = std::chrono::steady_clock::now();
  core::SE3d T_cur_last = T_cur_last_prior;
  const SparseAlignmentResult sparse =
      sparse_alignment_.Align(last.pyramid, cur, AlignmentPoints(last, *map), &T_cur_last);
  const bool use =
      sparse.converged && sparse.mean_abs_residual <= config_.tracking.max_alignment_residual;
  const double sparse_ms = MsSince(start);
  TrackingOutcome outcome =
      TrackFromPose(last.T_world_cam * (use ? T_cur_last : T_cur_last_prior).inverse(), cur, map);
  outcome.sparse = sparse;
  outcome.sparse_used = use;
  outcome.sparse_ms = sparse_ms;
  return outcome;
}

TrackingOutcome FrameTracker::TrackFromPose(const core::SE3d& T_world_cam_guess,
                                            const ImagePyramid& cur, LocalMap* map) const {
  TrackingOutcome outcome;
  outcome.T_world_cam = T_world_cam_guess;
  auto start = std::chrono::steady_clock::now();
  const std::vector<Aligned> aligned = AlignFeatures(T_world_cam_guess, cur, map, &outcome);
  outcome.feature_ms = MsSince(start);
  start = std::chrono::steady_clock::now();
  RefinePose(aligned, map, &outcome);
  outcome.refine_ms = MsSince(start);
  return outcome;
}

}  // namespace perch::frontend
