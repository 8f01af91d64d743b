"""The path-parameterised inverse-dynamics controller (docs/method.md §5.1, (3.61)-(3.66), (5.10)).

Every controller sample it computes, for the time its torque will act (now +
delay d),

    tau = M(q) [a - Kp y - Kd w] + C(q, q_dot) q_dot + G(q) + tau_f(q_dot)

with q_ref = phi(theta), y = q - q_ref, w = q_dot - phi'(theta) theta_dot,
a = phi'' theta_dot^2 + phi' theta_ddot, for the timing (theta, theta_dot,
theta_ddot) of the reference at now + d, and holds it for ``delay_samples``
samples before it reaches the joints. Two parts:

* The references (custom LeafSystems): the path parameterisation, each
  giving the joint reference (q_ref, v_ref = phi' theta_dot, a_ref = a)
  through :class:`PathPoint`. :class:`ProfileReference` times a velocity
  profile from the measured TCP: it estimates theta (the path's own
  projection, so any path works) and predicts theta over the delay by the
  Taylor series of theta_dot = h(theta), with the exact theta_ddot = h' h
  and theta_dddot = h'' h^2 + h'^2 h (4.17)-(4.18) (the neglected
  fourth-order term is below 1e-8 rad over 12 ms); one output holds the
  joint reference and the estimate, so that a sample costs one Python
  evaluation (:func:`add_profile_reference` splits it in C++).
  ``baseline.BaselineSource``, a :class:`PathReference`, times the ABB
  baseline by the clock.
* :class:`PathController` (a Diagram of Drake systems): the state predicted
  over the delay and the commanded acceleration a - Kp y - Kd w (one
  MatrixGain: both are linear in the state and the reference), Drake's
  InverseDynamics, the friction feed-forward, and the sampled output delay
  (a DiscreteTimeDelay). All of it runs in C++ and only when the delay
  samples it; the reference is the only Python a sample costs (what makes a
  simulated lap fast). (Drake's InverseDynamicsController is not used: its
  PID holds an integral state, so every integrator stage would evaluate the
  reference.)

CHOICE (the method writes y with the measured q): the measured state is first
predicted over the same delay, q + q_dot d + a d^2 / 2 and q_dot + a d, so that
y and w compare state and reference at the same instant, and the inverse
dynamics is evaluated at that predicted state. With the measured q the
feedback would see a permanent lag of q_dot d and drive the arm faster than
the profile, by about Kp d / Kd (24 % with the default gains).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence

import numpy as np
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import (
    BasicVector,
    Diagram,
    DiagramBuilder,
    LeafSystem,
    OutputPort,
)
from pydrake.systems.primitives import (
    Adder,
    Demultiplexer,
    DiscreteTimeDelay,
    MatrixGain,
    Multiplexer,
    ZeroOrderHold,
)
from pydrake.trajectories import PiecewisePolynomial

from irb_drake.execution.friction_system import FrictionSign, friction_system
from irb_drake.execution.settings import ExecutionData, FrictionVelocity
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.profiles import Profile, periodic_grid, sample, time_law
from irb_drake.planning.problem.task import Task
from irb_drake.robot.data import Friction
from irb_drake.robot.plant import Robot

# Knots a lap of the joint path's tables (PathPoint). Measured against the
# joint path itself at 2000 random thetas: circle_r15 phi within 1e-15 rad,
# phi' 3e-15, phi'' 1e-11 rad/rad^2; figure_eight 1e-13, 2e-12, 8e-9;
# rectangle_glue (C2 only: phi''' jumps where a corner blend meets an edge)
# 6e-11, 9e-8, 7e-4.
PATH_TABLE_POINTS = 8192

# Knots a lap of a profile's table (ProfileReference). Measured against the
# profile itself at 2000 random thetas: the circle_r15 plan's Fourier profile
# h within 2e-13 rad/s, h' 7e-13, h'' 1.3e-9; a 24-knot spline profile (C2
# only: h''' jumps at its knots) 2e-11, 5e-8, 1.4e-4 -- h'' enters only the
# prediction's third-order term, d^3 / 6 = 3e-7 s^3.
PROFILE_TABLE_POINTS = 4096

TWO_PI = 2 * math.pi


class PathPoint:
    """phi, phi', phi'' of a task's path at one theta, for the task's arm
    (its arm, planning/problem/arm.py).

    The reference asks for them every sample: instead of the IK of one
    point each time, the joint path of a whole lap is computed once
    (vectorised) and held in one of Drake's cubic Hermite splines at
    PATH_TABLE_POINTS knots, read in C++: through (phi, phi') with slopes
    (phi', phi''), so that its value gives phi and phi' and its derivative
    phi'' (rows n..2n-1).
    """

    def __init__(self, task: Task, placement: Placement, table_points: int = PATH_TABLE_POINTS):
        self.path = task.path
        self.placement = placement
        theta = 2 * np.pi * np.arange(table_points + 1) / table_points
        self.arm = task.arm.path(task, np.mod(theta, 2 * np.pi))
        jp = self.arm.at(placement)
        self.n = jp.q.shape[1]
        self._table = PiecewisePolynomial.CubicHermite(
            theta, np.vstack([jp.q.T, jp.dq.T]), np.vstack([jp.dq.T, jp.ddq.T]))

    def tcp(self, q: np.ndarray) -> tuple[float, float, float]:
        """The TCP position [m] at joints q (the first n entries of q: a
        plant state (q, q_dot) will do)."""
        return self.arm.tcp_point(q[:self.n])

    def joints(self, theta: np.ndarray) -> np.ndarray:
        """phi (N, n) [rad] at thetas (N,) [rad] of any lap (the table's)."""
        values = self._table.vector_values(np.mod(np.asarray(theta, float), TWO_PI))
        return values[:self.n].T

    def at(self, theta: float):
        """(phi, phi', phi'') at theta [rad], each (n,)."""
        s = float(theta) % TWO_PI
        n = self.n
        value = self._table.value(s)[:, 0]
        return value[:n], value[n:], self._table.EvalDerivative(s, 1)[n:, 0]

    def joint_reference(self, timing: Sequence[float]) -> np.ndarray:
        """(q_ref, v_ref, a_ref) (3n,) [rad, rad/s, rad/s^2] for the timing
        (theta, theta_dot, theta_ddot) [rad, rad/s, rad/s^2] (4.12)-(4.14)."""
        theta, theta_dot, theta_ddot = timing
        q, dq, ddq = self.at(theta)
        n = self.n
        out = np.empty(3 * n)
        out[:n] = q
        out[n:2 * n] = dq * theta_dot
        out[2 * n:] = ddq * (theta_dot * theta_dot) + dq * theta_ddot
        return out


class PathReference(LeafSystem):
    """Base of a reference timed without feedback: output ``joint_reference``
    (q_ref, v_ref, a_ref) along ``point``'s path for the timing its subclass
    gives."""

    def __init__(self, point: PathPoint):
        super().__init__()
        self.point = point
        self.DeclareVectorOutputPort("joint_reference", 3 * point.n, self._calc_joint_reference)

    def timing(self, context) -> Sequence[float]:
        """(theta, theta_dot, theta_ddot) of the reference at now + lead."""
        raise NotImplementedError

    def _calc_joint_reference(self, context, output: BasicVector) -> None:
        output.SetFromVector(self.point.joint_reference(self.timing(context)))


class ProfileReference(LeafSystem):
    """The reference of the velocity profile ``a`` along ``point``'s path, at
    now + ``lead`` [s], timed from the measured plant state.

    Ports: input ``state`` (q, q_dot of the plant), input ``last_estimate``;
    output ``reference``, (q_ref, v_ref, a_ref, theta_estimate) (3n + 1)
    [rad, rad/s, rad/s^2, rad].

    Time keeping (``time_keeping`` = k in [0, 1], 0 off): the path parameter
    is pulled toward the planned theta(t) of the profile's own time law,
    theta_ref = theta_est + k wrap(theta_plan(t) - theta_est). Without it the
    reference follows the arm wherever it is on the path, so a plant slower
    than the controller's model stretches the lap; with it the position gain
    acts on the time error too, and the lap keeps the plan's time (the arm
    trails by the small angle that makes up the model's torque deficit).

    The estimate is continued across laps (unwrapped: it counts the laps),
    each projection made near the last sample's estimate, which the input
    ``last_estimate`` gives -- a ZeroOrderHold of the output's estimate at
    the controller's sample (:func:`add_profile_reference`), so that the
    estimate stays on its branch where a path crosses itself.
    """

    def __init__(self, point: PathPoint, profile: Profile, a: np.ndarray,
                 lead: float, time_keeping: float = 0.0,
                 table_points: int = PROFILE_TABLE_POINTS):
        super().__init__()
        self.point = point
        self._project = point.path.projector(point.placement)
        self._a = np.asarray(a, float)
        self._lead = lead
        self._gain = time_keeping
        # h and h' of the profile, read in C++ every sample: a cubic Hermite
        # spline through (h, h') with slopes (h', h'').
        theta = np.append(periodic_grid(table_points), TWO_PI)
        h = sample(profile.basis(theta), self._a)
        self._profile = PiecewisePolynomial.CubicHermite(
            theta, np.vstack([h.h, h.dh]), np.vstack([h.dh, h.ddh]))
        # The plan's time law t(theta) over one lap, to invert by interpolation
        # (Python lists: bisect on them is what one sample needs, numpy is slower).
        theta_table, t_table = time_law(profile, self._a, table_points)
        self._theta_table, self._t_table = theta_table.tolist(), t_table.tolist()
        self._lap_time = self._t_table[-1]
        n = point.n
        self._n = n
        self._state_port = self.DeclareVectorInputPort("state", 2 * n)
        self._near_port = self.DeclareVectorInputPort("last_estimate", 1)
        self.DeclareVectorOutputPort("reference", 3 * n + 1, self._calc_reference)

    def profile_at(self, theta: float) -> tuple[float, float, float]:
        """h, h', h'' at theta (from the table)."""
        s = theta % TWO_PI
        h, h1 = self._profile.value(s).ravel().tolist()
        return h, h1, float(self._profile.EvalDerivative(s, 1)[1, 0])

    def estimate(self, q: np.ndarray, near: float | None = None) -> float:
        """theta of the path point closest to the TCP at joints q, in [0, 2
        pi); with ``near``, within the path's NEAR_WINDOW of it, continued
        from it (within pi of ``near``)."""
        theta = self._project(self.point.tcp(q), None if near is None else near % TWO_PI)
        if near is None:
            return theta
        return near + (theta - near + math.pi) % TWO_PI - math.pi

    def planned_theta(self, t: float) -> float:
        """theta [rad] in [0, 2 pi) of the plan's time law at time t [s]
        (linear between the table's points)."""
        t = t % self._lap_time
        times, thetas = self._t_table, self._theta_table
        k = min(bisect.bisect_right(times, t), len(times) - 1) - 1
        return thetas[k] + (thetas[k + 1] - thetas[k]) * (t - times[k]) / (times[k + 1] - times[k])

    def predict(self, theta: float, t: float | None = None) -> tuple[float, float, float]:
        """(theta, theta_dot, theta_ddot) ``lead`` seconds after ``theta`` at
        time ``t`` (with time keeping, pulled toward the plan at t + lead)."""
        d = self._lead
        h, h1, h2 = self.profile_at(theta)
        ahead = theta + h * d + 0.5 * h1 * h * d ** 2 + (h2 * h ** 2 + h1 ** 2 * h) * d ** 3 / 6
        if self._gain > 0 and t is not None:
            lag = (self.planned_theta(t + d) - ahead + math.pi) % TWO_PI - math.pi
            ahead = ahead + self._gain * lag
        h, h1 = self._profile.value(ahead % TWO_PI).ravel().tolist()
        return ahead, h, h1 * h

    def _calc_reference(self, context, output: BasicVector) -> None:
        theta = self.estimate(self._state_port.Eval(context),
                              float(self._near_port.Eval(context)[0]))
        n3 = 3 * self._n
        value = output.get_mutable_value()
        value[:n3] = self.point.joint_reference(self.predict(theta, context.get_time()))
        value[n3] = theta


def add_profile_reference(builder: DiagramBuilder, reference: ProfileReference,
                          state: OutputPort, period: float
                          ) -> tuple[OutputPort, ZeroOrderHold]:
    """Adds ``reference``, fed by the plant's ``state`` port, the split of
    its output, and the hold that feeds it its last sample's estimate.

    Returns:
        The joint-reference port (3n), and the hold: its state [rad] is the
        last sample's estimate, unwrapped since the start of a motion.
    """
    n = reference.point.n
    builder.AddNamedSystem("reference", reference)
    split = builder.AddNamedSystem("reference_split", Demultiplexer([3 * n, 1]))
    hold = builder.AddNamedSystem("last_estimate", ZeroOrderHold(period, 1))
    builder.Connect(state, reference.GetInputPort("state"))
    builder.Connect(reference.GetOutputPort("reference"), split.get_input_port())
    builder.Connect(split.get_output_port(1), hold.get_input_port())
    builder.Connect(hold.get_output_port(), reference.GetInputPort("last_estimate"))
    return split.get_output_port(0), hold


def feedback_gain(kp: np.ndarray, kd: np.ndarray, delay: float) -> np.ndarray:
    """The (3n, 5n) matrix that maps (q, q_dot, q_ref, v_ref, a_ref) to the
    state predicted over ``delay`` d [s] and the commanded acceleration:

        q_p = q + q_dot d + a_ref d^2 / 2,   v_p = q_dot + a_ref d,
        vdot = a_ref - Kp (q_p - q_ref) - Kd (v_p - v_ref)

    with the gains Kp [1/s^2], Kd [1/s] per joint."""
    n = len(kp)
    eye, zero = np.eye(n), np.zeros((n, n))
    Kp, Kd = np.diag(kp), np.diag(kd)
    predicted = np.block([[eye, delay * eye, zero, zero, 0.5 * delay ** 2 * eye],
                          [zero, eye, zero, zero, delay * eye]])
    # a_ref - Kp (P_q x - q_ref) - Kd (P_v x - v_ref), x the whole input.
    selected = np.block([[zero, zero, Kp, Kd, eye]])
    vdot = selected - np.hstack([Kp, Kd]) @ predicted
    return np.vstack([predicted, vdot])


class PathController(Diagram):
    """The docs/method.md §5.1 inverse-dynamics controller with its output delay.

    Ports: input ``state`` (q, q_dot of the plant), input ``joint_reference``
    (q_ref, v_ref, a_ref at the time the torque acts: a PathReference's);
    output ``torque`` [N m], the command computed ``delay_samples`` samples
    ago, and ``command``, the one it computes now (before the delay).
    """

    def __init__(self, robot: Robot, friction: Friction, settings: ExecutionData):
        """``robot`` is the controller's model (kept alive here: Drake's
        controller holds it by reference); ``friction`` its friction, used
        in the smooth variant (execution/settings.py, execution_friction)."""
        super().__init__()
        c = settings.controller
        n = robot.plant.num_positions()
        self.robot = robot
        self.period = c.period_s
        self._slots = c.delay_samples + 1   # the delay's state: [oldest, ..., newest]
        builder = DiagramBuilder()
        inputs = builder.AddNamedSystem("inputs", Multiplexer([2 * n, 3 * n]))
        feedback = builder.AddNamedSystem("feedback", MatrixGain(
            feedback_gain(*settings.gains(n), settings.delay)))
        split = builder.AddNamedSystem("predicted_state_and_acceleration",
                                       Demultiplexer([2 * n, n]))
        dynamics = builder.AddNamedSystem("inverse_dynamics", InverseDynamics(robot.plant))
        # Both inputs carry the velocity at entries n..2n-1: the predicted state
        # (then the commanded acceleration) or the joint reference.
        feed_forward = builder.AddNamedSystem("friction_feed_forward", friction_system(
            friction, n, 3 * n, n, FrictionSign.FEED_FORWARD))
        total = builder.AddNamedSystem("command", Adder(2, n))
        self._delay = builder.AddNamedSystem(
            "delay", DiscreteTimeDelay(c.period_s, c.delay_samples, n))
        builder.ExportInput(inputs.get_input_port(0), "state")
        builder.ExportInput(inputs.get_input_port(1), "joint_reference")
        builder.Connect(inputs.get_output_port(), feedback.get_input_port())
        builder.Connect(feedback.get_output_port(), split.get_input_port())
        builder.Connect(split.get_output_port(0), dynamics.GetInputPort("estimated_state"))
        builder.Connect(split.get_output_port(1), dynamics.GetInputPort("desired_acceleration"))
        if settings.friction_velocity is FrictionVelocity.MEASURED:
            builder.Connect(feedback.get_output_port(), feed_forward.get_input_port(0))
        else:
            builder.ConnectInput("joint_reference", feed_forward.get_input_port(0))
        builder.Connect(dynamics.GetOutputPort("generalized_force"), total.get_input_port(0))
        builder.Connect(feed_forward.get_output_port(0), total.get_input_port(1))
        builder.Connect(total.get_output_port(), self._delay.get_input_port())
        builder.ExportOutput(self._delay.get_output_port(), "torque")
        builder.ExportOutput(total.get_output_port(), "command")
        builder.BuildInto(self)

    def fill(self, root_context, torque: np.ndarray) -> None:
        """Sets every slot of the delay to ``torque`` (the start of a motion)."""
        self._delay.GetMyMutableContextFromRoot(root_context).SetDiscreteState(
            np.tile(torque, self._slots))
