"""The path-parameterised inverse-dynamics controller (SPEC 4.1, (3.61)-(3.66), (5.10)).

Two Drake systems:

* :class:`ProfileReference` -- the path-parameterised timing of a velocity
  profile: from the measured TCP it estimates theta (the path's own
  projection, so any path works) and predicts theta over the controller's
  input-output delay by the Taylor series of theta_dot = h(theta), using the
  exact theta_ddot = h' h and theta_dddot = h'' h^2 + h'^2 h (4.17)-(4.18);
  the neglected fourth-order term is below 1e-8 rad over 12 ms.
* :class:`PathController` -- every sample it computes, for the time its
  torque will act (now + delay),

      tau = M(q) [a - Kp y - Kd w] + C(q, q_dot) q_dot + G(q) + tau_f(q_dot)

  with q_ref = phi(theta), y = q - q_ref, w = q_dot - phi'(theta) theta_dot,
  a = phi'' theta_dot^2 + phi' theta_ddot, for the reference (theta,
  theta_dot, theta_ddot) at its input, and holds it for ``delay_samples``
  samples in its discrete state (a FIFO) before it reaches the output.

CHOICE (the SPEC writes y with the measured q): the measured state is first
predicted over the same delay, q + q_dot d + a d^2 / 2 and q_dot + a d, so that
y and w compare state and reference at the same instant. With the measured q
the feedback would see a permanent lag of q_dot d and drive the arm faster
than the profile, by about Kp d / Kd (24 % with the default gains).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.trajectories import PiecewisePolynomial

from irb_drake.execution.settings import ExecutionData
from irb_drake.planning.joint_path import joint_path
from irb_drake.planning.paths import Placement
from irb_drake.planning.profiles import Profile, time_law
from irb_drake.robot.data import RobotModel
from irb_drake.robot.dynamics import Dynamics
from irb_drake.robot.kinematics import tcp_position

REFERENCE_SIZE = 3  # theta [rad], theta_dot [rad/s], theta_ddot [rad/s^2]


# Knots a lap of the joint path's tables (PathPoint). Measured against the
# joint path itself at 2000 random thetas: circle_r15 phi within 1e-15 rad,
# phi' 3e-15, phi'' 1e-11 rad/rad^2; figure_eight 1e-13, 2e-12, 8e-9;
# rectangle_glue (C2 only: phi''' jumps where a corner blend meets an edge)
# 6e-11, 9e-8, 7e-4.
PATH_TABLE_POINTS = 8192


class PathPoint:
    """phi, phi', phi'' of a path at one theta (any path with ``tcp``).

    The controller asks for them every sample: instead of the IK of one
    point each time, the joint path of a whole lap is computed once
    (vectorised) and held in two of Drake's cubic Hermite splines, through
    (phi, phi') and through (phi', phi'') at PATH_TABLE_POINTS knots, read
    in C++: phi from the first, phi' and phi'' from the second.
    """

    def __init__(self, model: RobotModel, path, placement: Placement, branch: str,
                 table_points: int = PATH_TABLE_POINTS):
        self.path = path
        self.placement = placement
        self.branch = branch
        theta = 2 * np.pi * np.arange(table_points + 1) / table_points
        jp = joint_path(model, path.tcp(np.mod(theta, 2 * np.pi), placement), branch)
        self._position = PiecewisePolynomial.CubicHermite(theta, jp.q.T, jp.dq.T)
        self._slope = PiecewisePolynomial.CubicHermite(theta, jp.dq.T, jp.ddq.T)

    def at(self, theta: float):
        """(phi, phi', phi'') at theta [rad], each (n,)."""
        s = float(np.mod(theta, 2 * np.pi))
        return (self._position.value(s)[:, 0], self._slope.value(s)[:, 0],
                self._slope.EvalDerivative(s, 1)[:, 0])


class ProfileReference(LeafSystem):
    """Reference (theta, theta_dot, theta_ddot) at now + ``lead`` [s] for the
    Fourier profile ``a`` along ``path``, from the measured plant state.

    Time keeping (``time_keeping`` = k in [0, 1], 0 off): the path parameter
    is pulled toward the planned theta(t) of the profile's own time law,
    theta_ref = theta_est + k wrap(theta_plan(t) - theta_est). Without it the
    reference follows the arm wherever it is on the path, so a plant slower
    than the controller's model stretches the lap; with it the position gain
    acts on the time error too, and the lap keeps the plan's time (the arm
    trails by the small angle that makes up the model's torque deficit).
    """

    def __init__(self, model: RobotModel, path, placement: Placement, profile: Profile,
                 a: np.ndarray, lead: float, period: float, time_keeping: float = 0.0,
                 table_points: int = 4096):
        """``period`` [s]: how often the estimate is stored, the controller's sample."""
        super().__init__()
        self._model = model
        self._path = path
        self._placement = placement
        self._profile = profile
        self._a = np.asarray(a, float)
        self._lead = lead
        self._gain = time_keeping
        # The plan's time law t(theta) over one lap, to invert by interpolation.
        self._theta_table, self._t_table = time_law(profile, self._a, table_points)
        self._lap_time = float(self._t_table[-1])
        n = model.num_positioning_joints
        self._n = n
        self.DeclareVectorInputPort("state", 2 * n)
        # The last sample's estimate: each projection looks near it, so that the
        # estimate stays on its branch where a path crosses itself.
        self._last = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._store_estimate)
        # One projection per state, cached by Drake: the reference, the stored
        # estimate and the lap counter all read this port.
        self._estimate_port = self.DeclareVectorOutputPort(
            "theta_estimate", 1, self._calc_estimate)
        self.DeclareVectorOutputPort("reference", REFERENCE_SIZE, self._calc_reference)

    def profile_at(self, theta: float):
        """h, h', h'' at theta."""
        return self._profile.at(self._a, theta)

    def estimate(self, q: np.ndarray, near: float | None = None) -> float:
        """theta of the path point closest to the TCP at joints q (within the
        path's NEAR_WINDOW of ``near`` when given)."""
        return self._path.project(tcp_position(self._model, q), self._placement, near)

    def start(self, context, q: np.ndarray) -> float:
        """Sets the stored estimate for the arm at joints q (the start of a
        motion: the nearest point of the whole path); returns it."""
        theta = self.estimate(q)
        context.SetDiscreteState(self._last, [theta])
        return theta

    def stored_estimate(self, context) -> float:
        """The estimate stored at the last controller sample [rad]."""
        return float(context.get_discrete_state(self._last).get_value()[0])

    def _calc_estimate(self, context, output: BasicVector) -> None:
        q = self.get_input_port(0).Eval(context)[:self._n]
        output.SetAtIndex(0, self.estimate(q, self.stored_estimate(context)))

    def theta_estimate(self, context) -> float:
        """The cached estimate of theta [rad] for the state in ``context``."""
        return float(self._estimate_port.Eval(context)[0])

    def _store_estimate(self, context, discrete_state) -> None:
        discrete_state.set_value(self._last, [self.theta_estimate(context)])

    def planned_theta(self, t: float) -> float:
        """theta [rad] in [0, 2 pi) of the plan's time law at time t [s]."""
        return float(np.interp(np.mod(t, self._lap_time), self._t_table, self._theta_table))

    def predict(self, theta: float, t: float | None = None) -> np.ndarray:
        """(theta, theta_dot, theta_ddot) ``lead`` seconds after ``theta`` at
        time ``t`` (with time keeping, pulled toward the plan at t + lead)."""
        d = self._lead
        h, h1, h2 = self.profile_at(theta)
        ahead = theta + h * d + 0.5 * h1 * h * d ** 2 + (h2 * h ** 2 + h1 ** 2 * h) * d ** 3 / 6
        if self._gain > 0 and t is not None:
            lag = np.mod(self.planned_theta(t + d) - ahead + np.pi, 2 * np.pi) - np.pi
            ahead = ahead + self._gain * lag
        h, h1, _ = self.profile_at(ahead)
        return np.array([ahead, h, h1 * h])

    def _calc_reference(self, context, output: BasicVector) -> None:
        output.SetFromVector(self.predict(self.theta_estimate(context), context.get_time()))


