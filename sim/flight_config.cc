#include "sim/flight_config.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <utility>

#include "core/lie.h"
#include "core/sensor_yaml.h"
#include "core/time.h"

namespace perch::sim {
namespace {

std::string Number(double value) {
  char text[32];
  const auto result = std::to_chars(text, text + sizeof(text), value);
  return std::string(text, result.ptr);
}

void RequirePositive(double value, const std::string& key) {
  core::RequireConfig(std::isfinite(value) && value > 0.0, key,
                      "must be positive (got " + Number(value) + ")");
}

void RequireNonNegative(double value, const std::string& key) {
  core::RequireConfig(std::isfinite(value) && value >= 0.0, key,
                      "must be at least 0 (got " + Number(value) + ")");
}

void RequireProbability(double value, const std::string& key) {
  core::RequireConfig(value >= 0.0 && value < 1.0, key,
                      "must be in [0, 1) (got " + Number(value) + ")");
}

void RequireFinite(double value, const std::string& key) {
  core::RequireConfig(std::isfinite(value), key, "must be a number (got " + Number(value) + ")");
}

void RequireSize(const std::vector<double>& values, size_t size, const std::string& key) {
  core::RequireConfig(
      values.size() == size, key,
      "must have " + std::to_string(size) + " numbers (got " + std::to_string(values.size()) + ")");
}

Eigen::Vector3d ToVector3(const std::vector<double>& values) {
  return Eigen::Vector3d(values[0], values[1], values[2]);
}

Eigen::Matrix3d RotationFromDegrees(const std::vector<double>& rotation_vector_deg) {
  constexpr double kRadPerDeg = 3.14159265358979323846 / 180.0;
  return core::ExpSO3Matrix(Eigen::Vector3d(kRadPerDeg * ToVector3(rotation_vector_deg)));
}

}  // namespace

void LawnmowerConfig::Validate() const {
  RequirePositive(lane_length, "lane_length");
  RequirePositive(lane_spacing, "lane_spacing");
  core::RequireConfig(lanes >= 1, "lanes",
                      "must be at least 1 (got " + std::to_string(lanes) + ")");
}

void SpiralConfig::Validate() const {
  RequirePositive(start_radius, "start_radius");
  RequirePositive(pitch, "pitch");
  core::RequireConfig(max_radius > start_radius, "max_radius",
                      "must be larger than start_radius (got " + Number(max_radius) + ")");
}

void FlightConfig::Validate() const {
  RequirePositive(duration_s, "duration_s");
  RequireNonNegative(start_offset_s, "start_offset_s");
  for (const auto& [value, key] :
       {std::pair{duration_s, "duration_s"}, std::pair{start_offset_s, "start_offset_s"}}) {
    core::RequireConfig(
        value <= kMaxDurationS, key,
        "must be at most " + Number(kMaxDurationS) + " s (got " + Number(value) + ")");
  }
  RequireSize(start, 2, "start");
  RequirePositive(altitude, "altitude");
  RequirePositive(start_altitude, "start_altitude");
  RequirePositive(descent_altitude, "descent_altitude");
  RequirePositive(speed, "speed");
  RequirePositive(vertical_speed, "vertical_speed");
  RequireNonNegative(initial_hover_s, "initial_hover_s");
  RequireNonNegative(final_hover_s, "final_hover_s");
  RequirePositive(knot_spacing_s, "knot_spacing_s");
  RequireSize(center, 2, "center");
  core::ValidateSection("lawnmower", lawnmower);
  core::ValidateSection("spiral", spiral);
  RequirePositive(max_yaw_rate_deg_s, "max_yaw_rate_deg_s");
  core::RequireConfig(
      landing_target.empty() || landing_target.size() == 2, "landing_target",
      "must be empty or [x, y] (got " + std::to_string(landing_target.size()) + " numbers)");
}

void VibrationConfig::Validate() const {
  RequirePositive(rotor_hz, "rotor_hz");
  RequireNonNegative(rotor_wander_hz, "rotor_wander_hz");
  RequirePositive(rotor_wander_time_s, "rotor_wander_time_s");
  for (const auto& [values, key] : {std::pair{&accel_amplitudes, "accel_amplitudes"},
                                    std::pair{&gyro_amplitudes, "gyro_amplitudes"}}) {
    core::RequireConfig(values->size() % 3 == 0, key,
                        "must hold x y z per harmonic, a multiple of 3 numbers (got " +
                            std::to_string(values->size()) + ")");
    for (const double amplitude : *values) RequireNonNegative(amplitude, key);
  }
}

void SensorConfig::Validate() const {
  core::RequireConfig(width > 0 && height > 0, "width",
                      "the image size must be positive (got " + std::to_string(width) + "x" +
                          std::to_string(height) + ")");
  RequirePositive(camera_rate_hz, "camera_rate_hz");
  RequirePositive(fx, "fx");
  RequirePositive(fy, "fy");
  core::RequireConfig(
      distortion.empty() || distortion.size() == 4, "distortion",
      "must be empty or k1 k2 p1 p2 (got " + std::to_string(distortion.size()) + " numbers)");
  RequirePositive(baseline, "baseline");
  RequireSize(T_body_cam0, 16, "T_body_cam0");
  Eigen::Matrix4d T;
  for (int i = 0; i < 16; ++i) T(i / 4, i % 4) = T_body_cam0[i];
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const double orthogonality =
      (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  core::RequireConfig(orthogonality <= core::kRigidTransformTolerance && R.determinant() > 0.0 &&
                          T.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1)),
                      "T_body_cam0", "must be a rigid transform (rotation, translation; 0 0 0 1)");
  RequireNonNegative(photometric_noise_sigma, "photometric_noise_sigma");
  core::RequireConfig(exposure_variation >= 0.0 && exposure_variation < 1.0, "exposure_variation",
                      "must be in [0, 1) (got " + Number(exposure_variation) + ")");
  RequirePositive(exposure_period_s, "exposure_period_s");
  RequireNonNegative(exposure_time_s, "exposure_time_s");
  core::RequireConfig(exposure_time_s < 1.0 / camera_rate_hz, "exposure_time_s",
                      "must be shorter than the camera period, " + Number(1.0 / camera_rate_hz) +
                          " s (got " + Number(exposure_time_s) + ")");
  core::RequireConfig(
      motion_blur_max_samples >= 1 && motion_blur_max_samples % 2 == 1, "motion_blur_max_samples",
      "must be an odd number, at least 1 (got " + std::to_string(motion_blur_max_samples) + ")");
  RequirePositive(imu_rate_hz, "imu_rate_hz");
  RequireNonNegative(gyro_noise_density, "gyro_noise_density");
  RequireNonNegative(gyro_random_walk, "gyro_random_walk");
  RequireNonNegative(accel_noise_density, "accel_noise_density");
  RequireNonNegative(accel_random_walk, "accel_random_walk");
  RequireSize(initial_gyro_bias, 3, "initial_gyro_bias");
  RequireSize(initial_accel_bias, 3, "initial_accel_bias");
  core::ValidateSection("vibration", vibration);
  core::RequireConfig(std::isfinite(imu_residual_start_s), "imu_residual_start_s",
                      "must be a number (got " + Number(imu_residual_start_s) + ")");
}

