"""Cycle time against energy: the energy-optimal lap at each fixed lap time.

A point of the curve is the task planned for the least energy with its lap
window shrunk to one lap time T, with the placement held
at a given one (``PlacementMode.FIXED``) or re-optimised at that T
(``FREE``), for a profile kind (Fourier or the free-form spline). The
points are independent plans, so they run in parallel on a sweep backend
(sweep.py: local processes or a Dask cluster).
"""

from __future__ import annotations

import dataclasses
import enum
import time

import numpy as np

from irb_drake.planning.optimiser.evaluation import Plan
from irb_drake.planning.optimiser.search import PlanningError, plan
from irb_drake.planning.optimiser.sweep import ProgressCallback, Sweeper
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.profiles import Profile
from irb_drake.planning.problem.task import (
    LapWindow,
    Objective,
    Task,
    fixed_at,
    with_overrides,
    with_profile,
)
from irb_drake.robot.kinematics import UnreachableError


class PlacementMode(enum.Enum):
    FIXED = "fixed"      # the task's optimised placement held
    FREE = "free"        # re-optimised at each lap time


@dataclasses.dataclass(frozen=True)
class CurvePoint:
    """One planned point of a curve (SI; energy in J)."""
    lap_time: float              # the fixed lap time asked for [s]
    mode: PlacementMode
    profile: Profile
    energy: float                # true energy per lap; nan when the plan failed
    energy_penalised: float      # the same lap with the optimiser's penalised friction
    feasible: bool
    placement: Placement | None
    wall_time: float             # [s]
    reason: str = ""             # why a failed point failed

    @property
    def mean_power(self) -> float:
        """Energy per second of motion [W]."""
        return self.energy / self.lap_time


def at_lap_time(task: Task, lap_time: float) -> Task:
    """The task planned for energy at exactly ``lap_time`` [s]."""
    return dataclasses.replace(task, lap_window=LapWindow.at(lap_time),
                               objective=Objective.ENERGY)


def point_task(task: Task, lap_time: float, mode: PlacementMode, profile: Profile,
               placement: Placement) -> Task:
    """The task of one curve point (``placement`` is held when ``mode`` is FIXED)."""
    if mode is PlacementMode.FIXED:   # nothing to screen: one placement, one start
        held = with_overrides(fixed_at(task, placement), screen_samples=1, starts=1)
    else:
        held = task
    return with_profile(at_lap_time(held, lap_time), profile)


def plan_point(task: Task, lap_time: float, mode: PlacementMode, profile: Profile,
               placement: Placement) -> CurvePoint:
    """One point: the energy-optimal plan at ``lap_time``, or its failure."""
    start = time.perf_counter()
    try:
        result = plan(point_task(task, lap_time, mode, profile, placement))
    except (PlanningError, UnreachableError, ValueError) as e:
        return CurvePoint(lap_time, mode, profile, float("nan"), float("nan"), False, None,
                          time.perf_counter() - start, reason=str(e))
    return dataclasses.replace(from_plan(result, mode, profile), lap_time=lap_time,
                               wall_time=time.perf_counter() - start)


def from_plan(result: Plan, mode: PlacementMode, profile: Profile) -> CurvePoint:
    """A curve point that is an existing plan (the time-optimal lap)."""
    return CurvePoint(float(result.lap_time), mode, profile, float(result.energy),
                      float(result.energy_penalised), bool(result.feasible), result.placement,
                      float(result.search_time))


def curves(task: Task, lap_times: np.ndarray, modes: list[PlacementMode],
           profiles: list[Profile], placement: Placement,
           sweeper: Sweeper, fastest: dict[Profile, Plan],
           progress: ProgressCallback | None = None) -> list[CurvePoint]:
    """Every (mode, profile, lap time) point, planned on ``sweeper``; in that
    order (``progress(done, total, point)`` after each plan).

    ``fastest`` holds each profile's time-optimal lap at ``placement``: at
    (or below) its lap time the placement held leaves that lap alone, so
    the point is that plan (an energy plan there, with its limits tightened
    by the back-off, would find nothing).
    """
    jobs = [(float(T), mode, profile) for mode in modes for profile in profiles
            for T in lap_times]
    points: list[CurvePoint | None] = []
    planned = []
    for T, mode, profile in jobs:
        quickest = fastest.get(profile)
        if mode is PlacementMode.FIXED and quickest is not None and \
                T <= quickest.lap_time * (1 + 1e-9):
            points.append(from_plan(quickest, mode, profile))
        else:
            points.append(None)
            planned.append((task, T, mode, profile, placement))
    results = iter(sweeper.map(plan_point, planned, progress))
    return [p if p is not None else next(results) for p in points]
