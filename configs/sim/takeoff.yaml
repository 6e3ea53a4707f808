# A 40 s flight that starts on the ground: 3 s standing at 0.3 m (the body's height on its
# legs, below the 0.3 m clearance the rest of the flight keeps), a vertical climb to 5 m
# at 1 m/s, a lawn-mower survey, a descent to 4 m and a hover. The cameras see the ground
# from about 0.2 m at first: disparity about 250 px, and the ground texture (1 cm texels,
# scene.texture.texel_size_m) magnified 20 times, so the first seconds show little detail.
seed: 1
scene:
  terrain:
    size_x_m: 60.0
    size_y_m: 60.0
flight:
  duration_s: 40.0
  start: [0.0, 0.0]        # the scene keeps the origin clear of obstacles
  altitude: 5.0
  start_altitude: 0.3      # take-off
  descent_altitude: 4.0
  speed: 2.5
  vertical_speed: 1.0
  initial_hover_s: 3.0     # standing still: static initialization
  final_hover_s: 2.0
  knot_spacing_s: 1.0
  pattern: lawnmower
  center: [0.0, 0.0]
  lawnmower:
    lane_length: 24.0
    lane_spacing: 4.0
    lanes: 3
  yaw_mode: along_track
