#pragma once
// Config of a simulated flight (the `perch simulate` scenario file): the flight plan, the
// sensor rig, optional fault injection and the scene, nested in SimulationConfig. Keys and
// checks follow core/config.h. SI units unless the key names another (`_deg`, `_s`).
// World frame: z up, gravity -9.81 m/s^2 along z; the terrain lies around z = 0.

#include <cstdint>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/config.h"
#include "sim/scene_config.h"

namespace perch::sim {

enum class SurveyPattern { kLawnmower, kSpiral };
enum class YawMode { kAlongTrack, kFixed };

// Parallel lanes of `lane_length` along the pattern heading, `lane_spacing` apart; after
// the last lane the pattern is flown back in reverse, as often as the time allows.
struct LawnmowerConfig {
  double lane_length = 40.0;
  double lane_spacing = 4.0;
  int lanes = 5;

  template <class V>
  void Visit(V& v) {
    v("lane_length", lane_length);
    v("lane_spacing", lane_spacing);
    v("lanes", lanes);
  }
  void Validate() const;
};

// Archimedean spiral around the pattern center, from `start_radius` out to `max_radius`
// with `pitch` between turns, then back in, as often as the time allows.
struct SpiralConfig {
  double start_radius = 2.0;
  double max_radius = 20.0;
  double pitch = 8.0;

  template <class V>
  void Visit(V& v) {
    v("start_radius", start_radius);
    v("max_radius", max_radius);
    v("pitch", pitch);
  }
  void Validate() const;
};

// The flight: initial hover over `start`, climb from `start_altitude` to `altitude` (a
// take-off when it starts low), the flight to the first pattern point and the survey
// pattern at `altitude` and `speed`, an optional transit to `landing_target`, the descent to
// `descent_altitude` and a final hover. The pattern gets whatever time the other parts
// leave of `duration_s` (its last leg is cut short). The position is a quintic B-spline
// over this piecewise-linear plan, so corners are rounded over about 3 `knot_spacing_s`.
// In-flight start: with `start_offset_s` > 0 the plan is that much longer and the recorded
// flight (t = 0 of IMU, frames and ground truth) begins that far into it; the end of the
// plan (descent, final hover) stays at the end of the recording. With initial_hover_s: 0
// and start_offset_s of at least 3 knot spacings, the vehicle is already at `speed` at t = 0.
// Take-off: the flight must keep 0.3 m above the terrain, except that until it first gets
// there it may be lower (above the ground) within 0.5 m of where it starts; so it can start
// on the ground, e.g. at start_altitude 0.3 over ground at 0.1 m.
struct FlightConfig {
  // An hour: what a small UAV flies on one charge. Longer plans (and start offsets) are
  // refused, since the simulation holds the whole IMU and ground-truth streams in memory.
  static constexpr double kMaxDurationS = 3600.0;

  double duration_s = 90.0;
  double start_offset_s = 0.0;
  std::vector<double> start = {0.0, 0.0};  // [x, y]; the scene keeps the origin clear
  double altitude = 5.0;                   // low enough for stereo landing maps (docs/mapping.md)
  double start_altitude = 5.0;
  double descent_altitude = 4.0;
  double speed = 2.5;
  double vertical_speed = 1.0;
  double initial_hover_s = 3.0;
  double final_hover_s = 3.0;
  double knot_spacing_s = 1.0;
  SurveyPattern pattern = SurveyPattern::kLawnmower;
  std::vector<double> center = {0.0, 0.0};  // pattern center [x, y]
  double heading_deg = 0.0;                 // lane direction, counter-clockwise from +x
  LawnmowerConfig lawnmower;
  SpiralConfig spiral;
  YawMode yaw_mode = YawMode::kAlongTrack;
  double yaw_deg = 0.0;                // the yaw of kFixed
  double max_yaw_rate_deg_s = 45.0;    // turn rate of kAlongTrack between legs
  std::vector<double> landing_target;  // [x, y] to descend over; empty: where the pattern ends

