"""The excitation run: six-joint Fourier trajectories that make the base
parameters identifiable (docs/method.md §7.1).

The coefficients x of a :class:`~irb_drake.planning.studies.fourier.FourierShape`
minimise log cond(Y_b(x) D): the condition number of the base-parameter
regressor stacked over one period's grid (a periodic run repeats it), its
columns scaled by D, their RMS over random states, so that the criterion
does not depend on the parameters' units. A Drake MathematicalProgram
solved by SNOPT, subject to:

* rest at the start and the end (linear, :meth:`FourierShape.rest_rows`);
* joint range (less a margin), speed (a fraction of the datasheet's) and
  acceleration on a dense grid (linear in x), tightened so that they hold
  between its points too (:meth:`ExcitationProblem.solve`);
* torque within a fraction of each joint's bound (the wrist's URDF effort),
  through the plant's inverse dynamics with its derivatives (AutoDiffXd);
* clearance to the cell's boxes, the plinth, the floor and between the
  arm's own links (CellCollision's signed distances and their Jacobians)
  on the grid, then checked on the dense grid.

The criterion's gradient is exact: the singular values' derivatives through
the regressor's own, from unit-parameter evaluations on the AutoDiffXd plant
(robot/regressor.py).
"""

import dataclasses

import numpy as np
from pydrake.autodiffutils import AutoDiffXd, ExtractValue, InitializeAutoDiff
from pydrake.solvers import MathematicalProgram, SnoptSolver, SolverOptions

from irb_drake.planning.studies.fourier import FourierShape
from irb_drake.robot import dual
from irb_drake.robot.cell_collision import CellCollision
from irb_drake.robot.data import RobotModel
from irb_drake.robot.dynamics import GridDynamics
from irb_drake.robot.friction import FrictionModel, friction_torque
from irb_drake.robot.regressor import BaseParameters, Regressor
from irb_drake.robot.typed_yaml import NON_NEGATIVE, POSITIVE, Range, declared

RANDOM_HALVINGS = 20    # a random run is shrunk at most 2^20 times before it counts as none
BISECTIONS = 30         # steps of a plain random run's scale (to 2^-10 of its range)


@dataclasses.dataclass
class ExcitationData:
    """The excitation run's design (dynamics.yaml's ``excitation``)."""
    pose_deg: list[float] = declared([])
    harmonics: int = declared(0, Range(1, 8))
    period_s: float = declared(0.0, Range(1.0, 60.0))
    periods: int = declared(0, Range(1, 50))
    grid_points: int = declared(0, Range(8, 200))
    check_points: int = declared(0, Range(50, 20000))
    speed_fraction: float = declared(0.0, Range(0.0, 1.0, above=True))
    acceleration_rad_s2: list[float] = declared([])
    torque_fraction: float = declared(0.0, Range(0.0, 1.0, above=True))
    clearance_mm: float = declared(0.0, NON_NEGATIVE)
    joint_margin_deg: float = declared(0.0, NON_NEGATIVE)
    amplitude_rad: float = declared(0.0, POSITIVE)
    random_candidates: int = declared(0, Range(1, 1000))
    max_iterations: int = declared(0, Range(1, 10000))
    seed: int = declared(0, Range(0, 2 ** 32 - 1))
    rapid_chord_deg: float = declared(0.0, POSITIVE)
    rapid_zone: str = ""


def target_spacing(settings: ExcitationData, acceleration: np.ndarray) -> float:
    """The time [s] between the RAPID module's joint targets: straight
    joint moves between samples of a motion with |q_ddot| <= acceleration
    stray at most h^2 max|q_ddot| / 8 from it, so h keeps that within
    ``rapid_chord_deg``."""
    return float(np.sqrt(8.0 * np.radians(settings.rapid_chord_deg) / np.max(acceleration)))


@dataclasses.dataclass(frozen=True)
class Limits:
    """What the run must keep, SI: q within [lower, upper] [rad], |q_dot| <=
    speed [rad/s], |q_ddot| <= acceleration [rad/s^2], |tau| <= torque [N m]
    (6,) each, and clearance >= ``clearance`` [m]."""
    lower: np.ndarray
    upper: np.ndarray
    speed: np.ndarray
    acceleration: np.ndarray
    torque: np.ndarray
    clearance: float


