# Default `perch simulate` scenario: a 90 s lawn-mower survey at 5 m over the default
# 60 x 60 m scene, EuRoC-like stereo + IMU, no faults. Keys left out keep their built-in
# defaults (sim/flight_config.h, sim/scene_config.h); `scenario.yaml` in the output folder
# lists every key with the value used.
seed: 1
scene:
  terrain:
    size_x_m: 60.0
    size_y_m: 60.0
flight:
  duration_s: 90.0
  start: [0.0, 0.0]        # the scene keeps the origin clear of obstacles
  # Low enough for landing maps: the 11 cm stereo baseline gives 6 px of disparity at
  # half resolution from 5 m, 2.5 px from 10 m (docs/mapping.md).
  altitude: 5.0
  start_altitude: 5.0      # already in the air
  descent_altitude: 4.0
  speed: 2.5
  vertical_speed: 1.0
  initial_hover_s: 3.0      # the B-spline leaves rest ~2 s before the hover ends; static init needs 1 s
  final_hover_s: 3.0
  knot_spacing_s: 1.0
  pattern: lawnmower
  center: [0.0, 0.0]
  heading_deg: 0.0
  lawnmower:
    lane_length: 40.0
    lane_spacing: 4.0      # half the 8 m image footprint across the track at 5 m
    lanes: 5
  yaw_mode: along_track
  max_yaw_rate_deg_s: 45.0
sensors:
  width: 752
  height: 480
  camera_rate_hz: 20.0
  fx: 458.0
  fy: 458.0
  cx: 375.5
  cy: 239.5
  baseline: 0.11
  photometric_noise_sigma: 2.0
  imu_rate_hz: 200.0
  gyro_noise_density: 1.6968e-04
  gyro_random_walk: 1.9393e-05
  accel_noise_density: 2.0e-03
  accel_random_walk: 3.0e-03
output:
  images: true
  depth: false
  png_compression: 1
