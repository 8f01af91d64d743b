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
3. **Re-planned with the model's energy** (:func:`refine`): at its chosen
   T, the path and its timing together, the true energy the cost, kept
   where the dense check holds and it spends less.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.math import BsplineBasis
from pydrake.planning import KinematicTrajectoryOptimization
from pydrake.solvers import SnoptSolver, Solve, SolverOptions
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
# Points of t at which a move's re-planning (refine) holds its torque and sums its energy.
REFINE_SAMPLES = 30
# SNOPT's major iterations for a move's re-planning. Measured on the demo's ten
# moves: 20 give 2.41 J of the 2.76 J that solving to the end gives, in 6.9 s
# against 36 s (one process); 40 give 2.65 J in 11.7 s.
REFINE_ITERATIONS = 20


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

    @staticmethod
    def through(points: list[np.ndarray]) -> "AirPath":
        """``MoveJ`` through zones: from rest at ``points[0]`` to rest at
        ``points[-1]`` [rad], passing near the one or two points between
        without stopping -- the cubic B-spline whose control polygon holds
        each end three times (at rest, without acceleration) and each point
        between twice (with one, the middles of its two legs beside it). On
        the clamped uniform basis the curve passes within a sixth of the
        step before a doubled control point of it: the controller's zone, in
        joint space. None between: :meth:`line`."""
        points = [np.asarray(p, float) for p in points]
        first, *via, last = points
        if not via:
            return AirPath.line(first, last)
        if len(via) == 1:
            v = via[0]
            between = [0.5 * (first + v), v, v, 0.5 * (v + last)]
        elif len(via) == 2:
            between = [via[0], via[0], via[1], via[1]]
        else:
            raise ValueError(f"a MoveJ through at most two points, got {len(via)}")
        # (CONTROL_POINTS = 10: three at each end, four between.)
        return AirPath.of(np.column_stack([first] * 3 + between + [last] * 3))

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
    _rest_to_rest(kto, task, start, end)
    kto.AddPathEnergyCost(1.0)
    _hold_clearance(kto, task, placement)
    guess = np.linspace(start, end, CONTROL_POINTS).T                  # the straight line
    kto.SetInitialGuess(BsplineTrajectory(kto.basis(),
                                          list(guess.T.reshape(CONTROL_POINTS, n, 1))))
    result = Solve(kto.prog())
    if not result.is_success():
        raise AirMoveError(f"no collision-free path found from {np.degrees(start).round(1)} to "
                           f"{np.degrees(end).round(1)} deg "
                           f"({result.get_solution_result().name})")
    return _at_rest(result.GetSolution(kto.control_points()), start, end)


def _at_rest(points: np.ndarray, start: np.ndarray, end: np.ndarray) -> AirPath:
    """The path of a solved program's control points (n, m) [rad], its ends
    set exactly: three control points equal at each end are rest without
    acceleration there (the clamped cubic basis), what the program held to
    its tolerance."""
    points = np.array(points, float)
    points[:, :3], points[:, -3:] = np.asarray(start)[:, None], np.asarray(end)[:, None]
    return AirPath.of(points)


def _rest_to_rest(kto: KinematicTrajectoryOptimization, task: Task, start: np.ndarray,
                  end: np.ndarray) -> None:
    """The move's ends held at ``start`` and ``end`` at rest and without
    acceleration, its path inside the joint range (the B-spline's convex hull)."""
    n = len(start)
    lower, upper = task.arm.joint_range(task.robot)
    kto.AddPositionBounds(lower[:n], upper[:n])
    kto.AddPathPositionConstraint(start, start, 0.0)
    kto.AddPathPositionConstraint(end, end, 1.0)
    zero = np.zeros(n)
    for s in (0.0, 1.0):
        kto.AddPathVelocityConstraint(zero, zero, s)
        kto.AddPathAccelerationConstraint(zero, zero, s)


def _basis_weights(basis, s: np.ndarray, order: int) -> np.ndarray:
    """(K, m): the order-th derivative in s of a cubic B-spline on ``basis``
    at ``s`` (K,) is this times its control points (linear in them)."""
    m = basis.num_basis_functions()
    out = np.zeros((len(s), m))
    for i in range(m):
        unit = BsplineTrajectory(basis, [np.array([[1.0 if j == i else 0.0]]) for j in range(m)])
        curve = unit.MakeDerivative(order) if order else unit
        out[:, i] = [curve.value(x)[0, 0] for x in s]
    return out


def _joints_at(c, n: int, weights: np.ndarray, scale: float = 1.0):
    """scale * weights @ C^T (K, n) for the control points C (n, m) Drake
    passes column by column (x[m n + j] = C[j, m]): for floats, floats and
    None; for AutoDiffXd, a Dual over x and the chain d x / d (the program's
    variables)."""
    if c.dtype != object:
        C = np.asarray(c, float).reshape(-1, n).T
        return scale * weights @ C.T, None
    C = ExtractValue(c).reshape(-1, n).T
    # d q[k, i] / d x: weights[k, m] where x is point m's joint i.
    grad = np.einsum("km,ij->kimj", weights, np.eye(n)).reshape(len(weights), n, C.size)
    return dual.Dual(scale * weights @ C.T, scale * grad), ExtractGradient(c)


def _autodiff(d: dual.Dual, chain: np.ndarray) -> np.ndarray:
    """A Dual over the control points as AutoDiffXd over the program's variables."""
    return InitializeAutoDiff(d.value.ravel(), d.grad.reshape(d.value.size, -1) @ chain).ravel()


