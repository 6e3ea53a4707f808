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
  RequireConfig(max_correction_m > 0.0, "max_correction_m", "must be positive");
  RequireConfig(max_correction_deg > 0.0, "max_correction_deg", "must be positive");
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

IcpResult IcpFrontend::ProcessKeyframe(int64_t t_ns, mapping::PointCloud cloud_cam,
                                       const std::map<int64_t, core::SE3d>& T_world_body) {
  IcpResult result;
  int64_t t_target_ns = 0;
  const std::optional<mapping::PointCloud> target = Target(T_world_body, &t_target_ns);
  const auto estimate = T_world_body.find(t_ns);
  if (target && estimate != T_world_body.end()) {
    const core::SE3d T_world_ci = T_world_body.at(t_target_ns) * T_body_cam_;
    const core::SE3d guess = T_world_ci.inverse() * estimate->second * T_body_cam_;
    registration_->SetTarget(*target);
    result.registration = registration_->Align(cloud_cam, guess);
    result.outcome = Gate(result.registration, guess, &result);
    if (result.outcome == IcpOutcome::kAccepted) {
      const core::Matrix6d Ad_inv = core::AdjointSE3(T_body_cam_.inverse());
      core::RelativePoseMeasurement m;
      m.t_from_ns = t_target_ns;
      m.t_to_ns = t_ns;
      m.T_from_to = T_body_cam_ * result.registration.T_target_source * T_body_cam_.inverse();
      m.information =
          Ad_inv.transpose() * result.registration.degeneracy.projected_information * Ad_inv;
      m.source = "icp";
      result.measurement = std::move(m);
    }
  }
  recent_.emplace_back(t_ns,
                       mapping::VoxelDownsample(cloud_cam, config_.registration.voxel_size_m));
  while (static_cast<int>(recent_.size()) > config_.target_keyframes) recent_.pop_front();
  return result;
}

void IcpFrontend::RemoveKeyframe(int64_t t_ns) {
  for (auto it = recent_.begin(); it != recent_.end(); ++it) {
    if (it->first == t_ns) {
      recent_.erase(it);
      return;
    }
  }
}

std::optional<mapping::PointCloud> IcpFrontend::Target(
    const std::map<int64_t, core::SE3d>& T_world_body, int64_t* t_target_ns) const {
  // The newest earlier keyframe with an estimate is the target frame.
  auto newest = recent_.rbegin();
  while (newest != recent_.rend() && T_world_body.count(newest->first) == 0) ++newest;
  if (newest == recent_.rend()) return std::nullopt;
  *t_target_ns = newest->first;
  const core::SE3d T_ci_world = (T_world_body.at(newest->first) * T_body_cam_).inverse();
  mapping::PointCloud target;
  for (const auto& [t_ns, cloud_cam] : recent_) {
    const auto estimate = T_world_body.find(t_ns);
    if (estimate == T_world_body.end()) continue;
    const mapping::PointCloud moved =
        mapping::TransformCloud(T_ci_world * estimate->second * T_body_cam_, cloud_cam);
    target.insert(target.end(), moved.begin(), moved.end());
  }
  return target;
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
  if (registration.rms_residual_m > config_.max_rms_m) return IcpOutcome::kHighResidual;
  if (result->correction_m > config_.max_correction_m ||
      result->correction_deg > config_.max_correction_deg) {
    return IcpOutcome::kLargeCorrection;
  }
  return IcpOutcome::kAccepted;
}

}  // namespace perch::frontend
