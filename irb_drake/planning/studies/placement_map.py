"""Placement maps: the least energy per lap with the placement held at each
cell of a grid of tilts alpha and centres (x_c, z_c).

A cell holds alpha, x_c and z_c at its values, and every other placement
variable at a base placement (the task's free optimum: the map is a slice
through it). Per cell, one of (:class:`MapProfile`):

* ``OPTIMISED``: the energy-optimal profile at that placement, the task's
  lap window kept -- the refinement of search.py on the refinement grid
  with the dense check and its back-off (up to MAP_BACK_OFF_ROUNDS), the
  placement fixed, minimising the true energy as the delivered plan's
  true-energy stage does (:func:`cell_cost`; program.py
  then computes the joint path, its torque coefficients and clearances
  once, and leaves the geometric limits out of the program);
* ``CONSTANT``: constant path speed at one given lap time.

The energy of a cell is its true energy (exact friction and |.|) on the
dense check grid; a cell with no feasible lap is masked, with the limits it
violates there (:data:`REASON_ORDER`; ``unreachable``: the path leaves the
arm's reach; ``wrist``: the six-axis arm's wrist cannot hold the tool
through the lap, apart from the cell's boxes, which are ``collision``). The geometric limits (joint range, reach, plinth, floor,
collision) do not depend on the profile, so a cell that violates them is
masked before any solve.

The sweep runs one job per row of cells: a row walks its cells in order,
each optimised cell warm-started from the profile of the feasible cell
before it. A row's result depends on the row alone, so a map is the same,
cell by cell, on every sweep backend (sweep.py).
"""

from __future__ import annotations

import dataclasses
import enum
import time

import numpy as np

from irb_drake.planning.optimiser.evaluation import GridPlants, dense_trajectory
from irb_drake.planning.optimiser.program import FEASIBILITY_TOLERANCE, Cost, true_energy_cost
from irb_drake.planning.optimiser.search import refine
from irb_drake.planning.optimiser.sweep import ProgressCallback, Sweeper
from irb_drake.planning.problem.constraints import REGISTRY, check_trajectory
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.task import (
    LapWindow,
    OptimiserFriction,
    Task,
    fixed_at,
    with_overrides,
)
from irb_drake.robot.kinematics import UnreachableError, WristError


class MapProfile(enum.Enum):
    OPTIMISED = "optimised"   # the energy-optimal profile per cell
    CONSTANT = "constant"     # constant path speed at one lap time


# A map's cells sit anywhere, many where a limit binds, where the dense-grid
# peak moves with each back-off (the violation shrinks ~4x a round): more
# rounds than a task's search needs. Measured on circle_r15: 2 of 1681 cells
# still 2e-6 rad/s^2 over after 3 rounds, none after 4.
MAP_BACK_OFF_ROUNDS = 6
UNREACHABLE = "unreachable"      # a path point is out of the arm's reach
WRIST = "wrist"                  # the wrist cannot hold the tool through the lap (six axes)
SOLVER = "solver"                # the solver failed and the dense check found nothing
#: the reasons a cell is masked, in the order the primary one is picked:
#: what no profile can change first (the geometric limits), then the rest.
REASON_ORDER = ((UNREACHABLE, WRIST) + tuple(c.name for c in REGISTRY if c.geometric)
                + tuple(c.name for c in REGISTRY if not c.geometric) + (SOLVER,))


@dataclasses.dataclass(frozen=True)
class Cell:
    """One cell's answer (SI units)."""
    alpha: float                 # [rad]
    x_c: float                   # [m]
    z_c: float                   # [m]
    energy: float                # per lap [J]; nan when masked
    lap_time: float              # [s]; nan when masked
    reasons: tuple[str, ...]     # the limits violated, in REASON_ORDER; () when feasible
    coefficients: np.ndarray | None = None   # the cell's profile (a warm start)

    @property
    def feasible(self) -> bool:
        return not self.reasons

    @property
    def reason(self) -> str:
        """The primary reason ('' when feasible)."""
        return self.reasons[0] if self.reasons else ""


@dataclasses.dataclass(frozen=True)
class PlacementMap:
    """A map's cells on the grid alpha x z_c x x_c (A, Z, X)."""
    profile: MapProfile
    lap_time: float | None       # the constant-speed lap [s]; None when optimised
    base: Placement              # where the variables not mapped are held
    alpha: np.ndarray            # (A,) [rad]
    x_c: np.ndarray              # (X,) [m]
    z_c: np.ndarray              # (Z,) [m]
    cells: list                  # [A][Z][X] of Cell
    wall_time: float             # [s]

    def grid(self, field: str) -> np.ndarray:
        """(A, Z, X) array of one Cell field (energy, lap_time)."""
        return np.array([[[getattr(c, field) for c in row] for row in plane]
                         for plane in self.cells], float)

    def flat(self) -> list[Cell]:
        return [c for plane in self.cells for row in plane for c in row]

    def best(self) -> Cell | None:
        """The feasible cell of least energy (None when every cell is masked)."""
        feasible = [c for c in self.flat() if c.feasible]
        return min(feasible, key=lambda c: c.energy) if feasible else None


def _ordered(names) -> tuple[str, ...]:
    """``names`` in REASON_ORDER."""
    names = set(names)
    return tuple(r for r in REASON_ORDER if r in names)


