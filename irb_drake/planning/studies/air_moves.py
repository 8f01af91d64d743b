"""The moves through the air between a work cycle's beads (docs/method.md §8).

An air move goes from rest at one joint configuration to rest at another:
from home to a bead's approach point, from the approach point down to the
bead's start and back up (the approach and retract moves), from one bead's
approach point to the next one's, back home.

1. **The path** r(s), s in [0, 1]: a cubic B-spline in joint space by
   Drake's ``KinematicTrajectoryOptimization`` -- its ends at the two
   configurations, at rest and without acceleration (r' = r'' = 0 at s = 0
   and 1: a controller's jerk-limited start and stop), inside the joint range (the
   B-spline's convex hull), every watched pair of the arm's collision model
   at least the task's clearance apart at :data:`COLLISION_SAMPLES` points
   of s, the path's energy (the sum of the squared control-point steps)
   least.
2. **Its timing**: q(t) = r(t / T) over a duration T. Per T, the torque
   M q_ddot + C q_dot + g + friction from the plant and the true energy
   (the task's power model, exact |.|) on :data:`CHECK_POINTS` points, and
   the dense check of the joint speed and torque bounds and the clearance.
   The energy is not monotone in T (docs/method.md §8): cycle_order.py
   picks each move's T within the cycle's window.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.math import BsplineBasis
from pydrake.planning import KinematicTrajectoryOptimization
from pydrake.solvers import Solve
from pydrake.trajectories import BsplineTrajectory

from irb_drake.planning.problem.energy import power
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.task import Task
from irb_drake.robot import dual
from irb_drake.robot.friction import FrictionModel, friction_torque

# Control points of an air move's B-spline (cubic): enough to bend around a
# box, few enough to solve in a fraction of a second.
CONTROL_POINTS = 10
# Points of s at which the path's clearances are held in its program.
COLLISION_SAMPLES = 24
# Points of a timed move on which its energy and limits are computed.
CHECK_POINTS = 400


class AirMoveError(RuntimeError):
    """No collision-free path between two configurations (one line: why)."""


@dataclasses.dataclass(frozen=True)
class Timed:
    """An air move's path at one duration (SI units)."""
    duration: float              # [s]
    energy: float                # true energy [J]
    speed_margin: float          # least |q_dot| bound - |q_dot| over the move [rad/s]
    torque_margin: float         # least margin to the torque bounds [N m]
    clearance: float             # least clearance of any watched pair [m]

    def feasible(self, clearance: float) -> bool:
        """Whether it keeps the speed and torque bounds and ``clearance`` [m]."""
        return self.speed_margin >= 0 and self.torque_margin >= 0 and self.clearance >= clearance


@dataclasses.dataclass(frozen=True)
class AirPath:
    """An air move's path r(s) from ``start`` to ``end`` [rad]."""
    start: np.ndarray
    end: np.ndarray
    path: BsplineTrajectory      # r(s), s in [0, 1]

    def samples(self, points: int = CHECK_POINTS) -> tuple[np.ndarray, ...]:
        """s (N,) and r, r', r'' (N, n) at ``points`` points from 0 to 1."""
        s = np.linspace(0.0, 1.0, points)
        r = np.array([self.path.value(x).ravel() for x in s])
        d1, d2 = self.path.MakeDerivative(1), self.path.MakeDerivative(2)
        return (s, r, np.array([d1.value(x).ravel() for x in s]),
                np.array([d2.value(x).ravel() for x in s]))

    def points(self) -> np.ndarray:
        """The path's control points (n, m) [rad]."""
        return np.hstack(self.path.control_points())

    @staticmethod
    def of(points: np.ndarray) -> "AirPath":
        """The path of control points (n, m) [rad] on the clamped uniform
        cubic basis over s in [0, 1] (the program's, and MoveJ's)."""
        points = np.asarray(points, float)
        basis = BsplineBasis(4, points.shape[1])
        columns = [points[:, i:i + 1] for i in range(points.shape[1])]
        return AirPath(points[:, 0], points[:, -1], BsplineTrajectory(basis, columns))

    @staticmethod
    def line(start: np.ndarray, end: np.ndarray) -> "AirPath":
        """The straight line in joint space from ``start`` to ``end`` [rad],
        at rest and without acceleration at both -- as a controller's
        jerk-limited profile starts and stops -- (its control points on the
        line, the first three and the last three equal): ``MoveJ``'s path."""
        start, end = np.asarray(start, float), np.asarray(end, float)
        w = np.concatenate([[0.0, 0.0], np.linspace(0.0, 1.0, CONTROL_POINTS - 4), [1.0, 1.0]])
        return AirPath.of(start[:, None] + (end - start)[:, None] * w[None, :])

    def reversed(self) -> "AirPath":
        """The same path run from ``end`` to ``start``: r(1 - s)."""
        points = self.path.control_points()[::-1]
        return AirPath(self.end, self.start, BsplineTrajectory(self.path.basis(), points))


