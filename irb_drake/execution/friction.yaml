# Friction identification (scripts/identify_friction.py) and the simulated
# experiment that produces its logs (scripts/friction_experiment.py).
experiment:
  # The simulated robot: the data file's, with this friction instead -- on
  # purpose not the data file's (docs/method.md §2.4 model per joint 1-3), so that an
  # identification shows it finds the robot's friction, not the file's.
  robot_friction:
    - {Fs_Nm: 41.0, Fc_Nm: 27.5, Fv_Nm_s_rad: 10.2, ws_rad_s: 0.0110}
    - {Fs_Nm: 35.0, Fc_Nm: 28.4, Fv_Nm_s_rad: 9.1, ws_rad_s: 0.0045}
    - {Fs_Nm: 28.0, Fc_Nm: 18.5, Fv_Nm_s_rad: 8.4, ws_rad_s: 0.0075}
  # The experiment plan (the thesis's): each joint in turn, the others resting
  # at the pose, at each speed a run one way and a run back.
  pose_deg: [0.0, 0.0, 0.0]
  speeds_rad_s: {min: 0.002, max: 1.0, count: 14}   # log-spaced
  steady_s: 1.5               # each run at constant speed (shorter where travel_deg binds)
  travel_deg: 50.0            # the largest excursion of one run
  ramp_s: 0.3                 # each speed change: a cosine ramp of this duration
  # What the log of a real IRC5 looks like: its controller sample and noise.
  log_period_s: 0.004032
  torque_noise_Nm: 0.5        # white, standard deviation per sample
  seed: 1
identification:
  # A steady run: one of joints 1-3 moving (the others below still_speed),
  # its acceleration below steady_acceleration, its speed within
  # speed_tolerance of the run's median, at least min_steady_s long.
  still_speed_rad_s: 1.0e-4
  steady_acceleration_rad_s2: 0.02
  speed_tolerance: 0.02
  min_steady_s: 0.3
  # A direction gets its own fit with at least this many runs; else the runs
  # of both directions are fitted together (the model is symmetric).
  min_runs_per_direction: 6
  # The runs must reach into the Stribeck region (ws is 0.005-0.05 rad/s on
  # an arm joint) and a decade above it, where Fc and Fv show; and the fit
  # must match the runs' means to within this many times their noise (the
  # scatter of a run's samples over the square root of their number): logs
  # at one speed, only fast ones, zero or negated torque are refused.
  slowest_run_at_most_rad_s: 0.02
  fastest_run_at_least_rad_s: 0.2
  residual_at_most_noise_times: 20.0
