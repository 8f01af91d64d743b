"""The joint path of a task's arm on a theta grid, at any placement: one
interface, one class per arm model (docs/method.md §2.1, §6.7).

An :class:`ArmPath` is built once per grid and gives the joint path phi and
its first three theta-derivatives at a placement of floats or of Duals (a
placement being differentiated, planning/optimiser/program.py):

* :class:`ThreeJointPath`, the method's three joints with the TCP at the
  flange: the closed-form IK and its analytic derivatives (joint_path.py);
* :class:`SixJointPath`, all six joints with the task's tool held to the
  path by the orientation rule (orientation.py): the six-joint IK at a
  five-point stencil about each grid point (below).

Six joints, the stencil: phi(theta + s) is the IK along the path's quartic
Taylor polynomial at theta, p + s p' + s^2/2 p'' + s^3/6 p^(3) + s^4/24 p^(4)
(its tangent the polynomial's derivative), at s = -2H .. 2H; central
differences of those five give phi', phi'' and phi^(3) (errors O(H^4),
O(H^4), O(H^2)). The polynomial has the path's own first four derivatives
at theta, so the stencil never straddles a corner's blend (as a stencil
along the path itself would, where its curvature jumps) and phi^(k) is
one-sided there as the three joints' analytic one is. With a lead angle the
tool axis follows the tangent, whose second derivative is p^(4): phi^(3)
has it, and so does the jerk (docs/method.md §6.7).
"""

from __future__ import annotations

import abc
import dataclasses

import numpy as np

from irb_drake.planning.problem.joint_path import JointPath, joint_path
from irb_drake.planning.problem.orientation import tcp_rotations
from irb_drake.planning.problem.paths import TcpJet, place
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.task import Task
from irb_drake.robot import dual
from irb_drake.robot.kinematics import (
    WristError,
    arm_ik_rows,
    flange_pose,
    follow_lap,
    nearest_turns,
    reachable_distances,
    shoulder_distance,
    tcp_point,
    tcp_position,
)

# The stencil's step in theta [rad]. With |q| <= 2 pi a lap, rounding in
# phi''' is at most ~ 1e-16 * 6 * 2 pi / (2 H^3) = 1.5e-5 rad/rad^3; the
# truncation, H^2 / 4 phi^(5), is estimated at ~ 1e-3 at a 5 mm corner (1e-5
# of its phi'''). tests/test_arm6.py holds phi''' to the difference of phi'',
# and phi', phi'' to Drake's kinematics.
STENCIL_STEP = 5e-4
_OFFSETS = np.arange(-2, 3)
# Row k: the weights of phi^(k+1) on phi(theta + j H), j = -2 .. 2, times H^(k+1).
_WEIGHTS = np.array([[1.0, -8.0, 0.0, 8.0, -1.0],
                     [-1.0, 16.0, -30.0, 16.0, -1.0],
                     [-1.0, 2.0, 0.0, -2.0, 1.0]]) / np.array([[12.0], [12.0], [2.0]])


class ArmPath(abc.ABC):
    """The joint path of ``task``'s arm on the grid ``theta`` (N,) [rad]."""

    def __init__(self, task: Task, theta: np.ndarray):
        self.task = task
        self.theta = np.asarray(theta, float)
        self.local = task.path.local(self.theta)   # the path-frame jet: fixed per grid

    @abc.abstractmethod
    def tcp_position(self, q: np.ndarray) -> np.ndarray:
        """The TCP's position (N, 3) [m] in the base frame at joint rows q
        (N, n) (floats): the flange (three joints), the tool's TCP (six)."""

    def tcp_point(self, q: np.ndarray) -> tuple[float, float, float]:
        """:meth:`tcp_position` of one configuration q (n,) [m] (the
        controller's every sample)."""
        return tuple(self.tcp_position(np.asarray(q, float)[None])[0])

    @abc.abstractmethod
    def at(self, placement: Placement) -> JointPath:
        """phi, phi', phi'', phi''' (N, n) [rad] at ``placement`` (floats or
        Duals, the derivatives carried through).

        Raises:
            UnreachableError: a grid point is out of reach.
            WristError: the wrist cannot hold the lap (six joints).
        """

    @abc.abstractmethod
    def many(self, placements: np.ndarray) -> tuple[np.ndarray, JointPath | None]:
        """The joint paths at the free placement values ``placements`` (M,
        k), floats: the indices of those the arm can follow, and their
        paths end to end, (M_kept N, n) each (None where it follows none):
        the search's screening, one plant call per block of points for them
        all."""


