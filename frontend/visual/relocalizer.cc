#include "frontend/visual/relocalizer.h"

#include <algorithm>
#include <cmath>

#include "frontend/visual/absolute_pose_ransac.h"

namespace perch::frontend {
namespace {

// ORB's patch radius: its descriptors need this much room, and so does the orientation.
constexpr int kOrbRadius = 15;
constexpr int kOrbBorder = 32;
constexpr int kFastThreshold = 20;

// Orientation of the intensity centroid over the descriptor's disk (Rublee et al., ORB,
// ICCV 2011), in degrees as cv::KeyPoint wants it.
float CentroidAngleDeg(const cv::Mat& image, int x, int y) {
  double m10 = 0.0, m01 = 0.0;
  for (int v = -kOrbRadius; v <= kOrbRadius; ++v) {
    const uint8_t* row = image.ptr<uint8_t>(y + v);
    for (int u = -kOrbRadius; u <= kOrbRadius; ++u) {
      if (u * u + v * v > kOrbRadius * kOrbRadius) continue;
      m10 += u * row[x + u];
      m01 += v * row[x + u];
    }
  }
  const double angle = std::atan2(m01, m10) * 180.0 / M_PI;
  return static_cast<float>(angle < 0.0 ? angle + 360.0 : angle);
}

}  // namespace

Relocalizer::Relocalizer(const VisualFrontendConfig& config, const StereoCamera& camera)
    : config_(config.relocalization),
      camera_(camera),
      refiner_(config.pose_refinement, camera),
      orb_(cv::ORB::create(config.relocalization.orb_features, 1.2f, /*nlevels=*/1)) {}

Relocalizer::Described Relocalizer::Describe(const cv::Mat& image,
                                             const std::vector<Eigen::Vector2d>& pixels) const {
  Described described;
  for (size_t i = 0; i < pixels.size(); ++i) {
    const int x = static_cast<int>(std::lround(pixels[i].x()));
    const int y = static_cast<int>(std::lround(pixels[i].y()));
    if (x < kOrbBorder || y < kOrbBorder || x >= image.cols - kOrbBorder ||
        y >= image.rows - kOrbBorder) {
      continue;
    }
    cv::KeyPoint keypoint(static_cast<float>(pixels[i].x()), static_cast<float>(pixels[i].y()),
                          31.0f, CentroidAngleDeg(image, x, y), 0.0f, 0, static_cast<int>(i));
    described.keypoints.push_back(keypoint);
  }
  orb_->compute(image, described.keypoints, described.descriptors);
  return described;
}

RelocalizationResult Relocalizer::TryKeyframe(const Keyframe& keyframe, const Described& cur,
                                              const LocalMap& map) const {
  RelocalizationResult result;
  result.keyframe_id = keyframe.id;
  std::vector<Eigen::Vector2d> pixels;
  std::vector<const Landmark*> landmarks;
  for (const TrackedFeature& tracked : keyframe.features) {
    const Landmark* landmark = map.FindLandmark(tracked.landmark_id);
    if (landmark == nullptr) continue;
    pixels.push_back(tracked.feature.uv_px);
    landmarks.push_back(landmark);
  }
  const Described reference = Describe(keyframe.pyramid[0], pixels);
  if (reference.keypoints.empty() || cur.keypoints.empty()) return result;
  std::vector<std::vector<cv::DMatch>> knn;
  cv::BFMatcher(cv::NORM_HAMMING).knnMatch(reference.descriptors, cur.descriptors, knn, 2);
  std::vector<cv::DMatch> good;
  for (const auto& m : knn) {
    if (m.empty() || m[0].distance > config_.max_descriptor_distance) continue;
    if (m.size() > 1 && m[0].distance >= config_.ratio * m[1].distance) continue;
    good.push_back(m[0]);
  }
  // One landmark per current keypoint: the closest descriptor wins.
  std::sort(good.begin(), good.end(),
            [](const cv::DMatch& a, const cv::DMatch& b) { return a.distance < b.distance; });
  std::vector<bool> used(cur.keypoints.size(), false);
  std::vector<Eigen::Vector3d> bearings, points;
  std::vector<PoseObservation> observations;
  for (const cv::DMatch& match : good) {
    if (used[match.trainIdx]) continue;
    used[match.trainIdx] = true;
    const cv::Point2f& pt = cur.keypoints[match.trainIdx].pt;
    PoseObservation observation;
    observation.uv_px = Eigen::Vector2d(pt.x, pt.y);
    observation.p_world = landmarks[reference.keypoints[match.queryIdx].class_id]->p_world;
    observations.push_back(observation);
    bearings.push_back(camera_.Bearing(observation.uv_px));
    points.push_back(observation.p_world);
  }
  result.matches = static_cast<int>(observations.size());
  if (result.matches < config_.min_inliers) return result;
  const AbsolutePoseResult pose =
      SolveAbsolutePoseRansac(bearings, points, config_.algorithm, config_.threshold_px,
                              camera_.fx(), config_.max_iterations);
  if (!pose.ok || static_cast<int>(pose.inliers.size()) < config_.min_inliers) return result;
  std::vector<PoseObservation> inliers;
  for (const int i : pose.inliers) inliers.push_back(observations[i]);
  core::SE3d T_cam_world = pose.T_world_cam.inverse();
  const PoseRefinementResult refined = refiner_.Refine(inliers, &T_cam_world);
  if (!refined.converged || refined.num_inliers < config_.min_inliers) return result;
  result.ok = true;
  result.T_world_cam = T_cam_world.inverse();
  result.inliers = refined.num_inliers;
  return result;
}

RelocalizationResult Relocalizer::Relocalize(const ImagePyramid& cur, const LocalMap& map) const {
  std::vector<cv::KeyPoint> corners;
  cv::FAST(cur[0], corners, kFastThreshold, true);
  cv::KeyPointsFilter::retainBest(corners, config_.orb_features);
  std::vector<Eigen::Vector2d> pixels;
  for (const cv::KeyPoint& corner : corners) pixels.emplace_back(corner.pt.x, corner.pt.y);
  const Described described = Describe(cur[0], pixels);
  RelocalizationResult last;
  const auto& keyframes = map.keyframes();
  const int tries = std::min<int>(config_.keyframes, static_cast<int>(keyframes.size()));
  for (int i = 0; i < tries; ++i) {
    last = TryKeyframe(keyframes[keyframes.size() - 1 - i], described, map);
    if (last.ok) return last;
  }
  return last;
}

}  // namespace perch::frontend
