# docs/method.md §4.4 reference case 2: r = 0.10 m, lap 5-6 s,
# alpha, x_c, z_c free (gamma = 0, y_c = 0 fixed).
name: circle_r10
description: "Circle r = 0.10 m, lap 5-6 s, tilt and position free"
path: {kind: circle, radius_mm: 100.0}
lap_time_s: {min_s: 5.0, max_s: 6.0}
# The reference circles' own: one start on shorter grids (the defaults' six
# starts are for shapes, whose in-plane turn is free too).
solver: {starts: 1, grid_points: 30, refine_grid_points: 60}
