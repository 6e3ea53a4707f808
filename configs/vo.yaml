# Visual-only sliding window: stereo reprojection factors; the first pose prior fixes the
# 6-dof gauge.
# Pipeline config of `perch run`: run (tools/pipeline_config.h), frontend
# (frontend/visual/visual_frontend_config.h) and backend (backend/backend_config.h)
# sections; keys left out keep their defaults, and the run folder's config.yaml lists
# every key with the value used.
run:
  gyro_rotation_prior: false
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
      enabled: false
    icp:
      enabled: false
    priors:
      enabled: true
      pose: true
      position_sigma_m: 0.01
      roll_pitch_sigma_rad: 0.01
      yaw_sigma_rad: 0.01
  window:
    size: 10
    marginalization: true
    first_estimate_jacobians: true
  solver:
    type: window_schur
    max_iterations: 8
    num_threads: 1
    function_tolerance: 1.0e-4  # about 4 of 8 iterations (docs/backend.md: solver tolerances)
    deterministic: true
  batch:
    enabled: false