  template <class V>
  void Visit(V& v) {
    v("duration_s", duration_s);
    v("start_offset_s", start_offset_s);
    v("start", start);
    v("altitude", altitude);
    v("start_altitude", start_altitude);
    v("descent_altitude", descent_altitude);
    v("speed", speed);
    v("vertical_speed", vertical_speed);
    v("initial_hover_s", initial_hover_s);
    v("final_hover_s", final_hover_s);
    v("knot_spacing_s", knot_spacing_s);
    v.Choice("pattern", pattern,
             {{"lawnmower", SurveyPattern::kLawnmower}, {"spiral", SurveyPattern::kSpiral}});
    v("center", center);
    v("heading_deg", heading_deg);
    v("lawnmower", lawnmower);
    v("spiral", spiral);
    v.Choice("yaw_mode", yaw_mode,
             {{"along_track", YawMode::kAlongTrack}, {"fixed", YawMode::kFixed}});
    v("yaw_deg", yaw_deg);
    v("max_yaw_rate_deg_s", max_yaw_rate_deg_s);
    v("landing_target", landing_target);
  }
  void Validate() const;
};

// Rotor vibration added to the IMU readings: harmonics n = 1, 2, ... of the rotor speed,
//   accel_i += s^2 sum_n accel_amplitudes[3 (n - 1) + i] sin(n phi(t) + theta_n,i)
// for body axes i = x, y, z (peak m/s^2), and the same for the gyro (peak rad/s), with
//   phi(t) = 2 pi integral of f dt,   f(t) = rotor_hz s(t) + w(t),
//   s = sqrt(|specific force| / g) when follow_thrust (rotor speed grows with the square
//       root of the thrust, imbalance forces with the speed squared), else s = 1,
//   w an Ornstein-Uhlenbeck drift of the rotor speed: std rotor_wander_hz, correlation
//       time rotor_wander_time_s (motor control and airflow; 0 Hz: none).
// The random phases theta and the drift come from the seed, on their own stream. Readings
// are point samples at the IMU rate: a harmonic above imu_rate_hz / 2 aliases to
// |n f - k imu_rate_hz|, as rotor vibration does on real MAVs (EuRoC's ADIS16448 filters
// internally, but not enough to stop it). An axis of a harmonic has std amplitude / sqrt(2).
// Empty amplitude lists (the default) leave the readings unchanged.
struct VibrationConfig {
  double rotor_hz = 90.0;  // at hover thrust; EuRoC's IMU residual peaks near 87-98 Hz
  bool follow_thrust = true;
  double rotor_wander_hz = 0.0;
  double rotor_wander_time_s = 2.0;
  std::vector<double> accel_amplitudes;  // x y z per harmonic, peak m/s^2
  std::vector<double> gyro_amplitudes;   // x y z per harmonic, peak rad/s

