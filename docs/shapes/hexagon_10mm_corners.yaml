# A hexagon of 200 mm sides with 10 mm corners, lap 14-16 s: planned with the
# 24-knot spline, as the square (docs/method.md §4).
name: hexagon_10mm_corners
description: "A hexagon of 200 mm sides with 10 mm corners, lap 14-16 s, tilt and position free"
path: {kind: rounded_polygon, corner_radius_mm: 10.0,
       vertices_mm: [[200.0, 0.0], [100.0, 173.2], [-100.0, 173.2], [-200.0, 0.0],
                     [-100.0, -173.2], [100.0, -173.2]]}
lap_time_s: {min_s: 14.0, max_s: 16.0}
