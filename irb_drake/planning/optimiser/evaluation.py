"""A plan and its evaluation: the lap of a placement and profile on any
grid, the dense-grid check, and the true energy (docs/method.md §3.3, §4).

The optimiser works with the penalised friction and a smoothed |.| on a
coarse grid; what a plan reports is re-evaluated here with the exact
friction and the exact |.| on the task's report grid, independent of the
optimiser's grids, and checked on a grid ``check_factor`` times denser than
the refinement grid.
"""

from __future__ import annotations

import dataclasses
import enum

import numpy as np

from irb_drake.planning.optimiser.program import FEASIBILITY_TOLERANCE
from irb_drake.planning.optimiser.solver import LocalResult
from irb_drake.planning.problem.arm import ArmCollision
from irb_drake.planning.problem.arm_path import joint_path_of
from irb_drake.planning.problem.constraints import UNITS, check_trajectory
from irb_drake.planning.problem.energy import (
    FixedPath,
    Trajectory,
    fix_path,
    sample_trajectories,
    sample_trajectory,
)
from irb_drake.planning.problem.joint_path import JointPath
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.profiles import periodic_grid, sample
from irb_drake.planning.problem.task import Task
from irb_drake.robot.collision import QUERY_DISTANCE
from irb_drake.robot.dynamics import GridDynamics
from irb_drake.robot.friction import FrictionModel


def task_dynamics(task: Task, instances: int) -> GridDynamics:
    """The grid plant of ``instances`` arms of ``task``'s model: the three
    joints with the payload, or all six with the task's tool (built once
    per process, robot/cache.py)."""
    return task.arm.grid_dynamics(task.robot, instances)


@dataclasses.dataclass
class GridPlants:
    """The plants a task's planning needs, built once: the batched plants of
    its two optimisation grids and the collision model.

    Any other grid (screening, dense check, report) is evaluated in float on
    the refinement plant, in blocks of its size.
    """
    search: GridDynamics | None     # None where nothing is optimised (evaluation)
    refine: GridDynamics
    collision: ArmCollision
    # The last dense joint path and its clearances (dense_path): (key, path, clearance).
    _dense: tuple | None = dataclasses.field(default=None, repr=False, compare=False)

    @staticmethod
    def for_task(task: Task, search: bool = True) -> "GridPlants":
        """The plants of ``task``; without the search grid's when only evaluating.

        Each plant is built once per process (robot/cache.py): the many
        plans of a sweep share them: the many plans of a sweep share them.
        """
        s = task.solver
        return GridPlants(task_dynamics(task, s.grid_points) if search else None,
                          task_dynamics(task, s.refine_grid_points),
                          task.arm.collision(task))

    def dense_path(self, task: Task, placement: Placement) -> tuple[JointPath, np.ndarray]:
        """The joint path of ``placement`` on ``task``'s check grid and its
        clearances (N, P) [m]: what no profile changes, computed once for
        consecutive calls at one placement (a map's cell, a refinement with
        the placement held: each round's dense check).

        Raises:
            UnreachableError: a path point is out of reach.
            WristError: the wrist cannot hold the lap (six joints).
        """
        # The path, the arm and the grid are the task's objects: compared by identity.
        key = (task.path, task.arm, check_grid_points(task), dataclasses.astuple(placement))
        if self._dense is None or not _same(self._dense[0], key):
            path = joint_path_of(task, placement, periodic_grid(check_grid_points(task)))
            self._dense = (key, path, self.collision.clearances(path.q, placement))
        return self._dense[1], self._dense[2]


def _same(a: tuple, b: tuple) -> bool:
    """Whether two dense-path keys (path, arm, points, placement) are one."""
    return a[0] is b[0] and a[1] is b[1] and a[2:] == b[2:]


class Delivered(enum.Enum):
    """Which candidate a delivered energy plan is (search.deliver)."""
    PENALISED_OPTIMUM = "penalised_optimum"     # the search's optimum as it is
    TRUE_ENERGY_STAGE = "true_energy_stage"     # its profile re-optimised for true energy
    CONSTANT_SPEED = "constant_speed"           # constant path speed at the best lap time


@dataclasses.dataclass(frozen=True)
class ConstantLap:
    """Constant path speed at one lap time and placement: the simple
    alternative a plan competes with."""
    lap_time: float          # [s]
    energy: float            # true energy on the report grid [J]
    violates: tuple          # names of the limits it breaks on the dense grid

    @property
    def feasible(self) -> bool:
        return not self.violates


