"""Closed-form kinematics of the IRB 1600 (docs/method.md §2.1, thesis chapter 3).

Every function is written with numpy operations only, so it works for float
arrays and for :class:`~irb_drake.robot.dual.Dual` arrays (the planner
differentiates the path IK with respect to the placement); the IK takes one
point (3,) or many (N, 3) at once. Lengths in m, angles in rad.

Arm-plane geometry used throughout (q1 = 0, looking along -y): the shoulder
(joint 2) is at radius a1 and height d1; the lower arm of length a2 makes the
angle q2 with the vertical (forward positive); the forearm, from the elbow to
the wrist centre (d4) or the flange (d4 + d6, simplified robot), points at the
elevation -(q2 + q3).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from irb_drake.robot import dual
from irb_drake.robot.data import RobotModel

ELBOW_UP = "elbow_up"
ELBOW_DOWN = "elbow_down"
BRANCHES = (ELBOW_UP, ELBOW_DOWN)


class UnreachableError(ValueError):
    """A target the arm cannot reach; the message names it and the miss."""


def dh_rotation(theta, alpha: float):
    """Rot_z(theta) Rot_x(alpha), the rotation of (3.1): (3, 3), or (..., 3, 3)
    for an array ``theta`` (floats or Duals)."""
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    zero = 0.0 * ct
    return dual.stack([dual.stack([ct, -st * ca, st * sa], axis=-1),
                       dual.stack([st, ct * ca, -ct * sa], axis=-1),
                       dual.stack([zero, zero + sa, zero + ca], axis=-1)], axis=-2)


def dh_transform(theta, d, a, alpha) -> np.ndarray:
    """A_i = Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha) (3.1), 4x4 (or
    (..., 4, 4) for an array ``theta``), floats."""
    theta = np.asarray(theta, float)
    A = np.zeros(theta.shape + (4, 4))
    A[..., :3, :3] = dh_rotation(theta, alpha)
    A[..., :3, 3] = np.stack([a * np.cos(theta), a * np.sin(theta), d + 0.0 * theta], axis=-1)
    A[..., 3, 3] = 1.0
    return A


def dh_frames(model: RobotModel, q) -> list:
    """Poses X_0i of DH frames 0..6 in the base frame, as 4x4 arrays.

    ``q`` has 6 entries, or 3 for the planning robot (joints 4-6 held at 0).
    """
    q = list(q) + [0.0] * (len(model.dh_d) - len(q))
    frames = [np.eye(4)]
    for i, qi in enumerate(q):
        A = dh_transform(qi + model.dh_theta_offset[i], model.dh_d[i],
                         model.dh_a[i], model.dh_alpha[i])
        frames.append(frames[-1] @ A)
    return frames


def flange_pose(model: RobotModel, q) -> np.ndarray:
    """X_06, the flange pose (4x4) by the DH product (3.1)-(3.2)."""
    return dh_frames(model, q)[-1]


def forearm_length(model: RobotModel) -> float:
    """d = d4 + d6 [m]: elbow to flange of the simplified robot (3.3)."""
    return float(model.dh_d[3] + model.dh_d[5])


def tcp_position(model: RobotModel, q):
    """TCP (flange) position of the simplified robot, closed form (3.8)-(3.10).

    Args:
        q: joints 1-3 [rad], (3,) or (N, 3); joints 4-6 are held at 0.
    Returns:
        (x, y, z) in the base frame [m], shaped like ``q``.
    """
    a1, d1, a2 = model.dh_a[0], model.dh_d[0], model.dh_a[1]
    d = forearm_length(model)
    q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
    radial = a1 + a2 * np.sin(q2) + d * np.cos(q2 + q3)
    z = d1 + a2 * np.cos(q2) - d * np.sin(q2 + q3)
    return dual.stack([radial * np.cos(q1), radial * np.sin(q1), z], axis=-1)


def tcp_point(model: RobotModel, q) -> tuple[float, float, float]:
    """:func:`tcp_position` of one configuration, joints 1-3 of ``q`` [rad],
    in Python floats: the same (3.8)-(3.10) for the controller's sample,
    where numpy's overhead on single numbers is most of the cost.

    Returns:
        (x, y, z) in the base frame [m].
    """
    a1, d1, a2 = float(model.dh_a[0]), float(model.dh_d[0]), float(model.dh_a[1])
    d = forearm_length(model)
    q1, q2, q3 = float(q[0]), float(q[1]), float(q[2])
    radial = a1 + a2 * math.sin(q2) + d * math.cos(q2 + q3)
    return (radial * math.cos(q1), radial * math.sin(q1),
            d1 + a2 * math.cos(q2) - d * math.sin(q2 + q3))


def shoulder_distance(model: RobotModel, p):
    """Distance [m] from the shoulder (joint 2's axis) to TCP points p (N, 3),
    in the arm plane: the l of (4.5)-(4.11)."""
    rho = np.sqrt(p[..., 0] ** 2 + p[..., 1] ** 2)
    return np.sqrt((rho - model.dh_a[0]) ** 2 + (p[..., 2] - model.dh_d[0]) ** 2)


def reachable_distances(model: RobotModel, forearm: float | None = None
                        ) -> tuple[float, float]:
    """The shoulder distances [m] the end of a forearm of length d can have,
    |d - a2|..a2 + d: the simplified robot's TCP (d = d4 + d6, the default),
    or the wrist centre (d = d4)."""
    a2 = float(model.dh_a[1])
    d = forearm_length(model) if forearm is None else forearm
    return abs(d - a2), a2 + d


def _arm_plane_ik(model: RobotModel, p, d: float, branch: str):
    """Joints 1-3 that put the end of a forearm of length ``d`` at ``p``.

    ``p`` is one point (3,) or points (N, 3); the result has the same shape.
    The path IK (4.5)-(4.11) and the wrist-centre IK (3.12)-(3.21). The angle
    at the shoulder, asin(d sin(theta_m) / l) in (4.8), is taken as
    atan2(d sin(theta_m), a2 - d cos(theta_m)), which is the same where the
    asin is valid and stays right when that angle exceeds 90 deg.

    Raises:
        UnreachableError: naming the first point out of reach.
    """
    if branch not in BRANCHES:
        raise ValueError(f"unknown IK branch {branch!r}; use one of {BRANCHES}")
    a1, d1, a2 = model.dh_a[0], model.dh_d[0], model.dh_a[1]
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    rho = np.sqrt(x * x + y * y)
    theta_f = np.arctan2(d1 - z, rho - a1)
    l_sq = (rho - a1) ** 2 + (d1 - z) ** 2
    cos_m = (a2 * a2 + d * d - l_sq) / (2.0 * a2 * d)
    c = np.atleast_1d(dual.value(cos_m))
    bad = np.flatnonzero(~(np.abs(c) <= 1.0))
    if len(bad):
        point = np.atleast_2d(dual.value(p))[bad[0]]
        l = float(np.sqrt(np.atleast_1d(dual.value(l_sq))[bad[0]]))
        miss = l - (a2 + d) if c[bad[0]] < -1.0 else abs(d - a2) - l
        raise UnreachableError(
            f"point ({point[0]:.4f}, {point[1]:.4f}, {point[2]:.4f}) m is out of "
            f"reach by {miss * 1e3:.1f} mm (shoulder distance {l * 1e3:.1f} mm, "
            f"reachable {abs(d - a2) * 1e3:.1f}..{(a2 + d) * 1e3:.1f} mm)")
    theta_m = np.arccos(cos_m)
    shoulder = np.arctan2(d * np.sin(theta_m), a2 - d * np.cos(theta_m))
    q1 = np.arctan2(y, x)
    if branch == ELBOW_UP:
        theta_b = shoulder - theta_f
        return dual.stack([q1, np.pi / 2 - theta_b, np.pi / 2 - theta_m], axis=-1)
    theta_b = -shoulder - theta_f
    return dual.stack([q1, np.pi / 2 - theta_b, theta_m - 1.5 * np.pi], axis=-1)


def tcp_ik(model: RobotModel, p, branch: str = ELBOW_UP):
    """Joints 1-3 of the simplified robot with its TCP at ``p`` (4.5)-(4.11);
    ``p`` is (3,) or (N, 3).

    Raises:
        UnreachableError: naming the point and by how far it misses.
    """
    return _arm_plane_ik(model, p, forearm_length(model), branch)


@dataclasses.dataclass(frozen=True)
class ArmIkSolution:
    """A 6-joint IK solution; ``singular`` flags q5 = 0 (3.22)-(3.28)."""
    q: np.ndarray
    singular: bool


def arm_ik(model: RobotModel, X_flange: np.ndarray, branch: str = ELBOW_UP,
           wrist_flip: bool = False, singular_tol: float = 1e-9) -> ArmIkSolution:
    """All six joints with the flange at the pose ``X_flange`` (4x4).

    The wrist centre p - d6 z6 gives joints 1-3 (3.12)-(3.21); the wrist
    rotation R_36 = R_03^T R_06 gives joints 4-6 (3.22)-(3.28). With this DH
    table the third column of R_36 is (-s5 c4, -s5 s4, c5) and its third row
    (-s5 c6, s5 s6, c5). At s5 = 0 only q4 + q6 is defined: the solution then
    takes q4 = 0 and says ``singular``. ``wrist_flip`` selects s5 < 0.
    """
    X = np.asarray(X_flange, float)[None]
    q, singular = arm_ik_rows(model, X[:, :3, :3], X[:, :3, 3], branch, wrist_flip,
                              singular_tol)
    return ArmIkSolution(q=q[0], singular=bool(singular[0]))


def _dh_rotations(model: RobotModel, q, first: int = 0):
    """R (N, 3, 3) of DH frame first + k in DH frame ``first`` at rows q
    (N, k) of joints first + 1 .. first + k (floats or Duals): the product
    of the rotations of the transforms (3.1) (:func:`dh_rotation`)."""
    R = None
    for j in range(q.shape[1]):
        i = first + j
        A = dh_rotation(q[:, j] + model.dh_theta_offset[i], model.dh_alpha[i])
        R = A if R is None else R @ A
    return R


def arm_ik_rows(model: RobotModel, R06, p06, branch: str = ELBOW_UP, wrist_flip: bool = False,
                singular_tol: float = 1e-9):
    """:func:`arm_ik` at flange rotations R06 (N, 3, 3) and positions p06
    (N, 3), floats or Duals (a placement being differentiated): joints (N, 6)
    [rad] and which rows are singular (N,) (bool).

    Raises:
        UnreachableError: naming the first wrist centre out of reach.
    """
    p_wrist = p06 - model.dh_d[5] * R06[:, :, 2]
    q123 = _arm_plane_ik(model, p_wrist, float(model.dh_d[3]), branch)
    R36 = dual.swap_last(_dh_rotations(model, q123)) @ R06
    s5 = np.sqrt(R36[:, 0, 2] ** 2 + R36[:, 1, 2] ** 2) * (-1.0 if wrist_flip else 1.0)
    singular = np.abs(dual.value(s5)) < singular_tol
    safe = dual.where(singular, 1.0, s5)
    q5 = np.arctan2(s5, R36[:, 2, 2])
    q4 = dual.where(singular, 0.0, np.arctan2(-R36[:, 1, 2] / safe, -R36[:, 0, 2] / safe))
    # Where singular, q4 = 0 and q6 from R_56 = R_35^T R_36 (a turn about z6).
    R56 = dual.swap_last(_dh_rotations(model, dual.stack([q4, q5], axis=1), first=3)) @ R36
    q6 = dual.where(singular, np.arctan2(R56[:, 1, 0], R56[:, 0, 0]),
                    np.arctan2(R36[:, 2, 1] / safe, -R36[:, 2, 0] / safe))
    return dual.stack([q123[:, 0], q123[:, 1], q123[:, 2], q4, q5, q6], axis=1), singular


def arm_ik_many(model: RobotModel, X_flange: np.ndarray, branch: str = ELBOW_UP,
                wrist_flip: bool = False, singular_tol: float = 1e-9) -> np.ndarray:
    """:func:`arm_ik` at many flange poses (N, 4, 4) at once: joints (N, 6)
    [rad], a singular pose solved as arm_ik solves it.

    Raises:
        UnreachableError: naming the first wrist centre out of reach.
    """
    X = np.asarray(X_flange, float)
    return arm_ik_rows(model, X[:, :3, :3], X[:, :3, 3], branch, wrist_flip, singular_tol)[0]


class WristError(ValueError):
    """A six-axis joint path the wrist cannot hold through a lap (one line:
    the point and the joint)."""


def arm_path_ik(model: RobotModel, X_flange: np.ndarray, branch: str = ELBOW_UP,
                wrist_flip: bool = False, q5_margin: float = 0.0) -> np.ndarray:
    """All six joints (N, 6) [rad] at the flange poses ``X_flange`` (N, 4, 4)
    of one closed lap, sampled in order, with the arm's configuration held
    through it (:func:`hold_configuration`).

    Raises:
        UnreachableError: a pose out of the arm's reach.
        WristError: as hold_configuration.
    """
    return hold_configuration(model, arm_ik_many(model, X_flange, branch, wrist_flip),
                              q5_margin)


def hold_configuration(model: RobotModel, q: np.ndarray, q5_margin: float = 0.0) -> np.ndarray:
    """The IK solutions ``q`` (N, 6) [rad] of one closed lap, sampled in
    order, of one elbow and one wrist branch, as the arm follows them
    (docs/method.md §6.3): q5 at least ``q5_margin`` [rad] from the q5 = 0
    singularity, and every axis followed continuously from point to point
    (never wrapped), each lap starting where the last ended. Of each axis's
    whole turns, the one within its range whose largest |q| is least is
    taken. A new array; ``q`` is left as it was.

    Raises:
        WristError: q5 within the margin of 0 at a point; an axis that turns
            a full turn a lap (repeated laps would wind it up, e.g. axis 6
            under a tool that turns with the path) or that leaves its range.
    """
    q = np.array(q, float)
    near_zero = np.flatnonzero(np.abs(q[:, 4]) < q5_margin)
    if near_zero.size:
        k = int(near_zero[np.argmin(np.abs(q[near_zero, 4]))])
        raise WristError(f"point {k} of {len(q)}: q5 = {math.degrees(q[k, 4]):.2f} deg is within "
                         f"the margin of {math.degrees(q5_margin):g} deg of the wrist "
                         f"singularity q5 = 0")
    q = nearest_turns(model, follow_lap(q))
    for j in range(q.shape[1]):
        x = q[:, j]
        over = np.maximum(model.q_lower[j] - x, x - model.q_upper[j])
        if over.max() > 1e-9:
            k = int(np.argmax(over))
            raise WristError(f"point {k} of {len(q)}: axis {j + 1} at {math.degrees(x[k]):.1f} "
                             f"deg leaves its range [{math.degrees(model.q_lower[j]):g}, "
                             f"{math.degrees(model.q_upper[j]):g}] deg")
    return q


def follow_lap(q: np.ndarray) -> np.ndarray:
    """Joint rows ``q`` (N, n) [rad] of one closed lap, sampled in order, each
    axis followed continuously from point to point (never wrapped).

    Raises:
        WristError: an axis that turns a full turn a lap (repeated laps
            would wind it up).
    """
    turned = np.unwrap(np.asarray(q, float), axis=0)
    for j in range(turned.shape[1]):
        # The step from the last point back to the first closes the lap.
        closing = turned[0, j] - turned[-1, j]
        if abs(closing - np.angle(np.exp(1j * closing))) > np.pi:   # a whole turn off
            raise WristError(f"axis {j + 1} turns {math.degrees(turned[-1, j] - turned[0, j]):.0f}"
                             f" deg over the lap and does not come back: repeated laps would "
                             f"wind it up")
    return turned


def _range_overs(model: RobotModel, turned: np.ndarray, j: int) -> tuple[list, list]:
    """The followed lap ``turned`` (N,) of axis j shifted by whole turns, and
    by how much each shift leaves the axis's range [rad] (<= 0: inside)."""
    shifts = [turned - 2 * np.pi * k for k in range(-2, 3)]
    return [max(model.q_lower[j] - x.min(), x.max() - model.q_upper[j]) for x in shifts], shifts


def nearest_turns(model: RobotModel, q: np.ndarray) -> np.ndarray:
    """The followed lap ``q`` (N, n) (:func:`follow_lap`) with each axis at
    the whole turn within its range whose largest |q| is least; where none
    is within it, the one that leaves it least (which hold_configuration
    refuses, and from which a solver's joint-range limit can come back)."""
    q = np.array(q, float)
    for j in range(q.shape[1]):
        over, shifts = _range_overs(model, q[:, j], j)
        inside = [x for x, o in zip(shifts, over) if o <= 1e-9]
        q[:, j] = (min(inside, key=lambda x: float(np.abs(x).max())) if inside
                   else shifts[int(np.argmin(over))])
    return q
