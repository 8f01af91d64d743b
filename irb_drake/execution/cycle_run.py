"""A work cycle executed in the Drake Diagram (docs/method.md §8): what the
planned cycle and the programmer's really cost, and how closely the arm
follows each segment.

The same closed loop as a task's motion (diagram.py: the plant with its
friction, the inverse-dynamics controller with its output delay, the energy
meter), with a joint-space reference run by the clock: the cycle's motion
(planning/studies/cycle.py, cycle_motion) held in one of Drake's cubic
Hermite splines through (q, q_dot) with slopes (q_dot, q_ddot), its knots
every controller sample, read ``delay`` ahead by a TrajectorySource and
split into (q_ref, v_ref, a_ref) by a MatrixGain -- no Python between the
samples. The arm starts at home at rest; the run ends when the cycle's time
is up. Each segment's energy is the meter's over its time; its tracking
error the distance of the measured TCP from the planned one at the same
time (forward kinematics of q and of q_ref) and the largest joint error.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import MatrixGain, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from irb_drake.execution.diagram import ClosedLoop, read_logs, torque_excess
from irb_drake.execution.settings import ExecutionData
from irb_drake.planning.problem.cycle import Cycle
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.studies.cycle import CycleMotion, SegmentKind, cycle_motion, energy_of


@dataclasses.dataclass(frozen=True)
class SegmentExecution:
    """One executed segment (SI units)."""
    kind: SegmentKind
    name: str
    start: float                 # [s]
    end: float                   # [s]
    planned_energy: float        # [J]
    energy: float                # the meter's [J]
    rms_tcp_error: float         # [m]
    max_tcp_error: float         # [m]
    max_joint_error: float       # [rad]


@dataclasses.dataclass(frozen=True)
class CycleExecution:
    """An executed cycle: its segments and logs (SI units)."""
    name: str
    segments: tuple              # SegmentExecution, in the order run
    t: np.ndarray                # log times (N,) [s]
    q: np.ndarray                # (N, n) [rad]
    q_ref: np.ndarray            # the planned q at the log times (N, n) [rad]
    tcp_error: np.ndarray        # (N,) [m]
    torque: np.ndarray           # the torque that acts (N, n) [N m]
    torque_excess: np.ndarray    # per joint, largest excess over the bounds (0: none) [N m]
    wall_time: float             # [s]

    @property
    def energy(self) -> float:
        return energy_of(self.segments)

    @property
    def planned_energy(self) -> float:
        return float(sum(s.planned_energy for s in self.segments))

    @property
    def cycle_time(self) -> float:
        return float(self.t[-1])

    @property
    def max_tcp_error(self) -> float:
        return float(np.max(self.tcp_error))

    @property
    def torque_bound_exceeded(self) -> bool:
        return bool(np.any(self.torque_excess > 0))


def reference_spline(motion: CycleMotion) -> PiecewisePolynomial:
    """(q, q_dot) of ``motion`` as a cubic Hermite spline with slopes
    (q_dot, q_ddot): its value gives q and q_dot, its derivative's lower
    rows q_ddot."""
    return PiecewisePolynomial.CubicHermite(motion.t, np.vstack([motion.q.T, motion.q_dot.T]),
                                            np.vstack([motion.q_dot.T, motion.q_ddot.T]))


def reference_selection(n: int) -> np.ndarray:
    """The (3n, 4n) matrix taking a TrajectorySource's (q, q_dot, d/dt q,
    d/dt q_dot) to the controller's (q_ref, v_ref, a_ref)."""
    eye, zero = np.eye(n), np.zeros((n, n))
    return np.block([[eye, zero, zero, zero], [zero, eye, zero, zero],
                     [zero, zero, zero, eye]])


def execute_cycle(cycle: Cycle, settings: ExecutionData, name: str, placement: Placement,
                  segments: tuple) -> CycleExecution:
    """Simulates the cycle of ``segments`` at the part's ``placement`` and
    measures it (module docstring).

    Raises:
        SimulationStalled: the integrator's step fell below simulation.min_step_s.
    """
    task = cycle.beads[0].task
    period = settings.controller.period_s
    motion = cycle_motion(cycle, placement, segments, period)
    n = motion.q.shape[1]
    planned = reference_spline(motion)
    ahead = reference_spline(dataclasses.replace(motion, t=motion.t - settings.delay))
    builder = DiagramBuilder()
    loop = ClosedLoop(builder, task.arm.robot(task.robot), task.arm.robot(task.robot), settings)
    source = builder.AddNamedSystem("reference", TrajectorySource(ahead, 1, True))
    select = builder.AddNamedSystem("joint_reference", MatrixGain(reference_selection(n)))
    builder.Connect(source.get_output_port(), select.get_input_port())
    builder.Connect(select.get_output_port(), loop.controller.GetInputPort("joint_reference"))
    logs = loop.logged(builder, settings.simulation.log_period_s)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    loop.start(simulator, np.concatenate([motion.q[0], np.zeros(n)]))
    loop.fill(root)
    end = float(motion.t[-1])
    start = time.perf_counter()
    loop.advance(simulator, name, lambda: simulator.AdvanceTo(end))
    wall = time.perf_counter() - start
    return _measure(cycle, name, segments, planned, logs, root, wall)


def _measure(cycle: Cycle, name: str, segments: tuple, planned: PiecewisePolynomial,
             logs: dict, root, wall: float) -> CycleExecution:
    """The executed cycle's measures from the loggers' logs and the final state."""
    task = cycle.beads[0].task
    t, x, torque, energy = read_logs(logs, root)
    n = x.shape[1] // 2
    q = x[:, :n]
    q_ref = planned.vector_values(np.minimum(t, planned.end_time()))[:n].T
    arm = task.arm.path(task, np.zeros(1))
    tcp_error = np.linalg.norm(arm.tcp_position(q) - arm.tcp_position(q_ref), axis=1)
    total = energy.sum(axis=1)
    out, clock = [], 0.0
    for s in segments:
        inside = (t >= clock - 1e-9) & (t <= clock + s.duration + 1e-9)
        errors = tcp_error[inside] if inside.any() else np.zeros(1)
        out.append(SegmentExecution(
            s.kind, s.name, clock, clock + s.duration, s.energy,
            float(np.interp(clock + s.duration, t, total) - np.interp(clock, t, total)),
            float(np.sqrt(np.mean(errors ** 2))), float(np.max(errors)),
            float(np.max(np.abs(q[inside] - q_ref[inside]))) if inside.any() else 0.0))
        clock += s.duration
    return CycleExecution(name, tuple(out), t, q, q_ref, tcp_error, torque,
                          torque_excess(task.robot, torque), wall)
