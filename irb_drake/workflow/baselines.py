"""Which baselines a plan is compared with (docs/method.md §5.2), planning
those that need a search: the least-energy flat placement where the flat
one around the plan's centre cannot be made, and the optimised profile at
the baseline's lap time. Each is assessed by execution/motions.py.
"""

from __future__ import annotations

import dataclasses
import math

from irb_drake.execution.diagram import Motion, ProfileMotion
from irb_drake.execution.motions import (
    CURRENT,
    EXECUTED_POWER,
    FLAT_LEAST_ENERGY,
    HORIZONTAL,
    PROFILE_AT_BASELINE,
    SAME_PLANE,
    Baseline,
    assess_baseline,
    horizontal,
    motions,
)
from irb_drake.execution.settings import ExecutionData, baseline_lap_time
from irb_drake.planning.optimiser.evaluation import GridPlants, PlanRecord, sample_plan
from irb_drake.planning.optimiser.search import PlanningError, plan
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.profiles import Profile, ProfileKind
from irb_drake.planning.problem.task import (
    LapWindow,
    Objective,
    OptimiserFriction,
    Task,
    TaskError,
    with_profile,
)
from irb_drake.planning.studies.pareto import PlacementMode, point_task
from irb_drake.robot.kinematics import UnreachableError


def flat_task(task: Task, lap_time: float) -> Task:
    """The search for the least-energy flat baseline: alpha = gamma = 0 held,
    the in-plane turn free over a whole turn and the centre (x_c, z_c) free
    in the task's start box (over its bounds where the task holds it), at
    constant speed -- a one-term Fourier profile -- at exactly ``lap_time``
    (PlacementSpace.flat)."""
    # One coefficient, held by the lap time: no profile for a true-energy stage to improve.
    flat = dataclasses.replace(task, placement=task.placement.flat(),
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


def chosen_baselines(task: Task, settings: ExecutionData, record: PlanRecord,
                     current: Placement | None = None) -> list[Baseline]:
    """:func:`choose_baselines`, printing one line for each baseline that is
    no motion the arm can make, with what it breaks."""
    baselines = choose_baselines(task, settings, record, current)
    for b in baselines:
        if not b.feasible:
            print(f"{b.name}: not a motion the arm can make ({b.breaks()}); not executed, "
                  f"no saving against it")
    return baselines


def compared_motions(task: Task, settings: ExecutionData, record: PlanRecord, laps: int,
                     current: Placement | None = None) -> tuple[list[Baseline], list[Motion]]:
    """The baselines of a plan (:func:`chosen_baselines`, those the arm
    cannot make named) and the motions to execute: the plan and each
    baseline the arm can make, ``laps`` laps each (execution/motions.py)."""
    baselines = chosen_baselines(task, settings, record, current)
    return baselines, motions(task, settings, record, laps, baselines)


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