@dataclasses.dataclass
class Plan:
    """The answer: placement, profile, energies, checks, and how it was found."""
    task: Task
    placement: Placement
    coefficients: np.ndarray
    lap_time: float
    energy: float                   # true model, report grid [J]
    energy_per_joint: np.ndarray    # integral |tau_j q_dot_j| dt [J]
    energy_penalised: float         # penalised friction, exact |.| [J]
    energy_constant_speed: float    # h = 2 pi / T at the plan's lap time and placement [J]
    constant_speed_violates: tuple  # names of the limits that constant speed breaks
    checks: dict                    # constraint -> Check on the dense grid
    starts: list                    # LocalResult per start
    best_start: int
    refinements: list               # LocalResult per refinement round
    trajectory: Trajectory          # dense grid, exact friction
    search_time: float = 0.0        # from the loaded task to this plan [s]
    # Which candidate search.deliver chose; None where it did not run (the
    # lap-time objective, a given plan).
    delivered: Delivered | None = None
    # The least-energy constant-speed lap across the window that keeps every
    # limit at this placement (None: none does, or not an energy plan).
    best_constant_speed: ConstantLap | None = None
    candidates: dict = dataclasses.field(default_factory=dict)   # Delivered -> true energy [J]
    true_energy_rounds: list = dataclasses.field(default_factory=list)   # LocalResult

    @property
    def feasible(self) -> bool:
        return all(c.max_violation <= FEASIBILITY_TOLERANCE for c in self.checks.values())



def sample_plan(task: Task, placement: Placement, a: np.ndarray, num_points: int,
                dynamics: GridDynamics, friction: FrictionModel = FrictionModel.EXACT,
                collision: ArmCollision | None = None) -> Trajectory:
    """The lap of (placement, a) on a periodic grid of ``num_points`` (float).

    Raises:
        UnreachableError: a path point is out of reach.
        ValueError: the profile stops or reverses.
    """
    theta = periodic_grid(num_points)
    profile = sample(task.profile.basis(theta), a)
    return sample_trajectory(dynamics, task.robot.friction, joint_path_of(task, placement, theta),
                             profile, friction, collision)


def check_grid_points(task: Task) -> int:
    """Points of the dense check grid: check_factor x the refinement grid."""
    return task.solver.refine_grid_points * task.solver.check_factor


def dense_trajectory(task: Task, placement: Placement, a: np.ndarray,
                     plants: GridPlants) -> Trajectory:
    """The lap on the check grid, exact friction, with its clearances and
    what bounds them between the check points."""
    path, clearance = plants.dense_path(task, placement)
    profile = sample(task.profile.basis(periodic_grid(check_grid_points(task))), a)
    lap = sample_trajectory(plants.refine, task.robot.friction, path, profile)
    return watched(dataclasses.replace(lap, clearance=clearance), plants.collision)


def watched(lap: Trajectory, collision: ArmCollision) -> Trajectory:
    """``lap`` (floats, with its clearances) with each watched pair's bound
    on the relative acceleration of its points (:func:`near_pair_accelerations`):
    what the Collision limit's check bounds the clearance between its
    points by (constraints.py)."""
    return dataclasses.replace(lap, pair_acceleration=near_pair_accelerations(
        collision, lap.clearance, lap.q, lap.q_dot, lap.q_ddot))


def near_pair_accelerations(collision: ArmCollision, clearance: np.ndarray, q: np.ndarray,
                            q_dot: np.ndarray, q_ddot: np.ndarray) -> np.ndarray:
    """Each watched pair's bound (N, P) [m/s^2] on the relative acceleration
    of its points at the joint rows (N, n) each, at the points where some
    pair reads nearer than the query distance at it or the next; 0 at the
    others. CHOICE: a pair read at the query distance (0.15 m) at two
    neighbouring points is taken to stay beyond every clearance between
    them (it would have to come 140 mm nearer in one check interval)."""
    near = np.any(np.minimum(clearance, np.roll(clearance, -1, axis=0)) < QUERY_DISTANCE, axis=1)
    rows = near | np.roll(near, 1)
    out = np.zeros(np.shape(clearance))
    if rows.any():
        out[rows] = collision.pair_accelerations(q[rows], q_dot[rows], q_ddot[rows])
    return out


def finish_plan(task: Task, placement: Placement, a: np.ndarray, checks: dict,
                starts: list[LocalResult], best_start: int, refinements: list[LocalResult],
                trajectory: Trajectory, plants: GridPlants,
                steady: "ConstantSpeed | None" = None) -> Plan:
    """The true-energy re-evaluation of a plan on the report grid, with
    constant path speed at its own lap time beside it (``steady``: the
    placement's :class:`ConstantSpeed`, made here when not given)."""
    steady = steady or constant_speed(task, placement, plants, trajectory.clearance)
    # One joint path on the report grid serves the plan (exact and penalised
    # friction, one dynamics call) and constant path speed at the plan's own
    # lap time: what the plan saves by its profile alone.
    laps = sample_trajectories(plants.refine, task.robot.friction, steady.report.path,
                               sample(steady.report_basis, a),
                               (FrictionModel.EXACT, FrictionModel.PENALISED))
    true, penalised = laps[FrictionModel.EXACT], laps[FrictionModel.PENALISED]
    constant, = steady.laps([float(true.lap_time)])
    return Plan(task=task, placement=placement, coefficients=np.asarray(a, float),
                lap_time=float(true.lap_time), energy=float(true.energy(task.power)),
                energy_per_joint=true.energy_per_joint(),
                energy_penalised=float(penalised.energy(task.power)),
                energy_constant_speed=constant.energy,
                constant_speed_violates=constant.violates,
                checks=checks, starts=starts, best_start=best_start,
                refinements=refinements, trajectory=trajectory)


