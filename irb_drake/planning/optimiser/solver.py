"""The solver layer: a :class:`~irb_drake.planning.optimiser.program.GridProgram` as a
Drake MathematicalProgram, solved by IPOPT or SNOPT.

:func:`solve` is one local solve: it builds the program (:func:`build`) with
the rows that can matter at its start, sets the solver's options, runs it,
reads the iteration count from the solver's log, and solves again where
the rows it left out are violated at the end. :func:`curvature_scale` is
the variable scaling it is given.
"""

from __future__ import annotations

import dataclasses
import enum
import os
import re
import tempfile
import time

import numpy as np
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.solvers import (
    CommonSolverOption,
    IpoptSolver,
    MathematicalProgram,
    SnoptSolver,
    SolverOptions,
)

from irb_drake.planning.optimiser.program import SOLVER_FEASIBILITY, Cost, GridProgram
from irb_drake.planning.problem.energy import FixedPath, fix_path
from irb_drake.planning.problem.task import Objective, SolverName, Task
from irb_drake.robot.kinematics import UnreachableError


class SolveStatus(enum.Enum):
    """How a local solve ended."""
    SOLVED = "solved"                  # the solver's solution, its cost finite
    SOLVER_FAILED = "solver_failed"    # the solver stopped short (detail: its SolutionResult)
    NOT_EVALUABLE = "not_evaluable"    # it ended where the cost cannot be evaluated
    CRASHED = "crashed"                # the solve raised an error (detail: the error)


@dataclasses.dataclass
class LocalResult:
    """One local solve."""
    index: int
    solver: str
    status: SolveStatus
    detail: str                  # the solver's SolutionResult name, or the error
    iterations: int | None
    evaluations: int
    wall_time: float
    cost: float                  # the optimiser's cost at the end [J, or s for the lap time]
    z0: np.ndarray
    z: np.ndarray
    scale: np.ndarray | None = None   # the variable scale the solve used
    grid_points: int = 0              # theta grid of the solve
    minimised: Cost | None = None     # what ``cost`` is (None: the solve never ran)
    # The feasibility phase the solve started from (search.py, solve_start),
    # counted in the iterations, evaluations and wall time above.
    feasibility: "LocalResult | None" = None

    @property
    def success(self) -> bool:
        return self.status is SolveStatus.SOLVED

    def reason(self) -> str:
        """Why it failed (or that it did not), for a message."""
        return f"{self.status.value} ({self.detail})" if self.detail else self.status.value


def crashed(program: GridProgram, z0: np.ndarray, index: int, error: Exception) -> LocalResult:
    """The result of a start whose solve raised ``error``."""
    return LocalResult(index=index, solver=program.task.solver.name.value,
                       status=SolveStatus.CRASHED,
                       detail=f"{type(error).__name__}: {error}", iterations=None,
                       evaluations=0, wall_time=0.0, cost=float("nan"), z0=z0, z=z0,
                       minimised=program.cost)


@dataclasses.dataclass
class _Interrupt:
    """Whether Ctrl-C came while the solver called the program: Drake turns
    the KeyboardInterrupt raised in a callback into the solver's own error
    (SNOPT's RuntimeError "Exception while evaluating ..."), or the solver
    just stops; :func:`solve_once` raises it again after the solve."""
    came: bool = False

    def guarded(self, callback):
        def call(x):
            try:
                return callback(x)
            except KeyboardInterrupt:
                self.came = True
                raise
        return call


def build(program: GridProgram, interrupt: _Interrupt, margins: dict | None = None,
          scale: np.ndarray | None = None, rows: np.ndarray | None = None):
    """The MathematicalProgram of ``program`` and its decision variables.

    ``margins`` (constraint name -> amount) tightens bounds (the back-off).
    The program's variables are zeta = z / ``scale`` (default 1): a scale
    that evens out the cost's curvature across the variables lets the
    solver's quasi-Newton model converge in fewer iterations. ``rows``
    (a mask of the stacked constraint vector, default all) selects the
    rows the program holds. ``interrupt`` notes a Ctrl-C in a callback.
    """
    rows = np.ones(program.num_constraints, bool) if rows is None else rows
    scale = np.ones(program.nz) if scale is None else np.asarray(scale, float)
    prog = MathematicalProgram()
    zeta = prog.NewContinuousVariables(program.nz, "zeta")

    # Drake calls these with AutoDiffXd whose derivatives are dzeta/d(decision
    # variables), or with floats (values only); either way the numbers come
    # from the cached evaluation at z = scale * zeta.
    def cost(x):
        if x.dtype != object:
            return program.evaluate(scale * x).cost
        e = program.evaluate(scale * ExtractValue(x).ravel())
        gradient = (e.cost_gradient * scale)[None, :]
        return InitializeAutoDiff(np.array([e.cost]), gradient @ ExtractGradient(x))[0, 0]

    def constraints(x):
        if x.dtype != object:
            return program.evaluate(scale * x).values[rows]
        e = program.evaluate(scale * ExtractValue(x).ravel())
        jacobian = e.jacobian[rows] * scale[None, :]
        return InitializeAutoDiff(e.values[rows], jacobian @ ExtractGradient(x)).ravel()

    prog.AddCost(interrupt.guarded(cost), vars=zeta)
    b = program.stacked_bounds(margins)
    prog.AddConstraint(interrupt.guarded(constraints), b.lower[rows], b.upper[rows], zeta,
                       description="planning limits")
    for i, v in enumerate(program.free):
        j = program.n_a + i
        prog.AddBoundingBoxConstraint(v.lower / scale[j], v.upper / scale[j], zeta[j])
    return prog, zeta


