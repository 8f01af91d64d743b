"""The energy (or lap-time) problem on a theta grid as a Drake MathematicalProgram.

Decision vector z = [a_0 .. a_{n-1}, free placement variables] (rad/s, rad,
m). One evaluation at z (:meth:`GridProgram.evaluate`, cached by z) does:

1. the placement from z as Duals, d/dz seeded (planning/paths.py);
2. the TCP path and the joint path phi, phi', phi'', phi''' on the grid,
   vectorised over the points, the derivatives carried along (joint_path.py)
   -- computed once, with its torque coefficients and clearances
   (energy.py's FixedPath), when no placement variable is free;
3. the profile h, h', h'' = basis @ a and the joint motion (4.13)-(4.15);
4. the rigid-body torque of every grid point in one AutoDiffXd
   ``CalcInverseDynamics`` call on a plant holding one arm per point
   (robot/dynamics.py's GridDynamics): the Drake plant gives d tau / dz;
5. friction in the variants it needs: smooth (the torque constraint) and
   the cost's (:class:`Cost`: penalised (5.1.2) in the search, smooth in
   the true-energy stage);
6. the cost -- the energy (4.20) with that friction and a smoothed |.|, or
   the lap time when the task's objective is time -- and every active
   constraint of the registry (constraints.py), stacked into one vector
   with its Jacobian.

The program binds that as one cost and one vector constraint, both served
from the same cached evaluation; the placement's range is a bounding box.
"""

from __future__ import annotations

import dataclasses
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

from irb_drake.planning.constraints import Bounds, Constraint, active_constraints
from irb_drake.planning.energy import FixedPath, Trajectory, fix_path, sample_trajectories
from irb_drake.planning.joint_path import JointPath, joint_path
from irb_drake.planning.paths import Placement, place
from irb_drake.planning.profiles import periodic_grid, sample
from irb_drake.planning.sweep import cached, digest
from irb_drake.planning.task import Objective, SolverName, Task
from irb_drake.robot import dual
from irb_drake.robot.collision import CollisionModel
from irb_drake.robot.data import RobotModel
from irb_drake.robot.dynamics import GridDynamics
from irb_drake.robot.friction import FrictionModel
from irb_drake.robot.kinematics import UnreachableError

FEASIBILITY_TOLERANCE = 1e-6   # every violation <= this, in the constraint's own unit
# The solvers are asked for 10x that, so that a converged solve passes the check.
SOLVER_FEASIBILITY = FEASIBILITY_TOLERANCE / 10


@dataclasses.dataclass(frozen=True)
class Cost:
    """What a local solve minimises: the lap time, or the energy (4.20) with
    the friction variant ``friction`` (robot/friction.py) and |.| smoothed
    by ``smoothing`` [W] (energy.py)."""
    objective: Objective
    friction: FrictionModel
    smoothing: float = 0.0

    @property
    def unit(self) -> str:
        return "s" if self.objective is Objective.TIME else "J"

    @property
    def label(self) -> str:
        """What the cost is, for a progress line."""
        if self.objective is Objective.TIME:
            return "lap time"
        friction = ("penalised friction" if self.friction is FrictionModel.PENALISED
                    else "true friction")
        return f"{friction}, |.| smoothed {self.smoothing:g} W"


def search_cost(task: Task) -> Cost:
    """The cost of the search and its refinement: the lap time, or the
    energy with the low-velocity-penalised friction and the task's
    ``power.smoothing_W`` (docs/method.md §4.3)."""
    if task.objective is Objective.TIME:
        return Cost(Objective.TIME, FrictionModel.SMOOTH)
    return Cost(Objective.ENERGY, FrictionModel.PENALISED, task.power_smoothing)


def true_energy_cost(task: Task) -> Cost:
    """The cost of the true-energy stage: the friction the report uses
    (sign() smoothed at the data file's smoothing_rad_s) and |.| smoothed by
    the task's ``power.true_energy_smoothing_W``."""
    return Cost(Objective.ENERGY, FrictionModel.SMOOTH, task.true_energy_smoothing)


