# What a task file leaves out (formats/task_file.py). A task file needs only
#
#   name: my_task
#   path: {kind: circle, radius_mm: 150.0}
#   lap_time_s: {min_s: 9.0, max_s: 10.0}
#
# and any field below it wants otherwise; a section may give only the fields
# it changes, e.g. placement: {alpha_deg: {free: false, value: 30.0}}.
description: ""
robot_file: ""                 # empty: the package's models/irb1600_6_12.yaml
model: planning3               # or arm6: all six joints, the tool held to the path (docs/method.md §6)
objective: energy              # or time: the shortest lap within every limit
optimiser_friction: true_energy   # or penalised: the thesis's plan, as it is
profile: {kind: fourier, order: 5}   # n of (4.16): a_0 .. a_4; or {kind: spline, order: N knots}
power:
  model: abs_per_joint
  regenerative_efficiency: 0.0
  smoothing_W: 0.1             # |x| ~ sqrt(x^2 + 0.1^2) in the optimiser
  # |.| ~ sqrt(x^2 + d^2) in the true-energy stage [W]: within d of |x| a joint,
  # so a lap of T seconds is off by at most 3 d T (0.08 J at 26 s). The search's
  # smoothing_W (0.1 W) adds ~d a joint for every second a joint's power is near
  # zero, which makes slow laps look dearer than they are (measured on
  # rectangle_glue: its true-energy stage ends at 24 s with 0.1 W, at 26 s, 0.3 J
  # cheaper, with 1e-3 W and with 1e-5 W alike).
  true_energy_smoothing_W: 1.0e-3
# Each variable: fixed at value, or free in [lower, upper] with random starts
# drawn in [start_lower, start_upper] (docs/method.md §4: x_c > 0, z_c <= 0.6 m).
# The tilt, the in-plane turn and the centre's x and z are free, gamma and
# y_c fixed at 0. free: null is free unless the path is a circle (a turn in
# its plane moves no point of a circle off it).
placement:
  alpha_deg: {free: true, value: 0.0, lower: 0.0, upper: 90.0, start_lower: 0.0, start_upper: 90.0}
  beta_deg: {free: null, value: 0.0, lower: -180.0, upper: 180.0, start_lower: -90.0, start_upper: 90.0}
  gamma_deg: {free: false, value: 0.0, lower: -90.0, upper: 90.0, start_lower: 0.0, start_upper: 0.0}
  x_c_m: {free: true, value: 0.0, lower: 0.0, upper: 1.5, start_lower: 0.4, start_upper: 1.0}
  y_c_m: {free: false, value: 0.0, lower: -1.0, upper: 1.0, start_lower: 0.0, start_upper: 0.0}
  z_c_m: {free: true, value: 0.0, lower: -0.5, upper: 1.5, start_lower: -0.3, start_upper: 0.6}
  # The six-axis cell's tool spin about its axis: its x axis in the work object, from the
  # path frame's x, about the normal (docs/method.md §6.2); free only with model: arm6.
  spin_deg: {free: false, value: 0.0, lower: -180.0, upper: 180.0, start_lower: -180.0, start_upper: 180.0}
limits:
  min_path_speed_rad_s: 0.1    # theta_dot >= this: never stop, never reverse
  jerk_bound_rad_s3: []        # empty: no jerk bounds; else one per joint 1-3 (arm6: or 1-6)
  reach_min_m: 0.345           # shoulder distance of every path point (4.28)-(4.31)
  reach_max_m: 1.075
  elbow: elbow_up
collision:
  tool_radius_mm: 30.0         # the tool: a sphere at the TCP (planning3), the flange-to-TCP cylinder (arm6)
  clearance_mm: 10.0           # every watched pair at least this far apart (robot/collision.py)
tool:                          # the six-axis cell's tool and how it is held (docs/method.md §6)
  file: glue_gun_1_5kg.yaml    # a tool file (RAPID's tooldata): beside the task file, or one in models/
  lead_deg: 0.0                # the tool axis tilted from the plane's normal toward the travel (push > 0)
  q5_margin_deg: 5.0           # |q5| at least this through the lap: clear of the wrist singularity
  wrist_flip: false            # the wrist branch: q5 > 0 (false) or q5 < 0
  tip_mm: 40.0                 # the tool from its TCP that may touch the part (the nozzle); the rest keeps clearance_mm from it
cell:                          # the six-axis cell's obstacles (docs/method.md §6.5)
  workpiece_margin_mm: 20.0    # the part: a plate under the path, its outline's bounding rectangle grown by this
  workpiece_thickness_mm: 10.0
  boxes: []                    # fixed boxes, base frame: [{name, size_mm, centre_mm, rpy_deg}]
solver:
  name: snopt                  # or ipopt (SNOPT measured 2-3x faster on these problems)
  screen_samples: 400          # placements screened at constant speed before any local solve
  starts: 6                    # local solves from the best distinct screened placements (beta free: one start misses by up to 8 %)
  seed: 1
  grid_points: 40              # theta grid of the multi-start search
  refine_grid_points: 80       # theta grid of the refinement from the best start
  check_factor: 10             # constraints re-checked on a grid this much denser than that
  report_grid_points: 3001     # reported energy: a grid independent of the optimiser's
  max_iterations: 300
  stall_iterations: 80         # a start (its feasibility phase included) not converged in this many is cut
  back_off_iterations: 60      # a back-off round of the refinement (bounds tightened) not converged in this many is cut
  tolerance: 1.0e-7            # optimality tolerance of the refinement (the plan)
  start_tolerance: 1.0e-3      # of the search-grid solves: they only rank the starts (null: tolerance)
  lbfgs_history: 20            # IPOPT limited_memory_max_history (quasi-Newton memory)
  back_off_rounds: 3           # re-solves with bounds tightened by a dense-grid violation
  bend_weight: 1.0             # refinement grid 1 + this x curvature / mean curvature denser (0: uniform)
  # An energy plan of a Fourier profile that breaks an acceleration or jerk bound (too smooth to
  # slow down at each of many tight corners) is planned again with a spline profile of this many
  # knots (0: never; docs/method.md §4: a 100 mm square with 5 mm corners, a ten-pointed star and a
  # hexagon with 10 mm corners plan with 24 and not with the five cosines, in 4.9-14.8 s of search).
  free_form_knots: 24