class ThreeJointPath(ArmPath):
    """The method's three joints: the closed form (4.5)-(4.15)."""

    def at(self, placement):
        return dataclasses.replace(joint_path(self.task.robot, place(self.local, placement),
                                              self.task.arm.elbow), placement=placement)

    def tcp_position(self, q):
        return tcp_position(self.task.robot, q)

    def tcp_point(self, q):
        # The closed form in Python floats: numpy's overhead on single numbers
        # would be most of the controller's sample.
        return tcp_point(self.task.robot, q)

    def many(self, placements):
        """As ArmPath.many, in one batched IK: every placement's points at
        once, those with a point the IK cannot reach left out first."""
        task = self.task
        M, N = len(placements), len(self.theta)
        placed = place(self.local, task.placement.with_free(placements.T))
        # Each (M, N, 3); with every placement variable fixed, one placement M times.
        jets = TcpJet(*(np.broadcast_to(getattr(placed, f.name), (M, N, 3))
                        for f in dataclasses.fields(TcpJet)))
        # The closed-form IK reaches exactly the shoulder distances in this range.
        near, far = reachable_distances(task.robot)
        reach = shoulder_distance(task.robot, jets.p)
        kept = np.flatnonzero(np.all((reach >= near) & (reach <= far), axis=1))
        if not len(kept):
            return kept, None
        stacked = TcpJet(*(getattr(jets, f.name)[kept].reshape(-1, 3)
                           for f in dataclasses.fields(TcpJet)))
        return kept, joint_path(task.robot, stacked, task.arm.elbow)