core::CameraCalibration SensorConfig::Camera(int index) const {
  core::CameraCalibration camera;
  camera.name = index == 0 ? "cam0" : "cam1";
  camera.width = width;
  camera.height = height;
  camera.rate_hz = camera_rate_hz;
  camera.fx = fx;
  camera.fy = fy;
  camera.cx = cx;
  camera.cy = cy;
  if (!distortion.empty()) {
    camera.distortion_model = core::DistortionModel::kRadialTangential;
    camera.distortion = distortion;
  }
  Eigen::Matrix4d T;
  for (int i = 0; i < 16; ++i) T(i / 4, i % 4) = T_body_cam0[i];
  camera.T_body_cam = core::SE3d::FromMatrix(T);
  if (index == 1) {
    camera.T_body_cam = camera.T_body_cam *
                        core::SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(baseline, 0, 0));
  }
  return camera;
}

core::ImuCalibration SensorConfig::Imu() const {
  core::ImuCalibration imu;
  imu.rate_hz = imu_rate_hz;
  imu.gyro_noise_density = gyro_noise_density;
  imu.gyro_random_walk = gyro_random_walk;
  imu.accel_noise_density = accel_noise_density;
  imu.accel_random_walk = accel_random_walk;
  return imu;
}

void FaultConfig::Validate() const {
  RequireProbability(drop_frame_probability, "drop_frame_probability");
  RequireProbability(drop_right_probability, "drop_right_probability");
  core::RequireConfig(imu_gaps >= 0, "imu_gaps",
                      "must be at least 0 (got " + std::to_string(imu_gaps) + ")");
  RequirePositive(imu_gap_duration_s, "imu_gap_duration_s");
  RequireNonNegative(timestamp_jitter_s, "timestamp_jitter_s");
  core::RequireConfig(std::isfinite(camera_time_offset_s) && std::abs(camera_time_offset_s) < 1.0,
                      "camera_time_offset_s",
                      "must be within (-1, 1) s (got " + Number(camera_time_offset_s) + ")");
  RequireFinite(calibration_focal_error_px, "calibration_focal_error_px");
  RequireSize(calibration_principal_point_error_px, 2, "calibration_principal_point_error_px");
  RequireSize(calibration_distortion_error, 4, "calibration_distortion_error");
  RequireSize(calibration_rotation_error_deg, 3, "calibration_rotation_error_deg");
  RequireSize(calibration_translation_error_m, 3, "calibration_translation_error_m");
  RequireFinite(calibration_baseline_error_m, "calibration_baseline_error_m");
  RequireSize(calibration_stereo_rotation_error_deg, 3, "calibration_stereo_rotation_error_deg");
}

