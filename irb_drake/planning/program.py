"""The energy-planning problem on a theta grid: values and exact gradients.

Decision vector z = [a_0 .. a_{n-1}, free placement variables] (rad, m).
Structure for speed (the planner issue): for a placement, the joint path and
the path-dynamics coefficients m, c, g fix the torque of every profile, so
they are computed once per placement, by AutoDiffXd through the plant with
derivatives for the free placement variables only (:meth:`placement_stage`,
cached). Everything that depends on the profile is then closed-form in
h, h', h'' (linear in a), differentiated by the chain rule below.

Quantities are carried as (value, gradient) with the gradient's last axis
over z. Equations: speed/acceleration/jerk (4.13)-(4.15), torque (3.57) with
the path dynamics, energy (4.20), lap time, SPEC 3.4 constraints.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.autodiffutils import AutoDiffXd

from irb_drake.planning.constraints import (
    constraint_bounds,
    plinth_clearance,
    shoulder_distance,
)
from irb_drake.planning.energy import power
from irb_drake.planning.paths import Circle, Placement, joint_path
from irb_drake.planning.profiles import ProfileBasis, periodic_grid
from irb_drake.planning.task import Task
from irb_drake.robot.dynamics import Dynamics
from irb_drake.robot.friction import friction_derivative, friction_torque
from irb_drake.robot.kinematics import UnreachableError


@dataclasses.dataclass
class PlacementStage:
    """Placement-dependent arrays on the grid: value and d/d(free placement).

    Each ``x`` is (N, 3) or (N,) and ``Dx`` is that shape + (k,).
    """
    q: np.ndarray
    Dq: np.ndarray
    dq: np.ndarray
    Ddq: np.ndarray
    ddq: np.ndarray
    Dddq: np.ndarray
    dddq: np.ndarray
    Ddddq: np.ndarray
    m: np.ndarray
    Dm: np.ndarray
    c: np.ndarray
    Dc: np.ndarray
    g: np.ndarray
    Dg: np.ndarray
    tcp: np.ndarray
    Dtcp: np.ndarray
    reach: np.ndarray
    Dreach: np.ndarray


@dataclasses.dataclass
class Evaluation:
    """Cost and constraints at one z, each with its gradient/Jacobian over z."""
    cost: float
    cost_gradient: np.ndarray
    constraints: dict      # name -> (values (L,), Jacobian (L, nz))
    reachable: bool = True


class Problem:
    """The planning problem of ``task`` on a grid of ``num_points`` thetas."""

    def __init__(self, task: Task, dynamics: Dynamics, num_points: int):
        self.task = task
        self.dynamics = dynamics
        self.path = Circle(task.radius)
        self.theta = periodic_grid(num_points)
        self.step = 2 * np.pi / num_points
        self.basis = ProfileBasis.on(self.theta, task.order)
        self.free = [v for v in task.placement if v.free]
        self.n_a = task.order
        self.nz = self.n_a + len(self.free)
        self.bounds = constraint_bounds(task, num_points)
        self.num_points = num_points
        self._stage_key = None
        self._stage = None
        self._eval_key = None
        self._eval = None
        self.evaluations = 0   # distinct points evaluated (for the benchmark)

    # ------------------------------------------------------------ placement

    def placement(self, z) -> Placement:
        """The full placement (fixed values filled in) of decision vector z."""
        values = {v.name: v.value for v in self.task.placement}
        for v, x in zip(self.free, z[self.n_a:]):
            values[v.name] = x
        return Placement(**values)

    def split(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return z[:self.n_a], z[self.n_a:]

    def join(self, a: np.ndarray, placement: Placement) -> np.ndarray:
        p = [getattr(placement, v.name) for v in self.free]
        return np.concatenate([np.asarray(a, float), np.asarray(p, float)])

    def placement_stage(self, p_free: np.ndarray) -> PlacementStage:
        """Joint path and path dynamics for the free placement values (cached).

        Raises:
            UnreachableError: some grid point is out of reach.
        """
        key = np.asarray(p_free, float).tobytes()
        if key == self._stage_key:
            return self._stage
        k = len(p_free)
        placement = self.placement(np.concatenate([np.zeros(self.n_a), p_free]))
        if k:
            # Every placement value becomes AutoDiffXd (fixed ones with zero
            # derivatives), so that all path arithmetic is in one scalar type.
            seeds = {v.name: np.eye(k)[i] for i, v in enumerate(self.free)}
            placement = Placement(**{
                name: AutoDiffXd(float(value), seeds.get(name, np.zeros(k)))
                for name, value in dataclasses.asdict(placement).items()})
        tcp = self.path.tcp(self.theta, placement)
        jp = joint_path(self.task.robot, tcp, self.task.elbow)
        coefficients = self.dynamics.path_coefficients(jp.q, jp.dq, jp.ddq)
        reach = shoulder_distance(self.task, tcp.p)
        arrays = dict(q=jp.q, dq=jp.dq, ddq=jp.ddq, dddq=jp.dddq, m=coefficients.m,
                      c=coefficients.c, g=coefficients.g, tcp=tcp.p, reach=reach)
        fields = {}
        for name, x in arrays.items():
            fields[name], fields["D" + name] = _value_and_gradient(x, k)
        stage = PlacementStage(**fields)
        self._stage_key, self._stage = key, stage
        return stage

    # -------------------------------------------------------------- profile

    def evaluate(self, z: np.ndarray) -> Evaluation:
        """Cost and constraint values with gradients at z (cached by z)."""
        z = np.asarray(z, float)
        key = z.tobytes()
        if key == self._eval_key:
            return self._eval
        self.evaluations += 1
        a, p_free = self.split(z)
        try:
            stage = self.placement_stage(p_free)
        except UnreachableError:
            result = self._unreachable()
        else:
            result = self._evaluate(a, stage)
        self._eval_key, self._eval = key, result
        return result

    def _unreachable(self) -> Evaluation:
        """NaN everywhere: IPOPT then shortens its step (an evaluation error)."""
        nan = np.full(self.nz, np.nan)
        constraints = {name: (np.full(len(b.lower), np.nan),
                              np.full((len(b.lower), self.nz), np.nan))
                       for name, b in self.bounds.items()}
        return Evaluation(np.nan, nan, constraints, reachable=False)

    def _evaluate(self, a: np.ndarray, s: PlacementStage) -> Evaluation:
        B = self.basis
        h, h1, h2 = B.H0 @ a, B.H1 @ a, B.H2 @ a          # (N,)
        H0, H1, H2 = B.H0, B.H1, B.H2                      # d/da, (N, n)
        fr = self.task.robot.friction
        col, row = (lambda x: x[:, None, None]), (lambda X: X[:, None, :])

        # theta_ddot = h' h and theta_dddot = h'' h^2 + h'^2 h (4.17)-(4.18).
        tdd = h1 * h
        Dtdd = H1 * h[:, None] + H0 * h1[:, None]
        H = h[:, None]
        # Joint speed, acceleration, jerk (4.13)-(4.15): value (N,3), grads on a, p.
        v = s.dq * H
        Dv = (s.dq[..., None] * row(H0), s.Ddq * col(h))
        acc = s.ddq * H ** 2 + s.dq * tdd[:, None]
        Dacc = (s.ddq[..., None] * row(2 * H0 * H) + s.dq[..., None] * row(Dtdd),
                s.Dddq * col(h ** 2) + s.Ddq * col(tdd))
        constraints = {}
        if "joint_jerk" in self.bounds:
            tddd = h2 * h ** 2 + h1 ** 2 * h
            Dtddd = (H2 * (h ** 2)[:, None] + H0 * (2 * h * h2 + h1 ** 2)[:, None]
                     + H1 * (2 * h1 * h)[:, None])
            jerk = s.dddq * H ** 3 + 3 * s.ddq * (h * tdd)[:, None] + s.dq * tddd[:, None]
            Djerk = (s.dddq[..., None] * row(3 * H0 * H ** 2)
                     + 3 * s.ddq[..., None] * row(H0 * tdd[:, None] + Dtdd * H)
                     + s.dq[..., None] * row(Dtddd),
                     s.Ddddq * col(h ** 3) + 3 * s.Dddq * col(h * tdd) + s.Ddq * col(tddd))
            constraints["joint_jerk"] = (jerk, Djerk)

        def torque(variant):
            """tau = m theta_ddot + c theta_dot^2 + g + tau_f(q_dot) and grads."""
            f = friction_torque(fr, v, variant)
            df = friction_derivative(fr, v, variant)[..., None]
            tau = s.m * tdd[:, None] + s.c * H ** 2 + s.g + f
            Dtau = (s.m[..., None] * row(Dtdd) + s.c[..., None] * row(2 * H0 * H)
                    + df * Dv[0],
                    s.Dm * col(tdd) + s.Dc * col(h ** 2) + s.Dg + df * Dv[1])
            return tau, Dtau

        tau, Dtau = torque("smooth")
        # Energy with the penalised friction (5.1.2) and smoothed |.|.
        tau_e, Dtau_e = torque("penalised")
        p_joint = tau_e * v
        P, dP = power(p_joint, self.task.power, self.task.power_smoothing)
        Dp = tuple(Dt * v[..., None] + tau_e[..., None] * Dvv
                   for Dt, Dvv in zip(Dtau_e, Dv))
        DP = tuple(np.einsum("kj,kjz->kz", dP, D) for D in Dp)
        w = self.step / h
        energy = float(np.sum(P * w))
        grad_a = DP[0].T @ w - (P * self.step / h ** 2) @ H0
        grad_p = DP[1].T @ w
        # Lap time T = sum d theta / h.
        T = float(np.sum(w))
        DT = -(self.step / h ** 2) @ H0

        k = len(self.free)
        zeros_a = np.zeros((len(h), self.n_a))

        def flat(value, grads):  # (N, 3) value and (grad_a, grad_p) -> (3N,), (3N, nz)
            Da, Dp_ = grads
            J = np.concatenate([Da, Dp_], axis=-1)
            return value.reshape(-1), J.reshape(-1, self.nz)

        plinth, use_x = plinth_clearance(self.task, s.tcp)
        Dplinth = np.where(use_x[:, None], s.Dtcp[:, 0, :], s.Dtcp[:, 2, :])
        constraints = {name: flat(*values) for name, values in constraints.items()}
        constraints.update({
            "joint_range": flat(s.q, (np.zeros(s.q.shape + (self.n_a,)), s.Dq)),
            "joint_speed": flat(v, Dv),
            "joint_acceleration": flat(acc, Dacc),
            "joint_torque": flat(tau, Dtau),
            "lap_time": (np.array([T]), np.concatenate([DT, np.zeros(k)])[None, :]),
            "path_speed": (h, np.concatenate([H0, np.zeros((len(h), k))], axis=1)),
            "reach": (s.reach, np.concatenate([zeros_a, s.Dreach], axis=1)),
            "plinth": (plinth, np.concatenate([zeros_a, Dplinth], axis=1)),
            "floor": (s.tcp[:, 2], np.concatenate([zeros_a, s.Dtcp[:, 2, :]], axis=1)),
        })
        constraints = {name: constraints[name] for name in self.bounds}
        return Evaluation(cost=energy, cost_gradient=np.concatenate([grad_a, grad_p]),
                          constraints=constraints)


def _value_and_gradient(x, k: int):
    """Float values and (shape + (k,)) gradients of a float/AutoDiffXd array."""
    x = np.asarray(x)
    value = np.empty(x.shape)
    grad = np.zeros(x.shape + (k,))
    for index, element in np.ndenumerate(x):
        if isinstance(element, AutoDiffXd):
            value[index] = element.value()
            d = element.derivatives()
            if len(d):
                grad[index] = d
        else:
            value[index] = element
    return value, grad