def curvature_scale(program: GridProgram, z: np.ndarray, step: float = 1e-4) -> np.ndarray:
    """1 / sqrt(|d^2 cost / dz_i^2|) at z, for :func:`build`.

    Only a preconditioner (the solver's derivatives are exact): the
    diagonal of the cost's Hessian by central second differences of the
    double-precision cost, two cheap evaluations per variable. A profile
    coefficient leaves the joint path where it is, so its differences
    run along z's path fixed once (energy.py's FixedPath: no plant
    call). Ones where z cannot be evaluated.
    """
    z = np.asarray(z, float)
    try:
        path = program.joint_path_at(z)
        fixed = path if isinstance(path, FixedPath) else fix_path(program.dynamics, path)
    except (UnreachableError, ValueError):
        return np.ones(program.nz)
    # Each difference with its own centre: the closed form and the plant
    # call agree only to rounding, which a second difference magnifies.
    along_fixed = program.float_cost(z, fixed)
    along_plant = program.float_cost(z) if program.free else along_fixed
    diagonal = np.empty(program.nz)
    for i in range(program.nz):
        along, centre = (fixed, along_fixed) if i < program.n_a else (None, along_plant)
        e = np.zeros(program.nz)
        e[i] = step
        diagonal[i] = (program.float_cost(z + e, along) - 2 * centre
                       + program.float_cost(z - e, along)) / step ** 2
    if not np.all(np.isfinite(diagonal)):
        return np.ones(program.nz)
    curvature = np.abs(diagonal)
    # A flat direction (zero curvature) keeps a scale near the others'.
    return 1.0 / np.sqrt(np.maximum(curvature, 1e-6 * curvature.max()))


def violated(program: GridProgram, z: np.ndarray, rows: np.ndarray,
             margins: dict | None = None) -> bool:
    """Whether z violates any of the stacked ``rows`` (a mask; bounds
    tightened by ``margins``) by more than the solver's feasibility
    tolerance; True where z cannot be evaluated."""
    margin = program.margins_on(program.float_lap(z), margins)
    return margin is None or bool(np.any(margin[rows] < -SOLVER_FEASIBILITY))


def solve(program: GridProgram, z0: np.ndarray, index: int = 0,
          solver: SolverName | None = None, margins: dict | None = None,
          scale: np.ndarray | None = None, tolerance: float | None = None,
          near: float | None = None, max_iterations: int | None = None) -> LocalResult:
    """One local solve of ``program`` from z0 (variables scaled by ``scale``,
    see :func:`build`) to the optimality ``tolerance`` (default the task's
    ``solver.tolerance``), in at most ``max_iterations`` in all (default:
    the task's ``solver.max_iterations`` each solver run).

    Rows that cannot matter at z0 are left out of the program, which makes
    each evaluation cheaper: the constraints idle at z0
    (GridProgram.idle_constraints: every pair of the collision model beyond
    its query distance) and, for a warm start (``near`` given, e.g. from
    the optimum of a coarser grid), the rows of two-sided limits far from
    their bounds (GridProgram.near_rows) -- not when minimising the lap time,
    where the speed and acceleration rows are what holds the cost and
    without the far ones the solve runs off. They are checked where the
    solve ends: kept there, they are inactive at that point, so it is a
    solution of the whole problem too (their multipliers are zero);
    violated, the whole program is solved again from there. A solve
    that fails with fewer rows is solved again with all of them, from
    z0 (without a row the cost may run off where that row holds it).
    """
    if program.cost.objective is not Objective.ENERGY:
        near = None
    lap = program.float_lap(z0) if program.lazy or near is not None else None
    idle = program.idle_on(lap)
    kept = program.near_on(lap, near, margins) if near is not None else None
    if not idle and kept is None:
        return solve_once(program, z0, index, solver, margins, scale, tolerance,
                          max_iterations=max_iterations)
    omitted = program.rows_of(idle)
    left_out = omitted if kept is None else omitted | ~kept
    rows = None if kept is None else kept[~omitted]
    first = solve_once(program.without(idle), z0, index, solver, margins, scale, tolerance,
                       rows, max_iterations)
    if first.success and not violated(program, first.z, left_out, margins):
        return first
    # A budget of iterations is the whole solve's: the second run has what is left.
    left = None if max_iterations is None else max(1, max_iterations - (first.iterations or 0))
    second = solve_once(program, first.z if first.success else z0, index, solver, margins,
                        scale, tolerance, max_iterations=left)
    return chained(first, second)