def limits_of(model: RobotModel, settings: ExcitationData) -> Limits:
    """The run's limits from the robot file and the settings."""
    margin = np.radians(settings.joint_margin_deg)
    given = np.maximum(np.abs(model.torque_min), np.abs(model.torque_max))
    # The wrist's bounds where the file gives them, else its URDF effort.
    bounds = np.concatenate([given, model.wrist_effort[len(given) - len(model.links):]])
    return Limits(lower=model.q_lower + margin, upper=model.q_upper - margin,
                  speed=settings.speed_fraction * model.v_max,
                  acceleration=np.array(settings.acceleration_rad_s2, float),
                  torque=settings.torque_fraction * bounds,
                  clearance=settings.clearance_mm * 1e-3)


@dataclasses.dataclass(frozen=True)
class Margins:
    """How close a run comes to each limit: the smallest slack (limit less
    use) over the dense grid per joint [rad, rad/s, rad/s^2, N m], and the
    smallest clearance [m] with its pair."""
    joint_range: np.ndarray
    speed: np.ndarray
    acceleration: np.ndarray
    torque: np.ndarray
    clearance: float
    closest_pair: str

    @property
    def feasible(self) -> bool:
        return bool(min(self.joint_range.min(), self.speed.min(), self.acceleration.min(),
                        self.torque.min()) >= -1e-9 and self.clearance >= -1e-9)


@dataclasses.dataclass(frozen=True)
class Excitation:
    """A designed run: its shape and coefficients, the criterion's condition
    number, and its margins on the dense grid."""
    shape: FourierShape
    x: np.ndarray
    condition: float
    margins: Margins


