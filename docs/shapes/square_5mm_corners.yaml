# A 100 mm square with 5 mm corners, lap 5-6 s: five cosines cannot slow the
# tool at each corner (their best start breaks joint acceleration by about
# 7 rad/s² on the dense grid); the 24-knot spline plans it (docs/method.md §4).
name: square_5mm_corners
description: "A 100 mm square with 5 mm corners, lap 5-6 s, tilt and position free"
path: {kind: rounded_polygon, corner_radius_mm: 5.0,
       vertices_mm: [[-50, -50], [50, -50], [50, 50], [-50, 50]]}
lap_time_s: {min_s: 5.0, max_s: 6.0}
