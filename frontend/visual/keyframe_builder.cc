#include "frontend/visual/keyframe_builder.h"

#include <algorithm>
#include <cmath>

namespace perch::frontend {
namespace {

// Row search cannot place an edgelet whose edge runs along the row (gradient along y).
constexpr double kMinEdgeletRowGradient = 0.3;

bool StereoMatchable(const Feature& feature) {
  return feature.type != FeatureType::kEdgelet ||
         std::abs(feature.grad_dir.x()) >= kMinEdgeletRowGradient;
}

}  // namespace

int KeyframeBuilder::StereoLevel(const Feature& feature) const {
  return std::min(feature.level, config_.pyramid_levels - 2);
}

double KeyframeBuilder::DisparitySigma(const Feature& feature) const {
  return config_.stereo.disparity_sigma_px * (1 << StereoLevel(feature));
}

KeyframeBuilder::KeyframeBuilder(const VisualFrontendConfig& config, const StereoCamera& camera)
    : config_(config),
      camera_(camera),
      detector_(config.detector, camera.width(), camera.height()),
      stereo_(config.stereo, camera) {}

double KeyframeBuilder::Sigma(const Feature& feature) const {
  const double sigma = feature.type == FeatureType::kEdgelet
                           ? config_.keyframe.edgelet_observation_sigma_px
                           : config_.pose_refinement.corner_sigma_px;
  return sigma * (1 << feature.level);
}

bool KeyframeBuilder::MatchTracked(const Frame& frame, const ImagePyramid& right,
                                   const TrackedFeature& tracked, const LocalMap& map,
                                   double* disparity_px) const {
  const Landmark* landmark = map.FindLandmark(tracked.landmark_id);
  if (landmark == nullptr || !StereoMatchable(tracked.feature)) return false;
  const Eigen::Vector3d p_cam = frame.T_world_cam.inverse() * landmark->p_world;
  if (p_cam.z() <= 0.0) return false;
  StereoMatch match;
  if (!stereo_.MatchNear(frame.pyramid, right, tracked.feature.uv_px,
                         camera_.DisparityFromDepth(p_cam.z()), StereoLevel(tracked.feature),
                         &match)) {
    return false;
  }
  *disparity_px = match.disparity_px;
  return true;
}

void KeyframeBuilder::AddObservations(const TrackedFeature& tracked, double sigma_px,
                                      const double* disparity_px,
                                      core::KeyframeObservations* observations) const {
  core::FeatureObservation left;
  left.landmark_id = tracked.landmark_id;
  left.camera_index = 0;
  left.uv_px = tracked.feature.uv_px;
  left.sigma_px = sigma_px;
  observations->observations.push_back(left);
  if (disparity_px == nullptr) return;
  core::FeatureObservation right = left;
  right.camera_index = 1;
  right.uv_px.x() -= *disparity_px;
  observations->observations.push_back(right);
}

Landmark KeyframeBuilder::MakeLandmark(uint64_t id, uint64_t keyframe_id, const Feature& feature,
                                       double disparity_px) const {
  const Eigen::Vector3d p_cam = camera_.Triangulate(feature.uv_px, disparity_px);
  Landmark landmark;
  landmark.id = id;
  landmark.type = feature.type;
  landmark.anchor_keyframe_id = keyframe_id;
  landmark.bearing_anchor = p_cam.normalized();
  // Inverse distance 1/|p| = disparity * bearing_z / (fx b), linear in the disparity.
  const double d_rho_d_disparity =
      landmark.bearing_anchor.z() / (camera_.fx() * camera_.baseline_m());
  landmark.seed.mu = 1.0 / p_cam.norm();
  landmark.seed.sigma2 = std::pow(d_rho_d_disparity * DisparitySigma(feature), 2);
  landmark.seed.a = config_.depth_filter.prior_inlier_a;
  landmark.seed.b = config_.depth_filter.prior_outlier_b;
  landmark.seed.range = 1.0 / config_.stereo.min_depth_m;
  return landmark;
}

core::NewLandmark KeyframeBuilder::Announce(const Landmark& landmark, const Frame& frame,
                                            const Feature& feature, double disparity_px) const {
  const Eigen::Matrix3d R_world_cam = frame.T_world_cam.rotationMatrix();
  core::NewLandmark announced;
  announced.id = landmark.id;
  announced.p_world_initial = landmark.p_world;
  announced.covariance = R_world_cam *
                         camera_.TriangulationCovariance(feature.uv_px, disparity_px,
                                                         Sigma(feature), DisparitySigma(feature)) *
                         R_world_cam.transpose();
  return announced;
}

KeyframeOutput KeyframeBuilder::Build(const Frame& frame, const ImagePyramid& right,
                                      uint64_t keyframe_id, uint64_t* next_landmark_id,
                                      LocalMap* map) const {
  KeyframeOutput output;
  output.observations.t_ns = frame.t_ns;
  Keyframe keyframe;
  keyframe.id = keyframe_id;
  keyframe.t_ns = frame.t_ns;
  keyframe.T_world_cam = frame.T_world_cam;
  keyframe.pyramid = frame.pyramid;
  map->AddKeyframe(std::move(keyframe));

  std::vector<Eigen::Vector2d> occupied;
  for (const TrackedFeature& tracked : frame.features) {
    if (map->FindLandmark(tracked.landmark_id) == nullptr) continue;
    occupied.push_back(tracked.feature.uv_px);
    double disparity = 0.0;
    const bool matched = MatchTracked(frame, right, tracked, *map, &disparity);
    AddObservations(tracked, Sigma(tracked.feature), matched ? &disparity : nullptr,
                    &output.observations);
    map->AddObservation(keyframe_id, tracked);
  }
  for (const Feature& feature : detector_.Detect(frame.pyramid, occupied)) {
    StereoMatch match;
    if (!StereoMatchable(feature) ||
        !stereo_.Match(frame.pyramid, right, feature.uv_px, StereoLevel(feature), &match)) {
      continue;
    }
    const Landmark& landmark = map->AddLandmark(
        MakeLandmark((*next_landmark_id)++, keyframe_id, feature, match.disparity_px));
    const TrackedFeature tracked{landmark.id, feature};
    map->AddObservation(keyframe_id, tracked);
    output.new_landmarks.push_back(Announce(landmark, frame, feature, match.disparity_px));
    AddObservations(tracked, Sigma(feature), &match.disparity_px, &output.observations);
  }
  return output;
}

}  // namespace perch::frontend
