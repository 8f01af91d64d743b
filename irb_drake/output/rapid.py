"""RAPID export (SPEC 4.2): the baseline circle as the thesis programmed it,
and the optimised trajectory as a joint table an external controller replays.

The module has, per baseline plane, four robtargets at theta = 0, 90, 180,
270 deg and two MoveC (through 90 to 180, through 270 to 0), ``v100``,
``\\T:=`` half the lap, ``z10``, ``tool0``.

CHOICE (the method names no orientation): the tool is held constant along
the circle, its z axis into the workpiece along the plane's normal, tilted by
``tool_tilt`` about the plane's y axis, toward whichever side keeps the
wrist further from its q5 = 0 singularity (with the flange normal to a plane
that faces the robot, the forearm points almost along the tool and q5 stays
near 0, where axis 4 spins). Every target is checked by the 6-joint IK
(3.12)-(3.28); its confdata follows the ABB manual's definition:

* cf1, cf4, cf6: the quadrant of axis 1, 4, 6, floor(q / 90 deg), so 0..90 deg
  is 0 and -90..0 deg is -1;
* cfx, the configuration code 0..7: 4 if the wrist centre is behind axis 1,
  plus 2 if it is behind the lower arm, plus 1 if axis 5 is negative.

Axes 4 and 6 are followed continuously from target to target (the wrist
branch and the turn of each chosen closest to the previous target within
the joint ranges), never wrapped into (-180, 180].
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
from pydrake.math import RotationMatrix

from irb_drake.planning.paths import Circle, Placement
from irb_drake.robot.data import RobotModel
from irb_drake.robot.kinematics import ELBOW_UP, arm_ik, dh_frames

TARGET_ANGLES_DEG = (0, 90, 180, 270)
_EXTAX = "[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]"


@dataclasses.dataclass(frozen=True)
class RobTarget:
    """A RAPID robtarget: position [mm], quaternion (w, x, y, z), confdata."""
    name: str
    position_mm: np.ndarray
    quaternion: np.ndarray
    confdata: tuple
    joints: np.ndarray           # the 6-joint IK solution [rad]
    singular: bool


def tool_rotation(circle: Circle, placement: Placement, tilt: float = 0.0) -> np.ndarray:
    """Constant tool orientation: z into the plane (tilted by ``tilt`` [rad]
    about the plane's y axis), x along theta = 0."""
    R = placement.rotation() @ RotationMatrix.MakeYRotation(tilt).matrix()
    return np.column_stack([R[:, 0], -R[:, 1], -R[:, 2]])


def confdata(model: RobotModel, q: np.ndarray) -> tuple:
    """ABB confdata (cf1, cf4, cf6, cfx) of the 6 joints q [rad] (module docstring)."""
    cf1, cf4, cf6 = (int(np.floor(q[i] / (np.pi / 2) + 1e-12)) for i in (0, 3, 5))
    frames = dh_frames(model, q)
    wrist = frames[4][:3, 3]                 # the wrist centre (origin of DH frame 4)
    shoulder, elbow = frames[1][:3, 3], frames[2][:3, 3]
    forward = np.array([np.cos(q[0]), np.sin(q[0]), 0.0])   # axis 1's front, in the arm plane
    behind_axis1 = forward @ wrist < 0
    lower_arm = elbow - shoulder
    front_of_lower_arm = forward - (forward @ lower_arm) / (lower_arm @ lower_arm) * lower_arm
    behind_lower_arm = front_of_lower_arm @ (wrist - shoulder) < 0
    cfx = 4 * int(behind_axis1) + 2 * int(behind_lower_arm) + int(q[4] < 0)
    return cf1, cf4, cf6, cfx


def _wrist_options(model: RobotModel, X: np.ndarray):
    """Every 6-joint solution of pose X on the elbow-up branch: both wrist
    branches, each with axes 4 and 6 shifted by whole turns within range."""
    for flip in (False, True):
        solution = arm_ik(model, X, ELBOW_UP, wrist_flip=flip)
        for k4, k6 in itertools.product(range(-2, 3), repeat=2):
            q = solution.q.copy()
            q[3] += 2 * np.pi * k4
            q[5] += 2 * np.pi * k6
            if np.all(q >= model.q_lower - 1e-9) and np.all(q <= model.q_upper + 1e-9):
                yield q, solution.singular


def robtargets(model: RobotModel, circle: Circle, placement: Placement, prefix: str,
               tilt: float) -> list[RobTarget]:
    """The four robtargets of one baseline circle, the wrist followed
    continuously from the first (which takes the solution nearest q4 = q6 = 0).

    Raises:
        UnreachableError: a target the 6-joint arm cannot reach.
        ValueError: a target with no solution within the joint ranges.
    """
    R = tool_rotation(circle, placement, tilt)
    quaternion = RotationMatrix(R).ToQuaternion()
    previous = np.zeros(6)
    targets = []
    for angle in TARGET_ANGLES_DEG:
        p = circle.tcp(np.array([np.radians(angle)]), placement).p[0]
        X = np.eye(4)
        X[:3, :3], X[:3, 3] = R, p
        options = list(_wrist_options(model, X))
        if not options:
            raise ValueError(f"{prefix}_{angle}: no wrist solution within the joint ranges")
        q, singular = min(options, key=lambda o: float(np.abs(o[0] - previous).max()))
        previous = q
        targets.append(RobTarget(
            name=f"{prefix}_{angle}", position_mm=p * 1e3,
            quaternion=np.array([quaternion.w(), quaternion.x(), quaternion.y(), quaternion.z()]),
            confdata=confdata(model, q), joints=q, singular=singular))
    return targets


def baseline_tilt(model: RobotModel, circle: Circle, placement: Placement,
                  tilt: float) -> float:
    """+tilt or -tilt [rad]: the side that keeps the smallest |q5| over the
    targets largest (a side with a target out of the joint ranges loses)."""
    def wrist_margin(t):
        try:
            targets = robtargets(model, circle, placement, "check", t)
        except ValueError:   # a target out of the joint ranges on this side
            return -np.inf
        return min(abs(target.joints[4]) for target in targets)
    return max((tilt, -tilt), key=wrist_margin)


def _robtarget_line(t: RobTarget) -> str:
    pos = ",".join(f"{x:.3f}" for x in t.position_mm)
    quat = ",".join(f"{x:.8f}" for x in t.quaternion)
    conf = ",".join(str(c) for c in t.confdata)
    return f"    CONST robtarget {t.name}:=[[{pos}],[{quat}],[{conf}],{_EXTAX}];"


def rapid_module(model: RobotModel, circle: Circle, placements: dict, speed: str, zone: str,
                 tool: str, segment_time: float, tool_tilt: float,
                 module_name: str = "IrbDrakeBaseline") -> str:
    """The RAPID module text: one procedure per baseline placement
    (``tool_tilt`` [rad] as in :func:`tool_rotation`, its side chosen per plane)."""
    lines = [f"MODULE {module_name}",
             "    ! Generated by irb_drake scripts/export_rapid.py: the ABB baseline circles,",
             f"    ! radius {circle.radius * 1e3:.1f} mm, two MoveC per lap, "
             f"{2 * segment_time:g} s a lap; tool tilted {np.degrees(tool_tilt):g} deg from "
             f"the plane's normal."]
    procs = []
    for name, placement in placements.items():
        tilt = baseline_tilt(model, circle, placement, tool_tilt)
        t0, t90, t180, t270 = robtargets(model, circle, placement, name, tilt)
        for t in (t0, t90, t180, t270):
            lines.append(_robtarget_line(t))
            if t.singular:
                lines.append(f"    ! {t.name}: wrist singular (q5 = 0)")
        procs += [f"    PROC {name}()",
                  f"        MoveJ {t0.name}, {speed}, fine, {tool};",
                  f"        MoveC {t90.name}, {t180.name}, {speed} \\T:={segment_time:g}, "
                  f"{zone}, {tool};",
                  f"        MoveC {t270.name}, {t0.name}, {speed} \\T:={segment_time:g}, "
                  f"{zone}, {tool};",
                  "    ENDPROC"]
    lines += procs + ["ENDMODULE", ""]
    return "\n".join(lines)
