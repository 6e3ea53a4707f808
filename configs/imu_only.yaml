# IMU-only window (dead reckoning with priors): no landmarks, so the Schur solvers have
# nothing to eliminate and a dense normal-equation solver is used. Keys and bounds:
# backend/backend_config.h.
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
      enabled: false
    imu:
      enabled: true
      loss:
        type: none
    icp:
      enabled: false
    priors:
      enabled: true
      pose: true
      velocity: true
      biases: true
      velocity_sigma_m_s: 0.1
  window:
    size: 10
    marginalization: true
    first_estimate_jacobians: true
  solver:
    type: dense_normal_cholesky
    max_iterations: 8
    num_threads: 1
    deterministic: true
  batch:
    enabled: false
    solver:
      type: sparse_normal_cholesky