  template <class V>
  void Visit(V& v) {
    v("rotor_hz", rotor_hz);
    v("follow_thrust", follow_thrust);
    v("rotor_wander_hz", rotor_wander_hz);
    v("rotor_wander_time_s", rotor_wander_time_s);
    v("accel_amplitudes", accel_amplitudes);
    v("gyro_amplitudes", gyro_amplitudes);
  }
  void Validate() const;
  bool enabled() const { return !accel_amplitudes.empty() || !gyro_amplitudes.empty(); }
};

// The stereo camera pair and the IMU. Defaults are close to EuRoC's MAV rig (752x480,
// f = 458 px, 11 cm baseline, 20 Hz cameras, 200 Hz ADIS16448 noise), with the pair looking
// straight down: cam0 z = -body z, image top towards body +x. cam1 sits `baseline` along
// cam0's x axis with the same orientation and intrinsics (an ideal, rectified pair).
// The IMU frame is the body frame (EuRoC's state_groundtruth_estimate0 convention).
struct SensorConfig {
  int width = 752;
  int height = 480;
  double camera_rate_hz = 20.0;
  double fx = 458.0;
  double fy = 458.0;
  double cx = 375.5;
  double cy = 239.5;
  std::vector<double> distortion;  // radial-tangential k1 k2 p1 p2; empty: none
  double baseline = 0.11;
  // Row-major 4x4 T_body_cam0 (EuRoC T_BS).
  std::vector<double> T_body_cam0 = {0.0,  -1.0, 0.0,  0.05,   //
                                     -1.0, 0.0,  0.0,  0.055,  //
                                     0.0,  0.0,  -1.0, -0.05,  //
                                     0.0,  0.0,  0.0,  1.0};
  double photometric_noise_sigma = 2.0;  // intensity levels (0-255) per pixel
  // Exposure: gain = 1 + exposure_variation * sin(2 pi t / exposure_period_s + phase), the
  // same for both cameras, phase from the seed; 0 keeps the exposure constant.
  double exposure_variation = 0.0;
  double exposure_period_s = 10.0;
  // Motion blur: each image integrates the scene over exposure_time_s centred on its
  // capture time, as the mean of an odd number of renders spread evenly over the exposure,
  // enough for steps of at most 1 px of image motion (estimated from the ground plane under
  // the camera) and at most motion_blur_max_samples (odd). 0 s: sharp images, one render.
  double exposure_time_s = 0.0;
  int motion_blur_max_samples = 9;
  double imu_rate_hz = 200.0;
  double gyro_noise_density = 1.6968e-4;  // rad/s/sqrt(Hz)
  double gyro_random_walk = 1.9393e-5;    // rad/s^2/sqrt(Hz)
  double accel_noise_density = 2.0e-3;    // m/s^2/sqrt(Hz)
  double accel_random_walk = 3.0e-3;      // m/s^3/sqrt(Hz)
  bool imu_noise = true;                  // false: exact readings, biases stay at their start
  std::vector<double> initial_gyro_bias = {0.002, -0.001, 0.0015};
  std::vector<double> initial_accel_bias = {0.02, -0.03, 0.05};
  VibrationConfig vibration;
  // Replay of a real IMU residual (sim/imu_residual.h): sample k of the flight gets the
  // residual sample (first + k) mod n added, cycling; first is imu_residual_start_s into the
  // residual, or chosen from the seed when negative. The path is a residual CSV
  // (WriteImuResidual) or an EuRoC dataset folder with imu0 and state_groundtruth_estimate0,
  // whose residual is computed when the simulation starts; relative paths are relative to
  // the working directory (as scene.texture.image_path). Empty: no replay. The residual's
  // rate must match imu_rate_hz. Vibration and replay are added whether or not imu_noise is
  // set, and the ground-truth biases do not include them.
  std::string imu_residual_file;
  double imu_residual_start_s = -1.0;

  template <class V>
  void Visit(V& v) {
    v("width", width);
    v("height", height);
    v("camera_rate_hz", camera_rate_hz);
    v("fx", fx);
    v("fy", fy);
    v("cx", cx);
    v("cy", cy);
    v("distortion", distortion);
    v("baseline", baseline);
    v("T_body_cam0", T_body_cam0);
    v("photometric_noise_sigma", photometric_noise_sigma);
    v("exposure_variation", exposure_variation);
    v("exposure_period_s", exposure_period_s);
    v("exposure_time_s", exposure_time_s);
    v("motion_blur_max_samples", motion_blur_max_samples);
    v("imu_rate_hz", imu_rate_hz);
    v("gyro_noise_density", gyro_noise_density);
    v("gyro_random_walk", gyro_random_walk);
    v("accel_noise_density", accel_noise_density);
    v("accel_random_walk", accel_random_walk);
    v("imu_noise", imu_noise);
    v("initial_gyro_bias", initial_gyro_bias);
    v("initial_accel_bias", initial_accel_bias);
    v("vibration", vibration);
    v("imu_residual_file", imu_residual_file);
    v("imu_residual_start_s", imu_residual_start_s);
  }
  void Validate() const;