class SixJointPath(ArmPath):
    """All six joints, the tool held as the task's tool section says: the
    IK at the stencil of the module docstring."""

    def __init__(self, task: Task, theta: np.ndarray):
        super().__init__(task, theta)
        s = (_OFFSETS * STENCIL_STEP)[:, None, None]          # (5, 1, 1)
        L = self.local
        # The Taylor polynomial at each grid point, in the path frame: (5, N, 3).
        self._points = (L.p + s * L.dp + s ** 2 / 2 * L.ddp + s ** 3 / 6 * L.dddp
                        + s ** 4 / 24 * L.ddddp)
        self._tangents = L.dp + s * L.ddp + s ** 2 / 2 * L.dddp + s ** 3 / 6 * L.ddddp
        # Each axis's value at the first grid point, as the first joint path
        # on this grid took it (nearest_turns): every later one takes the
        # whole turns nearest it, so that a solver's joint path never jumps
        # by a turn between evaluations.
        self._reference: np.ndarray | None = None

    def at(self, placement):
        # A solver's z carries the profile's coefficients too, on which the
        # joint path does not depend: the IK runs on the placement's columns only.
        names = [f.name for f in dataclasses.fields(Placement)]
        values, used, k = dual.restricted([getattr(placement, n) for n in names])
        R_flange, p_flange = self._flange_frames(Placement(**dict(zip(names, values))))
        task = self.task
        q, _ = arm_ik_rows(task.robot, R_flange, p_flange, task.arm.elbow,
                           task.arm.tool.wrist_flip)
        N = len(self.theta)
        q = q + self._turns(dual.value(q).reshape(len(_OFFSETS), N, -1)).reshape(-1, q.shape[1])
        rows = [q[j * N:(j + 1) * N] for j in range(len(_OFFSETS))]
        phi, dq, ddq, dddq = (dual.widened(x, used, k) for x in _stencil_derivatives(rows))
        return JointPath(q=phi, dq=dq, ddq=ddq, dddq=dddq, tcp=place(self.local, placement),
                         placement=placement)

    def _flange_frames(self, placement: Placement):
        """The flange's rotations (5 N, 3, 3) and positions (5 N, 3) [m] that
        hold the tool at the stencil's points at ``placement`` (floats or
        Duals), the stencil's offsets slowest."""
        R = placement.rotation()
        turn = R.T if isinstance(R, dual.Dual) else np.asarray(R, float).T
        points = self._points.reshape(-1, 3) @ turn + placement.centre()
        tangents = self._tangents.reshape(-1, 3) @ turn
        setup = self.task.arm.tool
        return setup.tool.flange_frames(
            tcp_rotations(R, placement.spin, tangents, setup.orientation), points)

    def tcp_position(self, q):
        X_tool = self.task.arm.tool.tool.X_flange_tcp.GetAsMatrix4()
        return np.array([(flange_pose(self.task.robot, row) @ X_tool)[:3, 3]
                         for row in np.atleast_2d(q)])

    def many(self, placements):
        """As ArmPath.many, in one batched IK (the cost of the screening): every
        placement's stencil at once, those with a wrist centre out of reach
        left out first, each placement's turns taken afresh."""
        task = self.task
        model, N, S = task.robot, len(self.theta), len(_OFFSETS)
        frames = [self._flange_frames(task.placement.with_free(row)) for row in placements]
        R_flange = np.array([R for R, _ in frames])                 # (M, 5 N, 3, 3)
        p_flange = np.array([p for _, p in frames])                 # (M, 5 N, 3)
        near, far = reachable_distances(model, float(model.dh_d[3]))
        wrist = shoulder_distance(model, p_flange - model.dh_d[5] * R_flange[..., :, 2])
        kept = np.flatnonzero(np.all((wrist >= near) & (wrist <= far), axis=1))
        q, _ = arm_ik_rows(model, R_flange[kept].reshape(-1, 3, 3), p_flange[kept].reshape(-1, 3),
                           task.arm.elbow, task.arm.tool.wrist_flip)
        held, paths = [], []
        for i, stencil in zip(kept, q.reshape(len(kept), S, N, -1)):
            self._reference = None
            try:
                stencil = stencil + self._turns(stencil)
            except WristError:
                continue
            held.append(i)
            paths.append(_stencil_derivatives(list(stencil)))
        self._reference = None
        if not held:
            return np.array([], int), None
        jets = place(self.local, task.placement.with_free(placements[held].T))
        return np.array(held), JointPath(
            *(np.concatenate([p[order] for p in paths]) for order in range(4)),
            tcp=TcpJet(*(np.broadcast_to(getattr(jets, f.name), (len(held), N, 3)).reshape(-1, 3)
                         for f in dataclasses.fields(TcpJet))))

    def _turns(self, q: np.ndarray) -> np.ndarray:
        """The whole turns (5, N, 6) [rad] to add to the stencil's IK values
        ``q`` (5, N, 6): at the grid points, the lap followed continuously
        (follow_lap, docs/method.md §6.3) at the turns of :attr:`_reference`;
        each stencil point within half a turn of its grid point.

        Raises:
            WristError: an axis winds up over the lap.
        """
        centre = q[2]
        lap = follow_lap(centre)
        if self._reference is None:
            lap = nearest_turns(self.task.robot, lap)
            self._reference = lap[0]
        else:
            lap = lap + 2 * np.pi * np.round((self._reference - lap[0]) / (2 * np.pi))
        near = centre + np.angle(np.exp(1j * (q - centre)))   # each within half a turn
        return near - q + (lap - centre)


def _stencil_derivatives(rows: list) -> tuple:
    """phi, phi', phi'', phi''' (N, n) each from the joints at the stencil's
    five offsets ``rows`` (each (N, n), floats or Duals)."""
    derivatives = [sum(w * row for w, row in zip(weights, rows) if w != 0.0)
                   / STENCIL_STEP ** (order + 1) for order, weights in enumerate(_WEIGHTS)]
    return (rows[2], *derivatives)


def joint_path_of(task: Task, placement: Placement, theta: np.ndarray) -> JointPath:
    """phi and its derivatives of ``task``'s arm at ``placement`` on ``theta`` (once)."""
    return task.arm.path(task, theta).at(placement)
