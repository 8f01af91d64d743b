"""A planning task in SI units: the path, the lap window, the placement space,
the profile, the power model, the limits and the solver's settings.

A task file is read into a :class:`Task` by irb_drake/formats/task_file.py
(its schema, its checks, its units); the shipped tasks
(irb_drake/planning/tasks/*.yaml) are the reference cases of docs/method.md
§4.4.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from typing import TYPE_CHECKING

import numpy as np

from irb_drake.planning.problem.energy import PowerModel
from irb_drake.planning.problem.paths import Path as TcpPath
from irb_drake.planning.problem.placement import Placement, PlacementSpace
from irb_drake.planning.problem.profiles import Profile, ProfileKind
from irb_drake.robot.data import RobotModel
from irb_drake.robot.tool import Tool
from irb_drake.robot.typed_yaml import ConfigError

if TYPE_CHECKING:   # planning/problem/arm.py builds on this module
    from irb_drake.planning.problem.arm import Arm


class SolverName(enum.Enum):
    IPOPT = "ipopt"
    SNOPT = "snopt"


class Objective(enum.Enum):
    """What a plan minimises: the energy per lap (the method's), or the lap time."""
    ENERGY = "energy"
    TIME = "time"


class OptimiserFriction(enum.Enum):
    """The friction model an energy plan is optimised with (docs/method.md §4.3).

    Both search the placement with the low-velocity-penalised friction; the
    default then re-optimises the profile at that placement for the true
    energy and delivers the least true energy among that stage, the
    penalised optimum and constant speed across the lap window."""
    TRUE_ENERGY = "true_energy"
    PENALISED = "penalised"    # the thesis's (5.1.2): the penalised optimum as it is


# The smallest number of coefficients per profile kind (a spline needs its
# four-knot support to fit in one lap).
_MIN_ORDER = {ProfileKind.FOURIER: 1, ProfileKind.SPLINE: 4}
# The largest: a search's time grows steeply with the Fourier terms (measured on
# circle_r15, 2 cores: 15 terms 2.1 s, 25 terms 23 s, 100 terms 144 s; what more
# terms would resolve, the spline profile does), and 200 spline knots take
# grids of 500 and 1000 points.
_MAX_ORDER = {ProfileKind.FOURIER: 25, ProfileKind.SPLINE: 200}
# A spline profile's grids need this many points per knot to see each
# coefficient's bump (a coarser grid leaves directions the cost cannot see).
SPLINE_POINTS_PER_KNOT = 2.5


class TaskError(ConfigError):
    """A task is wrong; one line naming the file and the field."""


@dataclasses.dataclass(frozen=True)
class LapWindow:
    """The lap times a plan may take, [min, max] [s]."""
    min: float
    max: float

    def contains(self, lap_time: float, tolerance: float = 0.0) -> bool:
        """Whether ``lap_time`` [s] is in the window, give or take ``tolerance`` [s]."""
        return self.min - tolerance <= lap_time <= self.max + tolerance

    def record(self) -> dict:
        """The window as every file spells it (the task file's ``lap_time_s``)."""
        return {"min_s": float(self.min), "max_s": float(self.max)}

    @staticmethod
    def at(lap_time: float) -> "LapWindow":
        """The window of exactly one lap time [s]."""
        return LapWindow(lap_time, lap_time)


@dataclasses.dataclass(frozen=True)
class SolverSettings:
    """How a task is solved: the search's sample counts and grids, the
    solver and its tolerances (formats/task_file.py's ``solver`` section)."""
    name: SolverName
    screen_samples: int
    starts: int
    seed: int
    grid_points: int
    refine_grid_points: int
    check_factor: int
    report_grid_points: int
    max_iterations: int
    # A start's solve (its feasibility phase included), or the first
    # refinement round on a doubled grid, is cut after this many iterations
    # (search.py: one that has not converged by then has stalled).
    stall_iterations: int
    # A back-off round (a refinement round that starts at a checked solution
    # with its bounds moved a little) is cut after this many.
    back_off_iterations: int
    tolerance: float
    # The start solves only rank the starts (search.py): a looser tolerance
    # may do for them; None: they solve to ``tolerance`` too.
    start_tolerance: float | None
    lbfgs_history: int
    back_off_rounds: int
    # The refinement grid's density: 1 + bend_weight kappa / mean(kappa)
    # along the path (Path.bend_grid); 0: uniform.
    bend_weight: float
    # The spline profile's knots a Fourier plan too smooth for its corners is
    # planned again with (planning/optimiser/search.py, plan); 0: never.
    free_form_knots: int

    def stall_budget(self) -> int:
        """The iterations a start, or the first refinement round on a doubled
        grid, has."""
        return min(self.stall_iterations, self.max_iterations)

    def back_off_budget(self) -> int:
        """The iterations a back-off round of the refinement has."""
        return min(self.back_off_iterations, self.max_iterations)

    def tolerance_of_starts(self) -> float:
        """The optimality tolerance of the start solves."""
        return self.tolerance if self.start_tolerance is None else self.start_tolerance


@dataclasses.dataclass(frozen=True)
class Task:
    """A validated task in SI units."""
    name: str
    description: str
    source: str                  # the task file it was read from
    robot: RobotModel
    robot_file: str
    path: TcpPath
    path_record: dict            # the path as the task file gives it, for the record
    arm: Arm                     # the arm planned (planning/problem/arm.py), its own sections
    lap_window: LapWindow
    objective: Objective
    optimiser_friction: OptimiserFriction
    profile: Profile
    power: PowerModel
    power_smoothing: float       # [W], the search's |.| smoothing
    true_energy_smoothing: float   # [W], the true-energy stage's |.| smoothing
    placement: PlacementSpace
    current_placement: Placement | None   # the cell's placement today, if given
    min_path_speed: float        # [rad/s]
    jerk_bound: np.ndarray | None   # [rad/s^3] per joint
    clearance: float             # [m]
    solver: SolverSettings
    # The task file's data as loaded (formats/task_file.py's TaskData): every
    # default filled in, in the file's units; what result.yaml records of the
    # settings the planner does not change (formats/result_file.task_record).
    given: object = dataclasses.field(default=None, compare=False, repr=False)
    # The files it was read from, by what they held: role (task_file,
    # robot_file, tool_file) -> (path, SHA-256 of its bytes) (a result records
    # them, and is refused once one has changed: formats/result_file.py).
    inputs: dict = dataclasses.field(default_factory=dict, compare=False, repr=False)

    @property
    def free_names(self) -> tuple:
        return tuple(v.name for v in self.placement.free)

    @property
    def flange_tool(self) -> Tool | None:
        """The tool on the flange of the task's arm, if any (else the robot
        file's payload)."""
        return self.arm.flange_tool

    @property
    def joints(self) -> int:
        """How many joints the plan moves (the arm's)."""
        return self.arm.joints(self.robot)


def order_problem(profile: Profile) -> str | None:
    """What is wrong with the profile's number of coefficients, or None."""
    least, most = _MIN_ORDER[profile.kind], _MAX_ORDER[profile.kind]
    if profile.order < least:
        return (f"must be >= {least}, got {profile.order} (a {profile.kind.value} profile "
                f"needs order >= {least})")
    if profile.order > most:
        hint = "; for finer detail, a spline profile" if profile.kind is ProfileKind.FOURIER \
            else ""
        return (f"must be <= {most}, got {profile.order} (more {profile.kind.value} "
                f"coefficients take minutes to plan{hint})")
    return None


def least_spline_points(order: int) -> int:
    """The fewest grid points a spline profile of ``order`` knots needs."""
    return math.ceil(SPLINE_POINTS_PER_KNOT * order)


def with_profile(task: Task, profile: Profile) -> Task:
    """The task with another profile, its grids raised where a spline needs
    more points (SPLINE_POINTS_PER_KNOT).

    Raises:
        TaskError: too few or too many coefficients for the kind.
    """
    problem = order_problem(profile)
    if problem:
        raise TaskError(f"profile.order: {problem}")
    s = task.solver
    if profile.kind is ProfileKind.SPLINE:
        least = least_spline_points(profile.order)
        s = dataclasses.replace(s, grid_points=max(s.grid_points, least),
                                refine_grid_points=max(s.refine_grid_points, 2 * least))
    return dataclasses.replace(task, profile=profile, solver=s)


def fixed_at(task: Task, placement: Placement) -> Task:
    """The task with every placement variable fixed at ``placement``."""
    return dataclasses.replace(task, placement=task.placement.held_at(placement))


def with_overrides(task: Task, **solver_fields) -> Task:
    """The task with some solver fields replaced (command-line options)."""
    changes = {k: v for k, v in solver_fields.items() if v is not None}
    return dataclasses.replace(task, solver=dataclasses.replace(task.solver, **changes))
