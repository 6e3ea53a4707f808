# vio_icp followed by batch smoothing of the whole flight with all factors (batch.enabled);
# otherwise as vio_icp.yaml.
# Pipeline config of `perch run`: run (tools/pipeline_config.h), frontend
# (frontend/visual/visual_frontend_config.h) and backend (backend/backend_config.h)
# sections; keys left out keep their defaults, and the run folder's config.yaml lists
# every key with the value used.
run:
  gyro_rotation_prior: true
  build_map: true
frontend:
  keyframe:
    # The frontend reprojects at most 250 map points per frame (one per grid cell), most
    # of them from older keyframes, so the newest keyframe's share of them is a poor
    # overlap measure; translation over depth and parallax decide instead.
    min_tracked_fraction: 0.3
icp:
  enabled: true
  target_keyframes: 3          # local map of the last 3 keyframes' clouds
  min_constrained_directions: 3
  max_rms_m: 0.1
  max_intensity_rms: 30.0      # gray levels (photometric alignments): texture that does not match
  max_correction_m: 0.3        # farther from the estimate: a wrong minimum, dropped
  max_correction_deg: 3.0
  # Loop closures: also align to the archived keyframe nearest in the world (cloud
  # centroids within 2 m, at least 20 s older) and its 2 neighbours in time, with the
  # ground texture; this is what lowers drift (frontend/icp/icp_frontend.h).
  loop_max_distance_m: 2.0
  loop_min_age_s: 20.0
  loop_target_keyframes: 3
  registration:
    method: point_to_plane     # point_to_plane | pcl_nl_icp | pcl_gicp
    voxel_size_m: 0.1
    max_correspondence_distance_m: 0.5
    max_iterations: 30
    translation_epsilon_m: 0.0005
    rotation_epsilon_deg: 0.01
    normal_neighbors: 10
    normal_radius_m: 1.0
    robust_scale_m: 0.03
    max_source_points: 3000
    min_points: 50
    min_inliers: 50
    min_inlier_fraction: 0.2
    min_sigma_m: 0.01
    intensity_weight_m: 0.012  # loop closures align texture: a gray level weighs as 12 mm
    degeneracy:
      min_eigenvalue_ratio: 0.02
      min_eigenvalue: 0.001
mapping:
  dense_stereo:
    method: bm                 # sgbm | sgbm_3way | bm (mapping/mapping_config.h: why bm)
    downsample: 2              # half resolution: 4x faster
    num_disparities: 32        # at the matching resolution: ranges from about 0.8 m
    block_size: 9
    uniqueness_ratio: 10
    speckle_window: 50
    speckle_range: 2
    lr_max_diff: 1
    min_range_m: 0.3
    max_range_m: 20.0
    voxel_size_m: 0.0          # every point: 5 cm voxels cost recall (0.38 -> 0.29)
    pixel_stride: 3            # of the matching pixels (every 6th input pixel)
    refine_half_px: 10         # sub-pixel re-fit on 21x21 windows at full resolution
    max_residual_ratio: 1.6    # drop ground whose windows fit worse than flat ground does
    residual_half_window: 6    # (plants); mapping/dense_stereo.h
    intensity_blur_px: 3.0     # points' gray levels from the blurred image (photometric ICP)
  voxel_map:
    voxel_size_m: 0.05
    extent_m: 200.0
    max_voxels: 20000000
landing:
  cell_size_m: 0.1
  max_grid_size_m: 200.0
  landing:
    vehicle_radius_m: 0.3
    margin_m: 0.1
    max_slope_deg: 10.0
    max_roughness_m: 0.02
    max_step_m: 0.05
    step_noise_sigmas: 0.25   # less this many standard errors (landing/landing_map.h)
    min_coverage: 0.9
    min_cell_points: 1
    max_rejected_fraction: 0.3  # cells with more of their points gated by dense stereo are unknown
    min_clearance_m: 0.0
    clearance_saturation_m: 2.0
    candidate_separation_m: 2.0
    max_candidates: 10
backend:
  factors:
    visual:
      enabled: true
      pixel_sigma_scale: 1.0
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
      enabled: true
      # The registration's information counts its ~3000 point residuals as independent;
      # stereo depth errors are correlated over a cloud (sub-pixel disparity bias), so a
      # cloud is worth far fewer. 1e-3 measured least harmful (issue 6 note).
      information_scale: 0.001
      loss:
        type: cauchy
        threshold_sigmas: 3.0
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
    deterministic: true
  batch:
    enabled: true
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
    moving_start:
      min_keyframes: 5
      estimate_scale: false
      min_accel_excitation_m_s2: 0.2
      max_gravity_error_m_s2: 1.0
