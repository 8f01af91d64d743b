"""The ABB baseline (docs/method.md §5.2): a model of the controller's own motion.

ABB's planner is closed. A RAPID programmer writes the task's shape as
MoveC (a circle, a polygon's corners) and MoveL (a polygon's edges, the
points of a spline or contour), each move with its share of the lap time
(output/rapid.py): constant TCP speed. As theta is normalised arc length
for every path kind, that is the constant path speed 2 pi / T, optionally
with smooth ramps from and to rest around the laps, driving the same
controller and plant as the optimised motion. Which baselines a plan is
compared with, and whether the arm can make them, is motions.py's.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from irb_drake.execution.controller import PathPoint, PathReference


@dataclasses.dataclass(frozen=True)
class TimeLaw:
    """theta(t) of the baseline: constant speed 2 pi / lap_time for ``laps``
    laps, after and before a cosine ramp of ``ramp_time`` when ``ramps``.

    Ramp up: theta_dot = omega (1 - cos(pi t / T_r)) / 2, covering
    omega T_r / 2; ramp down mirrors it. theta_ddot is continuous.
    """
    lap_time: float
    laps: int
    ramps: bool = False
    ramp_time: float = 0.0

    @property
    def omega(self) -> float:
        return 2 * np.pi / self.lap_time

    @property
    def lap_start(self) -> float:
        """Time [s] at which the first constant-speed lap starts."""
        return self.ramp_time if self.ramps else 0.0

    @property
    def duration(self) -> float:
        """Time [s] from the start to the end of the motion."""
        return self.laps * self.lap_time + (2 * self.ramp_time if self.ramps else 0.0)

    def __call__(self, t: float) -> np.ndarray:
        """(theta, theta_dot, theta_ddot) at time t [s]."""
        w = self.omega
        if not self.ramps:
            return np.array([w * t, w, 0.0])
        Tr = self.ramp_time
        t_end = self.duration
        if t < 0:
            return np.zeros(3)
        if t < Tr:                  # ramp up from rest
            u = np.pi * t / Tr
            return np.array([w * (t - Tr * np.sin(u) / np.pi) / 2, w * (1 - np.cos(u)) / 2,
                             w * np.pi * np.sin(u) / (2 * Tr)])
        theta_up = w * Tr / 2
        if t <= t_end - Tr:         # constant speed
            return np.array([theta_up + w * (t - Tr), w, 0.0])
        total = 2 * theta_up + w * (t_end - 2 * Tr)
        if t >= t_end:              # at rest at the end
            return np.array([total, 0.0, 0.0])
        down = self(t_end - t)      # the ramp down mirrors the ramp up
        return np.array([total - down[0], down[1], -down[2]])


class BaselineSource(PathReference):
    """The baseline's joint reference along ``point``'s path, timed by the
    clock: the law's (theta, theta_dot, theta_ddot) at now + ``lead`` [s]."""

    def __init__(self, law: TimeLaw, lead: float, point: PathPoint):
        super().__init__(point)
        self.law = law
        self._lead = lead

    def timing(self, context) -> np.ndarray:
        return self.law(context.get_time() + self._lead)
