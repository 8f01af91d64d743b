"""The constraints of SPEC 3.4: their bounds, and the exact check of a lap.

The optimiser (problem.py) evaluates the same constraints with gradients on
its grid; :func:`check_trajectory` evaluates them exactly (exact friction) on
any sampled lap, as the dense-grid check and ``scripts/evaluate.py`` do.
Each constraint is a vector g with lower <= g <= upper, in its own unit.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from irb_drake.planning.energy import Trajectory
from irb_drake.planning.task import Task

# In the order the planner adds them; joint_jerk only with jerk bounds.
CONSTRAINTS = ("joint_range", "joint_speed", "joint_acceleration", "joint_jerk",
               "joint_torque", "lap_time", "path_speed", "reach", "plinth", "floor")
UNITS = {"joint_range": "rad", "joint_speed": "rad/s", "joint_acceleration": "rad/s^2",
         "joint_jerk": "rad/s^3", "joint_torque": "N m", "lap_time": "s",
         "path_speed": "rad/s", "reach": "m", "plinth": "m", "floor": "m"}


@dataclasses.dataclass(frozen=True)
class Bounds:
    lower: np.ndarray
    upper: np.ndarray

    def tightened(self, margin: float) -> "Bounds":
        """Bounds moved inwards by ``margin`` (infinite sides stay)."""
        return Bounds(self.lower + margin, self.upper - margin)


@dataclasses.dataclass(frozen=True)
class Check:
    """Worst margin (>= 0 inside the bounds) and largest violation (>= 0)."""
    worst_margin: float
    max_violation: float


def constraint_bounds(task: Task, num_points: int) -> dict:
    """Bounds of every constraint on a grid of ``num_points`` (name -> Bounds)."""
    model = task.robot
    N = num_points
    n = model.num_positioning_joints

    def per_joint(lo, hi):
        return Bounds(np.tile(lo, N), np.tile(hi, N))

    cap = np.minimum(model.v_max[:n], model.speed_cap)
    bounds = {
        "joint_range": per_joint(model.q_lower[:n], model.q_upper[:n]),
        "joint_speed": per_joint(-cap, cap),
        "joint_acceleration": per_joint(-model.accel_bound, model.accel_bound),
        "joint_torque": per_joint(model.torque_min, model.torque_max),
        "lap_time": Bounds(np.array([task.t_min]), np.array([task.t_max])),
        "path_speed": Bounds(np.full(N, task.min_path_speed), np.full(N, np.inf)),
        "reach": Bounds(np.full(N, task.reach_min), np.full(N, task.reach_max)),
        "plinth": Bounds(np.zeros(N), np.full(N, np.inf)),
        "floor": Bounds(np.full(N, -model.plinth_height), np.full(N, np.inf)),
    }
    if task.jerk_bound is not None:
        bounds["joint_jerk"] = per_joint(-task.jerk_bound, task.jerk_bound)
    return {name: bounds[name] for name in CONSTRAINTS if name in bounds}


def shoulder_distance(task: Task, p):
    """Distance [m] from the shoulder (joint 2) to TCP points p (N, 3)."""
    model = task.robot
    rho = np.sqrt(p[:, 0] ** 2 + p[:, 1] ** 2)
    return np.sqrt((rho - model.dh_a[0]) ** 2 + (p[:, 2] - model.dh_d[0]) ** 2)


def plinth_clearance(task: Task, p):
    """max(x - x_min, z) [m], >= 0 iff below z = 0 the TCP is at x >= x_min
    (4.32)-(4.33); also returns which branch of the max is taken."""
    ahead = p[:, 0] - task.robot.plinth_front_clearance
    height = p[:, 2]
    use_x = ahead >= height
    return np.where(use_x, ahead, height), use_x


def trajectory_values(task: Task, traj: Trajectory) -> dict:
    """Every constraint's values on a sampled lap (name -> flat array)."""
    values = {
        "joint_range": traj.q.reshape(-1),
        "joint_speed": traj.q_dot.reshape(-1),
        "joint_acceleration": traj.q_ddot.reshape(-1),
        "joint_jerk": traj.q_dddot.reshape(-1),
        "joint_torque": traj.tau.reshape(-1),
        "lap_time": np.array([traj.lap_time]),
        "path_speed": traj.h,
        "reach": shoulder_distance(task, traj.tcp),
        "plinth": plinth_clearance(task, traj.tcp)[0],
        "floor": traj.tcp[:, 2],
    }
    return {name: values[name] for name in constraint_bounds(task, 1)}


def check_trajectory(task: Task, traj: Trajectory) -> dict:
    """name -> :class:`Check` of every constraint on the lap ``traj``."""
    bounds = constraint_bounds(task, len(traj.theta))
    checks = {}
    for name, g in trajectory_values(task, traj).items():
        b = bounds[name]
        margin = np.minimum(g - b.lower, b.upper - g)
        worst = float(np.min(margin))
        checks[name] = Check(worst_margin=worst, max_violation=max(0.0, -worst))
    return checks
