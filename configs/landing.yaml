# perch landing --config: how a map cloud is judged for landing (landing/landing_map.h).
# World frame z up; lengths in metres. The thresholds match the simulator's landing truth
# defaults (sim/scene_config.h, LandingTruthConfig), so `--truth` compares like with like.
cell_size_m: 0.1          # elevation grid cell
max_grid_size_m: 200.0    # the grid covers the cloud's x-y extent, at most this per axis
landing:
  vehicle_radius_m: 0.3
  margin_m: 0.1           # footprint radius = vehicle_radius_m + margin_m
  max_slope_deg: 10.0
  max_roughness_m: 0.02   # RMS residual to the footprint's plane
  max_step_m: 0.05        # largest height jump between neighbouring cells
  step_noise_sigmas: 0.25 # ... less this many standard errors of the jump (map noise)
  min_coverage: 0.9       # observed fraction of the footprint; below: unknown
  min_cell_points: 1      # points a cell needs to count as observed
  max_rejected_fraction: 0.3  # more of a cell rejected: unknown (perch run: dense stereo's gate; clouds have none)
  min_clearance_m: 0.0    # candidate sites: distance to the nearest non-safe cell
  clearance_saturation_m: 2.0
  candidate_separation_m: 2.0
  max_candidates: 10
