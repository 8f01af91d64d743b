"""The time-optimal lap, cross-checked by Drake's own TOPP-RA.

The planner minimises the lap time with the task's ``objective: time``
(program.py): the same program, the lap time T = integral d theta / h as the
cost, every limit but the lap window kept. :func:`toppra_lap` solves the
same question on the same joint path with Drake's
``pydrake.multibody.optimization.Toppra`` -- the time-optimal path
parameterization by reachability analysis, a bang-bang profile on a fine
grid instead of a few Fourier terms -- so that the two can be compared:

* the path is the task's joint path phi(theta) at the placement, a cubic
  Hermite spline through phi and phi' at ``grid_points`` knots over one lap,
  started half a step off theta = 0 (Toppra's forward pass can fail at a
  knot where a joint's path derivative is exactly zero, as at theta = 0 and
  pi on a circle);
* the limits are the joint speed limits, the acceleration bounds and the
  torque bounds; Toppra's torque is rigid-body only, so friction cannot be
  folded in (at these speeds the torques stay far from their bounds);
* a lap that starts and ends at the same path speed v: the largest v for
  which ``SolvePathParameterization(v, v)`` finds a solution, found by
  bisection (it returns None otherwise, and says why only in the drake log,
  silenced meanwhile);
* Toppra's per-knot problem now and then fails on one grid and not on the
  next (measured on a circle_r15 time-optimal plan: "failed to find the
  maximum path acceleration at knot 1499/2000" with 2000 knots, a lap with
  1999 and 2001 whose times agree to 2e-7): a grid that finds no lap even
  from rest is replaced by the next one, up to GRID_ATTEMPTS grids.

Toppra's grid converges from above, about 1e-4 relative at 2000 points a lap.
"""

from __future__ import annotations

import dataclasses
import logging

import numpy as np
from pydrake.multibody.optimization import Toppra
from pydrake.trajectories import PiecewisePolynomial

from irb_drake.planning.optimiser.evaluation import Plan
from irb_drake.planning.optimiser.search import plan
from irb_drake.planning.problem.constraints import JointAcceleration, JointSpeed, JointTorque
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.profiles import Profile
from irb_drake.planning.problem.task import Objective, Task, fixed_at, with_overrides, with_profile

BISECTIONS = 12          # boundary speed to 2^-12 of its bracket
GRID_POINTS = 2000
GRID_ATTEMPTS = 3        # grids of GRID_POINTS, + 1, + 2 knots (module docstring)


class ToppraError(RuntimeError):
    """Toppra found no lap at any boundary speed."""


@dataclasses.dataclass(frozen=True)
class ToppraLap:
    """Toppra's time-optimal lap at one placement."""
    lap_time: float            # [s]
    boundary_speed: float      # theta_dot where the lap starts and ends [rad/s]
    grid_points: int


def _toppra(task: Task, placement: Placement, grid_points: int) -> tuple:
    """The Toppra problem, the joint path at its knots, and the spline and
    robot it refers to (the binding does not keep them alive: the caller must)."""
    step = 2 * np.pi / grid_points
    theta = step * (np.arange(grid_points + 1) + 0.5)
    path = task.arm.path(task, theta).at(placement)
    spline = PiecewisePolynomial.CubicHermite(theta, path.q.T, path.dq.T)
    robot = task.arm.robot(task.robot)
    toppra = Toppra(spline, robot.plant, theta)
    n = robot.num_joints
    # The registry's bounds (constraints.py), each over the joints it bounds;
    # a joint it leaves unbounded (the wrist's acceleration and torque: the
    # robot file has none) is free here too.
    for limit, add in ((JointSpeed, toppra.AddJointVelocityLimit),
                       (JointAcceleration, toppra.AddJointAccelerationLimit),
                       (JointTorque, toppra.AddJointTorqueLimit)):
        bound = limit.of(task)
        lower, upper = np.full(n, -np.inf), np.full(n, np.inf)
        lower[:len(bound.lower)], upper[:len(bound.upper)] = bound.lower, bound.upper
        add(lower, upper)
    return toppra, path, (spline, robot)


def toppra_lap(task: Task, placement: Placement, grid_points: int = GRID_POINTS) -> ToppraLap:
    """Toppra's shortest lap [s] that starts and ends at one path speed (module
    docstring), at ``placement``, on ``grid_points`` a lap (or the next grid
    that finds one, up to GRID_ATTEMPTS grids).

    Raises:
        ToppraError: no boundary speed gives a solution (not even from rest)
            on any of the grids.
    """
    for points in range(grid_points, grid_points + GRID_ATTEMPTS):
        lap = _toppra_lap(task, placement, points)
        if lap is not None:
            return lap
    raise ToppraError(f"Toppra found no lap even from rest to rest on grids of {grid_points}.."
                      f"{grid_points + GRID_ATTEMPTS - 1} knots (the drake log says why; rerun "
                      f"with it on)")


def _toppra_lap(task: Task, placement: Placement, grid_points: int) -> ToppraLap | None:
    """:func:`toppra_lap` on one grid of ``grid_points`` knots; None where
    Toppra finds no lap on it even from rest to rest."""
    toppra, path, _alive = _toppra(task, placement, grid_points)
    # An upper bound of the boundary speed: the joint speed limits at the first knot.
    with np.errstate(divide="ignore"):
        high = float(np.min(JointSpeed.of(task).upper / np.abs(path.dq[0])))
    # pydrake sends Drake's C++ log to Python's "drake" logger.
    drake_log = logging.getLogger("drake")
    log_level = drake_log.level
    drake_log.setLevel(logging.CRITICAL + 1)
    try:
        best = toppra.SolvePathParameterization(0.0, 0.0)
        if best is None:
            return None
        low, speed = 0.0, 0.0
        for _ in range(BISECTIONS):
            middle = 0.5 * (low + high)
            s = toppra.SolvePathParameterization(middle, middle)
            if s is None:
                high = middle
            else:
                low, best, speed = middle, s, middle
    finally:
        drake_log.setLevel(log_level)
    return ToppraLap(lap_time=float(best.end_time() - best.start_time()), boundary_speed=speed,
                     grid_points=grid_points)


def time_optimal_plan(task: Task, placement: Placement, profile: Profile) -> Plan:
    """The planner's shortest lap at ``placement`` held fixed, with ``profile``
    (its grids raised for a spline, task.with_profile).

    Raises:
        PlanningError: the solve failed.
    """
    held = with_overrides(fixed_at(task, placement), screen_samples=1, starts=1)
    timed = dataclasses.replace(with_profile(held, profile), objective=Objective.TIME)
    return plan(timed)
