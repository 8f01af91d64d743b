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
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from irb_drake.execution.diagram import ClosedLoop
from irb_drake.execution.dynamics_identification import DynamicsLog
from irb_drake.execution.settings import ExecutionData
from irb_drake.planning.studies.fourier import FourierShape
from irb_drake.robot.data import RobotModel
from irb_drake.robot.plant import Robot

# How far :func:`moved_robot` moves a robot file: each link's mass (and
# inertia) and each joint's friction by up to this fraction, each centre of
# mass by up to this distance per axis [m].
MOVED_MASS, MOVED_COM, MOVED_FRICTION = 0.2, 0.03, 0.2


def moved_robot(robot: RobotModel, seed: int) -> RobotModel:
    """A robot no setting was chosen on, to run the loop against: ``robot``
    with each link's mass and inertia scaled, its centre of mass moved and
    each joint's friction scaled, uniformly within the MOVED_ bounds, from
    ``seed``."""
    rng = np.random.default_rng(seed)

    def link(inertial):
        scale = rng.uniform(1 - MOVED_MASS, 1 + MOVED_MASS)
        return dataclasses.replace(inertial, mass=inertial.mass * scale,
                                   com=inertial.com + rng.uniform(-MOVED_COM, MOVED_COM, 3),
                                   inertia=inertial.inertia * scale)
    fr = robot.friction
    f = rng.uniform(1 - MOVED_FRICTION, 1 + MOVED_FRICTION, len(fr.Fc))
    return dataclasses.replace(
        robot, links=tuple(link(x) for x in robot.links),
        wrist_links=tuple(link(x) for x in robot.wrist_links),
        friction=dataclasses.replace(fr, Fs=fr.Fs * f, Fc=fr.Fc * f, Fv=fr.Fv * f))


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
    reference = FourierReference(shape, x, settings.delay)
    t, q, tau = _simulate(reference, shape, true_robot, settings, log_period)
    noise = np.random.default_rng(seed).normal(0.0, torque_noise, tau.shape)
    planned, _, _ = shape.states(x, t)
    return ExcitationRun(log=DynamicsLog("excitation", t, q, tau + noise),
                         noiseless=DynamicsLog("excitation", t, q, tau),
                         tracking_error=np.abs(q - planned).max(axis=0))


def run_targets(shape: FourierShape, x: np.ndarray, times: np.ndarray, targets: np.ndarray,
                robot: Callable[[], Robot], settings: ExecutionData,
                log_period: float) -> np.ndarray:
    """The largest distance [rad] per joint from the design of an arm that
    runs the RAPID module's joint ``targets`` (N, 6) at ``times`` (N,) [s]:
    the controller's interpolation modelled as the C2 cubic spline through
    them, at rest at both ends (ABB's own is closed), executed in the
    Diagram on ``robot()``."""
    spline = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        times, targets.T, np.zeros(shape.joints), np.zeros(shape.joints))
    spline.shiftRight(-settings.delay)   # the reference at now + the controller's delay
    t, q, _ = _simulate(TrajectorySource(spline, output_derivative_order=2), shape, robot,
                        settings, log_period)
    planned, _, _ = shape.states(x, t)
    return np.abs(q - planned).max(axis=0)


def _simulate(reference, shape: FourierShape, robot: Callable[[], Robot],
              settings: ExecutionData, log_period: float):
    """(t, q, tau) logged every ``log_period`` of the arm of ``robot()``
    under its own controller following ``reference`` (a system whose output
    is the joint reference (q, q_dot, q_ddot)) from rest at the pose."""
    builder = DiagramBuilder()
    loop = ClosedLoop(builder, robot(), robot(), settings)
    source = builder.AddNamedSystem("reference", reference)
    builder.Connect(source.get_output_port(0), loop.controller.GetInputPort("joint_reference"))
    state_log = LogVectorOutput(loop.state, builder, log_period)
    torque_log = LogVectorOutput(loop.torque, builder, log_period)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    loop.start(simulator, np.concatenate([shape.q0, np.zeros(shape.joints)]))
    loop.fill(root)
    loop.advance(simulator, "the excitation run", lambda: simulator.AdvanceTo(shape.duration))
    states = state_log.FindLog(root)
    return (states.sample_times(), states.data().T[:, :shape.joints],
            torque_log.FindLog(root).data().T)
