# Visual-inertial sliding window: stereo reprojection + IMU preintegration factors,
# marginalization with first-estimate Jacobians.
# Pipeline config of `perch run`: run (tools/pipeline_config.h), frontend
# (frontend/visual/visual_frontend_config.h) and backend (backend/backend_config.h)
# sections; keys left out keep their defaults, and the run folder's config.yaml lists
# every key with the value used.
run:
  gyro_rotation_prior: true
frontend:
  keyframe:
    # The frontend reprojects at most 250 map points per frame (one per grid cell), most
    # of them from older keyframes, so the newest keyframe's share of them is a poor
    # overlap measure; translation over depth and parallax decide instead.
    min_tracked_fraction: 0.3
backend:
  factors:
    visual:
      enabled: true
      # The frontend sigmas (1 px corners) x 0.15: consistent (NEES 6) on simulated images;
      # calibrate a real camera by the NEES of a flight with ground truth (docs/vio.md).
      pixel_sigma_scale: 0.15
      min_observing_keyframes: 2
      loss:
        type: huber
        threshold_sigmas: 2.0
    imu:
      enabled: true
      preintegration:
        gravity_m_s2: 9.81
        reintegration_gyro_bias_rad_s: 0.01
        reintegration_accel_bias_m_s2: 0.1
      loss:
        type: none
    icp:
      enabled: false
      information_scale: 1.0
      loss:
        type: cauchy
        threshold_sigmas: 3.0
    # Camera-IMU time offset td (t_imu = t_camera - td) as a state; off: the autodiff IMU
    # factor it needs makes the window update slower (docs/vio.md).
    time_offset:
      enabled: false
      initial_s: 0.0
      prior_sigma_s: 0.02
    priors:
      enabled: true
      pose: true
      velocity: true
      biases: true
      position_sigma_m: 0.01
      roll_pitch_sigma_rad: 0.02
      yaw_sigma_rad: 0.01
      velocity_sigma_m_s: 0.5
      gyro_bias_sigma_rad_s: 0.01
      accel_bias_sigma_m_s2: 0.2
  window:
    size: 10
    marginalization: true
    first_estimate_jacobians: true
  solver:
    type: window_schur
    max_iterations: 8
    num_threads: 1
    function_tolerance: 1.0e-4  # about 4 of 8 iterations (docs/backend.md: solver tolerances)
    initial_trust_region_radius: 1.0e12  # near Gauss-Newton: 1e4 froze a good IMU's biases
    deterministic: true
  batch:
    enabled: false
    solver:
      type: sparse_schur
      max_iterations: 30
      num_threads: 1
      function_tolerance: 1.0e-4  # docs/backend.md: solver tolerances
      deterministic: true
  health:
    max_gyro_bias_rad_s: 0.5
    max_accel_bias_m_s2: 3.0
    max_speed_m_s: 50.0
  initialization:
    static_start:
      window_s: 1.0
      # Spinning rotors shake the IMU: about 1.1 m/s^2 std on EuRoC's still start.
      max_accel_std_m_s2: 1.5
      max_gyro_std_rad_s: 0.2  # and about 0.085 rad/s on the gyro
      max_gravity_error_m_s2: 0.5
      max_visual_motion_m: 0.02  # the frames must stand still too (constant velocity reads g)
    moving_start:
      min_keyframes: 5
      estimate_scale: false
      min_accel_excitation_m_s2: 0.2
      max_gravity_error_m_s2: 1.0
