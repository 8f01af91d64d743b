"""Measurements of the planner for scripts/bench_optimize.py.

Besides timing the project's own local solves and search, this holds the
seed-style baseline the search is measured against: SLSQP (scipy) with
forward-difference gradients of a float-only evaluation of the same problem
(the same grid, cost and constraints, vectorised over the grid), from
seeded random starts by the rules of docs/method.md §4. scipy is an optional
dependency (the ``bench`` extra), imported only here, only when used.
"""

from __future__ import annotations

import dataclasses
import statistics
import time

import numpy as np

from irb_drake.planning.optimiser.evaluation import GridPlants, evaluate_plan
from irb_drake.planning.optimiser.program import GridProgram
from irb_drake.planning.optimiser.search import screen, select_starts, solve_start, start_points
from irb_drake.planning.problem.task import Task, with_overrides
from irb_drake.robot.friction import FrictionModel
from irb_drake.robot.kinematics import UnreachableError


@dataclasses.dataclass(frozen=True)
class SolveTiming:
    """One local solve: wall time [s], iterations, evaluations, cost [J], success."""
    wall_time: float
    iterations: int | None
    evaluations: int
    cost: float
    success: bool


def seed_style_starts(program: GridProgram, seed: int, count: int) -> list[np.ndarray]:
    """docs/method.md §4 random starts: a0 for a lap time drawn in the window, other
    a_i = 0, the placement uniform in the start box; only reachable ones."""
    task = program.task
    rng = np.random.default_rng(seed)
    starts = []
    while len(starts) < count:
        a = task.profile.constant(rng.uniform(task.lap_window.min, task.lap_window.max))
        p = np.array([rng.uniform(v.start_lower, v.start_upper) for v in program.free])
        z = np.concatenate([a, p])
        try:
            program.laps(z, (FrictionModel.SMOOTH,))
        except (UnreachableError, ValueError):
            continue
        starts.append(z)
    return starts


def screened_starts(task: Task, count: int) -> list[np.ndarray]:
    """The starts the search itself would use (screening, distinct basins)."""
    plants = GridPlants.for_task(task)
    program = GridProgram(task, plants.search, task.solver.grid_points)
    screened = screen(task, plants, program)
    return start_points(task, screened, select_starts(task, screened, count).chosen)


def time_local_solve(program: GridProgram, z0: np.ndarray) -> SolveTiming:
    """One local solve as the search does it (scaled variables, the start
    tolerance: search.solve_start), timed with its scale."""
    start = time.perf_counter()
    result = solve_start(program, z0)
    return SolveTiming(time.perf_counter() - start, result.iterations, result.evaluations,
                       result.cost, result.success)


def slsqp_solve(program: GridProgram, z0: np.ndarray, max_iterations: int = 300
                ) -> tuple[np.ndarray, SolveTiming]:
    """The baseline: scipy SLSQP, forward-difference gradients of the float
    evaluation (program.laps in float, vectorised over the grid)."""
    from scipy.optimize import minimize  # the bench extra, only here

    task = program.task
    bounds = program.stacked_bounds()
    finite_lower, finite_upper = np.isfinite(bounds.lower), np.isfinite(bounds.upper)
    count = [0]

    def evaluate(z):
        count[0] += 1
        try:
            laps = program.laps(z)
        except (UnreachableError, ValueError):
            return np.nan, None
        cost = float(laps[FrictionModel.PENALISED].energy(task.power, task.power_smoothing))
        return cost, program.stacked(laps[FrictionModel.SMOOTH])

    def cost(z):
        return evaluate(z)[0]

    def constraints(z):
        _, g = evaluate(z)
        if g is None:
            return np.full(int(finite_lower.sum() + finite_upper.sum()), -1.0)
        return np.concatenate([g[finite_lower] - bounds.lower[finite_lower],
                               bounds.upper[finite_upper] - g[finite_upper]])

    box = [(None, None)] * program.n_a + [(v.lower, v.upper) for v in program.free]
    start = time.perf_counter()
    result = minimize(cost, z0, method="SLSQP", bounds=box,
                      constraints=[{"type": "ineq", "fun": constraints}],
                      options={"maxiter": max_iterations, "ftol": task.solver.tolerance})
    wall = time.perf_counter() - start
    return result.x, SolveTiming(wall, int(result.nit), count[0], float(result.fun),
                                 bool(result.success))


def true_energy(task: Task, program: GridProgram, z: np.ndarray) -> tuple[float, bool]:
    """The true energy [J] of z on the report grid, and its dense-grid feasibility."""
    a, _ = program.split(z)
    plan = evaluate_plan(task, program.placement(z), a)
    return plan.energy, plan.feasible


def median(values) -> float:
    return float(statistics.median(values))


def growth(task: Task, z0: np.ndarray, grid_points=(30, 60, 120, 240),
           orders=(5, 10, 15)) -> tuple[list, list]:
    """Local-solve timings from z0 as the grid grows and as the profile gains terms."""
    by_points = []
    for n in grid_points:
        t = with_overrides(task, grid_points=n)
        program = GridProgram(t, GridPlants.for_task(t).search, n)
        by_points.append((n, time_local_solve(program, z0)))
    by_terms = []
    for order in orders:
        t = dataclasses.replace(task, profile=dataclasses.replace(task.profile, order=order))
        program = GridProgram(t, GridPlants.for_task(t).search, t.solver.grid_points)
        n = task.profile.order
        a = np.concatenate([z0[:n], np.zeros(order - n)])
        by_terms.append((order, time_local_solve(program, np.concatenate([a, z0[n:]]))))
    return by_points, by_terms
