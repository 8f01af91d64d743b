"""RAPID export (docs/method.md §5.2): the baseline as a RAPID programmer writes it for
the task's shape, and the optimised trajectory as a joint table an external
controller replays.

Every plan gets a ``wobjdata`` work object per baseline placement:
``wobj_abb_same_plane`` is the optimised placement (its user frame the path
frame: origin the centre, axes R_x(gamma) R_y(-alpha) R_z(beta)), and
``wobj_abb_horizontal`` the horizontal one around the same centre. The
robtargets are written in the work object's frame, so their positions are
the shape's own coordinates: a user's existing MoveL/MoveC program for the
part runs in the optimised plane by naming ``\\WObj:=wobj_abb_same_plane``.

The moves of one lap are the path's own (Path.moves): two MoveC for a circle;
MoveL along each edge and a MoveC per corner for a rounded polygon; MoveL
through points within ``chord_tolerance_mm`` for a spline or a contour. Each
move gets ``\\T:=`` its share of the lap time, the share of the path length
it covers: constant TCP speed at the baseline's lap time.

CHOICE (the method names no orientation): the tool is held constant in the
work object, its z axis into the workpiece along the plane's normal, tilted
by ``tool_tilt`` about the plane's y axis, toward whichever side keeps the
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
the joint ranges), never wrapped into (-180, 180]. The confdata is each
placement's own, so the two procedures have their own targets (the same
positions).
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
from pydrake.math import RotationMatrix

from irb_drake.planning.paths import Move, MoveKind, Path
from irb_drake.planning.placement import Placement
from irb_drake.robot import dual
from irb_drake.robot.data import RobotModel
from irb_drake.robot.kinematics import ELBOW_UP, arm_ik, dh_frames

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


def tool_rotation(tilt: float = 0.0) -> np.ndarray:
    """The constant tool orientation in the work object (path) frame: z into
    the plane, tilted by ``tilt`` [rad] about the plane's y axis; x along x."""
    R = RotationMatrix.MakeYRotation(tilt).matrix()
    return np.column_stack([R[:, 0], -R[:, 1], -R[:, 2]])


def _quaternion(R: np.ndarray) -> np.ndarray:
    q = RotationMatrix(R).ToQuaternion()
    return np.array([q.w(), q.x(), q.y(), q.z()])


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


def target_thetas(moves: list[Move]) -> list[float]:
    """theta [rad] of every target of one lap of ``moves``: the start, then each
    move's via (circular moves) and end; the last end (2 pi) is the start again."""
    thetas = [0.0]
    for move in moves:
        if move.via is not None:
            thetas.append(move.via)
        thetas.append(move.to)
    return thetas[:-1]


def robtargets(model: RobotModel, path: Path, placement: Placement, prefix: str,
               tilt: float, thetas: list[float]) -> list[RobTarget]:
    """The robtargets at ``thetas`` in the work object of ``placement``, the
    wrist followed continuously from the first (which takes the solution
    nearest q4 = q6 = 0).

    Raises:
        UnreachableError: a target the 6-joint arm cannot reach.
        ValueError: a target with no solution within the joint ranges.
    """
    local = tool_rotation(tilt)
    R = dual.value(placement.rotation()) @ local
    quaternion = _quaternion(local)
    shape = path.local(np.asarray(thetas, float)).p
    world = path.tcp(np.asarray(thetas, float), placement).p
    previous = np.zeros(6)
    targets = []
    for k, (s, p) in enumerate(zip(shape, world)):
        X = np.eye(4)
        X[:3, :3], X[:3, 3] = R, p
        options = list(_wrist_options(model, X))
        if not options:
            raise ValueError(f"{prefix}_{k}: no wrist solution within the joint ranges")
        q, singular = min(options, key=lambda o: float(np.abs(o[0] - previous).max()))
        previous = q
        targets.append(RobTarget(name=f"{prefix}_{k}", position_mm=s * 1e3,
                                 quaternion=quaternion, confdata=confdata(model, q), joints=q,
                                 singular=singular))
    return targets


