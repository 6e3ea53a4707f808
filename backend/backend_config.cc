#include "backend/backend_config.h"

#include <cmath>
#include <sstream>

namespace perch::backend {
namespace {

std::string Format(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

void RequirePositive(const char* key, double value) {
  core::RequireConfig(std::isfinite(value) && value > 0.0, key,
                      "must be finite and > 0 (got " + Format(value) + ")");
}

void RequireAtLeast(const char* key, int value, int minimum) {
  core::RequireConfig(
      value >= minimum, key,
      "must be at least " + std::to_string(minimum) + " (got " + std::to_string(value) + ")");
}

}  // namespace

void SolverConfig::Validate() const {
  RequireAtLeast("max_iterations", max_iterations, 1);
  RequireAtLeast("num_threads", num_threads, 1);
  RequirePositive("function_tolerance", function_tolerance);
  RequirePositive("initial_trust_region_radius", initial_trust_region_radius);
}

void VisualFactorConfig::Validate() const {
  RequirePositive("pixel_sigma_scale", pixel_sigma_scale);
  RequireAtLeast("min_observing_keyframes", min_observing_keyframes, 1);
  core::ValidateSection("loss", loss);
}

void ImuFactorConfig::Validate() const {
  core::ValidateSection("preintegration", preintegration);
  core::ValidateSection("loss", loss);
}

void RelativePoseFactorConfig::Validate() const {
  RequirePositive("information_scale", information_scale);
  core::ValidateSection("loss", loss);
}

void PriorFactorConfig::Validate() const {
  RequirePositive("position_sigma_m", position_sigma_m);
  RequirePositive("roll_pitch_sigma_rad", roll_pitch_sigma_rad);
  RequirePositive("yaw_sigma_rad", yaw_sigma_rad);
  RequirePositive("velocity_sigma_m_s", velocity_sigma_m_s);
  RequirePositive("gyro_bias_sigma_rad_s", gyro_bias_sigma_rad_s);
  RequirePositive("accel_bias_sigma_m_s2", accel_bias_sigma_m_s2);
}

void TimeOffsetConfig::Validate() const {
  core::RequireConfig(std::isfinite(initial_s) && std::abs(initial_s) <= 1.0, "initial_s",
                      "must be within [-1, 1] s");
  RequirePositive("prior_sigma_s", prior_sigma_s);
}

void FactorsConfig::Validate() const {
  core::ValidateSection("visual", visual);
  core::ValidateSection("imu", imu);
  core::ValidateSection("icp", icp);
  core::ValidateSection("priors", priors);
  core::ValidateSection("time_offset", time_offset);
  core::RequireConfig(!time_offset.enabled || imu.enabled, "time_offset.enabled",
                      "needs imu.enabled: true");
}

void WindowConfig::Validate() const { RequireAtLeast("size", size, 2); }

void BatchConfig::Validate() const { core::ValidateSection("solver", solver); }

void HealthConfig::Validate() const {
  RequirePositive("max_gyro_bias_rad_s", max_gyro_bias_rad_s);
  RequirePositive("max_accel_bias_m_s2", max_accel_bias_m_s2);
  RequirePositive("max_speed_m_s", max_speed_m_s);
}

void StaticInitConfig::Validate() const {
  RequirePositive("window_s", window_s);
  RequirePositive("max_accel_std_m_s2", max_accel_std_m_s2);
  RequirePositive("max_gyro_std_rad_s", max_gyro_std_rad_s);
  RequirePositive("max_gravity_error_m_s2", max_gravity_error_m_s2);
  RequirePositive("max_visual_motion_m", max_visual_motion_m);
}

void AlignmentConfig::Validate() const {
  RequireAtLeast("min_keyframes", min_keyframes, 3);
  RequirePositive("min_accel_excitation_m_s2", min_accel_excitation_m_s2);
  RequirePositive("max_gravity_error_m_s2", max_gravity_error_m_s2);
  RequireAtLeast("refinement_iterations", refinement_iterations, 0);
  RequirePositive("accel_bias_prior_sigma_m_s2", accel_bias_prior_sigma_m_s2);
  RequirePositive("gyro_bias_prior_sigma_rad_s", gyro_bias_prior_sigma_rad_s);
  RequirePositive("imu_sigma_scale", imu_sigma_scale);
}

void InitializationConfig::Validate() const {
  core::ValidateSection("static_start", static_start);
  core::ValidateSection("moving_start", moving_start);
}

void BackendConfig::Validate() const {
  core::ValidateSection("factors", factors);
  core::ValidateSection("window", window);
  core::ValidateSection("solver", solver);
  core::ValidateSection("batch", batch);
  core::ValidateSection("health", health);
  core::ValidateSection("initialization", initialization);
  // A VIO window without IMU needs the visual factors; an empty graph cannot be solved.
  core::RequireConfig(factors.visual.enabled || factors.imu.enabled || factors.icp.enabled,
                      "factors", "enable at least one of visual, imu, icp");
  // The covariances are the window's; the batch would replace the estimates they belong to.
  core::RequireConfig(!(window.covariance && batch.enabled), "window.covariance",
                      "is for the sliding window; switch batch.enabled off");
}

}  // namespace perch::backend
