#include "frontend/visual/map_maintenance.h"

#include <cmath>
#include <vector>

#include "frontend/visual/depth_filter.h"

namespace perch::frontend {

int UpdateDepthFilters(const StereoCamera& camera, const DepthFilterConfig& config,
                       const Frame& frame, LocalMap* map) {
  const double min_cos_parallax = std::cos(config.min_parallax_deg * M_PI / 180.0);
  int updated = 0;
  for (const TrackedFeature& tracked : frame.features) {
    if (tracked.feature.type == FeatureType::kEdgelet) continue;
    Landmark* landmark = map->FindLandmark(tracked.landmark_id);
    if (landmark == nullptr) continue;
    const Keyframe* anchor = map->FindKeyframe(landmark->anchor_keyframe_id);
    const core::SE3d T_anchor_cur = anchor->T_world_cam.inverse() * frame.T_world_cam;
    const Eigen::Vector3d f_cur = camera.Bearing(tracked.feature.uv_px);
    const Eigen::Vector3d& f_ref = landmark->bearing_anchor;
    if (f_ref.dot(T_anchor_cur.rotationMatrix() * f_cur) > min_cos_parallax) continue;
    double distance = 0.0;
    if (!TriangulateDistance(T_anchor_cur, f_ref, f_cur, &distance)) continue;
    const double pixel_error = config.pixel_error_px * (1 << tracked.feature.level);
    const double error_angle = 2.0 * std::atan(pixel_error / (2.0 * camera.fx()));
    const double tau = TriangulationSigma(T_anchor_cur, f_ref, distance, error_angle);
    const double tau2 = InverseDistanceVariance(distance, tau);
    if (!UpdateDepthSeed(1.0 / distance, tau2, &landmark->seed)) continue;
    map->UpdatePosition(landmark);
    ++updated;
  }
  return updated;
}

int CullLandmarks(const TrackingConfig& tracking, const DepthFilterConfig& depth_filter,
                  LocalMap* map) {
  std::vector<uint64_t> culled;
  for (const auto& [id, landmark] : map->landmarks()) {
    const bool failing = landmark.consecutive_failures >= tracking.max_failed_alignments;
    const bool outlier = landmark.seed.updates >= depth_filter.min_updates_to_cull &&
                         landmark.seed.InlierRatio() < depth_filter.min_inlier_ratio;
    if (failing || outlier) culled.push_back(id);
  }
  for (const uint64_t id : culled) map->RemoveLandmark(id);
  return static_cast<int>(culled.size());
}

}  // namespace perch::frontend