def baseline_targets(model: RobotModel, path: Path, placement: Placement, prefix: str,
                     tilt: float, thetas: list[float]) -> tuple[float, list[RobTarget]]:
    """The robtargets (:func:`robtargets`) of the tool tilted +tilt or -tilt
    [rad], whichever keeps the smallest |q5| over the targets largest (a side
    with a target out of the joint ranges loses); (that tilt, its targets).

    Raises:
        ValueError: neither side has every target within the joint ranges.
    """
    sides = []
    for side in (tilt, -tilt):
        try:
            targets = robtargets(model, path, placement, prefix, side, thetas)
        except ValueError:   # a target out of the joint ranges on this side
            continue
        sides.append((min(abs(target.joints[4]) for target in targets), side, targets))
    if not sides:
        raise ValueError(f"{prefix}: no tool tilt of +-{np.degrees(tilt):g} deg has every "
                         f"target within the joint ranges")
    _, side, targets = max(sides, key=lambda entry: entry[0])
    return side, targets


def _wobj_line(name: str, placement: Placement) -> str:
    origin = ",".join(f"{x:.3f}" for x in dual.value(placement.centre()) * 1e3)
    quat = ",".join(f"{x:.8f}" for x in _quaternion(dual.value(placement.rotation())))
    return (f"    PERS wobjdata {name}:=[FALSE,TRUE,\"\",[[{origin}],[{quat}]],"
            f"[[0,0,0],[1,0,0,0]]];")


def _robtarget_line(t: RobTarget) -> str:
    pos = ",".join(f"{x:.3f}" for x in t.position_mm)
    quat = ",".join(f"{x:.8f}" for x in t.quaternion)
    conf = ",".join(str(c) for c in t.confdata)
    return f"    CONST robtarget {t.name}:=[[{pos}],[{quat}],[{conf}],{_EXTAX}];"


def rapid_module(model: RobotModel, path: Path, placements: dict, speed: str, zone: str,
                 tool: str, lap_time: float, tool_tilt: float, tolerance: float,
                 module_name: str = "IrbDrakeBaseline") -> str:
    """The RAPID module text: a work object and one procedure per baseline
    placement, ``lap_time`` [s] a lap, ``tool_tilt`` [rad] as in
    :func:`tool_rotation` (its side chosen per placement), MoveL chords within
    ``tolerance`` [m] of the path."""
    moves = path.moves(tolerance)
    thetas = target_thetas(moves)
    index = {theta: k for k, theta in enumerate(thetas)}
    index[2 * np.pi] = 0        # the lap ends where it started
    kind = path.kind
    lines = [f"MODULE {module_name}",
             "    ! Generated by irb_drake scripts/export_rapid.py: the ABB baseline of a "
             f"{kind} path,",
             f"    ! {path.length() * 1e3:.1f} mm a lap in {lap_time:g} s "
             f"({path.length() * 1e3 / lap_time:.2f} mm/s), {len(moves)} moves; tool tilted "
             f"{np.degrees(tool_tilt):g} deg from the plane's normal.",
             "    ! wobj_abb_same_plane is the optimised placement: a program of the part "
             "runs there with \\WObj:=wobj_abb_same_plane."]
    procs = []
    for name, placement in placements.items():
        wobj = f"wobj_{name}"
        lines.append(_wobj_line(wobj, placement))
        _, targets = baseline_targets(model, path, placement, name, tool_tilt, thetas)
        for t in targets:
            lines.append(_robtarget_line(t))
            if t.singular:
                lines.append(f"    ! {t.name}: wrist singular (q5 = 0)")
        procs += [f"    PROC {name}()",
                  f"        MoveJ {targets[0].name}, {speed}, fine, {tool}\\WObj:={wobj};"]
        start = 0.0
        for move in moves:
            time = f"{speed} \\T:={(move.to - start) / (2 * np.pi) * lap_time:.4f}"
            to = targets[index[move.to]].name
            if move.kind is MoveKind.CIRCULAR:
                via = targets[index[move.via]].name
                procs.append(f"        MoveC {via}, {to}, {time}, {zone}, {tool}\\WObj:={wobj};")
            else:
                procs.append(f"        MoveL {to}, {time}, {zone}, {tool}\\WObj:={wobj};")
            start = move.to
        procs.append("    ENDPROC")
    lines += procs + ["ENDMODULE", ""]
    return "\n".join(lines)
