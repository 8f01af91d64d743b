"""The energy-optimal plan: MathematicalProgram, local solves, global search.

SPEC 3.4-3.5: the program has the decision vector of problem.py, the energy
(penalised friction, smoothed |.|) as cost and every SPEC 3.4 constraint at
every grid point. It is solved by IPOPT (default) or SNOPT from seeded random
starts (SPEC 3.5 rules) in parallel on a coarse grid, then refined from the
best start on a finer grid (``refine_grid_points``); then the plan is checked
on a grid ``check_factor`` times denser than that, with exact friction. Where the check finds a
violation, that constraint's bounds are tightened by it and the refinement
is repeated (at most ``back_off_rounds`` times). The energy reported is the
true model (exact friction, exact |.|) on the task's report grid.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import multiprocessing
import os
import re
import tempfile
import time
from typing import Callable

import numpy as np
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.solvers import (
    CommonSolverOption,
    IpoptSolver,
    MathematicalProgram,
    SnoptSolver,
    SolverOptions,
)

from irb_drake.planning.constraints import check_trajectory
from irb_drake.planning.energy import Trajectory, sample_trajectory
from irb_drake.planning.paths import Circle, Placement, joint_path
from irb_drake.planning.profiles import constant_speed, periodic_grid
from irb_drake.planning.program import Problem
from irb_drake.planning.task import Task, TaskError
from irb_drake.robot.dynamics import Dynamics
from irb_drake.robot.kinematics import UnreachableError
from irb_drake.robot.plant import make_robot

FEASIBILITY_TOLERANCE = 1e-6   # dense-grid check: every violation <= this, own units
BACK_OFF_FACTOR = 1.5          # a violated bound is tightened by this x the violation
_MAX_START_TRIES = 200


class PlanningError(RuntimeError):
    """No start produced a feasible plan; the message gives every reason."""


@dataclasses.dataclass
class LocalResult:
    """One local solve."""
    index: int
    solver: str
    status: str
    success: bool
    iterations: int | None
    evaluations: int
    wall_time: float
    cost: float
    z0: np.ndarray
    z: np.ndarray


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
    energy_constant_speed: float    # h = 2 pi / T_mid at the same placement [J]
    checks: dict                    # constraint -> Check on the dense grid
    starts: list                    # LocalResult per start
    best_start: int
    refinements: list               # LocalResult per refinement round
    trajectory: Trajectory          # dense grid, exact friction

    @property
    def feasible(self) -> bool:
        return all(c.max_violation <= FEASIBILITY_TOLERANCE for c in self.checks.values())


def make_problem(task: Task, num_points: int | None = None,
                 dynamics: Dynamics | None = None) -> Problem:
    """The task's Problem on ``num_points`` (default: the task's grid)."""
    dynamics = dynamics or Dynamics(make_robot(task.robot))
    return Problem(task, dynamics, num_points or task.solver.grid_points)


# ------------------------------------------------------------------ program


def _autodiff_function(problem: Problem, pick: Callable) -> Callable:
    """A MathematicalProgram callable from an Evaluation field.

    Drake calls it with AutoDiffXd (value and dz/d(decision variables)); the
    Jacobian over z comes from the cached Evaluation and is chained with dz.
    """
    def function(z):
        if z.dtype != object:
            return pick(problem.evaluate(z))[0]
        value, jacobian = pick(problem.evaluate(ExtractValue(z).ravel()))
        return InitializeAutoDiff(value, jacobian @ ExtractGradient(z))
    return function


def build_program(problem: Problem, margins: dict | None = None):
    """The MathematicalProgram and its decision variables z.

    ``margins`` (constraint -> amount) tightens bounds (the back-off).
    """
    margins = margins or {}
    prog = MathematicalProgram()
    z = prog.NewContinuousVariables(problem.nz, "z")
    a = z[:problem.n_a]
    cost = _autodiff_function(problem, lambda e: (np.array([e.cost]), e.cost_gradient[None, :]))
    prog.AddCost(lambda x: cost(x).reshape(-1)[0], vars=z)
    for name, bounds in problem.bounds.items():
        b = bounds.tightened(margins.get(name, 0.0))
        if name == "path_speed":   # h = H0 a: linear in the coefficients
            prog.AddLinearConstraint(problem.basis.H0, b.lower, b.upper, a)
            continue
        function = _autodiff_function(problem, lambda e, n=name: e.constraints[n])
        prog.AddConstraint(function, b.lower, b.upper, z, description=name)
    for v, zi in zip(problem.free, z[problem.n_a:]):
        prog.AddBoundingBoxConstraint(v.lower, v.upper, zi)
    return prog, z


def _solver_options(name: str, task: Task, log_file: str) -> tuple:
    options = SolverOptions()
    s = task.solver
    if name == "ipopt":
        solver = IpoptSolver()
        options.SetOption(solver.solver_id(), "max_iter", s.max_iterations)
        options.SetOption(solver.solver_id(), "tol", s.tolerance)
        options.SetOption(solver.solver_id(), "constr_viol_tol", FEASIBILITY_TOLERANCE / 10)
        options.SetOption(solver.solver_id(), "print_level", 0)
        options.SetOption(solver.solver_id(), "file_print_level", 3)
        options.SetOption(solver.solver_id(), "limited_memory_max_history", s.lbfgs_history)
    else:
        solver = SnoptSolver()
        options.SetOption(solver.solver_id(), "Major iterations limit", s.max_iterations)
        options.SetOption(solver.solver_id(), "Major optimality tolerance", s.tolerance)
        options.SetOption(solver.solver_id(), "Major feasibility tolerance",
                          FEASIBILITY_TOLERANCE / 10)
    options.SetOption(CommonSolverOption.kPrintFileName, log_file)
    return solver, options


_ITERATIONS = {"ipopt": re.compile(r"Number of Iterations\.*:\s*(\d+)"),
               "snopt": re.compile(r"No\. of major iterations\s+(\d+)")}


def solve_local(problem: Problem, z0: np.ndarray, index: int = 0,
                solver_name: str | None = None, margins: dict | None = None
                ) -> LocalResult:
    """One local solve from z0."""
    name = solver_name or problem.task.solver.name
    prog, z = build_program(problem, margins)
    prog.SetInitialGuess(z, z0)
    counter = _CountingEvaluations(problem)
    with tempfile.TemporaryDirectory() as tmp:
        log = os.path.join(tmp, "solver.log")
        solver, options = _solver_options(name, problem.task, log)
        start = time.perf_counter()
        result = solver.Solve(prog, z0, options)
        wall = time.perf_counter() - start
        match = _ITERATIONS[name].search(open(log).read()) if os.path.exists(log) else None
    z_opt = result.GetSolution(z)
    evaluation = problem.evaluate(z_opt)
    success = bool(result.is_success()) and np.isfinite(evaluation.cost)
    return LocalResult(
        index=index, solver=name, status=result.get_solution_result().name,
        success=success, iterations=int(match.group(1)) if match else None,
        evaluations=counter.count(), wall_time=wall, cost=float(evaluation.cost),
        z0=np.asarray(z0, float), z=z_opt)


class _CountingEvaluations:
    """Counts the distinct points the problem evaluates from now on."""

    def __init__(self, problem: Problem):
        self._problem = problem
        self._before = problem.evaluations

    def count(self) -> int:
        return self._problem.evaluations - self._before


# ------------------------------------------------------------ global search


def start_points(problem: Problem, seed: int, count: int) -> list[np.ndarray]:
    """Reproducible SPEC 3.5 starts: a0 with the lap time inside the window,
    other a_i = 0, placement uniform in the start box; each start reaches
    every grid point of its path.

    Raises:
        TaskError: no reachable start exists in the start box (for instance a
            fixed placement value puts the path out of reach).
    """
    task = problem.task
    rng = np.random.default_rng(seed)
    starts = []
    last_error = None
    for _ in range(count):
        for _ in range(_MAX_START_TRIES):
            T = rng.uniform(task.t_min, task.t_max)
            a = constant_speed(T, task.order)
            p = np.array([rng.uniform(v.start_lower, v.start_upper) for v in problem.free])
            try:
                problem.placement_stage(p)
            except UnreachableError as e:
                last_error = e
                continue
            starts.append(np.concatenate([a, p]))
            break
        else:
            fixed = ", ".join(f"{v.file_field} = {v.value:g}" for v in task.placement
                              if not v.free) or "none"
            raise TaskError(
                f"{task.source}: placement: no start in the start box reaches the whole "
                f"path (fixed: {fixed}); e.g. {last_error}")
    return starts


_WORKER_PROBLEM: Problem | None = None


def _worker_init(task: Task) -> None:
    global _WORKER_PROBLEM
    _WORKER_PROBLEM = make_problem(task)


def _worker_solve(args) -> LocalResult:
    index, z0 = args
    try:
        return solve_local(_WORKER_PROBLEM, z0, index)
    except Exception as e:  # a crashed start is a failed start, with its reason
        return LocalResult(index=index, solver=_WORKER_PROBLEM.task.solver.name,
                           status=f"error: {type(e).__name__}: {e}", success=False,
                           iterations=None, evaluations=0, wall_time=0.0,
                           cost=float("nan"), z0=z0, z=z0)


def search(task: Task, dynamics: Dynamics, jobs: int = 1,
           progress: Callable[[LocalResult, int], None] | None = None) -> list[LocalResult]:
    """All starts' local solves, in start order (parallel over ``jobs``; each
    worker process builds its own plant)."""
    problem = make_problem(task, dynamics=dynamics)
    starts = start_points(problem, task.solver.seed, task.solver.starts)
    total = len(starts)
    results = []
    if jobs <= 1:
        for index, z0 in enumerate(starts):
            results.append(solve_local(problem, z0, index))
            if progress:
                progress(results[-1], total)
    else:
        context = multiprocessing.get_context("fork")
        with concurrent.futures.ProcessPoolExecutor(
                jobs, mp_context=context, initializer=_worker_init,
                initargs=(task,)) as pool:
            futures = [pool.submit(_worker_solve, (i, z0)) for i, z0 in enumerate(starts)]
            for future in concurrent.futures.as_completed(futures):
                results.append(future.result())
                if progress:
                    progress(results[-1], total)
    return sorted(results, key=lambda r: r.index)


def refine(task: Task, z0: np.ndarray, dynamics: Dynamics
           ) -> tuple[list[LocalResult], np.ndarray, dict | None, Trajectory | None]:
    """Refinement from the best start on the refinement grid, checked on the
    dense grid, with back-off of violated constraints. Returns the rounds, the
    final z, and its dense checks and trajectory (None if a round failed)."""
    s = task.solver
    fine = make_problem(task, s.refine_grid_points, dynamics)
    rounds, margins, z = [], {}, z0
    checks = trajectory = None
    for round_index in range(s.back_off_rounds + 1):
        result = solve_local(fine, z, index=round_index, margins=margins)
        rounds.append(result)
        if not result.success:
            return rounds, z, None, None
        z = result.z
        trajectory = dense_trajectory(task, fine, z, dynamics)
        checks = check_trajectory(task, trajectory)
        violated = {n: c.max_violation for n, c in checks.items()
                    if c.max_violation > FEASIBILITY_TOLERANCE}
        if not violated:
            break
        for n, violation in violated.items():
            margins[n] = margins.get(n, 0.0) + BACK_OFF_FACTOR * violation
    return rounds, z, checks, trajectory


def sample_plan(task: Task, placement: Placement, a: np.ndarray, num_points: int,
                dynamics: Dynamics, friction: str = "exact") -> Trajectory:
    """The lap of (placement, a) on a periodic grid of ``num_points``."""
    tcp = Circle(task.radius).tcp(periodic_grid(num_points), placement)
    path = joint_path(task.robot, tcp, task.elbow)
    return sample_trajectory(dynamics, path, a, friction)


def check_grid_points(task: Task) -> int:
    """Points of the dense check grid: check_factor x the refinement grid."""
    return task.solver.refine_grid_points * task.solver.check_factor


def dense_trajectory(task: Task, problem: Problem, z: np.ndarray,
                     dynamics: Dynamics) -> Trajectory:
    """The lap of decision vector z on the check grid."""
    return sample_plan(task, problem.placement(z), problem.split(z)[0],
                       check_grid_points(task), dynamics)


def plan(task: Task, jobs: int = 1,
         progress: Callable[[LocalResult, int], None] | None = None) -> Plan:
    """The full SPEC 3.5 search for ``task``.

    Raises:
        TaskError: bad input found while setting up (e.g. unreachable placement).
        PlanningError: every start failed (the message lists their statuses).
    """
    dynamics = Dynamics(make_robot(task.robot))
    starts = search(task, dynamics, jobs, progress)
    good = [r for r in starts if r.success]
    if not good:
        reasons = "; ".join(f"start {r.index + 1}: {r.status}" for r in starts)
        raise PlanningError(f"every start failed: {reasons}")
    best = min(good, key=lambda r: r.cost)
    rounds, z, checks, trajectory = refine(task, best.z, dynamics)
    problem = make_problem(task, dynamics=dynamics)
    if checks is None:
        # The refinement failed: keep the best start's plan, checked the same way.
        z = best.z
        trajectory = dense_trajectory(task, problem, z, dynamics)
        checks = check_trajectory(task, trajectory)
    return finish_plan(task, problem.placement(z), problem.split(z)[0], checks, starts,
                       best.index, rounds, trajectory, dynamics)


def finish_plan(task: Task, placement: Placement, a: np.ndarray, checks: dict,
                starts: list, best_start: int, refinements: list,
                trajectory: Trajectory, dynamics: Dynamics) -> Plan:
    """The true-energy re-evaluation of a plan on the report grid."""
    n = task.solver.report_grid_points
    true = sample_plan(task, placement, a, n, dynamics, "exact")
    penalised = sample_plan(task, placement, a, n, dynamics, "penalised")
    constant = sample_plan(task, placement, constant_speed(0.5 * (task.t_min + task.t_max),
                                                           task.order), n, dynamics)
    return Plan(task=task, placement=placement, coefficients=np.asarray(a, float),
                lap_time=true.lap_time, energy=true.energy(task.power),
                energy_per_joint=true.energy_per_joint(),
                energy_penalised=penalised.energy(task.power),
                energy_constant_speed=constant.energy(task.power),
                checks=checks, starts=starts, best_start=best_start,
                refinements=refinements, trajectory=trajectory)


def evaluate_plan(task: Task, placement: Placement, a: np.ndarray) -> Plan:
    """A given plan, not optimised: energies and dense-grid checks.

    Raises:
        UnreachableError: a path point is out of reach.
        ValueError: the profile stops or reverses.
    """
    dynamics = Dynamics(make_robot(task.robot))
    trajectory = sample_plan(task, placement, a, check_grid_points(task), dynamics)
    return finish_plan(task, placement, a, check_trajectory(task, trajectory), [], -1, [],
                       trajectory, dynamics)
