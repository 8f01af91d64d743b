# docs/method.md §4.4 reference case 3: r = 0.15 m, lap 9-10 s, horizontal plane:
# alpha fixed at 0, x_c and z_c free (gamma = 0, y_c = 0 fixed).
name: circle_r15_horizontal
description: "Circle r = 0.15 m, lap 9-10 s, horizontal (alpha = 0), position free"
path: {kind: circle, radius_mm: 150.0}
lap_time_s: {min_s: 9.0, max_s: 10.0}
placement:
  alpha_deg: {free: false}   # held at its value, 0: the horizontal plane
# The reference circles' own: one start on shorter grids (the defaults' six
# starts are for shapes, whose in-plane turn is free too).
solver: {starts: 1, grid_points: 30, refine_grid_points: 60}
