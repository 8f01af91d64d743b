"""The six-joint arm's inverse dynamics as a regressor linear in its inertial
parameters (docs/method.md §7.2).

Each moving body b (links 1-6 and, where the arm carries one, the tool)
enters the joint torque linearly through ten parameters, in its Drake body
frame B (the URDF link frame L_i; the tool's is the flange frame):

    pi_b = (m, m c_x, m c_y, m c_z, I_xx, I_yy, I_zz, I_xy, I_xz, I_yz)

the mass [kg], the first moment [kg m] and the rotational inertia about B's
origin [kg m^2], so that tau(q, q_dot, q_ddot) = Y(q, q_dot, q_ddot) pi with
pi the bodies' parameters stacked (:data:`PARAMETERS` each).

Y comes from the plant itself, not a second dynamics model: with every other
body's inertia zero, the torque of a plant whose body b has mass 1, first
moment h and inertia I is affine in (h, I), so one evaluation per parameter
gives its column exactly (the differences of unit-parameter evaluations;
Drake's ``SpatialInertia`` without its validity check holds any (h, I) at
unit mass). Gravity enters through the force elements (Drake 1.51:
``CalcInverseDynamics`` omits it otherwise).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.multibody.tree import (
    ModelInstanceIndex,
    MultibodyForces,
    MultibodyForces_,
    SpatialInertia,
    SpatialInertia_,
    UnitInertia,
    UnitInertia_,
)

from irb_drake.robot import dual
from irb_drake.robot.data import RobotModel
from irb_drake.robot.plant import make_grid_plant
from irb_drake.robot.tool import Tool
from irb_drake.robot.urdf import BASE_LINK

PARAMETERS = ("m", "mcx", "mcy", "mcz", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")
# Units of each parameter, for reports.
UNITS = ("kg", "kg m", "kg m", "kg m") + ("kg m^2",) * 6
VARIANT = "arm6"
STRUCTURE_SAMPLES = 400     # random states that reveal the base parameters
STRUCTURE_SEED = 0
# A column is dependent when what is left of it, after the chosen columns'
# part, is below this fraction of its norm (columns scaled to unit norm).
DEPENDENT_TOLERANCE = 1e-4
BLOCK = 256   # samples per plant call (the grid plant's arms)


def parameters_of(M: SpatialInertia) -> np.ndarray:
    """pi_b (:data:`PARAMETERS`) of a spatial inertia about the body origin."""
    m = M.get_mass()
    I = M.CalcRotationalInertia().CopyToFullMatrix3()
    return np.concatenate([[m], m * M.get_com(),
                           [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]])


def _autodiff_inertia(pi: np.ndarray):
    """pi_b (floats) as a constant AutoDiffXd spatial inertia, unchecked."""
    m = float(pi[0])
    G = inertia_matrix(pi) / m
    unit = UnitInertia_[AutoDiffXd](*(AutoDiffXd(float(x)) for x in (
        G[0, 0], G[1, 1], G[2, 2], G[0, 1], G[0, 2], G[1, 2])))
    return SpatialInertia_[AutoDiffXd](AutoDiffXd(m), np.array(
        [AutoDiffXd(float(c)) for c in np.asarray(pi[1:4]) / m]), unit, True)


def inertia_matrix(pi: np.ndarray) -> np.ndarray:
    """The 3x3 rotational inertia about the body origin held in pi_b."""
    xx, yy, zz, xy, xz, yz = pi[4:10]
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def spatial_inertia(pi: np.ndarray, check: bool = True) -> SpatialInertia:
    """pi_b as Drake's spatial inertia about the body origin (Drake checks
    it is physically valid unless ``check`` is False)."""
    m = float(pi[0])
    G = inertia_matrix(pi) / m
    unit = UnitInertia(G[0, 0], G[1, 1], G[2, 2], G[0, 1], G[0, 2], G[1, 2])
    return SpatialInertia(m, np.asarray(pi[1:4]) / m, unit, not check)


def pseudo_inertia(pi) -> np.ndarray:
    """The 4x4 pseudo-inertia [[S, h], [h^T, m]], S = tr(I)/2 1 - I, of pi_b
    (floats or symbolic): positive semidefinite exactly when some mass
    density realises pi_b (Wensing, Kim, Slotine 2017)."""
    I = inertia_matrix(pi)
    S = 0.5 * (I[0, 0] + I[1, 1] + I[2, 2]) * np.eye(3) - I
    h = np.asarray(pi[1:4])
    return np.block([[S, h[:, None]], [h[None, :], np.array([[pi[0]]])]])


def _unit_columns(columns, torque, clear) -> list:
    """Y's ``columns`` (indices into the parameters), in order, from
    ``torque(body, pi_b)`` -- the torque with that body alone at pi_b -- and
    ``clear(body)``, which zeroes it again: m's column is the body at unit
    mass, every other parameter's the difference it makes at unit mass."""
    wanted = sorted(set(np.asarray(columns).tolist()))
    out = {}
    for b in sorted({c // 10 for c in wanted}):
        unit_mass = np.concatenate([[1.0], np.zeros(9)])
        at_unit_mass = torque(b, unit_mass)
        for k in (c - 10 * b for c in wanted if c // 10 == b):
            pi = unit_mass.copy()
            pi[k] = 1.0
            out[10 * b + k] = at_unit_mass if k == 0 else torque(b, pi) - at_unit_mass
        clear(b)
    return [out[c] for c in wanted]


@dataclasses.dataclass(frozen=True)
class Body:
    """One moving body of the regressor: its name and prior parameters pi_b."""
    name: str
    prior: np.ndarray


class Regressor:
    """Y(q, q_dot, q_ddot) of the six-joint arm (module docstring), many
    samples per plant call."""

    def __init__(self, model: RobotModel, tool: Tool | None = None, block: int = BLOCK):
        self.plant = make_grid_plant(model, block, VARIANT, tool)
        self._autodiff = None     # the AutoDiffXd plant, built on first use
        self.tool = tool
        self.block = block
        self.n = self.plant.num_positions() // block
        self._context = self.plant.CreateDefaultContext()
        self._forces = MultibodyForces(self.plant)
        # Instance k's bodies: world is instance 0, the default one 1, arm k at 2 + k.
        self._bodies = [[self.plant.get_body(i) for i in self.plant.GetBodyIndices(
            ModelInstanceIndex(2 + k)) if self.plant.get_body(i).name() != BASE_LINK]
            for k in range(block)]
        self.bodies = tuple(Body(b.name(), parameters_of(b.CalcSpatialInertiaInBodyFrame(
            self._context))) for b in self._bodies[0])
        for b in range(len(self.bodies)):
            self._set(b, SpatialInertia.Zero())

    @property
    def names(self) -> list[str]:
        """"body.parameter" of each column of Y."""
        return [f"{b.name}.{p}" for b in self.bodies for p in PARAMETERS]

    @property
    def prior(self) -> np.ndarray:
        """pi of the model the regressor was built from (its plant's bodies)."""
        return np.concatenate([b.prior for b in self.bodies])

    def __call__(self, q: np.ndarray, v: np.ndarray, a: np.ndarray,
                 columns: np.ndarray | None = None) -> np.ndarray:
        """Y (N, n, p) [N m per parameter unit] at samples q, q_dot, q_ddot
        (N, n); only its ``columns`` (indices into :attr:`names`) when given."""
        N = len(q)
        wanted = range(10 * len(self.bodies)) if columns is None else columns
        starts = range(0, N, self.block)
        states = [tuple(self._padded(x, s) for x in (q, v, a)) for s in starts]
        out = _unit_columns(wanted, lambda b, pi: self._torque(states, b, pi),
                            lambda b: self._set(b, SpatialInertia.Zero()))
        return np.stack(out, axis=-1)[:N]

    def _padded(self, x: np.ndarray, start: int) -> np.ndarray:
        rows = np.asarray(x[start:start + self.block], float)
        return np.concatenate([rows, np.zeros((self.block - len(rows), self.n))]).reshape(-1)

    def _set(self, body: int, M: SpatialInertia) -> None:
        """Body ``body`` of every arm to M (the plant starts with every body zero)."""
        for bodies in self._bodies:
            bodies[body].SetSpatialInertiaInBodyFrame(self._context, M)

    def with_gradient(self, q: dual.Dual, v: dual.Dual, a: dual.Dual,
                      columns: np.ndarray) -> dual.Dual:
        """Y's ``columns`` (N, n, c) at states given with their gradients over
        k parameters (Duals of (N, n), N at most one block), and their
        gradients (N, n, c, k): the same unit-parameter evaluations on the
        AutoDiffXd plant."""
        if self._autodiff is None:
            plant = self.plant.ToAutoDiffXd()
            self._autodiff = (plant, plant.CreateDefaultContext(),
                              MultibodyForces_[AutoDiffXd](plant))
        plant, context, forces = self._autodiff
        N, k = len(q.value), q.grad.shape[-1]

        def stacked(x: dual.Dual) -> np.ndarray:
            value = np.zeros((self.block, self.n))
            grad = np.zeros((self.block, self.n, k))
            value[:N], grad[:N] = x.value, x.grad
            return InitializeAutoDiff(value.reshape(-1), grad.reshape(-1, k)).ravel()
        states = [stacked(x) for x in (q, v, a)]
        zero = SpatialInertia_[AutoDiffXd].Zero()
        for bodies in self._bodies:
            for body in bodies:
                plant.get_body(body.index()).SetSpatialInertiaInBodyFrame(context, zero)

        def torque(body: int, pi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            M = _autodiff_inertia(pi)
            for bodies in self._bodies:
                plant.get_body(bodies[body].index()).SetSpatialInertiaInBodyFrame(context, M)
            plant.SetPositions(context, states[0])
            plant.SetVelocities(context, states[1])
            plant.CalcForceElementsContribution(context, forces)
            tau = plant.CalcInverseDynamics(context, states[2], forces)
            return (ExtractValue(tau).reshape(self.block, self.n)[:N],
                    ExtractGradient(tau).reshape(self.block, self.n, k)[:N])
        def stacked_torque(body: int, pi: np.ndarray) -> np.ndarray:
            value, grad = torque(body, pi)       # (N, n, 1 + k): one difference for both
            return np.concatenate([value[..., None], grad], axis=-1)

        def clear(body: int) -> None:
            for bodies in self._bodies:
                plant.get_body(bodies[body].index()).SetSpatialInertiaInBodyFrame(context, zero)
        out = np.stack(_unit_columns(columns, stacked_torque, clear), axis=-2)   # (N, n, c, 1 + k)
        return dual.Dual(out[..., 0], out[..., 1:])

    def _torque(self, states: list, body: int, pi: np.ndarray) -> np.ndarray:
        """tau (blocks * block, n) with body ``body`` of every arm at pi_b, the others 0."""
        self._set(body, spatial_inertia(pi, check=False))
        out = []
        for q, v, a in states:
            self.plant.SetPositions(self._context, q)
            self.plant.SetVelocities(self._context, v)
            self.plant.CalcForceElementsContribution(self._context, self._forces)
            out.append(self.plant.CalcInverseDynamics(self._context, a, self._forces)
                       .reshape(self.block, self.n))
        return np.concatenate(out)


@dataclasses.dataclass(frozen=True)
class BaseParameters:
    """Which parameters any motion determines: ``independent`` columns of Y
    (indices into the parameter vector), and K with Y[:, dependent] =
    Y[:, independent] K, so that the base parameters are
    beta = pi[independent] + K pi[dependent]."""
    independent: np.ndarray
    dependent: np.ndarray
    K: np.ndarray
    names: tuple          # one readable formula per base parameter
    scale: np.ndarray     # RMS of each independent column over random states

    def of(self, pi: np.ndarray) -> np.ndarray:
        """beta of the full parameter vector(s) pi (..., p)."""
        return pi[..., self.independent] + pi[..., self.dependent] @ self.K.T


def base_parameters(regressor: Regressor, model: RobotModel) -> BaseParameters:
    """The base parameters of the arm (module docstring, step 3), from Y at
    random states within the joint ranges (speeds and accelerations of
    order one)."""
    rng = np.random.default_rng(STRUCTURE_SEED)
    shape = (STRUCTURE_SAMPLES, regressor.n)
    q = rng.uniform(model.q_lower, model.q_upper, shape)
    Y = regressor(q, rng.normal(size=shape), rng.normal(size=shape)).reshape(-1, len(
        regressor.names))
    norms = np.linalg.norm(Y, axis=0)
    chosen: list[int] = []
    basis = np.zeros((Y.shape[0], 0))
    for k in np.argsort(-norms):        # the strongest columns first (a pivoted Gram-Schmidt)
        if norms[k] <= DEPENDENT_TOLERANCE * norms.max():
            continue                    # a parameter no motion shows (rounding at most)
        column = Y[:, k] / norms[k]
        rest = column - basis @ (basis.T @ column)
        rest = rest - basis @ (basis.T @ rest)     # projected twice: orthogonal to rounding
        if np.linalg.norm(rest) > DEPENDENT_TOLERANCE:
            chosen.append(int(k))
            basis = np.column_stack([basis, rest / np.linalg.norm(rest)])
    independent = np.array(sorted(chosen))
    dependent = np.array([k for k in range(Y.shape[1]) if k not in set(chosen)])
    K, *_ = np.linalg.lstsq(Y[:, independent], Y[:, dependent], rcond=None)
    K[np.abs(K) < 1e-9 * max(1.0, np.abs(K).max())] = 0.0
    names = regressor.names
    formulas = []
    for i, k in enumerate(independent):
        terms = [names[k]] + [f"{K[i, d]:+.4g} {names[dependent[d]]}"
                              for d in np.flatnonzero(K[i])]
        formulas.append(" ".join(terms))
    return BaseParameters(independent, dependent, K, tuple(formulas),
                          norms[independent] / np.sqrt(len(Y)))