void OutputConfig::Validate() const {
  core::RequireConfig(png_compression >= 0 && png_compression <= 9, "png_compression",
                      "must be in 0..9 (got " + std::to_string(png_compression) + ")");
  core::RequireConfig(images || !depth, "depth", "needs output.images: true");
}

void SimulationConfig::Validate() const {
  core::RequireConfig(seed >= 0, "seed", "must be at least 0 (got " + std::to_string(seed) + ")");
  core::RequireConfig(start_time_ns >= core::kNsPerSecond, "start_time_ns",
                      "must be at least 1000000000 (got " + std::to_string(start_time_ns) + ")");
  core::ValidateSection("scene", scene);
  core::ValidateSection("landing_truth", landing_truth);
  core::ValidateSection("flight", flight);
  core::ValidateSection("sensors", sensors);
  core::ValidateSection("faults", faults);
  core::ValidateSection("output", output);
  // Clipped at 3 sigma, jitter below half a frame period keeps the stamps increasing.
  const double half_period_s = 0.5 / sensors.camera_rate_hz;
  core::RequireConfig(3.0 * faults.timestamp_jitter_s < half_period_s, "faults.timestamp_jitter_s",
                      "3 sigma must stay below half a camera period, " + Number(half_period_s) +
                          " s (got " + Number(faults.timestamp_jitter_s) + ")");
  core::RequireConfig(
      sensors.imu_rate_hz >= sensors.camera_rate_hz, "sensors.imu_rate_hz",
      "must be at least sensors.camera_rate_hz (got " + Number(sensors.imu_rate_hz) + ")");
  const core::CameraCalibration written = WrittenCamera(0);
  core::RequireConfig(written.fx > 0.0 && written.fy > 0.0, "faults.calibration_focal_error_px",
                      "must leave the written focal lengths positive (got " +
                          Number(faults.calibration_focal_error_px) + ")");
  core::RequireConfig(sensors.baseline + faults.calibration_baseline_error_m > 0.0,
                      "faults.calibration_baseline_error_m",
                      "must leave the written baseline positive (got " +
                          Number(faults.calibration_baseline_error_m) + " with sensors.baseline " +
                          Number(sensors.baseline) + ")");
}

core::CameraCalibration SimulationConfig::WrittenCamera(int index) const {
  SensorConfig written = sensors;
  written.fx += faults.calibration_focal_error_px;
  written.fy += faults.calibration_focal_error_px;
  written.cx += faults.calibration_principal_point_error_px[0];
  written.cy += faults.calibration_principal_point_error_px[1];
  const bool distortion_error =
      std::any_of(faults.calibration_distortion_error.begin(),
                  faults.calibration_distortion_error.end(), [](double e) { return e != 0.0; });
  if (distortion_error) {
    written.distortion.resize(4, 0.0);
    for (int i = 0; i < 4; ++i) written.distortion[i] += faults.calibration_distortion_error[i];
  }
  Eigen::Matrix4d T;
  for (int i = 0; i < 16; ++i) T(i / 4, i % 4) = sensors.T_body_cam0[i];
  T.topLeftCorner<3, 3>() =
      T.topLeftCorner<3, 3>() * RotationFromDegrees(faults.calibration_rotation_error_deg);
  T.topRightCorner<3, 1>() += ToVector3(faults.calibration_translation_error_m);
  for (int i = 0; i < 16; ++i) written.T_body_cam0[i] = T(i / 4, i % 4);
  written.baseline += faults.calibration_baseline_error_m;
  core::CameraCalibration camera = written.Camera(index);
  if (index == 1) {
    const core::CameraCalibration cam0 = written.Camera(0);
    const Eigen::Matrix3d R_cam0_cam1 =
        RotationFromDegrees(faults.calibration_stereo_rotation_error_deg);
    camera.T_body_cam = cam0.T_body_cam * core::SE3d(Eigen::Quaterniond(R_cam0_cam1),
                                                     Eigen::Vector3d(written.baseline, 0, 0));
  }
  return camera;
}

}  // namespace perch::sim
