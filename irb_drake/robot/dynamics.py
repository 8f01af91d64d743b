"""Inverse dynamics through the Drake plant, for float and AutoDiffXd.

    tau = M(q) q_ddot + C(q, q_dot) q_dot + G(q) + tau_f(q_dot)             (3.57)

Two forms: :class:`GridDynamics`, a whole grid of path points per call, on
a plant that holds one arm per point (the planner's and every report's);
:class:`Dynamics`, one arm and one point per call, the plain reference the
tests and scripts/bench_dynamics.py hold the grid form and the controller
(Drake's InverseDynamics system, execution/controller.py) against.

Pitfall handled here (measured with Drake 1.51): ``CalcInverseDynamics`` omits gravity
unless the forces object was first filled by ``CalcForceElementsContribution``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.autodiffutils import (
    AutoDiffXd,
    ExtractGradient,
    ExtractValue,
    InitializeAutoDiff,
)
from pydrake.multibody.tree import MultibodyForces, MultibodyForces_

from irb_drake.robot import dual
from irb_drake.robot.data import RobotModel
from irb_drake.robot.friction import FrictionModel, friction_torque
from irb_drake.robot.plant import Robot, make_grid_plant
from irb_drake.robot.tool import Tool


class Dynamics:
    """M, C q_dot, G and inverse dynamics of a :class:`Robot`'s plant.

    Holds one float and one AutoDiffXd copy of the plant; each method picks
    the scalar type from its inputs (an object array means AutoDiffXd).
    """

    def __init__(self, robot: Robot):
        self.robot = robot
        self.n = robot.plant.num_positions()
        self.friction = robot.model.friction.over(self.n)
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

    def friction_torque(self, v, variant: FrictionModel | None = FrictionModel.EXACT) -> np.ndarray:
        """tau_f(q_dot) [N m] over all n joints (joints without data: 0);
        ``v`` is (n,) or (N, n)."""
        v = np.asarray(v)
        if variant is None:
            return np.zeros(v.shape, dtype=v.dtype)
        return friction_torque(self.friction, v, variant)

    def inverse_dynamics(self, q, v, vdot, friction: FrictionModel | None = FrictionModel.EXACT
                         ) -> np.ndarray:
        """tau (3.57) [N m]; ``friction`` is a friction variant or None."""
        T, plant, context = self._set(q, v)
        forces = self._forces[T]
        plant.CalcForceElementsContribution(context, forces)
        vdot = _as_autodiff(vdot) if T is AutoDiffXd else np.asarray(vdot, float)
        tau = plant.CalcInverseDynamics(context, vdot, forces)
        return tau + self.friction_torque(v, friction)


def _as_autodiff(x) -> np.ndarray:
    """An AutoDiffXd array from a float or AutoDiffXd array."""
    x = np.asarray(x)
    if x.dtype == object:
        return x
    return np.array([AutoDiffXd(float(xi)) for xi in x], dtype=object)


class GridDynamics:
    """The rigid-body part of (3.57), M(q) q_ddot + C(q, q_dot) q_dot + G(q),
    at many points per plant call.

    The plant holds ``instances`` independent copies of the arm
    (robot/plant.py's make_grid_plant): row k of the inputs goes to arm k, so
    one ``CalcInverseDynamics`` evaluates ``instances`` points. Inputs of any
    number of points are cut into blocks of that size (the last one padded).
    Floats are evaluated on the double plant; :class:`~irb_drake.robot.dual.Dual`
    inputs on the AutoDiffXd plant, with their gradients as its derivatives,
    so the result carries d tau / d(whatever the inputs depend on).
    """

    def __init__(self, model: RobotModel, instances: int, variant: str = "planning3",
                 tool: Tool | None = None):
        """``instances`` arms of ``variant`` (robot/plant.make_grid_plant),
        each with ``tool`` on its flange when given."""
        plant = make_grid_plant(model, instances, variant, tool)
        plant_ad = plant.ToAutoDiffXd()
        self.instances = instances
        self.n = plant.num_positions() // instances
        self._float = (plant, plant.CreateDefaultContext(), MultibodyForces(plant))
        self._autodiff = (plant_ad, plant_ad.CreateDefaultContext(),
                          MultibodyForces_[AutoDiffXd](plant_ad))

    def inverse_dynamics(self, q, v, vdot):
        """tau [N m] (N, n) for q, q_dot, q_ddot (N, n) each, floats or Duals."""
        if not any(isinstance(x, dual.Dual) for x in (q, v, vdot)):
            return self._blocks(np.asarray(q, float), np.asarray(v, float),
                                np.asarray(vdot, float), self._call_float)
        k = next(x.size for x in (q, v, vdot) if isinstance(x, dual.Dual))
        stacked = [np.concatenate([dual.value(x)[..., None], dual.gradient(x, k)], axis=-1)
                   for x in (q, v, vdot)]
        out = self._blocks(*stacked, self._call_autodiff)
        return dual.Dual(out[..., 0], out[..., 1:])

    def along_path(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> "PathTorque":
        """The rigid-body torque of motions along the fixed joint path
        q = phi(theta) with phi' = ``dq``, phi'' = ``ddq`` (floats, (N, n)):
        three float plant calls (see :class:`PathTorque`)."""
        rest = np.zeros_like(q)
        gravity = self.inverse_dynamics(q, rest, rest)
        return PathTorque(m=self.inverse_dynamics(q, rest, dq) - gravity,
                          b=self.inverse_dynamics(q, dq, ddq) - gravity, c=gravity)

    def _blocks(self, q, v, vdot, call):
        """``call`` on blocks of ``instances`` rows; rows carry (n,) or (n, 1 + k)."""
        N, I = len(q), self.instances
        out = []
        for start in range(0, N, I):
            rows = slice(start, min(start + I, N))
            pad = I - (rows.stop - rows.start)
            block = [np.concatenate([x[rows], np.zeros((pad,) + x.shape[1:])]) for x in
                     (q, v, vdot)]
            out.append(call(*block)[:I - pad])
        return np.concatenate(out)

    def _call_float(self, q, v, vdot) -> np.ndarray:
        plant, context, forces = self._float
        plant.SetPositions(context, q.reshape(-1))
        plant.SetVelocities(context, v.reshape(-1))
        # Gravity enters through the force elements (module docstring).
        plant.CalcForceElementsContribution(context, forces)
        return plant.CalcInverseDynamics(context, vdot.reshape(-1), forces).reshape(q.shape)

    def _call_autodiff(self, q, v, vdot) -> np.ndarray:
        """As _call_float; each input row holds value then gradient, (n, 1 + k)."""
        plant, context, forces = self._autodiff
        k = q.shape[-1] - 1

        def autodiff(x):
            return InitializeAutoDiff(x[..., 0].reshape(-1), x[..., 1:].reshape(-1, k)).ravel()

        plant.SetPositions(context, autodiff(q))
        plant.SetVelocities(context, autodiff(v))
        plant.CalcForceElementsContribution(context, forces)
        tau = plant.CalcInverseDynamics(context, autodiff(vdot), forces)
        value = ExtractValue(tau).reshape(q.shape[:-1] + (1,))
        grad = ExtractGradient(tau).reshape(q.shape[:-1] + (k,))
        return np.concatenate([value, grad], axis=-1)


@dataclasses.dataclass(frozen=True)
class PathTorque:
    """The rigid-body part of (3.57) along one fixed joint path, as a
    function of the path motion only.

    With q_dot = phi' theta_dot and q_ddot = phi'' theta_dot^2 + phi'
    theta_ddot (4.13)-(4.14), and C(q, q_dot) q_dot quadratic in q_dot,

        tau = m theta_ddot + b theta_dot^2 + c,
        m = M phi',  b = M phi'' + C(q, phi') phi',  c = G(q),

    each (N, n) [N m per unit]: the plant's inverse dynamics at (q, 0, phi'),
    (q, phi', phi'') and (q, 0, 0), less gravity for the first two. A
    placement held fixed leaves only the profile free, and the torque is
    then this closed form in it: no plant call per evaluation.
    """
    m: np.ndarray
    b: np.ndarray
    c: np.ndarray

    def at(self, theta_dot, theta_ddot):
        """tau [N m] (N, n) for path speed and acceleration (N, 1) each, floats or Duals."""
        return self.m * theta_ddot + self.b * theta_dot ** 2 + self.c
