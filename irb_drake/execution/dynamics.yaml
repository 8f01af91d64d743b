# The excitation run and the identification of the six-joint dynamics
# (irb-drake excitation, irb-drake identify-dynamics; docs/method.md §7).
excitation:
  # The run starts and ends at rest at this pose (joints 1-6); keep it where
  # the arm may stand, away from the cell's boxes.
  pose_deg: [0.0, 10.0, -10.0, 0.0, 30.0, 0.0]
  harmonics: 5                # per joint, of the base period
  period_s: 12.0              # the base period: the run repeats it
  periods: 8                  # whole periods: 96 s of excitation
  grid_points: 24             # per period: the criterion, torque and clearance
  check_points: 600           # per period: joint range, speed, acceleration
  speed_fraction: 0.6         # of each joint's datasheet speed
  # CHOICE: the datasheet gives no accelerations; these keep the drives far
  # from their torque while exciting the inertias.
  acceleration_rad_s2: [2.0, 2.0, 2.5, 5.0, 5.0, 6.0]
  torque_fraction: 0.7        # of each joint's torque bound (the wrist: its URDF effort)
  clearance_mm: 30.0          # to the cell, the plinth, the floor and itself
  joint_margin_deg: 5.0       # inside each joint range
  amplitude_rad: 0.15         # of a random start's coefficients, before it is scaled to fit
  random_candidates: 50       # random feasible runs the design starts from and is judged by
  max_iterations: 60          # SNOPT major iterations
  seed: 1
  # The RAPID module: MoveAbsJ to joint targets close enough that the
  # straight joint moves between them stay within this of the design.
  rapid_chord_deg: 0.05
  rapid_zone: z1
simulation:
  # The log a controller would write: every 4.032 ms (an IRC5's sample),
  # torque with white noise of this standard deviation.
  log_period_s: 0.004032
  torque_noise_Nm: 0.5
  seed: 2
identification:
  filter_window_s: 0.08       # Savitzky-Golay window of the derivatives
  filter_order: 4             # its polynomial order
  decimate: 5                 # every 5th filtered sample enters the estimate
  friction_min_speed_rad_s: 0.02   # slower samples leave their joint's rows
  min_duration_s: 20.0        # shorter logs are refused
  min_travel_deg: 5.0         # each joint must move at least this much
  clipped_fraction: 0.02      # torque held at its peak for more of the log: clipped
  saturated_fraction: 0.999   # torque this close to a drive's bound (joints 1-3): saturated
  gap_factor: 1.5             # a step this many times the median sample time: a gap
  prior_weight: 1.0e-6        # the pull towards the prior, relative to each parameter's data
  pseudo_inertia_margin: 1.0e-7    # each body's pseudo-inertia >= this x identity [SI]
  poorly_identified_relative_std: 0.3   # a base parameter with more is named poorly excited