def chained(first: LocalResult, second: LocalResult, **fields) -> LocalResult:
    """``second`` solved on from ``first``: its end, ``first``'s start, both
    runs' wall time, evaluations and iterations (None if either is unknown);
    ``fields`` replace more."""
    return dataclasses.replace(
        second, z0=first.z0, wall_time=first.wall_time + second.wall_time,
        evaluations=first.evaluations + second.evaluations,
        iterations=None if None in (first.iterations, second.iterations)
        else first.iterations + second.iterations, **fields)


def solve_once(program: GridProgram, z0: np.ndarray, index: int = 0,
               solver: SolverName | None = None, margins: dict | None = None,
               scale: np.ndarray | None = None, tolerance: float | None = None,
               rows: np.ndarray | None = None, max_iterations: int | None = None
               ) -> LocalResult:
    """One solver run of ``program`` (its ``rows``, default all) from z0."""
    solver = solver or program.task.solver.name
    scale = np.ones(program.nz) if scale is None else np.asarray(scale, float)
    interrupt = _Interrupt()
    prog, zeta = build(program, interrupt, margins, scale, rows)
    before = program.evaluations
    # The solver's own log, read for its iteration count: a file unlinked as
    # soon as it is made, which the solver opens by its /proc/self/fd name
    # (Linux), so that no run -- a killed one either -- leaves one behind.
    fd, name = tempfile.mkstemp(prefix="irb_drake-solver-", suffix=".log")
    os.unlink(name)
    try:
        log = f"/proc/self/fd/{fd}"
        drake_solver, options = _solver_options(
            solver, program.task, log, tolerance or program.task.solver.tolerance,
            max_iterations or program.task.solver.max_iterations)
        start = time.perf_counter()
        try:
            result = drake_solver.Solve(prog, np.asarray(z0, float) / scale, options)
        except RuntimeError:
            if interrupt.came:
                raise KeyboardInterrupt from None
            raise
        if interrupt.came:
            raise KeyboardInterrupt
        wall = time.perf_counter() - start
        iterations = _iterations(solver, log)
    finally:
        os.close(fd)
    z_opt = scale * result.GetSolution(zeta)
    evaluation = program.evaluate(z_opt)
    if not result.is_success():
        status = SolveStatus.SOLVER_FAILED
    elif not np.isfinite(evaluation.cost):
        status = SolveStatus.NOT_EVALUABLE
    else:
        status = SolveStatus.SOLVED
    return LocalResult(
        index=index, solver=solver.value, status=status,
        detail=result.get_solution_result().name,
        iterations=iterations, evaluations=program.evaluations - before, wall_time=wall,
        cost=float(evaluation.cost), z0=np.asarray(z0, float), z=z_opt, scale=scale,
        grid_points=program.num_points, minimised=program.cost)


def _solver_options(solver: SolverName, task: Task, log_file: str, tolerance: float,
                    max_iterations: int) -> tuple:
    options = SolverOptions()
    s = task.solver
    if solver is SolverName.IPOPT:
        drake_solver = IpoptSolver()
        sid = drake_solver.solver_id()
        options.SetOption(sid, "max_iter", max_iterations)
        options.SetOption(sid, "tol", tolerance)
        options.SetOption(sid, "constr_viol_tol", SOLVER_FEASIBILITY)
        options.SetOption(sid, "print_level", 0)
        options.SetOption(sid, "file_print_level", 3)
        options.SetOption(sid, "limited_memory_max_history", s.lbfgs_history)
    else:
        drake_solver = SnoptSolver()
        sid = drake_solver.solver_id()
        options.SetOption(sid, "Major iterations limit", max_iterations)
        options.SetOption(sid, "Major optimality tolerance", tolerance)
        options.SetOption(sid, "Major feasibility tolerance", SOLVER_FEASIBILITY)
    options.SetOption(CommonSolverOption.kPrintFileName, log_file)
    return drake_solver, options


_ITERATIONS = {SolverName.IPOPT: re.compile(r"Number of Iterations\.*:\s*(\d+)"),
               SolverName.SNOPT: re.compile(r"No\. of major iterations\s+(\d+)")}


def _iterations(solver: SolverName, log_file: str) -> int | None:
    """The iteration count from the solver's log (neither reports it otherwise)."""
    if not os.path.exists(log_file):
        return None
    with open(log_file) as f:
        match = _ITERATIONS[solver].search(f.read())
    return int(match.group(1)) if match else None