def plan_path(task: Task, placement: Placement, start: np.ndarray, end: np.ndarray
              ) -> AirPath:
    """Step 1: the least-energy collision-free path from ``start`` to
    ``end`` (joint angles [rad], the task's arm) at the part's ``placement``.

    Raises:
        AirMoveError: the program finds no such path.
    """
    n = len(start)
    kto = KinematicTrajectoryOptimization(n, CONTROL_POINTS, 4, 1.0)
    lower, upper = task.arm.joint_range(task.robot)
    kto.AddPositionBounds(lower[:n], upper[:n])
    kto.AddPathPositionConstraint(start, start, 0.0)
    kto.AddPathPositionConstraint(end, end, 1.0)
    zero = np.zeros(n)
    kto.AddPathVelocityConstraint(zero, zero, 0.0)
    kto.AddPathVelocityConstraint(zero, zero, 1.0)
    kto.AddPathAccelerationConstraint(zero, zero, 0.0)
    kto.AddPathAccelerationConstraint(zero, zero, 1.0)
    kto.AddPathEnergyCost(1.0)
    collision = task.arm.collision(task)
    basis = kto.basis()
    s = np.linspace(0.0, 1.0, COLLISION_SAMPLES)
    # q(s_k) = sum_i B_i(s_k) c_i: linear in the control points c (n, m).
    weights = np.array([[basis.EvaluateBasisFunctionI(i, x) for i in range(CONTROL_POINTS)]
                        for x in s])                                   # (K, m)
    # dq[k, i] / dx, x the control points point by point (x[m n + j] = c[j, m]).
    grad_q = np.einsum("km,ij->kimj", weights, np.eye(n)).reshape(len(s), n, n * CONTROL_POINTS)

    def clearances(c):
        # Drake passes the control points column by column (n rows, m columns).
        values = ExtractValue(c).reshape(-1) if c.dtype == object else np.asarray(c, float)
        C = values.reshape(CONTROL_POINTS, n).T
        q = weights @ C.T                                              # (K, n)
        if c.dtype != object:
            return collision.clearances(q, placement).ravel()
        d = collision.clearances(dual.Dual(q, grad_q), placement)
        return InitializeAutoDiff(d.value.ravel(), d.grad.reshape(-1, n * CONTROL_POINTS)
                                  @ ExtractGradient(c)).ravel()
    pairs = len(task.arm.collision_pairs(task.robot))
    control = kto.control_points()
    kto.get_mutable_prog().AddConstraint(
        clearances, np.full(len(s) * pairs, task.clearance), np.full(len(s) * pairs, np.inf),
        control.T.reshape(-1), description="air move clearance")
    guess = np.linspace(start, end, CONTROL_POINTS).T                  # the straight line
    kto.SetInitialGuess(BsplineTrajectory(basis, list(guess.T.reshape(CONTROL_POINTS, n, 1))))
    result = Solve(kto.prog())
    if not result.is_success():
        raise AirMoveError(f"no collision-free path found from {np.degrees(start).round(1)} to "
                           f"{np.degrees(end).round(1)} deg "
                           f"({result.get_solution_result().name})")
    points = result.GetSolution(control)                               # (n, m)
    return AirPath(np.asarray(start, float), np.asarray(end, float),
                   BsplineTrajectory(basis, [points[:, i:i + 1] for i in range(CONTROL_POINTS)]))


def timings(task: Task, placement: Placement, move: AirPath, durations) -> list[Timed]:
    """Step 2: ``move`` over each of ``durations`` [s], q(t) = r(t / T). The
    path's torque coefficients and clearances are computed once: with
    theta_dot = 1 / T and theta_ddot = 0 the rigid-body torque is
    b / T^2 + c (dynamics.PathTorque), friction added per duration."""
    s, r, dr, ddr = move.samples()
    n = r.shape[1]
    torque = task.arm.grid_dynamics(task.robot, 40).along_path(r, dr, ddr)
    clear = task.arm.collision(task).clearances(r, placement)
    least_clearance = float(np.min(clear)) if clear.size else np.inf
    friction = task.robot.friction.over(n)
    speed = task.robot.speed_bounds(n)
    # The torque bounds the robot file gives (joints 1-3, or all six).
    bounded = min(n, len(task.robot.torque_max))
    lower, upper = task.robot.torque_min[:bounded], task.robot.torque_max[:bounded]
    out = []
    for duration in durations:
        v, a = dr / duration, ddr / duration ** 2
        tau = torque.b / duration ** 2 + torque.c + friction_torque(
            friction, v, FrictionModel.EXACT, direction=a)
        p = power(tau * v, task.power)
        energy = float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(s * duration)))
        margin = np.minimum(tau[:, :bounded] - lower, upper - tau[:, :bounded])
        out.append(Timed(float(duration), energy, float(np.min(speed - np.abs(v))),
                         float(np.nanmin(margin)) if np.isfinite(margin).any() else np.inf,
                         least_clearance))
    return out


def least_duration(task: Task, move: AirPath) -> float:
    """The shortest duration [s] the joint speed bounds allow the move."""
    _, _, dr, _ = move.samples()
    speed = task.robot.speed_bounds(dr.shape[1])
    return float(np.max(np.abs(dr) / speed))