def _hold_clearance(kto: KinematicTrajectoryOptimization, task: Task,
                    placement: Placement) -> None:
    """Every watched pair of the arm's collision model at least the task's
    clearance apart at COLLISION_SAMPLES points of s (their derivatives
    through the collision model's own)."""
    n = kto.num_positions()
    collision = task.arm.collision(task)
    weights = _basis_weights(kto.basis(), np.linspace(0.0, 1.0, COLLISION_SAMPLES), 0)

    def clearances(c):
        q, chain = _joints_at(c, n, weights)
        d = collision.clearances(q, placement)
        return d.ravel() if chain is None else _autodiff(d, chain)
    pairs = len(task.arm.collision_pairs(task.robot))
    rows = COLLISION_SAMPLES * pairs
    kto.get_mutable_prog().AddConstraint(
        clearances, np.full(rows, task.clearance), np.full(rows, np.inf),
        kto.control_points().T.reshape(-1), description="air move clearance")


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


def refine(task: Task, placement: Placement, move: AirPath, duration: float) -> AirPath:
    """Step 3: the move re-planned at its chosen ``duration`` [s] with the
    robot model's energy as the cost: the program of step 1 (rest to rest,
    the joint range, the clearance) over q(t), a cubic B-spline over [0, T]
    from ``move``, with the joint speed bounds (KTO's velocity bounds) and
    the torque bounds held and the true energy least -- the plant's torque
    with the smooth friction, |.| smoothed by the task's
    power.true_energy_smoothing_W, on REFINE_SAMPLES points, their
    derivatives through the plant by autodiff, at most REFINE_ITERATIONS
    iterations. Kept where its path stays in the joint range and, timed on
    the dense CHECK_POINTS, it keeps every limit and spends less true energy
    than ``move``; else ``move`` is."""
    n = len(move.start)
    kto = KinematicTrajectoryOptimization(n, CONTROL_POINTS, 4, duration)
    _rest_to_rest(kto, task, move.start, move.end)
    kto.AddDurationConstraint(duration, duration)
    speed = task.robot.speed_bounds(n)
    kto.AddVelocityBounds(-speed, speed)
    # No joint accelerates harder than on the kinematic path: the controller
    # tracks the re-planned move as closely (measured on the two-bead test
    # cycle: without this bound an approach move's TCP error rose from 0.7 to
    # 2.1 mm for 1 J).
    _, _, _, ddr = move.samples()
    harder = np.max(np.abs(ddr), axis=0) / duration ** 2
    kto.AddAccelerationBounds(-harder, harder)
    _hold_clearance(kto, task, placement)
    s = np.linspace(0.0, 1.0, REFINE_SAMPLES)
    weights = [_basis_weights(kto.basis(), s, order) for order in range(3)]
    step = np.full(len(s), duration / (len(s) - 1))                    # trapezoid rule in t
    step[[0, -1]] *= 0.5
    dynamics = task.arm.grid_dynamics(task.robot, REFINE_SAMPLES)
    friction = task.robot.friction.over(n)
    bounded = min(n, len(task.robot.torque_max))
    last: dict = {}

    def motion(c):
        # One evaluation's energy and torque, shared by the cost and the constraint.
        key = (ExtractValue(c) if c.dtype == object else np.asarray(c, float)).tobytes()
        key += bytes([c.dtype == object])
        if key not in last:
            q, chain = _joints_at(c, n, weights[0])
            v, _ = _joints_at(c, n, weights[1], 1.0 / duration)
            a, _ = _joints_at(c, n, weights[2], 1.0 / duration ** 2)
            tau = dynamics.inverse_dynamics(q, v, a) + friction_torque(
                friction, v, FrictionModel.SMOOTH, direction=a)
            p = power(tau * v, task.power, task.true_energy_smoothing)
            last.clear()
            last[key] = ((p * step).sum(), tau[:, :bounded], chain)
        return last[key]

    def cost(c):
        energy, _, chain = motion(c)
        return energy if chain is None else _autodiff(energy.reshape(1), chain)[0]

    def torque(c):
        _, tau, chain = motion(c)
        return tau.ravel() if chain is None else _autodiff(tau, chain)

    prog = kto.get_mutable_prog()
    control = kto.control_points()
    variables = control.T.reshape(-1)
    prog.AddCost(cost, variables, description="air move energy")
    prog.AddConstraint(torque, np.tile(task.robot.torque_min[:bounded], len(s)),
                       np.tile(task.robot.torque_max[:bounded], len(s)), variables,
                       description="air move torque")
    prog.SetInitialGuess(control, move.points())
    prog.SetInitialGuess(kto.duration(), duration)
    options = SolverOptions()
    options.SetOption(SnoptSolver().solver_id(), "Major iterations limit", REFINE_ITERATIONS)
    result = Solve(prog, None, options)
    # The last iterate, whether or not the solve ended at its limit: it is kept
    # only where the dense check below passes.
    refined = _at_rest(result.GetSolution(control), move.start, move.end)
    lower, upper = task.arm.joint_range(task.robot)
    _, r, _, _ = refined.samples()
    if np.any(r < lower[:n]) or np.any(r > upper[:n]):
        return move
    before, after = (timings(task, placement, m, [duration])[0] for m in (move, refined))
    return refined if after.feasible(task.clearance) and after.energy < before.energy else move


def least_duration(task: Task, move: AirPath) -> float:
    """The shortest duration [s] the joint speed bounds allow the move."""
    _, _, dr, _ = move.samples()
    speed = task.robot.speed_bounds(dr.shape[1])
    return float(np.max(np.abs(dr) / speed))
