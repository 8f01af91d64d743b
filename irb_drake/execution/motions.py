"""The motions of a task: the optimised plan and the ABB baselines the arm
can make (docs/method.md §5.2-5.3).

Assesses a baseline on the dense grid against the arm's physical limits
(constraints.PHYSICAL) -- a baseline that breaks one is no motion the arm
can make, so no saving is measured against it, and it is listed with what
it breaks; builds the motions executed in the Diagram of diagram.py. Which
baselines a plan is compared with (some planned for) is workflow/
baselines.py's; the comparison of their executions is comparison.py's;
writing is output/'s.
"""

from __future__ import annotations

import dataclasses
import math

from irb_drake.execution.baseline import TimeLaw
from irb_drake.execution.diagram import Motion, ProfileMotion, TimedMotion
from irb_drake.execution.settings import ExecutionData
from irb_drake.planning.optimiser.evaluation import (
    GridPlants,
    PlanRecord,
    dense_trajectory,
    sample_plan,
    violated,
)
from irb_drake.planning.optimiser.program import FEASIBILITY_TOLERANCE
from irb_drake.planning.problem.constraints import PHYSICAL, Check, check_trajectory
from irb_drake.planning.problem.energy import PowerModel
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.task import Task
from irb_drake.robot.kinematics import UnreachableError

OPTIMISED = "optimised"
SAME_PLANE = "abb_same_plane"              # the optimised placement at constant speed
HORIZONTAL = "abb_horizontal"              # flat (alpha = gamma = 0) around the plan's centre
FLAT_LEAST_ENERGY = "abb_horizontal_least_energy"   # the least-energy flat one the arm can make
CURRENT = "current_cell"                   # the cell's placement today (the task's or given)
# The optimised profile at the plan's placement at the baseline's lap time,
# where that differs from the plan's: a step of the comparison's waterfall.
PROFILE_AT_BASELINE = "optimised_at_baseline_lap_time"
# Executed energy is measured the thesis's way, whatever the task's power model.
EXECUTED_POWER = PowerModel("abs_per_joint")


def plan_breaks(task: Task, record: PlanRecord) -> tuple[dict, dict]:
    """The limits the plan breaks on the dense grid (a result edited by hand,
    or planned with other limits), as a baseline's are sorted
    (:func:`assess_baseline`): the physical ones, which make it no motion
    the arm can make, and the planner's own beside them; limit -> Check.

    Raises:
        UnreachableError: a point of the plan's path is out of reach.
    """
    plants = GridPlants.for_task(task, search=False)
    return broken_limits(check_trajectory(task, dense_trajectory(task, record.placement,
                                                                record.coefficients, plants)))


def broken_limits(checks: dict) -> tuple[dict, dict]:
    """The limits dense-grid ``checks`` find broken (limit -> Check): the
    physical ones (constraints.PHYSICAL), which make a motion no motion the
    arm can make, and the planner's own beside them."""
    over = {n: c for n, c in checks.items() if c.max_violation > FEASIBILITY_TOLERANCE}
    return ({n: c for n, c in over.items() if n in PHYSICAL},
            {n: c for n, c in over.items() if n not in PHYSICAL})


# ---------------------------------------------------------------- baselines


@dataclasses.dataclass(frozen=True)
class Baseline:
    """One ABB baseline: constant TCP speed at ``lap_time`` along the task's
    path at ``placement``, assessed on the dense grid."""
    name: str
    placement: Placement
    lap_time: float                  # [s]
    energy: float                    # planned true energy per lap, EXECUTED_POWER [J]
    why: str                         # what it is, and why this one
    broken: dict                     # physical limit -> Check: what makes it impossible
    information: dict                # the planner's own limits it breaks -> Check

    @property
    def feasible(self) -> bool:
        """Whether the arm can make it: no physical limit broken."""
        return not self.broken

    def breaks(self) -> str:
        """The physical limits it breaks, each by how much (one line)."""
        return violated(self.broken)


def assess_baseline(task: Task, plants: GridPlants, name: str, placement: Placement,
                    lap_time: float, why: str) -> Baseline:
    """The baseline at ``placement`` and ``lap_time`` [s], checked on the dense
    grid: the physical limits it breaks, and the others beside them."""
    steady = task.profile.constant(lap_time)
    try:
        lap = sample_plan(task, placement, steady, task.solver.report_grid_points,
                          plants.refine)
        checks = check_trajectory(task, dense_trajectory(task, placement, steady, plants))
    except UnreachableError as e:
        return Baseline(name, placement, lap_time, math.nan, why,
                        {"unreachable": Check(-math.inf, math.inf, str(e))}, {})
    return Baseline(name, placement, lap_time, float(lap.energy(EXECUTED_POWER)), why,
                    *broken_limits(checks))


def horizontal(placement: Placement) -> Placement:
    """The horizontal plane (alpha = gamma = 0, the in-plane turn kept) around
    the same centre."""
    return dataclasses.replace(placement, alpha=0.0, gamma=0.0)


# ------------------------------------------------------------------ motions


def motions(task: Task, settings: ExecutionData, record: PlanRecord, laps: int,
            baselines: list[Baseline]) -> list[Motion]:
    """The optimised motion and each baseline the arm can make, with planned
    energies per lap (true model, abs_per_joint, on the task's report grid)."""
    dynamics = GridPlants.for_task(task, search=False).refine
    n = task.solver.report_grid_points
    planned = sample_plan(task, record.placement, record.coefficients, n, dynamics)
    result: list[Motion] = [ProfileMotion(OPTIMISED, record.placement,
                                          planned.energy(EXECUTED_POWER), planned.lap_time,
                                          coefficients=record.coefficients)]
    b = settings.baseline
    for baseline in baselines:
        if baseline.feasible:
            law = TimeLaw(baseline.lap_time, laps, b.ramps, b.ramp_time_s)
            result.append(TimedMotion(baseline.name, baseline.placement, baseline.energy,
                                      baseline.lap_time, law=law))
    return result
