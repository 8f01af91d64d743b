# A ten-pointed star with 15 mm corners, lap 14-16 s: its five-cosine start
# breaks joint acceleration a little (0.12 rad/s²), its refinement fails, and
# the 24-knot spline plans it (docs/method.md §4).
name: star_15mm_corners
description: "A ten-pointed star with 15 mm corners, lap 14-16 s, tilt and position free"
path: {kind: rounded_polygon, corner_radius_mm: 15.0,
       vertices_mm: [[150, 0], [46, 34], [46, 143], [-18, 56], [-121, 88], [-57, 0],
                     [-121, -88], [-18, -56], [46, -143], [46, -34]]}
lap_time_s: {min_s: 14.0, max_s: 16.0}
