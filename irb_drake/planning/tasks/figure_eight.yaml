# A figure eight (a lemniscate of Gerono through 12 waypoints, 300 x 150 mm)
# that crosses itself at the path-frame origin; tilt, turn and position free.
name: figure_eight
description: "Figure eight 300 x 150 mm, spline through 12 waypoints, lap 9-11 s, tilt, turn and position free"
path:
  kind: spline
  waypoints_mm: [[150.0, 0.0], [129.9, -65.0], [75.0, -65.0], [0.0, -0.0], [-75.0, 65.0], [-129.9, 65.0], [-150.0, 0.0], [-129.9, -65.0], [-75.0, -65.0], [-0.0, -0.0], [75.0, 65.0], [129.9, 65.0]]
lap_time_s: {min_s: 9.0, max_s: 11.0}
