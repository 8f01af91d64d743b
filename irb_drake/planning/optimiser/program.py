"""The energy (or lap-time) problem on a theta grid: its variables, evaluation,
cost and constraints (planning/optimiser/solver.py builds it as a Drake
MathematicalProgram and solves it).

Decision vector z = [a_0 .. a_{n-1}, free placement variables] (rad/s, rad,
m). One evaluation at z (:meth:`GridProgram.evaluate`, cached by z) does:

1. the placement from z as Duals, d/dz seeded (planning/problem/paths.py);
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

The solver layer binds that as one cost and one vector constraint, both
served from the same cached evaluation; the placement's range is a bounding
box.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from irb_drake.planning.problem.arm import ArmCollision
from irb_drake.planning.problem.constraints import Bounds, Constraint, active_constraints
from irb_drake.planning.problem.energy import FixedPath, Trajectory, fix_path, sample_trajectories
from irb_drake.planning.problem.joint_path import JointPath
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.profiles import periodic_grid, sample
from irb_drake.planning.problem.task import Objective, Task
from irb_drake.robot import dual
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
    by ``smoothing`` [W] (energy.py); nothing (``objective`` None,
    :data:`FEASIBILITY`): a point within the constraints is all it asks."""
    objective: Objective | None
    friction: FrictionModel
    smoothing: float = 0.0

    @property
    def unit(self) -> str:
        return {Objective.TIME: "s", Objective.ENERGY: "J", None: ""}[self.objective]

    @property
    def label(self) -> str:
        """What the cost is, for a progress line."""
        if self.objective is None:
            return "feasibility"
        if self.objective is Objective.TIME:
            return "lap time"
        friction = ("penalised friction" if self.friction is FrictionModel.PENALISED
                    else "true friction")
        return f"{friction}, |.| smoothed {self.smoothing:g} W"


#: no cost: the search's feasibility phase (search.py, solve_start)
FEASIBILITY = Cost(None, FrictionModel.SMOOTH)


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


@dataclasses.dataclass
class Evaluation:
    """Cost and stacked constraints at one z, with gradient and Jacobian over z."""
    cost: float
    cost_gradient: np.ndarray
    values: np.ndarray           # (L,)
    jacobian: np.ndarray         # (L, nz)
    reachable: bool = True


