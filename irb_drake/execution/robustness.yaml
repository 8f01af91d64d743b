# Monte Carlo robustness (scripts/robustness.py): how the simulated robot may
# differ from the data file. Each sample draws every quantity below; the plan
# and the controller keep the data file's model.
masses:
  relative_std: 0.05           # each link's mass (and inertia) x N(1, this)
com:
  std_mm: 5.0                  # each link's c.o.m. moved by N(0, this) per axis
friction:
  # A common factor for joints 1-3, log-normal: exp(N(0, this)) ...
  scale_log_std: 0.15
  # ... times each parameter (Fs, Fc, Fv, ws) of each joint x N(1, this).
  parameter_relative_std: 0.05
payload:
  min_kg: 0.0                  # uniform in [min, max], at the data file's payload c.o.m.
  max_kg: 2.0
laps: 1                        # laps of each motion per sample
seed: 1
