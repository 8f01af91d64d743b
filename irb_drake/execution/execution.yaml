# Execution settings (docs/method.md §4): controller, plant model error, ABB baseline,
# simulation, RAPID export and the yearly-cost figures of the report.
controller:
  period_s: 0.004032          # IRC5 controller sample time (docs/method.md §5.1)
  delay_samples: 3            # input-output delay, 3 samples = 0.012096 s
  # Gains of the error dynamics y'' + (Kd + Kp D) y' + Kp y = 0 (the prediction
  # over the delay D adds Kp D to the damping): omega_n = 40 rad/s, damping
  # ratio 0.74. The sampled loop with its delay must let an error die out: its
  # spectral radius (execution/controller.py, loop_spectral_radius) is 0.944
  # here, and a file above 0.99 is refused. Kp 1600 / Kd 80, critically damped
  # without the delay, gives 1.0022: holding a pose, a 1 mrad error grew to
  # 0.18 rad in 10 s (2500 / 100, 1.062, chatters at once). Measured on the
  # circle_r15 plan (10.000 s lap): 0.056 mm RMS nominally, 2.2 mm with the
  # +10 % mass / +20 % friction plant; Kp 400 / Kd 40: 0.12 and 7.9 mm.
  # Per axis 1-6 (a three-joint run reads 1-3; an arm6 run all six). CHOICE: the
  # wrist's are the arm's: the loop's stability does not depend on the inertia.
  kp_1_s2: [1600.0, 1600.0, 1600.0, 1600.0, 1600.0, 1600.0]   # position gain [1/s^2]
  kd_1_s: [40.0, 40.0, 40.0, 40.0, 40.0, 40.0]                # velocity gain [1/s]
  # Velocity at which the controller evaluates its friction model tau_f:
  # "measured" (the method's tau_f(q_dot), predicted over the delay) or
  # "reference" (phi' theta_dot, a feed-forward).
  friction_velocity: measured
  # Time keeping of the optimised motion's reference, 0..1 (0: off, the pure
  # path-parameterised controller of the method): theta is pulled toward the
  # plan's theta(t) by this fraction of the lag. CHOICE: on by default, as a
  # production cell keeps its cycle time. Measured on circle_r15 with the
  # +10 % mass / +20 % friction plant: off, the 10.000 s lap is not done
  # within 1.5 times its time; 0.2: 10.040 s; 0.5: 10.010 s; 1.0: 10.004 s;
  # RMS TCP error 2.2 mm throughout.
  time_keeping_gain: 0.5
plant:
  # The simulated robot may differ from the controller's model (model error).
  mass_scale: 1.0
  friction_scale: 1.0
baseline:
  # The ABB baseline's lap: "plan" runs it at the optimised plan's own lap time
  # (a fair comparison: the same cycle time), "fixed" at lap_time_s (the
  # thesis's two MoveC with \T:=5 each, 10 s a lap, whatever the task).
  lap_time: plan
  lap_time_s: 10.0
  ramps: false                # smooth start from / stop to rest around the laps
  ramp_time_s: 1.0
simulation:
  # The simulated friction is the docs/method.md §2.4 model with sign(q_dot) regularised
  # as tanh(q_dot / stiction_velocity) -- a continuous-time integrator cannot
  # integrate the jump of sign() (it stalls in stick-slip chatter). 0.01 rad/s
  # is the smallest round value at which the friction curve of every joint is
  # monotonic (no negative damping from the Stribeck dip); at 0.005 rad/s
  # joints 1 and 3 still have slopes of -418 and -327 N m s/rad.
  # The controller's model uses the same friction (plant = model when nominal).
  stiction_velocity_rad_s: 0.01
  # The integrator, as Drake's SimulatorConfig: its error-controlled RK3 at
  # this accuracy. The controller's samples end a step anyway; a largest step
  # equal to the sample period would leave a step of one rounding error
  # (1e-16 s) before many samples (381 of 2444 on a circle_r15 lap), three
  # derivatives each.
  simulator: {integration_scheme: runge_kutta3, accuracy: 1.0e-4, max_step_size: 0.01,
              use_error_control: true}
  # Error control that wants a step below this stops the run with one line
  # (the simulation stalls) instead of crawling on for hours. Measured on
  # circle_r15 constant-speed laps: the smallest step a lap needs is 7.7e-5 s
  # at a 0.5 s lap, 2.3e-4 s at 10 s. With the unstable gains Kd 80 (see
  # controller), the least-energy flat baseline on some Monte Carlo robots
  # went 1e-4 -> 1.6e-6 s within half a simulated second and then crawled on.
  min_step_s: 1.0e-6
  log_period_s: 0.004032
  # An executed lap counts as inside the task's lap window within this much:
  # a dozen controller samples. A plan at the window's edge executes within
  # about 0.1 % of its lap time (the arm's lag under time keeping).
  lap_window_tolerance_s: 0.05
rapid:
  speed: v100
  zone: z10
  tool: tool0                 # each move gets \T:= its share of the baseline's lap time
  # The tool's z axis is the plane's normal tilted by this much, toward the side
  # that keeps the wrist away from q5 = 0 (output/rapid.py). Measured on the
  # circle_r15 plan: untilted, q5 is 9-16 deg in the optimised plane and axis 4
  # turns a full circle per lap; tilted 30 deg, q5 stays near 40 deg.
  tool_tilt_deg: 30.0
  # MoveL chords of a spline or contour, and a polygon corner's MoveC, stay
  # this close to the path (a glue bead's tolerance is about 0.5-1 mm).
  chord_tolerance_mm: 0.5
  # A work cycle's planned move is written as MoveAbsJ through joint targets
  # on its path, as many as keep the joint-space chords between them this
  # close to it (output/rapid.py). Measured on the demo cycle's moves: 8
  # targets a move leave 1.5 deg, 16 leave 0.49 deg.
  joint_chord_tolerance_deg: 0.5
  # The controller's predefined zonedata, name: TCP zone radius (pzone_tcp) in
  # mm (ABB's Technical reference manual, RAPID Instructions, Functions and
  # Data types: zonedata). A move's zone is `zone`, or the largest of these
  # within half of the shorter move it joins, or fine.
  zones_mm: {z0: 0.3, z1: 1.0, z5: 5.0, z10: 10.0, z15: 15.0, z20: 20.0, z30: 30.0,
             z40: 40.0, z50: 50.0, z60: 60.0, z80: 80.0, z100: 100.0, z150: 150.0,
             z200: 200.0}
economics:
  # The comparison's yearly energy, cost and CO2. They are of the mechanical
  # energy at the joints (the model's sum |tau_j q_dot_j|): drive, motor and
  # controller losses and the cabinet's standby power are not in it.
  # "own_power": each motion's own mean power x operating_hours_per_year.
  # "thesis_reference": the thesis's reference (docs/method.md §5.3: a robot
  # using 300 kWh a day, 77 t CO2 a year) given to the flat baseline, the
  # other motions scaled by their mean power -- a figure of the thesis, not of
  # these motions.
  basis: own_power
  # CHOICE: two 8-hour shifts on 250 working days a year; set your cell's.
  operating_hours_per_year: 4000.0
  # The thesis's electricity price.
  price_nok_per_kwh: 0.305
  # The thesis's emission factor: 77 t CO2 a year for 300 kWh a day (109 500
  # kWh) by the US EPA calculator, i.e. a US grid mix; set your grid's.
  co2_kg_per_kwh: 0.703
  # thesis_reference only: the reference robot's energy a day and CO2 a year.
  reference_kwh_per_day: 300.0
  reference_co2_t_per_year: 77.0
