# A 5-minute flight for drift studies: take-off from 1 m at the origin, a spiral survey
# at 5 m flown out and in (about 800 m, turns 4 m apart), a descent to 3 m and a hover
# (6000 stereo pairs). 5 m as for the default survey: from 12 m the 11 cm baseline leaves
# 4 px of disparity and the map of flat ground is 5-6 cm thick even with the true poses.
seed: 1
scene:
  terrain:
    size_x_m: 60.0
    size_y_m: 60.0
flight:
  duration_s: 300.0
  start: [0.0, 0.0]
  altitude: 5.0
  start_altitude: 1.0      # take-off
  descent_altitude: 3.0
  speed: 3.0
  vertical_speed: 1.0
  initial_hover_s: 3.0      # the B-spline leaves rest ~2 s before the hover ends; static init needs 1 s
  final_hover_s: 5.0
  knot_spacing_s: 1.0
  pattern: spiral
  center: [0.0, 0.0]
  spiral:
    start_radius: 3.0
    max_radius: 18.0
    pitch: 4.0
  yaw_mode: along_track
