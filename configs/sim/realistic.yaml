# A 40 s lawn-mower survey at 5 m that is as hard as a real MAV, for robustness studies:
# - IMU: EuRoC V1_01's real residual (its rotor vibration, noise and unmodelled errors,
#   sim/imu_residual.h) replayed on top of the white noise and bias walk, plus a synthetic
#   rotor vibration of the same size. Together the IMU is about 1.4 times as disturbed as
#   EuRoC's in flight (accel std about 1.5, 0.7, 1.2 m/s^2 per axis); drop one of the two
#   for EuRoC's level. imu_residual_file is relative to the working directory: run from the
#   repository root with ../shared/data beside it. Without the shared data, set
#   imu_residual_file: "" (the vibration alone then matches EuRoC's in-flight level).
# - cameras: EuRoC cam0's radial-tangential distortion, auto-exposure swings of +-30 %,
#   8 ms exposures with motion blur (2-3 px along the track, more in the turns), and a
#   written calibration that is slightly off (focal length, principal point, distortion,
#   camera-IMU rotation and translation, stereo baseline and relative rotation).
seed: 1
scene:
  terrain:
    size_x_m: 60.0
    size_y_m: 60.0
flight:
  duration_s: 40.0
  start: [0.0, 0.0]        # the scene keeps the origin clear of obstacles
  altitude: 5.0
  start_altitude: 5.0
  descent_altitude: 4.0
  speed: 2.5
  vertical_speed: 1.0
  initial_hover_s: 3.0     # the B-spline leaves rest ~2 s before the hover ends; static init needs 1 s
  final_hover_s: 2.0
  knot_spacing_s: 1.0
  pattern: lawnmower
  center: [0.0, 0.0]
  lawnmower:
    lane_length: 24.0
    lane_spacing: 4.0
    lanes: 3
  yaw_mode: along_track
sensors:
  distortion: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]  # EuRoC cam0
  photometric_noise_sigma: 2.0
  exposure_variation: 0.3
  exposure_period_s: 8.0
  exposure_time_s: 0.008
  motion_blur_max_samples: 9
  # Fitted to EuRoC's in-flight residual (tests/sim/imu_residual_data_test.cc): the rotor
  # fundamental near 87 Hz, its second harmonic aliased from 174 Hz to about 26 Hz.
  vibration:
    rotor_hz: 87.0
    follow_thrust: true
    rotor_wander_hz: 3.0
    rotor_wander_time_s: 1.0
    accel_amplitudes: [1.50, 0.55, 1.20,   0.15, 0.45, 0.10]  # x y z of harmonics 1, 2 [m/s^2]
    gyro_amplitudes: [0.010, 0.065, 0.012,   0.014, 0.005, 0.005]  # [rad/s]
  imu_residual_file: ../shared/data/euroc/V1_01_easy_micro
  imu_residual_start_s: -1.0  # from the seed
faults:
  calibration_focal_error_px: 1.0
  calibration_principal_point_error_px: [0.8, -0.6]
  calibration_distortion_error: [0.002, -0.001, 0.0, 0.0]
  calibration_rotation_error_deg: [0.15, -0.1, 0.2]
  calibration_translation_error_m: [0.003, -0.002, 0.002]
  calibration_baseline_error_m: 0.0005
  calibration_stereo_rotation_error_deg: [0.02, -0.03, 0.01]