@dataclasses.dataclass(frozen=True)
class ConstantSpeed:
    """Constant path speed at one placement: the report and dense grids'
    joint paths fixed once with their torque coefficients (and the dense
    grid's clearances, energy.py's FixedPath), so that each lap time is
    closed-form arithmetic. Every candidate of a plan shares one."""
    task: Task
    dynamics: GridDynamics
    report: FixedPath
    report_basis: np.ndarray
    dense: FixedPath
    dense_basis: np.ndarray
    # The dense grid's pair acceleration bounds (N, P) at unit path speed
    # [m/s^2 per (rad/s)^2]: at constant speed h every body's velocity is h
    # times and its acceleration h^2 times that of unit speed (q_dot = phi' h,
    # q_ddot = phi'' h^2), so the bound scales by h^2.
    dense_acceleration: np.ndarray

    def laps(self, lap_times) -> list[ConstantLap]:
        """Constant path speed 2 pi / T for each T of ``lap_times`` [s]: the
        true energy on the report grid and the limits broken on the dense grid."""
        task, friction = self.task, self.task.robot.friction
        laps = []
        for T in lap_times:
            steady = task.profile.constant(float(T))
            energy = sample_trajectory(self.dynamics, friction, self.report,
                                       sample(self.report_basis, steady)).energy(task.power)
            h = 2 * np.pi / float(T)
            dense = dataclasses.replace(
                sample_trajectory(self.dynamics, friction, self.dense,
                                  sample(self.dense_basis, steady)),
                pair_acceleration=h ** 2 * self.dense_acceleration)
            violates = tuple(name for name, c in check_trajectory(task, dense).items()
                             if c.max_violation > FEASIBILITY_TOLERANCE)
            laps.append(ConstantLap(float(T), float(energy), violates))
        return laps


def constant_speed(task: Task, placement: Placement, plants: GridPlants,
                   clearance: np.ndarray | None = None) -> ConstantSpeed:
    """The :class:`ConstantSpeed` of ``placement``; ``clearance``, the dense
    grid's (N, P) [m], is reused where a caller has it.

    Raises:
        UnreachableError: a path point is out of reach.
    """
    fixed = []
    for points in (task.solver.report_grid_points, check_grid_points(task)):
        theta = periodic_grid(points)
        fixed.append((fix_path(plants.refine, joint_path_of(task, placement, theta)),
                      task.profile.basis(theta)))
    (report, report_basis), (dense, dense_basis) = fixed
    if clearance is None:
        clearance = plants.collision.clearances(dense.path.q, placement)
    unit = near_pair_accelerations(plants.collision, clearance, dense.path.q, dense.path.dq,
                                   dense.path.ddq)
    return ConstantSpeed(task, plants.refine, report, report_basis,
                         dataclasses.replace(dense, clearance=clearance), dense_basis, unit)


def evaluate_plan(task: Task, placement: Placement, a: np.ndarray) -> Plan:
    """A given plan, not optimised: energies and dense-grid checks.

    Raises:
        UnreachableError: a path point is out of reach.
        ValueError: the profile stops or reverses.
    """
    plants = GridPlants.for_task(task, search=False)
    trajectory = dense_trajectory(task, placement, np.asarray(a, float), plants)
    return finish_plan(task, placement, a, check_trajectory(task, trajectory), [], -1, [],
                       trajectory, plants)


def violated(checks: dict) -> str:
    """The violated limits of dense-grid checks, each with what it is and by how much."""
    return "; ".join(
        f"{n}: {c.detail}" if c.detail else f"{n} by {c.max_violation:.3g} {UNITS[n]}"
        for n, c in checks.items() if c.max_violation > FEASIBILITY_TOLERANCE)


@dataclasses.dataclass(frozen=True)
class PlanRecord:
    """What is kept of a plan to execute, export or compare it
    (formats/result_file.py reads it from result.yaml)."""
    placement: Placement
    coefficients: np.ndarray
    lap_time: float                  # [s]
    energy: float                    # true energy per lap [J]
    delivered: Delivered | None = None   # which candidate the plan is
