"""The motions of a task: the optimised plan and the ABB baselines the arm
can make (docs/method.md §5.2-5.3).

Assesses each baseline on the dense grid
against the arm's physical limits (constraints.PHYSICAL) -- a baseline
that breaks one is no motion the arm can make, so no saving is measured
against it, and it is listed with what it breaks; builds the motions
executed in the Diagram of diagram.py. The comparison of their executions
is comparison.py's; writing is output/'s.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from irb_drake.execution.baseline import TimeLaw
from irb_drake.execution.diagram import Motion, ProfileMotion, TimedMotion
from irb_drake.execution.settings import ExecutionData, baseline_lap_time
from irb_drake.planning.constraints import PHYSICAL, Check, check_trajectory
from irb_drake.planning.energy import PowerModel
from irb_drake.planning.evaluation import Delivered, GridPlants, dense_trajectory, sample_plan
from irb_drake.planning.pareto import PlacementMode, point_task
from irb_drake.planning.placement import Placement, PlacementSpace
from irb_drake.planning.profiles import Profile, ProfileKind
from irb_drake.planning.program import FEASIBILITY_TOLERANCE
from irb_drake.planning.search import PlanningError, plan, violated
from irb_drake.planning.task import (
    LapWindow,
    Objective,
    OptimiserFriction,
    Task,
    TaskError,
    with_profile,
)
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


@dataclasses.dataclass(frozen=True)
class PlanRecord:
    """What execution needs of a plan (formats/result_file.py reads it from
    result.yaml)."""
    placement: Placement
    coefficients: np.ndarray
    lap_time: float                  # [s]
    energy: float                    # true energy per lap [J]
    delivered: Delivered | None = None   # which candidate the plan is


def plan_violations(task: Task, record: PlanRecord) -> str:
    """The limits the plan breaks on the dense grid, each by how much ('' if
    none): a result edited by hand, or planned with other limits.

    Raises:
        UnreachableError: a point of the plan's path is out of reach.
    """
    plants = GridPlants.for_task(task, search=False)
    return violated(check_trajectory(task, dense_trajectory(task, record.placement,
                                                           record.coefficients, plants)))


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
    over = {n: c for n, c in checks.items() if c.max_violation > FEASIBILITY_TOLERANCE}
    return Baseline(name, placement, lap_time, float(lap.energy(EXECUTED_POWER)), why,
                    {n: c for n, c in over.items() if n in PHYSICAL},
                    {n: c for n, c in over.items() if n not in PHYSICAL})


def horizontal(placement: Placement) -> Placement:
    """The horizontal plane (alpha = gamma = 0, the in-plane turn kept) around
    the same centre."""
    return dataclasses.replace(placement, alpha=0.0, gamma=0.0)


def flat_task(task: Task, lap_time: float) -> Task:
    """The search for the least-energy flat baseline: alpha = gamma = 0 held,
    the in-plane turn free over a whole turn and the centre (x_c, z_c) free
    in the task's start box (over its bounds where the task holds it), at
    constant speed -- a one-term Fourier profile -- at exactly ``lap_time``."""
    def variable(v):
        if v.name in ("alpha", "gamma"):
            return dataclasses.replace(v, free=False, value=0.0)
        if v.name == "beta":
            return dataclasses.replace(v, free=True, lower=-math.pi, upper=math.pi,
                                       start_lower=-math.pi, start_upper=math.pi)
        if v.name in ("x_c", "z_c") and not v.free:
            return dataclasses.replace(v, free=True, start_lower=v.lower, start_upper=v.upper)
        return v
    # One coefficient, held by the lap time: no profile for a true-energy stage to improve.
    space = PlacementSpace(tuple(variable(v) for v in task.placement))
    flat = dataclasses.replace(task, placement=space,
                               lap_window=LapWindow.at(lap_time), objective=Objective.ENERGY,
                               optimiser_friction=OptimiserFriction.PENALISED)
    return with_profile(flat, Profile(ProfileKind.FOURIER, 1))


def least_energy_flat(task: Task, plants: GridPlants, lap_time: float,
                      around_centre: Baseline) -> Baseline | None:
    """The least-energy flat baseline the arm can make, searched by the
    planner (:func:`flat_task`) when the flat one ``around_centre`` cannot
    be made; None where the search finds none."""
    try:
        found = plan(flat_task(task, lap_time))
    except (TaskError, PlanningError, UnreachableError, ValueError):
        return None
    if not found.feasible:
        return None
    why = (f"the least-energy flat placement the arm can make (alpha = gamma = 0, centre "
           f"and in-plane turn searched), as {HORIZONTAL} around the plan's centre breaks "
           f"{around_centre.breaks()}")
    best = assess_baseline(task, plants, FLAT_LEAST_ENERGY, found.placement, lap_time, why)
    return best if best.feasible else None


def choose_baselines(task: Task, settings: ExecutionData, record: PlanRecord,
                     current: Placement | None = None) -> list[Baseline]:
    """The baselines of a plan, each assessed (:func:`assess_baseline`), at
    the baseline's lap time (the settings'):

    * the optimised placement at constant speed (``SAME_PLANE``);
    * flat around the plan's centre (``HORIZONTAL``), and where the arm
      cannot make that, the least-energy flat one it can
      (``FLAT_LEAST_ENERGY``, :func:`least_energy_flat`);
    * the cell's current placement (``CURRENT``): ``current``, else the
      task's ``current_placement``, if either is given.

    Those that cannot be made are returned too (``feasible`` False)."""
    lap = baseline_lap_time(settings, record.lap_time)
    plants = GridPlants.for_task(task, search=False)
    same = assess_baseline(task, plants, SAME_PLANE, record.placement, lap,
                           "the optimised placement at constant speed")
    flat = assess_baseline(task, plants, HORIZONTAL, horizontal(record.placement), lap,
                           "the horizontal plane around the plan's centre")
    baselines = [same, flat]
    if not flat.feasible:
        fallback = least_energy_flat(task, plants, lap, flat)
        if fallback is not None:
            baselines.append(fallback)
    current = current if current is not None else task.current_placement
    if current is not None:
        baselines.append(assess_baseline(task, plants, CURRENT, current, lap,
                                         "the cell's current placement"))
    return baselines


# ------------------------------------------------------------------ motions


def profile_at_baseline(task: Task, settings: ExecutionData, record: PlanRecord,
                        laps: int) -> Motion | None:
    """Where the baseline's lap time differs from the plan's: the energy-optimal
    profile at the plan's placement at the baseline's lap time (planned with
    the lap window shrunk to it); None where they agree or no such plan
    keeps every limit."""
    lap = baseline_lap_time(settings, record.lap_time)
    if math.isclose(lap, record.lap_time, rel_tol=1e-9):
        return None
    try:
        found = plan(point_task(task, lap, PlacementMode.FIXED, task.profile, record.placement))
    except (TaskError, PlanningError, UnreachableError, ValueError):
        return None
    if not found.feasible:
        return None
    energy = sample_plan(task, record.placement, found.coefficients,
                         task.solver.report_grid_points,
                         GridPlants.for_task(task, search=False).refine).energy(EXECUTED_POWER)
    return ProfileMotion(PROFILE_AT_BASELINE, record.placement, float(energy),
                         float(found.lap_time), coefficients=found.coefficients)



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