class ExcitationProblem:
    """The design (module docstring) for ``model`` with ``tool`` on the flange
    in a cell of ``collision``."""

    def __init__(self, model: RobotModel, regressor: Regressor, base: BaseParameters,
                 collision: CellCollision, settings: ExcitationData):
        self.model, self.settings = model, settings
        self.shape = FourierShape(np.radians(settings.pose_deg), settings.harmonics,
                                  settings.period_s, settings.periods)
        self.limits = limits_of(model, settings)
        self.regressor, self.base, self.collision = regressor, base, collision
        self.grid = np.arange(settings.grid_points) * settings.period_s / settings.grid_points
        self.dense = np.arange(settings.check_points) * settings.period_s / settings.check_points
        self.dynamics = GridDynamics(model, settings.grid_points, "arm6", regressor.tool)
        self.friction = model.friction.over(self.shape.joints)
        # q - q0, q_dot, q_ddot on the grid, each linear in x: (N, n, size), once.
        self._grid_maps = [self.shape.matrices(self.grid, k) for k in range(3)]

    def _grid_states(self, x: np.ndarray) -> list[dual.Dual]:
        """q, q_dot, q_ddot on the grid for coefficients x, with their
        derivatives in x (the solver's every evaluation)."""
        return [dual.Dual(m @ x + (self.shape.q0 if k == 0 else 0.0), m)
                for k, m in enumerate(self._grid_maps)]

    @property
    def kappa(self) -> float:
        """q - q0, q_dot and q_ddot are trigonometric polynomials of degree L:
        kept within kappa = cos(pi L / N) of a bound at N > 2L equispaced
        points of a period, they keep the bound everywhere (Ehlich and
        Zeller, 1964), not only at the check points."""
        return float(np.cos(np.pi * self.shape.harmonics / len(self.dense)))

    # ------------------------------------------------------------ criterion

    def condition(self, x: np.ndarray) -> float:
        """cond(Y_b D) over one period's grid for coefficients x."""
        q, v, a = self.shape.states(x, self.grid)
        Y = self.regressor(q, v, a, self.base.independent).reshape(-1, len(self.base.scale))
        s = np.linalg.svd(Y / self.base.scale, compute_uv=False)
        return float(s[0] / s[-1]) if s[-1] > 0 else np.inf

    def _criterion(self, x):
        """log cond and its gradient, as AutoDiffXd: with Y_b D = U S V^T,
        d log(s_1 / s_r) = u_1^T dY v_1 / s_1 - u_r^T dY v_r / s_r, dY the
        regressor's own derivative (Regressor.with_gradient)."""
        value = ExtractValue(x).reshape(-1)
        Y = self.regressor.with_gradient(*self._grid_states(value), self.base.independent)
        r = len(self.base.scale)
        scaled = Y.value.reshape(-1, r) / self.base.scale
        d_scaled = Y.grad.reshape(-1, r, len(value)) / self.base.scale[:, None]
        U, singular, Vt = np.linalg.svd(scaled, full_matrices=False)
        if singular[-1] <= 0:
            return AutoDiffXd(np.inf)
        first = np.einsum("i,ijk,j->k", U[:, 0], d_scaled, Vt[0]) / singular[0]
        last = np.einsum("i,ijk,j->k", U[:, -1], d_scaled, Vt[-1]) / singular[-1]
        f = np.log(singular[0] / singular[-1])
        return InitializeAutoDiff(np.array([f]), (first - last)[None, :])[0, 0]

    # ---------------------------------------------------------- constraints

    def torque(self, q, v, a):
        """tau [N m] (N, 6) of the prior model, its friction smooth, at the
        states q, q_dot, q_ddot (N, 6): floats or Duals."""
        return self.dynamics.inverse_dynamics(q, v, a) + friction_torque(
            self.friction, v, FrictionModel.SMOOTH)

    def _torque_rows(self, x):
        tau = self.torque(*self._grid_states(ExtractValue(x).reshape(-1)))
        scaled = tau.value / self.limits.torque
        grad = tau.grad / self.limits.torque[None, :, None]
        return _autodiff(scaled.reshape(-1), grad.reshape(scaled.size, -1))

    def _clearance_rows(self, x):
        q = self._grid_states(ExtractValue(x).reshape(-1))[0]
        d = self.collision.clearances(q)
        return _autodiff(d.value.reshape(-1), d.grad.reshape(d.value.size, -1))

    # ------------------------------------------------------------- the run

    def margins(self, x: np.ndarray) -> Margins:
        """The run's margins on the dense grid (one period: it repeats)."""
        lim = self.limits
        q, v, a = self.shape.states(x, self.dense)
        tau = self.torque(q, v, a)
        clearance, pair = np.inf, ""
        for row in q[::max(1, len(q) // (4 * self.settings.grid_points))]:
            for (p, r), value in self.collision.at(row).items():
                if value < clearance:
                    clearance, pair = float(value), f"{p} vs {r}"
        return Margins(
            joint_range=np.minimum(q.min(axis=0) - lim.lower, lim.upper - q.max(axis=0)),
            speed=lim.speed - np.abs(v).max(axis=0),
            acceleration=lim.acceleration - np.abs(a).max(axis=0),
            torque=lim.torque - np.abs(tau).max(axis=0),
            clearance=clearance - lim.clearance, closest_pair=pair)

    def _random(self, rng: np.random.Generator) -> np.ndarray:
        """Random coefficients of a run at rest at both ends."""
        rest = self.shape.rest_rows()
        x = rng.normal(size=self.shape.size) * self.settings.amplitude_rad
        return x - np.linalg.pinv(rest) @ (rest @ x)

    def random_feasible(self, rng: np.random.Generator) -> np.ndarray:
        """A random run at rest at both ends, each joint's coefficients scaled
        to the largest its own range, speed and acceleration allow (linear:
        exact; the rest rows are per joint, so scaling keeps them), then all
        halved until torque and clearance hold on the dense grid: the design's
        start and the baseline it is judged against first."""
        shape, lim = self.shape, self.limits
        x = self._random(rng)
        q, v, a = (self.shape.matrices(self.dense, k) @ x for k in range(3))
        room = np.where(q > 0, lim.upper - shape.q0, shape.q0 - lim.lower)
        scale = np.min(np.stack([room / np.maximum(np.abs(q), 1e-12),
                                 lim.speed / np.maximum(np.abs(v), 1e-12),
                                 lim.acceleration / np.maximum(np.abs(a), 1e-12)]), axis=(0, 1))
        for j in range(shape.joints):
            x[shape.joint_slice(j)] *= self.kappa * scale[j]
        for _ in range(RANDOM_HALVINGS):
            if self.margins(x).feasible:
                return x
            x = 0.5 * x
        return np.zeros_like(x)

    def random_uniform(self, rng: np.random.Generator) -> np.ndarray:
        """A random run at rest at both ends scaled as a whole (every joint by
        one factor, found by bisection) to the largest that keeps every limit
        on the dense grid: random coefficients made feasible, the plain
        baseline."""
        return self.largest_feasible(self._random(rng), 2.0 ** RANDOM_HALVINGS)

    def largest_feasible(self, x: np.ndarray, most: float = 1.0) -> np.ndarray:
        """s x for the largest s <= ``most`` (by bisection) that keeps every
        limit on the dense grid (0: none does)."""
        low, high = 0.0, most
        if self.margins(most * x).feasible:
            return most * x
        for _ in range(BISECTIONS):
            middle = 0.5 * (low + high)
            low, high = (middle, high) if self.margins(middle * x).feasible else (low, middle)
        return low * x

    def solve(self, start: np.ndarray) -> Excitation:
        """SNOPT from ``start`` (feasible or not); the result as designed."""
        prog = MathematicalProgram()
        x = prog.NewContinuousVariables(self.shape.size, "x")
        rest = self.shape.rest_rows()
        prog.AddLinearEqualityConstraint(rest, np.zeros(len(rest)), x)
        lim = self.limits
        N, kappa = len(self.dense), self.kappa
        middle, half = (lim.lower + lim.upper) / 2 - self.shape.q0, (lim.upper - lim.lower) / 2
        for order, centre, width in ((0, middle, half), (1, 0.0, lim.speed),
                                     (2, 0.0, lim.acceleration)):
            M = self.shape.matrices(self.dense, order).reshape(-1, self.shape.size)
            low, high = centre - kappa * width, centre + kappa * width
            prog.AddLinearConstraint(M, np.tile(low, N), np.tile(high, N), x)
        rows = self.settings.grid_points * self.shape.joints
        prog.AddConstraint(self._torque_rows, -np.ones(rows), np.ones(rows), x)
        pairs = len(self.collision.pairs) * self.settings.grid_points
        prog.AddConstraint(self._clearance_rows, np.full(pairs, lim.clearance),
                           np.full(pairs, np.inf), x)
        prog.AddCost(self._criterion, x)
        prog.SetInitialGuess(x, start)
        options = SolverOptions()
        options.SetOption(SnoptSolver.id(), "Major iterations limit",
                          self.settings.max_iterations)
        result = SnoptSolver().Solve(prog, start, options)
        best = result.GetSolution(x)
        return Excitation(self.shape, best, self.condition(best), self.margins(best))


def _autodiff(value: np.ndarray, gradient: np.ndarray) -> np.ndarray:
    """An AutoDiffXd vector of ``value`` (m,) with ``gradient`` (m, k)."""
    return InitializeAutoDiff(value, gradient).reshape(-1)


@dataclasses.dataclass(frozen=True)
class Design:
    """A designed run and the condition numbers of the random feasible runs
    it is judged against: ``scaled`` (each joint scaled to its own limits;
    the best of them is the design's start) and ``plain`` (random coefficients
    scaled as a whole)."""
    excitation: Excitation
    scaled: list
    plain: list


def design(problem: ExcitationProblem) -> Design:
    """The designed run from the best of the settings' ``random_candidates``
    random feasible runs, never worse than that start; and as many plain
    random runs, for the comparison."""
    rng = np.random.default_rng(problem.settings.seed)
    count = problem.settings.random_candidates
    candidates = [problem.random_feasible(rng) for _ in range(count)]
    conditions = [problem.condition(c) for c in candidates]
    start = candidates[int(np.argmin(conditions))]
    designed = problem.solve(start)
    if not designed.margins.feasible:
        # Torque and clearance are the solver's on the coarse grid: between
        # its points the run may pass a limit, and is scaled back inside.
        x = problem.largest_feasible(designed.x)
        designed = Excitation(problem.shape, x, problem.condition(x), problem.margins(x))
    if not designed.margins.feasible or designed.condition > min(conditions):
        designed = Excitation(problem.shape, start, min(conditions), problem.margins(start))
    plain = [problem.condition(problem.random_uniform(rng)) for _ in range(count)]
    return Design(designed, conditions, plain)
