# A 40 s recording that starts in flight: the plan begins 5 s earlier at the start of the
# first lane, without a hover, so at t = 0 the vehicle is 12.5 m into that lane at 2.5 m/s
# (5 s is more than the 3 knot spacings the spline needs to reach constant speed). An
# estimator gets no static initialization. The recording ends with the spline coming to rest
# over the last 3 s, without a descent.
seed: 1
scene:
  terrain:
    size_x_m: 60.0
    size_y_m: 60.0
flight:
  duration_s: 40.0
  start_offset_s: 5.0
  start: [-15.0, -4.0]     # the start of the first lane
  altitude: 5.0
  start_altitude: 5.0
  descent_altitude: 5.0    # no descent
  speed: 2.5
  initial_hover_s: 0.0
  final_hover_s: 0.0
  knot_spacing_s: 1.0
  pattern: lawnmower
  center: [0.0, 0.0]
  lawnmower:
    lane_length: 30.0
    lane_spacing: 4.0
    lanes: 3
  yaw_mode: along_track