def grid_dynamics(model: RobotModel, instances: int) -> GridDynamics:
    """The grid plant of ``instances`` arms of ``model``, built once per
    process (sweep.cached): every plan, map cell and report shares it."""
    return cached(digest("grid dynamics", model, instances),
                  lambda: GridDynamics(model, instances))


def collision_model(model: RobotModel, tool_radius: float) -> CollisionModel:
    """The collision model of ``model`` with a tool of ``tool_radius`` [m],
    built once per process (sweep.cached)."""
    return cached(digest("collision model", model, tool_radius),
                  lambda: CollisionModel(model, tool_radius))


@dataclasses.dataclass
class Evaluation:
    """Cost and stacked constraints at one z, with gradient and Jacobian over z."""
    cost: float
    cost_gradient: np.ndarray
    values: np.ndarray           # (L,)
    jacobian: np.ndarray         # (L, nz)
    reachable: bool = True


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
    cost: float                  # the optimiser's cost at the end [J, or s for the lap time]
    z0: np.ndarray
    z: np.ndarray
    scale: np.ndarray | None = None   # the variable scale the solve used
    grid_points: int = 0              # theta grid of the solve
    minimised: Cost | None = None     # what ``cost`` is (None: the solve never ran)


class GridProgram:
    """The planning problem of ``task`` on a periodic grid of ``num_points`` thetas."""

    def __init__(self, task: Task, dynamics: GridDynamics, num_points: int,
                 collision: CollisionModel | None = None, omit: frozenset[str] = frozenset(),
                 cost: Cost | None = None):
        """``omit``: names of active constraints to leave out (:meth:`solve`);
        ``cost``: what it minimises (default :func:`search_cost`)."""
        self.task = task
        self.cost = cost or search_cost(task)
        self.dynamics = dynamics
        self.collision = collision or collision_model(task.robot, task.tool_radius)
        self.num_points = num_points
        self.theta = periodic_grid(num_points)
        self._shape = task.path.local(self.theta)   # the path-frame jet: fixed per grid
        self.basis = task.profile.basis(self.theta)
        self.free = [v for v in task.placement if v.free]
        self.n_a = task.profile.order
        self.nz = self.n_a + len(self.free)
        # With the placement held, the geometric limits are constants of the
        # path: the program leaves them out (the dense check still has them).
        self.constraints = [c for c in active_constraints(task)
                            if (self.free or not c.geometric) and c.name not in omit]
        # The clearances (the costliest part of a lap after the dynamics) only
        # while a constraint reads them.
        self._clearances = self.collision if any(c.uses_clearance for c in self.constraints) \
            else None
        self.bounds = {c.name: c.bounds(task, num_points) for c in self.constraints}
        self.rows = {}   # constraint name -> its slice of the stacked vector
        start = 0
        for c in self.constraints:
            size = len(self.bounds[c.name].lower)
            self.rows[c.name] = slice(start, start + size)
            start += size
        self.num_constraints = start
        self._cache_key = None
        self._cache = None
        self._fixed: FixedPath | None = None
        self._reduced: dict[frozenset[str], GridProgram] = {}   # by omitted names (solve)
        # The constraints that can be idle (those that override Constraint.idle).
        self._lazy = [c for c in self.constraints if type(c).idle is not Constraint.idle]
        self.evaluations = 0   # distinct points evaluated (for the benchmark)

    # ------------------------------------------------------------ z vector

    def placement(self, z) -> Placement:
        """The full placement (fixed values filled in) of z (floats or Dual)."""
        values = {v.name: v.value for v in self.task.placement}
        for i, v in enumerate(self.free):
            values[v.name] = z[self.n_a + i]
        return Placement(**values)

    def split(self, z):
        """(coefficients, free placement values) of z."""
        return z[:self.n_a], z[self.n_a:]

    def join(self, a: np.ndarray, placement: Placement) -> np.ndarray:
        p = [getattr(placement, v.name) for v in self.free]
        return np.concatenate([np.asarray(a, float), np.asarray(p, float)])

    # ---------------------------------------------------------- evaluation

    def laps(self, z, variants: tuple[FrictionModel, ...] | None = None,
             path: FixedPath | None = None, clearances: bool = True) -> dict:
        """The lap of z on the grid per friction variant (floats or Duals as z;
        default the constraints' smooth one and the cost's),
        along ``path`` (the fixed joint path of z's placement) when given; with
        the clearances unless ``clearances`` is False.

        Raises:
            UnreachableError: a grid point is out of reach.
        """
        a, _ = self.split(z)
        if variants is None:
            variants = tuple(dict.fromkeys((FrictionModel.SMOOTH, self.cost.friction)))
        return sample_trajectories(self.dynamics, self.task.robot.friction,
                                   path if path is not None else self._path(z),
                                   sample(self.basis, a), variants,
                                   self._clearances if clearances else None)

    def _path(self, z) -> JointPath | FixedPath:
        """The joint path of z's placement (floats or Duals as z); the fixed
        one when no placement variable is free.

        Raises:
            UnreachableError: a grid point is out of reach.
        """
        if not self.free:
            return self._fixed_path()
        tcp = place(self._shape, self.placement(z))
        return joint_path(self.task.robot, tcp, self.task.elbow)

    def _fixed_path(self) -> FixedPath:
        """The joint path, its torque coefficients and clearances when no
        placement variable is free: they do not depend on z, so they are
        computed once (energy.py's FixedPath).

        Raises:
            UnreachableError: a grid point is out of reach.
        """
        if self._fixed is None:
            tcp = place(self._shape, self.placement(np.zeros(self.nz)))
            path = joint_path(self.task.robot, tcp, self.task.elbow)
            self._fixed = fix_path(self.dynamics, path, self._clearances)
        return self._fixed

    def stacked(self, lap: Trajectory):
        """Every active constraint's values on ``lap``, one flat vector."""
        parts = [c.values(self.task, lap) for c in self.constraints]
        if not isinstance(lap.h, dual.Dual):
            return np.concatenate([np.reshape(p, -1) for p in parts])
        return (np.concatenate([dual.value(p).reshape(-1) for p in parts]),
                np.concatenate([dual.gradient(p, self.nz).reshape(-1, self.nz)
                                for p in parts]))

    def evaluate(self, z: np.ndarray) -> Evaluation:
        """Cost and constraints with their derivatives at z (cached by z)."""
        z = np.asarray(z, float)
        key = z.tobytes()
        if key == self._cache_key:
            return self._cache
        self.evaluations += 1
        try:
            with np.errstate(over="ignore", invalid="ignore"):
                laps = self.laps(dual.Dual.seed(z))
        except (UnreachableError, ValueError):
            result = self._unreachable()
        else:
            cost = self.objective(laps)
            values, jacobian = self.stacked(laps[FrictionModel.SMOOTH])
            result = Evaluation(float(cost.value), cost.grad, values, jacobian)
        self._cache_key, self._cache = key, result
        return result

    def objective(self, laps: dict):
        """The cost of the laps (:attr:`cost`): the energy (4.20) with the
        cost's friction and smoothed |.| [J], or the lap time [s]; ``laps``
        holds at least the cost's friction variant."""
        lap = laps[self.cost.friction]
        if self.cost.objective is Objective.TIME:
            return lap.lap_time
        return lap.energy(self.task.power, self.cost.smoothing)

    def _unreachable(self) -> Evaluation:
        """NaN everywhere: IPOPT then shortens its step (an evaluation error);
        the same for a trial profile that stops (h <= 0)."""
        L = self.num_constraints
        return Evaluation(np.nan, np.full(self.nz, np.nan), np.full(L, np.nan),
                          np.full((L, self.nz), np.nan), reachable=False)

    def constraint_values(self, evaluation: Evaluation, name: str) -> np.ndarray:
        """One constraint's part of the stacked values."""
        return evaluation.values[self.rows[name]]

    def stacked_bounds(self, margins: dict | None = None) -> Bounds:
        """The stacked lower and upper bounds, each tightened by ``margins[name]``."""
        margins = margins or {}
        parts = [self.bounds[c.name].tightened(margins.get(c.name, 0.0))
                 for c in self.constraints]
        return Bounds(np.concatenate([b.lower for b in parts]),
                      np.concatenate([b.upper for b in parts]))

    # ------------------------------------------------------------- program

    def build(self, margins: dict | None = None, scale: np.ndarray | None = None,
              rows: np.ndarray | None = None):
        """The MathematicalProgram and its decision variables.

        ``margins`` (constraint name -> amount) tightens bounds (the back-off).
        The program's variables are zeta = z / ``scale`` (default 1): a scale
        that evens out the cost's curvature across the variables lets the
        solver's quasi-Newton model converge in fewer iterations. ``rows``
        (a mask of the stacked constraint vector, default all) selects the
        rows the program holds.
        """
        rows = np.ones(self.num_constraints, bool) if rows is None else rows
        scale = np.ones(self.nz) if scale is None else np.asarray(scale, float)
        prog = MathematicalProgram()
        zeta = prog.NewContinuousVariables(self.nz, "zeta")

        # Drake calls these with AutoDiffXd whose derivatives are dzeta/d(decision
        # variables), or with floats (values only); either way the numbers come
        # from the cached evaluation at z = scale * zeta.
        def cost(x):
            if x.dtype != object:
                return self.evaluate(scale * x).cost
            e = self.evaluate(scale * ExtractValue(x).ravel())
            gradient = (e.cost_gradient * scale)[None, :]
            return InitializeAutoDiff(np.array([e.cost]), gradient @ ExtractGradient(x))[0, 0]

        def constraints(x):
            if x.dtype != object:
                return self.evaluate(scale * x).values[rows]
            e = self.evaluate(scale * ExtractValue(x).ravel())
            jacobian = e.jacobian[rows] * scale[None, :]
            return InitializeAutoDiff(e.values[rows], jacobian @ ExtractGradient(x)).ravel()

        prog.AddCost(cost, vars=zeta)
        b = self.stacked_bounds(margins)
        prog.AddConstraint(constraints, b.lower[rows], b.upper[rows], zeta,
                           description="planning limits")
        for i, v in enumerate(self.free):
            j = self.n_a + i
            prog.AddBoundingBoxConstraint(v.lower / scale[j], v.upper / scale[j], zeta[j])
        return prog, zeta

    def float_cost(self, z: np.ndarray, path: FixedPath | None = None) -> float:
        """The cost at z in double precision (no derivatives, no clearances:
        only constraints read them), along ``path`` (the fixed joint path of
        z's placement) when given; nan where z cannot be evaluated."""
        try:
            laps = self.laps(np.asarray(z, float), (self.cost.friction,), path,
                             clearances=False)
        except (UnreachableError, ValueError):
            return float("nan")
        return float(self.objective(laps))

    def curvature_scale(self, z: np.ndarray, step: float = 1e-4) -> np.ndarray:
        """1 / sqrt(|d^2 cost / dz_i^2|) at z, for :meth:`build`.

        Only a preconditioner (the solver's derivatives are exact): the
        diagonal of the cost's Hessian by central second differences of the
        double-precision cost, two cheap evaluations per variable. A profile
        coefficient leaves the joint path where it is, so its differences
        run along z's path fixed once (energy.py's FixedPath: no plant
        call). Ones where z cannot be evaluated.
        """
        z = np.asarray(z, float)
        try:
            path = self._path(z)
            fixed = path if isinstance(path, FixedPath) else fix_path(self.dynamics, path)
        except (UnreachableError, ValueError):
            return np.ones(self.nz)
        # Each difference with its own centre: the closed form and the plant
        # call agree only to rounding, which a second difference magnifies.
        along_fixed = self.float_cost(z, fixed)
        along_plant = self.float_cost(z) if self.free else along_fixed
        diagonal = np.empty(self.nz)
        for i in range(self.nz):
            along, centre = (fixed, along_fixed) if i < self.n_a else (None, along_plant)
            e = np.zeros(self.nz)
            e[i] = step
            diagonal[i] = (self.float_cost(z + e, along) - 2 * centre
                           + self.float_cost(z - e, along)) / step ** 2
        if not np.all(np.isfinite(diagonal)):
            return np.ones(self.nz)
        curvature = np.abs(diagonal)
        # A flat direction (zero curvature) keeps a scale near the others'.
        return 1.0 / np.sqrt(np.maximum(curvature, 1e-6 * curvature.max()))

    def _float_lap(self, z: np.ndarray) -> Trajectory | None:
        """The smooth-friction lap at z in float; None where z cannot be evaluated."""
        try:
            return self.laps(np.asarray(z, float), (FrictionModel.SMOOTH,))[FrictionModel.SMOOTH]
        except (UnreachableError, ValueError):
            return None

    def _idle(self, lap: Trajectory | None) -> frozenset[str]:
        """Names of the constraints idle on ``lap`` (none where it is None)."""
        if lap is None:
            return frozenset()
        return frozenset(c.name for c in self._lazy
                         if c.idle(np.reshape(c.values(self.task, lap), -1)))

    def idle_constraints(self, z: np.ndarray) -> frozenset[str]:
        """Names of this program's constraints that tell a solver nothing at z
        (``Constraint.idle``: saturated values, zero derivatives), from one
        float evaluation; none where z cannot be evaluated."""
        return self._idle(self._float_lap(z)) if self._lazy else frozenset()

    def _margins(self, lap: Trajectory | None, margins: dict | None) -> np.ndarray | None:
        """Each stacked row's margin inside its bounds (tightened by
        ``margins``) on ``lap``; None where it is None."""
        return None if lap is None else self.stacked_bounds(margins).margin(self.stacked(lap))

    def _near(self, lap: Trajectory | None, near: float,
              margins: dict | None) -> np.ndarray | None:
        """:meth:`near_rows` on ``lap``."""
        margin = self._margins(lap, margins)
        if margin is None:
            return None
        b = self.stacked_bounds(margins)
        width = b.upper - b.lower
        return ~np.isfinite(width) | (margin < near * width)

    def near_rows(self, z: np.ndarray, near: float, margins: dict | None = None
                  ) -> np.ndarray | None:
        """The rows a warm-started solve from z needs (a mask of the stacked
        vector): every row of a one-sided limit, and the rows of a two-sided
        one within ``near`` times its range of a bound at z; None (all)
        where z cannot be evaluated."""
        return self._near(self._float_lap(z), near, margins)

    def rows_of(self, names) -> np.ndarray:
        """The stacked rows of the constraints ``names``."""
        mask = np.zeros(self.num_constraints, bool)
        for name in names:
            mask[self.rows[name]] = True
        return mask

    def violated(self, z: np.ndarray, rows: np.ndarray, margins: dict | None = None) -> bool:
        """Whether z violates any of the stacked ``rows`` (a mask; bounds
        tightened by ``margins``) by more than the solver's feasibility
        tolerance; True where z cannot be evaluated."""
        margin = self._margins(self._float_lap(z), margins)
        return margin is None or bool(np.any(margin[rows] < -SOLVER_FEASIBILITY))

    def solve(self, z0: np.ndarray, index: int = 0, solver: SolverName | None = None,
              margins: dict | None = None, scale: np.ndarray | None = None,
              tolerance: float | None = None, near: float | None = None) -> LocalResult:
        """One local solve from z0 (variables scaled by ``scale``, see :meth:`build`)
        to the optimality ``tolerance`` (default the task's ``solver.tolerance``).

        Rows that cannot matter at z0 are left out of the program, which makes
        each evaluation cheaper: the constraints idle at z0
        (:meth:`idle_constraints`: every pair of the collision model beyond
        its query distance) and, for a warm start (``near`` given, e.g. from
        the optimum of a coarser grid), the rows of two-sided limits far from
        their bounds (:meth:`near_rows`) -- not when minimising the lap time,
        where the speed and acceleration rows are what holds the cost and
        without the far ones the solve runs off. They are checked where the
        solve ends: kept there, they are inactive at that point, so it is a
        solution of the whole problem too (their multipliers are zero);
        violated, the whole program is solved again from there. A solve
        that fails with fewer rows is solved again with all of them, from
        z0 (without a row the cost may run off where that row holds it).
        """
        if self.cost.objective is not Objective.ENERGY:
            near = None
        lap = self._float_lap(z0) if self._lazy or near is not None else None
        idle = self._idle(lap)
        kept = self._near(lap, near, margins) if near is not None else None
        if not idle and kept is None:
            return self._solve(z0, index, solver, margins, scale, tolerance)
        omitted = self.rows_of(idle)
        left_out = omitted if kept is None else omitted | ~kept
        reduced = self
        if idle:
            if idle not in self._reduced:
                self._reduced[idle] = GridProgram(self.task, self.dynamics, self.num_points,
                                                  self.collision, idle, self.cost)
            reduced = self._reduced[idle]
        rows = None if kept is None else kept[~omitted]
        first = reduced._solve(z0, index, solver, margins, scale, tolerance, rows)
        if first.success and not self.violated(first.z, left_out, margins):
            return first
        second = self._solve(first.z if first.success else z0, index, solver, margins, scale,
                             tolerance)
        return dataclasses.replace(
            second, z0=first.z0, wall_time=first.wall_time + second.wall_time,
            evaluations=first.evaluations + second.evaluations,
            iterations=None if None in (first.iterations, second.iterations)
            else first.iterations + second.iterations)

    def _solve(self, z0: np.ndarray, index: int, solver: SolverName | None,
               margins: dict | None, scale: np.ndarray | None,
               tolerance: float | None = None, rows: np.ndarray | None = None) -> LocalResult:
        """One solver run of this program (its ``rows``, default all) from z0."""
        solver = solver or self.task.solver_name
        scale = np.ones(self.nz) if scale is None else np.asarray(scale, float)
        prog, zeta = self.build(margins, scale, rows)
        before = self.evaluations
        with tempfile.TemporaryDirectory() as tmp:
            log = os.path.join(tmp, "solver.log")
            drake_solver, options = _solver_options(
                solver, self.task, log, tolerance or self.task.solver.tolerance)
            start = time.perf_counter()
            result = drake_solver.Solve(prog, np.asarray(z0, float) / scale, options)
            wall = time.perf_counter() - start
            iterations = _iterations(solver, log)
        z_opt = scale * result.GetSolution(zeta)
        evaluation = self.evaluate(z_opt)
        return LocalResult(
            index=index, solver=solver.value, status=result.get_solution_result().name,
            success=bool(result.is_success()) and np.isfinite(evaluation.cost),
            iterations=iterations, evaluations=self.evaluations - before, wall_time=wall,
            cost=float(evaluation.cost), z0=np.asarray(z0, float), z=z_opt, scale=scale,
            grid_points=self.num_points, minimised=self.cost)


def _solver_options(solver: SolverName, task: Task, log_file: str, tolerance: float) -> tuple:
    options = SolverOptions()
    s = task.solver
    if solver is SolverName.IPOPT:
        drake_solver = IpoptSolver()
        sid = drake_solver.solver_id()
        options.SetOption(sid, "max_iter", s.max_iterations)
        options.SetOption(sid, "tol", tolerance)
        options.SetOption(sid, "constr_viol_tol", SOLVER_FEASIBILITY)
        options.SetOption(sid, "print_level", 0)
        options.SetOption(sid, "file_print_level", 3)
        options.SetOption(sid, "limited_memory_max_history", s.lbfgs_history)
    else:
        drake_solver = SnoptSolver()
        sid = drake_solver.solver_id()
        options.SetOption(sid, "Major iterations limit", s.max_iterations)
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
