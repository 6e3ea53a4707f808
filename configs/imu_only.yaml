# IMU-only window (dead reckoning with priors): no landmarks, so the Schur solvers have
# nothing to eliminate and a dense normal-equation solver is used. Keys and bounds:
# backend/backend_config.h.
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
