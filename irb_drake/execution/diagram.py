"""Execution in a Drake Diagram: what a motion really costs (docs/method.md §5).

The diagram: the robot's continuous MultibodyPlant; a friction system that
applies the friction (possibly scaled: model error) through the plant's
applied-generalized-force port; the controller (controller.py) with its
reference -- the optimised profile or the ABB baseline (baseline.py); an
energy meter integrating |tau_i q_dot_i| of the commanded torque and the
plant's velocity per joint; loggers. Only the reference is Python, once a
controller sample; everything between samples runs in C++. The controller's
torque also enters the applied-generalized-force port, not the actuation
port, because the plant clips actuation to the URDF effort limits without a
word; a torque beyond the docs/method.md §2.2 bounds is reported instead
(:class:`Execution`).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from pydrake.multibody.tree import BodyIndex, SpatialInertia
from pydrake.symbolic import MakeVectorVariable
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    LogVectorOutput,
    Multiplexer,
    SymbolicVectorSystem,
)

from irb_drake.execution.baseline import BaselineSource, TimeLaw
from irb_drake.execution.controller import (
    PathController,
    PathPoint,
    ProfileReference,
    add_profile_reference,
)
from irb_drake.execution.friction_system import FrictionSign, friction_system
from irb_drake.execution.settings import ExecutionData, execution_friction
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.task import LapWindow, Task
from irb_drake.robot.data import RobotModel


def energy_meter(n: int) -> SymbolicVectorSystem:
    """Input (tau, q, q_dot): the commanded torque and the plant state;
    state and output E_i = integral |tau_i q_dot_i| dt per joint [J] (docs/method.md
    §5.1, as the thesis logged trqRefFlt and velRaw)."""
    u = MakeVectorVariable(3 * n, "u")
    E = MakeVectorVariable(n, "E")
    tau, v = u[:n], u[2 * n:]
    power = [abs(t * w) for t, w in zip(tau, v)]
    return SymbolicVectorSystem(state=E, input=u, dynamics=power, output=E)


# The optimised motion runs until its laps are done (theta estimated from the
# measured TCP), but at most this many times its planned duration.
LAP_TIME_LIMIT = 1.5
LAP_END_TOLERANCE = 1e-6   # [rad]: a lap that ends at the last log still counts


# Drake's integrator says this when error control wants a step below the
# requested minimum (IntegratorBase::set_requested_minimum_step_size).
_MIN_STEP_MESSAGE = "smaller than minimum allowed"


class SimulationStalled(RuntimeError):
    """The simulated arm makes no progress: the integrator's error control
    wants steps below ``simulation.min_step_s`` (one line naming the motion,
    the time and the setting)."""


@dataclasses.dataclass(frozen=True)
class Motion:
    """What to execute along the task's path at ``placement``: one of
    :class:`ProfileMotion` and :class:`TimedMotion`."""
    name: str
    placement: Placement
    planned_energy: float      # [J] a lap
    planned_lap_time: float    # [s]


@dataclasses.dataclass(frozen=True)
class ProfileMotion(Motion):
    """The optimised velocity profile (its ``coefficients``), timed from the
    measured TCP (controller.py's ProfileReference)."""
    coefficients: np.ndarray


@dataclasses.dataclass(frozen=True)
class TimedMotion(Motion):
    """A time law theta(t) run by the clock (baseline.py): an ABB baseline."""
    law: TimeLaw


@dataclasses.dataclass
class Execution:
    """Logs and measures of one executed motion (SI; energies in J)."""
    name: str
    t: np.ndarray
    q: np.ndarray
    q_dot: np.ndarray
    torque: np.ndarray
    energy: np.ndarray             # meter per joint, cumulative
    theta: np.ndarray              # estimate from the measured TCP, unwrapped
    tcp_error: np.ndarray          # distance of the TCP from the path [m]
    joint_error: np.ndarray        # q - phi(theta estimate) [rad]
    lap_starts: np.ndarray         # times [s] at which laps 1..K start (completed laps)
    lap_ends: np.ndarray           # times [s] at which laps 1..K end
    energy_per_lap: np.ndarray     # [J]
    energy_per_lap_per_joint: np.ndarray  # (K, n) [J]
    planned_energy: float
    planned_lap_time: float        # [s]
    torque_excess: np.ndarray      # per joint, largest excess over the bounds (0: none) [N m]
    wall_time: float
    simulated_time: float

    @property
    def lap_times(self) -> np.ndarray:
        """Duration of each completed lap [s]."""
        return self.lap_ends - self.lap_starts

    @property
    def mean_lap_time(self) -> float:
        return float(np.mean(self.lap_times)) if len(self.lap_times) else float("nan")

    @property
    def mean_energy_per_lap(self) -> float:
        return float(np.mean(self.energy_per_lap)) if len(self.energy_per_lap) else float("nan")

    def within(self, window: LapWindow, tolerance: float) -> bool:
        """Whether laps were completed and each took a time in ``window``,
        give or take ``tolerance`` [s]."""
        laps = self.lap_times
        return bool(len(laps)) and all(window.contains(float(t), tolerance) for t in laps)

    @property
    def energy_per_second(self) -> float:
        """Mean power over the completed laps [W]: energy per second of motion."""
        return float(np.sum(self.energy_per_lap) / np.sum(self.lap_times)) \
            if len(self.lap_times) else float("nan")

    @property
    def rms_tcp_error(self) -> float:
        return float(np.sqrt(np.mean(self.tcp_error ** 2)))

    @property
    def max_tcp_error(self) -> float:
        return float(np.max(self.tcp_error))

    @property
    def max_joint_error(self) -> float:
        return float(np.max(np.abs(self.joint_error)))

    @property
    def peak_torque(self) -> np.ndarray:
        return np.max(np.abs(self.torque), axis=0)

    @property
    def real_time_factor(self) -> float:
        return self.simulated_time / self.wall_time

    @property
    def torque_bound_exceeded(self) -> bool:
        return bool(np.any(self.torque_excess > 0))


def _scale_masses(robot, context, scale: float) -> None:
    """Multiplies every body's mass (and so its inertia) by ``scale``."""
    plant = robot.plant
    for i in range(plant.num_bodies()):
        body = plant.get_body(BodyIndex(i))
        M = body.CalcSpatialInertiaInBodyFrame(context)
        if M.get_mass() > 0:
            body.SetSpatialInertiaInBodyFrame(context, SpatialInertia(
                M.get_mass() * scale, M.get_com(), M.get_unit_inertia()))


def execute(task: Task, settings: ExecutionData, motion: Motion, laps: int = 1,
            log_period: float | None = None, robot_model: RobotModel | None = None
            ) -> Execution:
    """Simulates ``laps`` laps of ``motion`` and measures it; the simulated
    robot is ``robot_model`` where it is not the task's (e.g. a robot whose
    friction differs from the data file the plan and the controller use)."""
    model = task.robot
    simulated = robot_model or model
    builder = DiagramBuilder()
    robot = task.arm.robot(simulated)    # the simulated robot
    loop = ClosedLoop(builder, robot, task.arm.robot(model), settings)
    plant, controller = loop.plant, loop.controller
    point = PathPoint(task, motion.placement)
    run = (_ProfileRun if isinstance(motion, ProfileMotion) else _TimedRun)(
        motion, task, settings, point, builder, plant.get_state_output_port())
    builder.Connect(run.joint_reference, controller.GetInputPort("joint_reference"))
    logs = loop.logged(builder, log_period or settings.simulation.log_period_s)
    diagram = builder.Build()

    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    x0 = run.initial_state()
    loop.start(simulator, x0)
    run.start(root, x0)
    loop.fill(root)
    start = time.perf_counter()
    loop.advance(simulator, motion.name, lambda: run.advance(simulator, laps))
    wall = time.perf_counter() - start
    return _measure(task, motion, run, laps, point, logs, root, wall, root.get_time())


class ClosedLoop:
    """The simulated ``robot`` (its plant and friction) under the controller
    of ``controller_robot`` (the model the controller believes), wired in
    ``builder``: input ``joint_reference`` of the controller is left for the
    caller; ``state`` and ``torque`` are the plant's state and the torque
    that acts on it (module docstring)."""

    def __init__(self, builder: DiagramBuilder, robot, controller_robot,
                 settings: ExecutionData):
        n = robot.plant.num_positions()
        self.robot, self.settings = robot, settings
        self.plant = builder.AddNamedSystem("plant", robot.plant)
        self.controller = builder.AddNamedSystem("controller", PathController(
            controller_robot, execution_friction(controller_robot.model.friction, settings),
            settings))
        friction = builder.AddNamedSystem("friction", friction_system(
            execution_friction(robot.model.friction, settings, settings.plant.friction_scale),
            n, 2 * n, n, FrictionSign.RESISTING))
        forces = builder.AddNamedSystem("applied_forces", Adder(2, n))
        self.state = self.plant.get_state_output_port()
        self.torque = self.controller.GetOutputPort("torque")
        builder.Connect(self.state, self.controller.GetInputPort("state"))
        builder.Connect(self.state, friction.get_input_port(0))
        builder.Connect(self.torque, forces.get_input_port(0))
        builder.Connect(friction.get_output_port(0), forces.get_input_port(1))
        builder.Connect(forces.get_output_port(0),
                        self.plant.get_applied_generalized_force_input_port())

    def logged(self, builder: DiagramBuilder, period: float) -> dict:
        """The energy meter of the torque that acts and the plant's velocity,
        and loggers of ``state``, ``torque`` and ``energy`` every ``period``
        [s] (read back by :func:`read_logs`)."""
        n = self.robot.plant.num_positions()
        meter_inputs = builder.AddNamedSystem("meter_inputs", Multiplexer([n, 2 * n]))
        meter = builder.AddNamedSystem("energy_meter", energy_meter(n))
        builder.Connect(self.torque, meter_inputs.get_input_port(0))
        builder.Connect(self.state, meter_inputs.get_input_port(1))
        builder.Connect(meter_inputs.get_output_port(0), meter.get_input_port(0))
        return {name: LogVectorOutput(port, builder, period) for name, port in (
            ("state", self.state), ("torque", self.torque), ("energy", meter.get_output_port(0)))}

    def start(self, simulator: Simulator, x0: np.ndarray) -> None:
        """The simulator's settings, the plant's model error, the arm at x0."""
        settings = self.settings
        ApplySimulatorConfig(settings.simulation.simulator, simulator)
        plant_context = self.plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
        _scale_masses(self.robot, plant_context, settings.plant.mass_scale)
        self.plant.SetPositionsAndVelocities(plant_context, x0)
        integrator = simulator.get_mutable_integrator()
        # The first step tried is the largest (Drake's own first guess may be
        # below a min_step_s the file allows, and is refused).
        integrator.request_initial_step_size_target(settings.simulation.simulator.max_step_size)
        # A step collapsing below this is a stall (a joint chattering in
        # stick-slip), not a motion: it ends the run with one line instead of
        # running on for hours.
        integrator.set_requested_minimum_step_size(settings.simulation.min_step_s)
        integrator.set_throw_on_minimum_step_size_violation(True)

    def fill(self, root) -> None:
        """The delay starts full of the first command (the arm was already moving)."""
        controller = self.controller
        controller.fill(root, controller.GetOutputPort("command").Eval(
            controller.GetMyContextFromRoot(root)))

    def advance(self, simulator: Simulator, name: str, run) -> None:
        """``run()`` (which advances the simulator), a stall said in one line."""
        try:
            run()
        except RuntimeError as e:
            if _MIN_STEP_MESSAGE not in str(e):
                raise
            root = simulator.get_context()
            raise SimulationStalled(
                f"{name}: the simulation stalled at t = {root.get_time():.3f} s: the "
                f"integrator needs steps below simulation.min_step_s = "
                f"{self.settings.simulation.min_step_s:g} s (the arm chatters, e.g. a joint in "
                f"stick-slip near zero speed)") from None


class _ProfileRun:
    """A :class:`ProfileMotion` in the diagram: its reference follows the
    measured TCP; the run ends when its theta estimate has covered the laps."""

    def __init__(self, motion: ProfileMotion, task: Task, settings: ExecutionData,
                 point: PathPoint, builder: DiagramBuilder, state):
        self.point = point
        self.reference = ProfileReference(point, task.profile, motion.coefficients,
                                          settings.delay, settings.controller.time_keeping_gain)
        self.joint_reference, self.hold = add_profile_reference(
            builder, self.reference, state, settings.controller.period_s)
        self.lap_time = motion.planned_lap_time
        self.period = settings.controller.period_s

    def initial_state(self) -> np.ndarray:
        """On the path at theta = 0, at the profile's speed there."""
        h = self.reference.profile_at(0.0)[0]
        q, dq, _ = self.point.at(0.0)
        return np.concatenate([q, dq * h])

    def start(self, root, x0: np.ndarray) -> None:
        """The hold starts at the nearest point of the whole path to x0."""
        self.hold_context = self.hold.GetMyMutableContextFromRoot(root)
        n = len(x0) // 2
        self.hold_context.SetDiscreteState([self.reference.estimate(x0[:n])])

    def advance(self, simulator: Simulator, laps: int) -> None:
        """Simulates until the estimate of theta (the hold's state, unwrapped)
        has covered ``laps`` laps: to the plan's end, then sample by sample,
        at most LAP_TIME_LIMIT times the plan's duration. A faster arm runs
        on to the plan's end; the laps are measured from the logs
        (``_measure``), not from where the simulation stopped."""
        state = self.hold_context.get_discrete_state_vector()
        start = state.GetAtIndex(0)
        simulator.AdvanceTo(laps * self.lap_time)
        end = laps * self.lap_time * LAP_TIME_LIMIT
        context = simulator.get_context()
        while state.GetAtIndex(0) - start < 2 * np.pi * laps and context.get_time() < end:
            simulator.AdvanceTo(min(context.get_time() + self.period, end))

    def lap_bounds(self, theta: np.ndarray, t: np.ndarray, laps: int) -> tuple:
        """(starts, ends) [s] of the completed laps: where the measured theta
        crosses each multiple of 2 pi."""
        ends = np.array([np.interp(2 * np.pi * k, theta, t) for k in range(1, laps + 1)
                         if theta[-1] >= 2 * np.pi * k - LAP_END_TOLERANCE])
        return np.concatenate([[0.0], ends[:-1]]), ends


class _TimedRun:
    """A :class:`TimedMotion` in the diagram: its reference runs by the clock."""

    def __init__(self, motion: TimedMotion, task: Task, settings: ExecutionData,
                 point: PathPoint, builder: DiagramBuilder, state):
        self.point, self.law = point, motion.law
        reference = builder.AddNamedSystem("reference", BaselineSource(
            motion.law, settings.delay, point))
        self.joint_reference = reference.GetOutputPort("joint_reference")

    def initial_state(self) -> np.ndarray:
        """On the path at the law's start, at its speed there."""
        theta, theta_dot, _ = self.law(0.0)
        q, dq, _ = self.point.at(theta)
        return np.concatenate([q, dq * theta_dot])

    def start(self, root, x0: np.ndarray) -> None:
        """Nothing to set: the law is a function of the clock."""

    def advance(self, simulator: Simulator, laps: int) -> None:
        simulator.AdvanceTo(self.law.duration)

    def lap_bounds(self, theta: np.ndarray, t: np.ndarray, laps: int) -> tuple:
        """(starts, ends) [s] of the laps: the law's own."""
        starts = self.law.lap_start + self.law.lap_time * np.arange(laps)
        return starts, starts + self.law.lap_time


def _projections(path, placement, tcp: np.ndarray) -> list[float]:
    """theta of each logged TCP point, each projection near the previous one."""
    project = path.projector(placement)
    theta = [project(tcp[0])]
    for p in tcp[1:]:
        theta.append(project(p, theta[-1]))
    return theta


def _measure(task: Task, motion: Motion, run: _ProfileRun | _TimedRun, laps: int,
             point: PathPoint, logs: dict, root, wall: float, duration: float) -> Execution:
    t, x, torque, energy = read_logs(logs, root)
    n = x.shape[1] // 2
    q, v = x[:, :n], x[:, n:]
    model, path = task.robot, point.path
    tcp = point.arm.tcp_position(q)
    theta = np.unwrap(_projections(path, motion.placement, tcp))
    theta -= 2 * np.pi * np.round(theta[0] / (2 * np.pi))
    on_path = path.tcp(np.mod(theta, 2 * np.pi), motion.placement)
    tcp_error = np.linalg.norm(tcp - on_path.p, axis=1)
    joint_error = q - point.joints(theta)
    starts, ends = run.lap_bounds(theta, t, laps)
    per_joint = np.array([[np.interp(te, t, energy[:, j]) - np.interp(ts, t, energy[:, j])
                           for j in range(n)] for ts, te in zip(starts, ends)])
    return Execution(
        name=motion.name, t=t, q=q, q_dot=v, torque=torque, energy=energy, theta=theta,
        tcp_error=tcp_error, joint_error=joint_error, lap_starts=starts, lap_ends=ends,
        energy_per_lap=per_joint.sum(axis=1) if len(per_joint) else np.zeros(0),
        energy_per_lap_per_joint=per_joint, planned_energy=motion.planned_energy,
        planned_lap_time=motion.planned_lap_time,
        torque_excess=torque_excess(model, torque), wall_time=wall, simulated_time=duration)


def read_logs(logs: dict, root) -> tuple[np.ndarray, ...]:
    """(t (N,) [s], the plant's state, the torque that acts, the meter's
    energy per joint) from the loggers of ClosedLoop.logged, with the values
    where the simulation stopped appended (the end of the last lap)."""
    final = {name: logger.GetInputPort("data").Eval(logger.GetMyContextFromRoot(root))
             for name, logger in logs.items()}
    t = np.append(logs["state"].FindLog(root).sample_times(), root.get_time())
    return (t, *(np.vstack([logs[name].FindLog(root).data().T, final[name]])
                 for name in ("state", "torque", "energy")))


def torque_excess(model: RobotModel, torque: np.ndarray) -> np.ndarray:
    """Per joint with torque bounds (the wrist's if given), the largest
    excess [N m] of ``torque`` (N, n) over them; 0 where none."""
    k = min(len(model.torque_max), torque.shape[1])
    bounded = torque[:, :k]
    excess = np.maximum(np.max(bounded - model.torque_max[:k], axis=0),
                        np.max(model.torque_min[:k] - bounded, axis=0))
    return np.maximum(excess, 0.0)