class GridProgram:
    """The planning problem of ``task`` on a periodic theta grid."""

    def __init__(self, task: Task, dynamics: GridDynamics, grid: int | np.ndarray,
                 collision: ArmCollision | None = None,
                 omit: frozenset[str] = frozenset(),
                 cost: Cost | None = None):
        """``grid``: a number of uniform points, or the grid's thetas in [0,
        2 pi), increasing [rad] (the refinement's, denser where the path
        bends: Path.bend_grid); ``omit``: names of active constraints to
        leave out (:meth:`without`); ``cost``: what it minimises (default
        :func:`search_cost`)."""
        self.task = task
        self.cost = cost or search_cost(task)
        self.dynamics = dynamics
        self.collision = collision or task.arm.collision(task)
        self.theta = (periodic_grid(grid) if isinstance(grid, (int, np.integer))
                      else np.asarray(grid, float))
        self.num_points = num_points = len(self.theta)
        self._arm = task.arm.path(task, self.theta)   # the arm's joint path on this grid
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
        # The torque only while the cost or a constraint reads it: the
        # geometric limits depend on the joint path alone.
        self._torque = self.cost.objective is not None or not all(c.geometric
                                                                   for c in self.constraints)
        self.bounds = {c.name: c.bounds(num_points) for c in self.constraints}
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
        self._reduced: dict[frozenset[str], GridProgram] = {}   # by omitted names (without)
        # The constraints that can be idle (those that override Constraint.idle).
        self.lazy = [c for c in self.constraints if type(c).idle is not Constraint.idle]
        self.evaluations = 0   # distinct points evaluated (for the benchmark)

    # ------------------------------------------------------------ z vector

    def placement(self, z) -> Placement:
        """The full placement (fixed values filled in) of z (floats or Dual)."""
        return self.task.placement.with_free([z[self.n_a + i] for i in range(len(self.free))])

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
            WristError: the wrist cannot hold the lap (six joints).
        """
        a, _ = self.split(z)
        if variants is None:
            variants = tuple(dict.fromkeys((FrictionModel.SMOOTH, self.cost.friction)))
        return sample_trajectories(self.dynamics if self._torque else None,
                                   self.task.robot.friction,
                                   path if path is not None else self.joint_path_at(z),
                                   sample(self.basis, a), variants,
                                   self._clearances if clearances else None)

    def joint_path_at(self, z) -> JointPath | FixedPath:
        """The joint path of z's placement (floats or Duals as z); the fixed
        one when no placement variable is free.

        Raises:
            UnreachableError: a grid point is out of reach.
            WristError: the wrist cannot hold the lap (six joints).
        """
        if not self.free:
            return self._fixed_path()
        return self._arm.at(self.placement(z))

    def _fixed_path(self) -> FixedPath:
        """The joint path, its torque coefficients and clearances when no
        placement variable is free: they do not depend on z, so they are
        computed once (energy.py's FixedPath).

        Raises:
            UnreachableError: a grid point is out of reach.
            WristError: the wrist cannot hold the lap (six joints).
        """
        if self._fixed is None:
            path = self._arm.at(self.placement(np.zeros(self.nz)))
            self._fixed = fix_path(self.dynamics, path, self._clearances)
        return self._fixed

    def stacked(self, lap: Trajectory):
        """Every active constraint's values on ``lap``, one flat vector."""
        parts = [c.values(lap) for c in self.constraints]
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
        # A point at the edge of the IK's reach (an arccos at exactly 1) has an
        # infinite derivative: no warning, it is read as out of reach.
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            try:
                laps = self.laps(dual.Dual.seed(z))
            except (UnreachableError, ValueError):
                laps = None
            if laps is not None:
                cost = self.objective(laps)
                values, jacobian = self.stacked(laps[FrictionModel.SMOOTH])
        if laps is None or not (np.all(np.isfinite(cost.grad)) and np.all(np.isfinite(jacobian))):
            result = self._unreachable()
        else:
            result = Evaluation(float(cost.value), cost.grad, values, jacobian)
        self._cache_key, self._cache = key, result
        return result

    def objective(self, laps: dict):
        """The cost of the laps (:attr:`cost`): the energy (4.20) with the
        cost's friction and smoothed |.| [J], or the lap time [s]; ``laps``
        holds at least the cost's friction variant."""
        lap = laps[self.cost.friction]
        if self.cost.objective is None:
            # Zero, as a float or as a Dual with a zero gradient like the lap's.
            return 0.0 * lap.lap_time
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

    def float_lap(self, z: np.ndarray) -> Trajectory | None:
        """The smooth-friction lap at z in float; None where z cannot be evaluated."""
        try:
            laps = self.laps(np.asarray(z, float), (FrictionModel.SMOOTH,))
            return laps[FrictionModel.SMOOTH]
        except (UnreachableError, ValueError):
            return None

    def idle_on(self, lap: Trajectory | None) -> frozenset[str]:
        """Names of the constraints idle on ``lap`` (none where it is None)."""
        if lap is None:
            return frozenset()
        return frozenset(c.name for c in self.lazy
                         if c.idle(np.reshape(c.values(lap), -1)))

    def idle_constraints(self, z: np.ndarray) -> frozenset[str]:
        """Names of this program's constraints that tell a solver nothing at z
        (``Constraint.idle``: saturated values, zero derivatives), from one
        float evaluation; none where z cannot be evaluated."""
        return self.idle_on(self.float_lap(z)) if self.lazy else frozenset()

    def margins_on(self, lap: Trajectory | None, margins: dict | None) -> np.ndarray | None:
        """Each stacked row's margin inside its bounds (tightened by
        ``margins``) on ``lap``; None where it is None."""
        return None if lap is None else self.stacked_bounds(margins).margin(self.stacked(lap))

    def near_on(self, lap: Trajectory | None, near: float,
                margins: dict | None) -> np.ndarray | None:
        """:meth:`near_rows` on ``lap``."""
        margin = self.margins_on(lap, margins)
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
        return self.near_on(self.float_lap(z), near, margins)

    def rows_of(self, names) -> np.ndarray:
        """The stacked rows of the constraints ``names``."""
        mask = np.zeros(self.num_constraints, bool)
        for name in names:
            mask[self.rows[name]] = True
        return mask

    def feasibility(self) -> "GridProgram":
        """The feasibility phase's program (search.py, solve_start): this
        grid with no cost and only the geometric limits, those of the joint
        path alone that no profile can mend (the joint range, the reach, the
        collisions)."""
        kept = frozenset(c.name for c in self.constraints if c.geometric)
        return GridProgram(self.task, self.dynamics, self.theta, self.collision,
                           frozenset(c.name for c in self.constraints) - kept, FEASIBILITY)

    def geometric_violation(self, lap: Trajectory | None) -> float:
        """The worst violation on ``lap`` of this program's geometric limits,
        each in its own unit (inf where the lap could not be evaluated)."""
        if lap is None:
            return np.inf
        return self.worst_violation(lap, [c for c in self.constraints if c.geometric])

    def worst_violation(self, lap: Trajectory, constraints: list[Constraint]) -> float:
        """The worst violation on the float ``lap`` of ``constraints`` (of this
        program), each in its own unit; 0 where it keeps them all."""
        return max((-float(np.min(self.bounds[c.name].margin(np.reshape(c.values(lap), -1))))
                    for c in constraints), default=0.0)

    def without(self, names: frozenset[str]) -> "GridProgram":
        """This program without the constraints ``names`` (built once per set)."""
        if not names:
            return self
        if names not in self._reduced:
            self._reduced[names] = GridProgram(self.task, self.dynamics, self.theta,
                                               self.collision, names, self.cost)
        return self._reduced[names]
