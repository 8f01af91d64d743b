# Gluing a window frame: a 400 x 300 mm rectangle with 40 mm corners,
# tilt, in-plane turn and position free.
name: rectangle_glue
description: "Rounded rectangle 400 x 300 mm, corner radius 40 mm, lap 24-26 s, tilt, turn and position free"
path:
  kind: rounded_polygon
  vertices_mm: [[-200.0, -150.0], [200.0, -150.0], [200.0, 150.0], [-200.0, 150.0]]
  corner_radius_mm: 40.0     # curvature-continuous blends (docs/method.md)
lap_time_s: {min_s: 24.0, max_s: 26.0}