class PathController(LeafSystem):
    """The SPEC 4.1 inverse-dynamics controller with its output delay.

    Ports: input ``state`` (q, q_dot of the plant), input ``reference``
    (theta, theta_dot, theta_ddot at the time the torque acts); output
    ``torque`` [N m], the command computed ``delay_samples`` samples ago.
    """

    def __init__(self, dynamics: Dynamics, point: PathPoint, settings: ExecutionData):
        """``dynamics`` is the controller's model; its friction is used in
        the smooth variant (execution/settings.py, execution_friction)."""
        super().__init__()
        c = settings.controller
        self._dynamics = dynamics
        self._point = point
        self._kp, self._kd = settings.kp, settings.kd
        self._delay = settings.delay
        self._friction_on_reference = c.friction_velocity == "reference"
        self._slots = c.delay_samples + 1   # [computed now, ..., applied now]
        n = dynamics.n
        self._n = n
        self.period = c.period_s
        self.DeclareVectorInputPort("state", 2 * n)
        self.DeclareVectorInputPort("reference", REFERENCE_SIZE)
        self._fifo = self.DeclareDiscreteState(self._slots * n)
        self.DeclarePeriodicDiscreteUpdateEvent(c.period_s, 0.0, self._update)
        self.DeclareVectorOutputPort("torque", n, self._calc_torque,
                                     prerequisites_of_calc={self.xd_ticket()})

    def command(self, x: np.ndarray, reference: np.ndarray) -> np.ndarray:
        """tau [N m] for measured state x and the reference at now + delay."""
        n, d = self._n, self._delay
        theta, theta_dot, theta_ddot = reference
        q_ref, dq, ddq = self._point.at(theta)
        v_ref = dq * theta_dot
        a_ref = ddq * theta_dot ** 2 + dq * theta_ddot
        q = x[:n] + x[n:] * d + 0.5 * a_ref * d ** 2     # predicted over the delay
        v = x[n:] + a_ref * d
        y = q - q_ref
        w = v - v_ref
        vdot = a_ref - self._kp * y - self._kd * w
        v_friction = v_ref if self._friction_on_reference else v
        return (self._dynamics.inverse_dynamics(q, v, vdot, friction=None)
                + self._dynamics.friction_torque(v_friction, "smooth"))

    def fill(self, context, torque: np.ndarray) -> None:
        """Sets every FIFO slot to ``torque`` (the start of a motion)."""
        context.SetDiscreteState(self._fifo, np.tile(torque, self._slots))

    def _update(self, context, discrete_state) -> None:
        x = self.get_input_port(0).Eval(context)
        reference = self.get_input_port(1).Eval(context)
        fifo = context.get_discrete_state(self._fifo).get_value()
        shifted = np.concatenate([self.command(x, reference), fifo[:-self._n]])
        discrete_state.set_value(self._fifo, shifted)

    def _calc_torque(self, context, output: BasicVector) -> None:
        fifo = context.get_discrete_state(self._fifo).get_value()
        output.SetFromVector(fifo[-self._n:])
