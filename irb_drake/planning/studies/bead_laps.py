"""A bead's lap run from rest to rest (docs/method.md §8).

A bead of a work cycle starts and ends at rest at its start point (the
moves to and from it are rest-to-rest: a glue program stops at a fine point
where the dispenser starts). Its planned profile h(theta) is that of the
periodic lap, whose speed at the start is not zero; the bead runs it on a
warped clock: theta(t) = Theta(tau(t)), Theta the profile's own time law
and tau the lap's phase [s], whose rate sigma = d tau / dt rises from 0 to
1 over the first ``ramp`` seconds (sigma = (1 - cos(pi t / ramp)) / 2) and
falls back to 0 over the last. The ramps cover ramp / 2 of the phase each,
so the bead lasts its lap time plus ``ramp``, and

    theta_dot = h(theta) sigma,   theta_ddot = h'(theta) h(theta) sigma^2 + h(theta) sigma_dot.

Its joint speeds are those of the lap, at most (sigma <= 1); its torque is
computed again on the warped motion, on points every :data:`STEP` seconds,
and so is its true energy.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from irb_drake.planning.problem.arm_path import joint_path_of
from irb_drake.planning.problem.energy import power
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.profiles import sample, time_law
from irb_drake.planning.problem.task import Task
from irb_drake.robot.friction import FrictionModel, friction_torque

# Time between the points a ramped lap is sampled on [s]: the controller's
# sample (4 ms) is finer than needed for the energy, this keeps a 16 s bead
# under 2000 points.
STEP = 0.01
# Points of the profile's time law Theta(tau), interpolated linearly.
TIME_LAW_POINTS = 4096


def phase(t: np.ndarray, lap_time: float, ramp: float) -> tuple[np.ndarray, ...]:
    """(tau [s], sigma, sigma_dot [1/s]) at times t (N,) [s] of a lap of
    ``lap_time`` [s] run from rest to rest with ramps of ``ramp`` [s]
    (module docstring); the lap lasts lap_time + ramp."""
    t = np.asarray(t, float)
    end = lap_time + ramp
    up, down = t < ramp, t > end - ramp
    u = np.pi * np.clip(t, 0.0, ramp) / ramp
    w = np.pi * np.clip(end - t, 0.0, ramp) / ramp
    tau = np.where(up, 0.5 * (t - ramp * np.sin(u) / np.pi),
                   np.where(down, lap_time - 0.5 * ((end - t) - ramp * np.sin(w) / np.pi),
                            t - 0.5 * ramp))
    sigma = np.where(up, 0.5 * (1 - np.cos(u)), np.where(down, 0.5 * (1 - np.cos(w)), 1.0))
    sigma_dot = np.where(up, 0.5 * np.pi * np.sin(u) / ramp,
                         np.where(down, -0.5 * np.pi * np.sin(w) / ramp, 0.0))
    return tau, sigma, sigma_dot


@dataclasses.dataclass(frozen=True)
class RampedLap:
    """A bead's lap from rest to rest, sampled (SI units; arrays (N,) or (N, n))."""
    t: np.ndarray
    theta: np.ndarray
    q: np.ndarray
    q_dot: np.ndarray
    q_ddot: np.ndarray
    tau: np.ndarray
    energy: float                # true energy (the task's power model) [J]
    torque_margin: float         # least margin to the torque bounds [N m] (< 0: broken)

    @property
    def duration(self) -> float:
        return float(self.t[-1])


def ramped_lap(task: Task, placement: Placement, coefficients: np.ndarray, ramp: float,
               step: float = STEP) -> RampedLap:
    """The lap of profile ``coefficients`` along ``task``'s path at
    ``placement``, from rest to rest with ramps of ``ramp`` [s], sampled
    every ``step`` [s] at most (and at its end).

    Raises:
        ValueError: the profile stops or reverses, or the ramps are longer
            than the lap.
        UnreachableError: a point of the path is out of reach.
    """
    theta_table, t_table = time_law(task.profile, coefficients, TIME_LAW_POINTS)
    lap_time = float(t_table[-1])
    if ramp > lap_time:
        raise ValueError(f"ramps of {ramp:g} s are longer than the lap of {lap_time:.3f} s")
    t = np.linspace(0.0, lap_time + ramp, max(int(np.ceil((lap_time + ramp) / step)), 2) + 1)
    tau, sigma, sigma_dot = phase(t, lap_time, ramp)
    theta = np.interp(tau, t_table, theta_table)
    h = sample(task.profile.basis(theta), coefficients)
    theta_dot = h.h * sigma
    theta_ddot = h.dh * h.h * sigma ** 2 + h.h * sigma_dot
    path = joint_path_of(task, placement, theta)
    q_dot = path.dq * theta_dot[:, None]
    q_ddot = path.ddq * theta_dot[:, None] ** 2 + path.dq * theta_ddot[:, None]
    n = q_dot.shape[1]
    rigid = task.arm.grid_dynamics(task.robot, 40).along_path(path.q, path.dq, path.ddq)
    tau_joint = rigid.at(theta_dot[:, None], theta_ddot[:, None]) + friction_torque(
        task.robot.friction.over(n), q_dot, FrictionModel.EXACT, direction=q_ddot)
    p = power(tau_joint * q_dot, task.power)
    energy = float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(t)))
    bounded = min(n, len(task.robot.torque_max))
    margin = np.minimum(tau_joint[:, :bounded] - task.robot.torque_min[:bounded],
                        task.robot.torque_max[:bounded] - tau_joint[:, :bounded])
    least = float(np.nanmin(margin)) if np.isfinite(margin).any() else np.inf
    return RampedLap(t, theta, np.asarray(path.q, float), q_dot, q_ddot, tau_joint, energy,
                     least)
