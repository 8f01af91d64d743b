# Sealing a free-form closed edge: a periodic spline through eight waypoints,
# tilt, in-plane turn and position free.
name: contour_spline
description: "Free-form closed edge, spline through 8 waypoints, lap 10-12 s, tilt, turn and position free"
path:
  kind: spline
  waypoints_mm: [[160.0, 0.0], [110.0, 90.0], [10.0, 110.0], [-90.0, 140.0], [-160.0, 50.0], [-130.0, -70.0], [-30.0, -60.0], [70.0, -110.0]]
lap_time_s: {min_s: 10.0, max_s: 12.0}
