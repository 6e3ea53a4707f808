#include "frontend/icp/icp_frontend.h"

#include <cmath>
#include <utility>

#include "core/lie.h"

namespace perch::frontend {

namespace {

double RotationAngleDeg(const core::SE3d& T) {
  return core::LogSO3(T.quaternion()).norm() * 180.0 / M_PI;
}

}  // namespace

void IcpConfig::Validate() const {
  using core::RequireConfig;
  RequireConfig(target_keyframes >= 1, "target_keyframes",
                "must be at least 1 (got " + std::to_string(target_keyframes) + ")");
  RequireConfig(min_constrained_directions >= 1 && min_constrained_directions <= 6,
                "min_constrained_directions",
                "must be in [1, 6] (got " + std::to_string(min_constrained_directions) + ")");
  RequireConfig(max_rms_m > 0.0, "max_rms_m", "must be positive");
  RequireConfig(max_intensity_rms >= 0.0, "max_intensity_rms", "must be non-negative");
  RequireConfig(max_correction_m > 0.0, "max_correction_m", "must be positive");
  RequireConfig(max_correction_deg > 0.0, "max_correction_deg", "must be positive");
  RequireConfig(loop_max_distance_m >= 0.0, "loop_max_distance_m", "must be non-negative");
  RequireConfig(loop_min_age_s >= 0.0, "loop_min_age_s", "must be non-negative");
  RequireConfig(loop_target_keyframes >= 1, "loop_target_keyframes",
                "must be at least 1 (got " + std::to_string(loop_target_keyframes) + ")");
  core::ValidateSection("registration", registration);
}

const char* IcpOutcomeName(IcpOutcome outcome) {
  switch (outcome) {
    case IcpOutcome::kAccepted:
      return "accepted";
    case IcpOutcome::kNoTarget:
      return "no_target";
    case IcpOutcome::kNotConverged:
      return "not_converged";
    case IcpOutcome::kDegenerate:
      return "degenerate";
    case IcpOutcome::kHighResidual:
      return "high_residual";
    case IcpOutcome::kLargeCorrection:
      return "large_correction";
  }
  return "unknown";
}

IcpFrontend::IcpFrontend(const IcpConfig& config, const core::SE3d& T_body_cam)
    : config_(config),
      T_body_cam_(T_body_cam),
      registration_(std::make_unique<mapping::CloudRegistration>(config.registration)) {}

IcpFrontend::~IcpFrontend() = default;

IcpResult IcpFrontend::ProcessKeyframe(int64_t t_ns, const mapping::PointCloud& cloud_cam,
                                       const std::map<int64_t, core::SE3d>& T_world_body,
                                       const mapping::Intensities& intensities) {
  Cloud cloud;
  cloud.points_cam = mapping::VoxelDownsample(
      cloud_cam, intensities, config_.registration.voxel_size_m, &cloud.intensities);
  IcpResult result;
  int64_t t_target_ns = 0;
  const std::optional<Cloud> target = Target(T_world_body, &t_target_ns);
  const auto estimate = T_world_body.find(t_ns);
  if (target && estimate != T_world_body.end()) {
    result = AlignTo(*target, t_target_ns, T_world_body.at(t_target_ns), t_ns, estimate->second,
                     cloud, config_.sequential_photometric);
  }
  if (closes_loops()) archive_[t_ns].cloud = cloud;
  recent_.emplace_back(t_ns, std::move(cloud));
  while (static_cast<int>(recent_.size()) > config_.target_keyframes) recent_.pop_front();
  return result;
}

IcpResult IcpFrontend::CloseLoop(int64_t t_ns, const std::map<int64_t, core::SE3d>& T_world_body) {
  const auto archived = archive_.find(t_ns);
  const auto estimate = T_world_body.find(t_ns);
  if (archived == archive_.end() || estimate == T_world_body.end()) return {};
  const Cloud& cloud = archived->second.cloud;
  if (cloud.points_cam.empty()) return {};
  const core::SE3d T_world_cj = estimate->second * T_body_cam_;
  const std::optional<int64_t> candidate =
      LoopCandidate(t_ns, T_world_cj * mapping::Centroid(cloud.points_cam));
  if (!candidate) return {};
  // The candidate and its neighbours in time, in the candidate's camera frame.
  const core::SE3d& T_world_bi = *archive_.at(*candidate).T_world_body;
  const core::SE3d T_ci_world = (T_world_bi * T_body_cam_).inverse();
  auto first = archive_.find(*candidate);
  for (int k = 0; k < (config_.loop_target_keyframes - 1) / 2 && first != archive_.begin(); ++k) {
    --first;
  }
  Cloud target;
  int taken = 0;
  for (auto it = first; it != archive_.end() && taken < config_.loop_target_keyframes; ++it) {
    if (!it->second.T_world_body) continue;  // still in the window
    AppendCloud(it->second.cloud, T_ci_world * *it->second.T_world_body * T_body_cam_, true,
                &target);
    ++taken;
  }
  IcpResult result = AlignTo(target, *candidate, T_world_bi, t_ns, estimate->second, cloud, true);
  if (result.measurement) {
    result.measurement->loop_closure = true;
    result.measurement->T_world_from = T_world_bi;
  }
  return result;
}

void IcpFrontend::SetFinalPose(int64_t t_ns, const core::SE3d& T_world_body) {
  const auto archived = archive_.find(t_ns);
  if (archived == archive_.end()) return;
  archived->second.T_world_body = T_world_body;
  archived->second.centroid_world =
      T_world_body * T_body_cam_ * mapping::Centroid(archived->second.cloud.points_cam);
}

void IcpFrontend::RemoveKeyframe(int64_t t_ns) {
  archive_.erase(t_ns);
  for (auto it = recent_.begin(); it != recent_.end(); ++it) {
    if (it->first == t_ns) {
      recent_.erase(it);
      return;
    }
  }
}

std::optional<int64_t> IcpFrontend::LoopCandidate(int64_t t_ns,
                                                  const Eigen::Vector3d& centroid_world) const {
  const int64_t max_t_ns = t_ns - static_cast<int64_t>(config_.loop_min_age_s * 1e9);
  std::optional<int64_t> best;
  double best_distance = config_.loop_max_distance_m;
  for (auto it = archive_.begin(); it != archive_.end() && it->first <= max_t_ns; ++it) {
    if (!it->second.T_world_body || it->second.cloud.points_cam.empty()) continue;
    const double distance = (it->second.centroid_world - centroid_world).head<2>().norm();
    if (distance < best_distance) {
      best_distance = distance;
      best = it->first;
    }
  }
  return best;
}

std::optional<IcpFrontend::Cloud> IcpFrontend::Target(
    const std::map<int64_t, core::SE3d>& T_world_body, int64_t* t_target_ns) const {
  // The newest earlier keyframe with an estimate is the target frame.
  auto newest = recent_.rbegin();
  while (newest != recent_.rend() && T_world_body.count(newest->first) == 0) ++newest;
  if (newest == recent_.rend()) return std::nullopt;
  *t_target_ns = newest->first;
  const core::SE3d T_ci_world = (T_world_body.at(newest->first) * T_body_cam_).inverse();
  Cloud target;
  for (const auto& [t_ns, cloud] : recent_) {
    const auto estimate = T_world_body.find(t_ns);
    if (estimate == T_world_body.end()) continue;
    AppendCloud(cloud, T_ci_world * estimate->second * T_body_cam_, config_.sequential_photometric,
                &target);
  }
  return target;
}

void IcpFrontend::AppendCloud(const Cloud& cloud, const core::SE3d& T_target_cloud,
                              bool photometric, Cloud* target) {
  const mapping::PointCloud moved = mapping::TransformCloud(T_target_cloud, cloud.points_cam);
  target->points_cam.insert(target->points_cam.end(), moved.begin(), moved.end());
  if (!photometric) return;
  target->intensities.insert(target->intensities.end(), cloud.intensities.begin(),
                             cloud.intensities.end());
  // Intensities only if every cloud of the target has them.
  if (target->intensities.size() != target->points_cam.size()) target->intensities.clear();
}

IcpResult IcpFrontend::AlignTo(const Cloud& target, int64_t t_target_ns,
                               const core::SE3d& T_world_bi, int64_t t_ns,
                               const core::SE3d& T_world_bj, const Cloud& cloud, bool photometric) {
  IcpResult result;
  result.t_target_ns = t_target_ns;
  const core::SE3d guess = (T_world_bi * T_body_cam_).inverse() * T_world_bj * T_body_cam_;
  static const mapping::Intensities kNone;
  registration_->SetTarget(target.points_cam, photometric ? target.intensities : kNone);
  result.registration =
      registration_->Align(cloud.points_cam, guess, photometric ? cloud.intensities : kNone);
  result.outcome = Gate(result.registration, guess, &result);
  if (result.outcome != IcpOutcome::kAccepted) return result;
  const core::Matrix6d Ad_inv = core::AdjointSE3(T_body_cam_.inverse());
  core::RelativePoseMeasurement m;
  m.t_from_ns = t_target_ns;
  m.t_to_ns = t_ns;
  m.T_from_to = T_body_cam_ * result.registration.T_target_source * T_body_cam_.inverse();
  m.information =
      Ad_inv.transpose() * result.registration.degeneracy.projected_information * Ad_inv;
  m.producer = core::Producer::kIcp;
  result.measurement = std::move(m);
  return result;
}

IcpOutcome IcpFrontend::Gate(const mapping::RegistrationResult& registration,
                             const core::SE3d& guess, IcpResult* result) const {
  if (!registration.converged) return IcpOutcome::kNotConverged;
  const core::SE3d correction = guess.inverse() * registration.T_target_source;
  result->correction_m = correction.translation().norm();
  result->correction_deg = RotationAngleDeg(correction);
  if (registration.degeneracy.rank < config_.min_constrained_directions) {
    return IcpOutcome::kDegenerate;
  }
  if (registration.rms_residual_m > config_.max_rms_m ||
      (config_.max_intensity_rms > 0.0 && registration.num_photometric > 0 &&
       registration.rms_intensity > config_.max_intensity_rms)) {
    return IcpOutcome::kHighResidual;
  }
  if (result->correction_m > config_.max_correction_m ||
      result->correction_deg > config_.max_correction_deg) {
    return IcpOutcome::kLargeCorrection;
  }
  return IcpOutcome::kAccepted;
}

}  // namespace perch::frontend