  // The calibrations written to sensor.yaml.
  core::CameraCalibration Camera(int index) const;  // 0: cam0, 1: cam1
  core::ImuCalibration Imu() const;
};

// Faults for robustness studies; all off by default. Camera stamps are written as
// true capture time + camera_time_offset_s + jitter (one draw per pair, both images),
// so an estimator must find t_imu = t_cam - offset.
// Calibration errors: images are rendered with the true calibration (sensors), while the
// sensor.yaml files get the true values plus these errors: fx and fy + focal_error_px, (cx,
// cy) + principal_point_error_px, k1 k2 p1 p2 + distortion_error (a nonzero error writes a
// distortion model even where the truth has none), R_body_cam0 * Exp(rotation_error_deg)
// (a rotation vector in cam0's frame), p_body_cam0 + translation_error_m (body frame), and
// cam1 = cam0 * (Exp(stereo_rotation_error_deg), baseline + baseline_error_m along x).
struct FaultConfig {
  double drop_frame_probability = 0.0;  // both images of a pair missing
  double drop_right_probability = 0.0;  // only cam1's image missing
  int imu_gaps = 0;                     // gaps placed at random in the IMU stream
  double imu_gap_duration_s = 0.1;
  double timestamp_jitter_s = 0.0;  // std of the camera stamp jitter, clipped at 3 sigma
  double camera_time_offset_s = 0.0;
  double calibration_focal_error_px = 0.0;
  std::vector<double> calibration_principal_point_error_px = {0.0, 0.0};
  std::vector<double> calibration_distortion_error = {0.0, 0.0, 0.0, 0.0};
  std::vector<double> calibration_rotation_error_deg = {0.0, 0.0, 0.0};
  std::vector<double> calibration_translation_error_m = {0.0, 0.0, 0.0};
  double calibration_baseline_error_m = 0.0;
  std::vector<double> calibration_stereo_rotation_error_deg = {0.0, 0.0, 0.0};

  template <class V>
  void Visit(V& v) {
    v("drop_frame_probability", drop_frame_probability);
    v("drop_right_probability", drop_right_probability);
    v("imu_gaps", imu_gaps);
    v("imu_gap_duration_s", imu_gap_duration_s);
    v("timestamp_jitter_s", timestamp_jitter_s);
    v("camera_time_offset_s", camera_time_offset_s);
    v("calibration_focal_error_px", calibration_focal_error_px);
    v("calibration_principal_point_error_px", calibration_principal_point_error_px);
    v("calibration_distortion_error", calibration_distortion_error);
    v("calibration_rotation_error_deg", calibration_rotation_error_deg);
    v("calibration_translation_error_m", calibration_translation_error_m);
    v("calibration_baseline_error_m", calibration_baseline_error_m);
    v("calibration_stereo_rotation_error_deg", calibration_stereo_rotation_error_deg);
  }
  void Validate() const;
};

struct OutputConfig {
  bool images = true;  // false: calibration, IMU, ground truth and landing truth only
  // mav0/cam0/depth/<t>.png: 16-bit disparity * 256 of cam0 (0 = no surface).
  bool depth = false;
  int png_compression = 1;  // cv::IMWRITE_PNG_COMPRESSION, 0-9; 1 is fast and still small

  template <class V>
  void Visit(V& v) {
    v("images", images);
    v("depth", depth);
    v("png_compression", png_compression);
  }
  void Validate() const;
};

// One seed drives everything; each consumer (scene, IMU, faults, image noise, exposure,
// IMU gaps, vibration, residual start) draws from its own stream derived from it
// (sim/imu_simulator.h DeriveSeed).
struct SimulationConfig {
  int64_t seed = 1;
  int64_t scene_seed = -1;  // >= 0: the scene's own seed, to vary the noise over one scene
  // Stamp of t = 0 (2001-09-09); at least 1 s, so camera_time_offset_s keeps stamps positive.
  int64_t start_time_ns = 1'000'000'000'000'000'000;
  SceneConfig scene;
  LandingTruthConfig landing_truth;
  FlightConfig flight;
  SensorConfig sensors;
  FaultConfig faults;
  OutputConfig output;

  template <class V>
  void Visit(V& v) {
    v("seed", seed);
    v("scene_seed", scene_seed);
    v("start_time_ns", start_time_ns);
    v("scene", scene);
    v("landing_truth", landing_truth);
    v("flight", flight);
    v("sensors", sensors);
    v("faults", faults);
    v("output", output);
  }
  void Validate() const;

  // The calibration written to camN/sensor.yaml: sensors.Camera(index) with the faults'
  // calibration errors.
  core::CameraCalibration WrittenCamera(int index) const;
};

}  // namespace perch::sim
