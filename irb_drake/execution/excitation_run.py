"""An excitation run executed in the Diagram on a simulated "true robot"
(docs/method.md §7.3): what the controller's log of the run would hold.

The plant is built from a robot file other than the user's (the true
robot's masses, wrist, tool and friction). CHOICE: its controller is the
true robot's own, as a robot's controller is tuned to its robot: the prior
the user plans with plays no part in the log, only in the identification.
The log holds the measured joint positions and the torque that acts (the
commanded torque, as an IRC5 logs its torque reference), every
``log_period`` with white torque noise. Velocities are not logged: the
identification derives them, as it must from a real log.
"""

from __future__ import annotations

import dataclasses
from typing import Callable

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput

from irb_drake.execution.diagram import ClosedLoop
from irb_drake.execution.dynamics_identification import DynamicsLog
from irb_drake.execution.settings import ExecutionData
from irb_drake.planning.studies.fourier import FourierShape
from irb_drake.robot.plant import Robot


class FourierReference(LeafSystem):
    """Output ``joint_reference`` (q, q_dot, q_ddot) of the run at now +
    ``lead`` [s] (the controller's delay)."""

    def __init__(self, shape: FourierShape, x: np.ndarray, lead: float):
        super().__init__()
        self._shape, self._x, self._lead = shape, np.asarray(x, float), lead
        self.DeclareVectorOutputPort("joint_reference", 3 * shape.joints, self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        t = np.array([min(context.get_time() + self._lead, self._shape.duration)])
        q, v, a = self._shape.states(self._x, t)
        output.SetFromVector(np.concatenate([q[0], v[0], a[0]]))


@dataclasses.dataclass(frozen=True)
class ExcitationRun:
    """The simulated log, the same log without its noise (the torque the true
    robot needed), and how closely the arm followed the design: the largest
    joint error [rad] per joint."""
    log: DynamicsLog
    noiseless: DynamicsLog
    tracking_error: np.ndarray


def run_excitation(shape: FourierShape, x: np.ndarray, true_robot: Callable[[], Robot],
                   settings: ExecutionData, log_period: float, torque_noise: float,
                   seed: int) -> ExcitationRun:
    """Simulates the run of coefficients ``x`` on the robot ``true_robot()``
    builds (a plant for the arm, another for its controller: module
    docstring)."""
    builder = DiagramBuilder()
    loop = ClosedLoop(builder, true_robot(), true_robot(), settings)
    reference = builder.AddNamedSystem("reference", FourierReference(shape, x, settings.delay))
    builder.Connect(reference.GetOutputPort("joint_reference"),
                    loop.controller.GetInputPort("joint_reference"))
    state_log = LogVectorOutput(loop.state, builder, log_period)
    torque_log = LogVectorOutput(loop.torque, builder, log_period)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    x0 = np.concatenate([shape.q0, np.zeros(shape.joints)])
    loop.start(simulator, x0)
    loop.fill(root)
    loop.advance(simulator, "the excitation run", lambda: simulator.AdvanceTo(shape.duration))
    states = state_log.FindLog(root)
    t = states.sample_times()
    n = shape.joints
    q = states.data().T[:, :n]
    tau = torque_log.FindLog(root).data().T
    noise = np.random.default_rng(seed).normal(0.0, torque_noise, tau.shape)
    planned, _, _ = shape.states(x, t)
    return ExcitationRun(log=DynamicsLog("excitation", t, q, tau + noise),
                         noiseless=DynamicsLog("excitation", t, q, tau),
                         tracking_error=np.abs(q - planned).max(axis=0))
