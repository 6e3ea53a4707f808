# Visual-only sliding window: stereo reprojection factors; the first pose prior fixes the
# 6-dof gauge. Keys and bounds: backend/backend_config.h.
factors:
  visual:
    enabled: true
    pixel_sigma_scale: 1.0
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
  type: dense_schur
  max_iterations: 8
  num_threads: 1
  function_tolerance: 1.0e-6
  deterministic: true
batch:
  enabled: false