def _violated(checks: dict, only=None) -> tuple[str, ...]:
    return _ordered(n for n, c in checks.items() if c.max_violation > FEASIBILITY_TOLERANCE
                    and (only is None or n in only))


_GEOMETRIC = frozenset(c.name for c in REGISTRY if c.geometric)


def _masked(placement: Placement, reasons) -> Cell:
    return Cell(placement.alpha, placement.x_c, placement.z_c, float("nan"), float("nan"),
                _ordered(reasons))


def _constant_cell(task: Task, plants: GridPlants, placement: Placement,
                   lap_time: float) -> Cell:
    """Constant path speed 2 pi / lap_time at ``placement``, on the dense grid."""
    held = dataclasses.replace(fixed_at(task, placement), lap_window=LapWindow.at(lap_time))
    a = held.profile.constant(lap_time)
    try:
        lap = dense_trajectory(held, placement, a, plants)
    except UnreachableError:
        return _masked(placement, (UNREACHABLE,))
    except WristError:
        return _masked(placement, (WRIST,))
    reasons = _violated(check_trajectory(held, lap))
    if reasons:
        return _masked(placement, reasons)
    return Cell(placement.alpha, placement.x_c, placement.z_c, float(lap.energy(task.power)),
                float(lap.lap_time), (), a)


def cell_cost(task: Task) -> Cost | None:
    """What a cell's profile minimises: the true energy, as the delivered plan's
    true-energy stage does with the placement held (docs/method.md §4.3),
    unless the task asks for the penalised friction (None: the search's cost)."""
    if task.optimiser_friction is OptimiserFriction.TRUE_ENERGY:
        return true_energy_cost(task)
    return None


def optimised_cell(task: Task, plants: GridPlants, placement: Placement,
                    start: np.ndarray | None) -> Cell:
    """The energy-optimal profile at ``placement`` within the task's lap
    window (:func:`cell_cost`), from ``start`` (default: constant speed at
    the window's longest, the search's)."""
    held = with_overrides(fixed_at(task, placement),
                          back_off_rounds=max(task.solver.back_off_rounds, MAP_BACK_OFF_ROUNDS))
    z0 = held.profile.constant(task.lap_window.max) if start is None else start
    try:
        lap = dense_trajectory(held, placement, held.profile.constant(task.lap_window.max), plants)
    except UnreachableError:
        return _masked(placement, (UNREACHABLE,))
    except WristError:
        return _masked(placement, (WRIST,))
    geometric = _violated(check_trajectory(held, lap), _GEOMETRIC)
    if geometric:       # no profile changes these: no solve
        return _masked(placement, geometric)
    rounds, z, checks, lap = refine(held, plants, z0, solve_first=True, cost=cell_cost(task))
    if checks is None:   # a round failed: what the dense check finds where it stopped
        try:
            found = _violated(check_trajectory(held, dense_trajectory(held, placement, z,
                                                                      plants)))
        except (UnreachableError, ValueError):
            found = ()
        return _masked(placement, found or (SOLVER,))
    reasons = _violated(checks)
    if reasons:
        return _masked(placement, reasons)
    return Cell(placement.alpha, placement.x_c, placement.z_c, float(lap.energy(task.power)),
                float(lap.lap_time), (), z)


def map_row(task: Task, profile: MapProfile, lap_time: float | None,
            placements: list[Placement]) -> list[Cell]:
    """A sweep job: the cells of one row, in order, each optimised cell
    warm-started from the last feasible one before it."""
    plants = GridPlants.for_task(task, search=False)
    cells, start = [], None
    for placement in placements:
        if profile is MapProfile.CONSTANT:
            cell = _constant_cell(task, plants, placement, lap_time)
        else:
            cell = optimised_cell(task, plants, placement, start)
            if cell.feasible:
                start = cell.coefficients
        cells.append(cell)
    return cells


def placement_map(task: Task, profile: MapProfile, base: Placement, alpha: np.ndarray,
                  x_c: np.ndarray, z_c: np.ndarray, sweeper: Sweeper,
                  lap_time: float | None = None,
                  progress: ProgressCallback | None = None) -> PlacementMap:
    """The map of ``task`` on the grid alpha x z_c x x_c [rad, m], a row
    along x_c per (alpha, z_c) on ``sweeper``; ``progress(cells done,
    cells, None)`` after each row. ``lap_time`` [s] is the constant-speed
    lap (needed for ``CONSTANT``, unused otherwise).
    """
    if profile is MapProfile.CONSTANT and lap_time is None:
        raise ValueError("a constant-speed map needs its lap time")
    start = time.perf_counter()
    rows = [(a, z) for a in alpha for z in z_c]
    jobs = [(task, profile, lap_time if profile is MapProfile.CONSTANT else None,
             [dataclasses.replace(base, alpha=float(a), x_c=float(x), z_c=float(z))
              for x in x_c]) for a, z in rows]
    total = len(rows) * len(x_c)

    def done(count: int, _jobs: int, _row) -> None:
        if progress:
            progress(count * len(x_c), total, None)
    results = sweeper.map(map_row, jobs, done)
    cells = [results[i * len(z_c):(i + 1) * len(z_c)] for i in range(len(alpha))]
    return PlacementMap(profile, lap_time if profile is MapProfile.CONSTANT else None, base,
                        np.asarray(alpha, float), np.asarray(x_c, float),
                        np.asarray(z_c, float), cells, time.perf_counter() - start)
