"""Inverse dynamics through the Drake plant, for float and AutoDiffXd.

    tau = M(q) q_ddot + C(q, q_dot) q_dot + G(q) + tau_f(q_dot)             (3.57)

and the path-dynamics coefficients of a joint path q = phi(s) (thesis 4.2,
the form Drake's Toppra uses): with q_dot = phi' s_dot and
q_ddot = phi'' s_dot^2 + phi' s_ddot,

    tau = m(s) s_ddot + c(s) s_dot^2 + g(s) + tau_f(phi' s_dot),
    m = M phi',   c = M phi'' + C(q, phi') phi',   g = G.

Pitfall handled here (DEVELOPERS.md): ``CalcInverseDynamics`` omits gravity
unless the forces object was first filled by ``CalcForceElementsContribution``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.multibody.tree import MultibodyForces, MultibodyForces_

from irb_drake.robot.friction import friction_torque
from irb_drake.robot.plant import Robot


@dataclasses.dataclass(frozen=True)
class PathCoefficients:
    """m, c, g of the path dynamics at N path points, each (N, n) [N m]."""
    m: np.ndarray
    c: np.ndarray
    g: np.ndarray

    def torque(self, s_dot, s_ddot) -> np.ndarray:
        """Rigid-body torque (N, n) for path speed and acceleration arrays (N,)."""
        s_dot = np.asarray(s_dot)[:, None]
        s_ddot = np.asarray(s_ddot)[:, None]
        return self.m * s_ddot + self.c * s_dot ** 2 + self.g


class Dynamics:
    """M, C q_dot, G and inverse dynamics of a :class:`Robot`'s plant.

    Holds one float and one AutoDiffXd copy of the plant; each method picks
    the scalar type from its inputs (an object array means AutoDiffXd).
    """

    def __init__(self, robot: Robot):
        self.robot = robot
        self.friction = robot.model.friction
        self.n = robot.plant.num_positions()
        self._n_friction = len(self.friction.Fc)
        plant_ad = robot.plant.ToAutoDiffXd()
        self._plants = {float: robot.plant, AutoDiffXd: plant_ad}
        self._contexts = {float: robot.plant.CreateDefaultContext(),
                          AutoDiffXd: plant_ad.CreateDefaultContext()}
        self._forces = {float: MultibodyForces(robot.plant),
                        AutoDiffXd: MultibodyForces_[AutoDiffXd](plant_ad)}

    def _set(self, q, v):
        T = AutoDiffXd if np.asarray(q).dtype == object or np.asarray(v).dtype == object \
            else float
        plant, context = self._plants[T], self._contexts[T]
        if T is AutoDiffXd:
            q = _as_autodiff(q)
            v = _as_autodiff(v)
        plant.SetPositions(context, q)
        plant.SetVelocities(context, v)
        return T, plant, context

    def mass_matrix(self, q) -> np.ndarray:
        """M(q), n x n [kg m^2]."""
        _, plant, context = self._set(q, np.zeros(self.n))
        return plant.CalcMassMatrix(context)

    def coriolis(self, q, v) -> np.ndarray:
        """C(q, q_dot) q_dot [N m]."""
        _, plant, context = self._set(q, v)
        return plant.CalcBiasTerm(context)

    def gravity(self, q) -> np.ndarray:
        """G(q) [N m]: the torque that holds the arm still against gravity."""
        _, plant, context = self._set(q, np.zeros(self.n))
        return -plant.CalcGravityGeneralizedForces(context)

    def friction_torque(self, v, variant: str | None = "exact") -> np.ndarray:
        """tau_f(q_dot) [N m] over all n joints (joints without data: 0);
        ``v`` is (n,) or (N, n)."""
        v = np.asarray(v)
        tau = np.zeros(v.shape, dtype=v.dtype)
        if variant is not None:
            nf = self._n_friction
            tau[..., :nf] = friction_torque(self.friction, v[..., :nf], variant)
        return tau

    def inverse_dynamics(self, q, v, vdot, friction: str | None = "exact"
                         ) -> np.ndarray:
        """tau (3.57) [N m]; ``friction`` is a friction variant or None."""
        T, plant, context = self._set(q, v)
        forces = self._forces[T]
        plant.CalcForceElementsContribution(context, forces)
        vdot = _as_autodiff(vdot) if T is AutoDiffXd else np.asarray(vdot, float)
        tau = plant.CalcInverseDynamics(context, vdot, forces)
        return tau + self.friction_torque(v, friction)

    def path_coefficients(self, q, dq, ddq) -> PathCoefficients:
        """m, c, g of the path q = phi(s) at N points.

        Args:
            q, dq, ddq: phi, phi', phi'' as (N, n) arrays (float or AutoDiffXd).
        """
        q, dq, ddq = (np.asarray(x) for x in (q, dq, ddq))
        rows = []
        for qk, dqk, ddqk in zip(q, dq, ddq):
            T, plant, context = self._set(qk, dqk)
            M = plant.CalcMassMatrix(context)
            c = M @ ddqk + plant.CalcBiasTerm(context)
            g = -plant.CalcGravityGeneralizedForces(context)
            rows.append((M @ dqk, c, g))
        m, c, g = (np.array([r[i] for r in rows]) for i in range(3))
        return PathCoefficients(m=m, c=c, g=g)


def _as_autodiff(x) -> np.ndarray:
    """An AutoDiffXd array from a float or AutoDiffXd array."""
    x = np.asarray(x)
    if x.dtype == object:
        return x
    return np.array([AutoDiffXd(float(xi)) for xi in x], dtype=object)
