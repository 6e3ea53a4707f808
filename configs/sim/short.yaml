# A 12 s flight for quick checks: 3 s hover, one 16 m lane and the turn into the next at 8 m over a
# 40 x 40 m scene (about 240 stereo pairs).
seed: 1
scene:
  terrain:
    size_x_m: 40.0
    size_y_m: 40.0
flight:
  duration_s: 12.0
  start: [-8.0, -3.0]      # the start of the first lane
  altitude: 8.0
  start_altitude: 8.0
  descent_altitude: 8.0    # no descent
  speed: 2.5
  initial_hover_s: 3.0      # the B-spline leaves rest ~2 s before the hover ends; static init needs 1 s
  final_hover_s: 1.0
  knot_spacing_s: 1.0
  pattern: lawnmower
  lawnmower:
    lane_length: 16.0
    lane_spacing: 6.0
    lanes: 2
  yaw_mode: along_track
