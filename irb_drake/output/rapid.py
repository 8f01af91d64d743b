"""RAPID export (docs/method.md §5.2): the baseline as a RAPID programmer writes it for
the task's shape, and the optimised trajectory as a joint table an external
controller replays.

The module (:func:`rapid_module`) holds, per baseline placement the arm can
make, a ``wobjdata`` work object (``wobj_<prefix>_same_plane`` is the
optimised placement: its user frame the path frame, origin the centre, axes
R_x(gamma) R_y(-alpha) R_z(beta); ``..._horizontal`` and the others their
own), its robtargets in the work object's frame -- their positions are the
shape's own coordinates, so a user's existing MoveL/MoveC program for the
part runs in the optimised plane by naming its work object -- and two
procedures: ``<prefix>_<baseline>_lap``, the moves of one lap, and
``<prefix>_<baseline>``, which goes to the start once (MoveJ ... fine) and
runs laps in a WHILE loop, each lap flowing into the next through its
zones. ``main`` runs the first baseline. Every declared name starts with the
prefix (the task's name by default), so modules of several tasks can share
a controller task (one of them with ``main``).

The moves of one lap are the path's own (Path.moves): two MoveC for a
circle; for a rounded polygon, MoveL along each edge and biarcs (MoveC
pairs) over each corner, tangent to the edges and to each other, within
the chord tolerance of the blend; MoveL through points within the chord
tolerance for a spline or a contour. Each move gets ``\\T:=`` its share of
the lap time, the share of the lap's length it covers (constant TCP speed
at the baseline's lap time), rounded so that the values add up to the lap
to 0.1 ms; each move's zone is the settings' zone, or the largest of the
controller's zones within half of the shorter move it joins.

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
placement's own, so each baseline has its own targets (the same positions).

A tool the task's arm holds (the six-axis cell's ``tool`` section)
replaces that choice (:class:`HeldTool` in place of :class:`TiltedTool0`): the module declares the tool as a ``tooldata`` (its TCP frame,
mass and centre of mass from the tool file), every move names it, and each
target holds the tool as the plan does (docs/method.md §6.2: on the plane's
inward normal at the task's lead toward the travel, spun by the placement's
spin), on the task's wrist branch: its orientation is the TCP frame's at the
path point, in the work object.

A work cycle's module (:func:`cycle_module`, six axes) holds the whole
planned cycle: each bead a lap procedure written as above, in the part's
one work object, and the moves between them as MoveAbsJ through joint
targets on their planned paths (:func:`move_targets`).
"""

from __future__ import annotations

import dataclasses
import itertools
import re

import numpy as np
from pydrake.math import RotationMatrix

from irb_drake.execution.motions import CURRENT, FLAT_LEAST_ENERGY, HORIZONTAL, SAME_PLANE
from irb_drake.execution.settings import RapidData
from irb_drake.planning.problem.arm import ToolSetup
from irb_drake.planning.problem.cycle import Cycle
from irb_drake.planning.problem.orientation import tcp_poses
from irb_drake.planning.problem.paths import Move, MoveKind, Path
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.studies.air_moves import AirPath
from irb_drake.planning.studies.cycle import energy_of, run_task, time_of
from irb_drake.robot import dual
from irb_drake.robot.data import RobotModel
from irb_drake.robot.kinematics import ELBOW_UP, arm_ik, dh_frames
from irb_drake.robot.tool import Tool
from irb_drake.robot.units import MM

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


def _wrist_options(model: RobotModel, X: np.ndarray, flips=(False, True)):
    """Every 6-joint solution of flange pose X on the elbow-up branch: the
    wrist branches ``flips``, each with axes 4 and 6 shifted by whole turns
    within range."""
    for flip in flips:
        solution = arm_ik(model, X, ELBOW_UP, wrist_flip=flip)
        for k4, k6 in itertools.product(range(-2, 3), repeat=2):
            q = solution.q.copy()
            q[3] += 2 * np.pi * k4
            q[5] += 2 * np.pi * k6
            if np.all(q >= model.q_lower - 1e-9) and np.all(q <= model.q_upper + 1e-9):
                yield q, solution.singular


def _followed(model: RobotModel, prefix: str, points: np.ndarray, flanges: np.ndarray,
              quaternions: np.ndarray, flips=(False, True)) -> list[RobTarget]:
    """The robtargets ``<prefix>_<k>`` at ``points`` (path frame [m], (n, 3))
    with the flange at ``flanges`` (n, 4, 4) and the TCP's orientation in the
    work object ``quaternions`` (n, 4), the wrist (branches ``flips``)
    followed continuously from the first, which takes the solution nearest
    q4 = q6 = 0.

    Raises:
        ValueError: a target with no solution within the joint ranges.
    """
    previous = np.zeros(6)
    targets = []
    for k, (s, X, quaternion) in enumerate(zip(points, flanges, quaternions)):
        options = list(_wrist_options(model, X, flips))
        if not options:
            raise ValueError(f"{prefix}_{k}: no wrist solution within the joint ranges")
        q, singular = min(options, key=lambda o: float(np.abs(o[0] - previous).max()))
        previous = q
        targets.append(RobTarget(name=f"{prefix}_{k}", position_mm=np.asarray(s) * 1e3,
                                 quaternion=quaternion, confdata=confdata(model, q), joints=q,
                                 singular=singular))
    return targets


def robtargets(model: RobotModel, placement: Placement, prefix: str, tilt: float,
               points: np.ndarray) -> list[RobTarget]:
    """The robtargets at ``points`` (path frame [m], (n, 3)) in the work
    object of ``placement``, named ``<prefix>_<k>``, tool0 held at
    :func:`tool_rotation` of ``tilt``, the wrist followed continuously
    (:func:`_followed`).

    Raises:
        UnreachableError: a target the 6-joint arm cannot reach.
        ValueError: a target with no solution within the joint ranges.
    """
    local = tool_rotation(tilt)
    R_placement = dual.value(placement.rotation())
    shape = np.asarray(points, float)
    X = np.tile(np.eye(4), (len(shape), 1, 1))
    X[:, :3, :3] = R_placement @ local
    X[:, :3, 3] = shape @ R_placement.T + dual.value(placement.centre())
    return _followed(model, prefix, shape, X, np.tile(_quaternion(local), (len(shape), 1)))


def held_targets(model: RobotModel, path: Path, placement: Placement, prefix: str,
                 held: ToolSetup, points: np.ndarray) -> list[RobTarget]:
    """The robtargets at ``points`` (path frame [m], (n, 3), in the order of
    the lap) with the six-axis cell's tool held as ``held`` says (module
    docstring): each TCP frame the orientation rule's (planning/problem/orientation.py)
    at the path point nearest the target, on the task's wrist branch,
    followed continuously (:func:`_followed`).

    Raises:
        UnreachableError: a target the 6-joint arm cannot reach.
        ValueError: a target with no solution within the joint ranges.
    """
    shape = np.asarray(points, float)
    theta = [path.project_local(shape[0])]
    for s in shape[1:]:
        theta.append(path.project_local(s, theta[-1]))
    X = tcp_poses(path, placement, np.array(theta), held.orientation)
    R_placement = dual.value(placement.rotation())
    X[:, :3, 3] = shape @ R_placement.T + dual.value(placement.centre())   # the targets' own
    quaternions = np.array([_quaternion(R_placement.T @ R) for R in X[:, :3, :3]])
    return _followed(model, prefix, shape, held.tool.flange_pose(X), quaternions,
                     (held.wrist_flip,))


def tooldata_line(name: str, tool: Tool) -> str:
    """The RAPID ``tooldata`` of ``tool``: held by the robot, its TCP frame in
    the flange frame [mm], its mass [kg] and centre of mass [mm] (the tool
    file gives no inertia: a point mass, the axes of moment the flange's)."""
    X = tool.X_flange_tcp
    tcp = ",".join(f"{x:.3f}" for x in X.translation() * 1e3)
    quat = ",".join(f"{x:.8f}" for x in _quaternion(X.rotation().matrix()))
    com = ",".join(f"{x:.3f}" for x in np.asarray(tool.com) * 1e3)
    return (f"    PERS tooldata {name}:=[TRUE,[[{tcp}],[{quat}]],"
            f"[{tool.mass:g},[{com}],[1,0,0,0],0,0,0]];")


def baseline_targets(model: RobotModel, placement: Placement, prefix: str, tilt: float,
                     points: np.ndarray) -> tuple[float, list[RobTarget]]:
    """The robtargets (:func:`robtargets`) of the tool tilted +tilt or -tilt
    [rad], whichever keeps the smallest |q5| over the targets largest (a side
    with a target out of the joint ranges loses); (that tilt, its targets).

    Raises:
        ValueError: neither side has every target within the joint ranges.
    """
    sides = []
    for side in (tilt, -tilt):
        try:
            targets = robtargets(model, placement, prefix, side, points)
        except ValueError:   # a target out of the joint ranges on this side
            continue
        sides.append((min(abs(target.joints[4]) for target in targets), side, targets))
    if not sides:
        raise ValueError(f"{prefix}: no tool tilt of +-{np.degrees(tilt):g} deg has every "
                         f"target within the joint ranges")
    _, side, targets = max(sides, key=lambda entry: entry[0])
    return side, targets


# ------------------------------------------------------------------- tool


@dataclasses.dataclass(frozen=True)
class TiltedTool0:
    """The targets of a module whose task holds no tool: the style's tool
    (tool0 by default) tilted from the plane's normal toward the side that
    keeps q5 clear (module docstring, :func:`baseline_targets`)."""
    style: "RapidStyle"

    def tool_name(self, prefix: str) -> str:
        return self.style.tool

    def header(self) -> str:
        return f"tool tilted {np.degrees(self.style.tool_tilt):g} deg from the plane's normal."

    def declarations(self, name: str) -> list[str]:
        return []

    def targets(self, model: RobotModel, path: Path, placement: Placement, prefix: str,
                points: np.ndarray) -> list[RobTarget]:
        return baseline_targets(model, placement, prefix, self.style.tool_tilt, points)[1]


@dataclasses.dataclass(frozen=True)
class HeldTool:
    """The targets of a module whose task's arm holds ``setup``'s tool to the
    path: declared as a tooldata and held as the plan holds it
    (:func:`held_targets`)."""
    setup: ToolSetup

    def tool_name(self, prefix: str) -> str:
        return f"tool_{prefix}"

    def header(self) -> str:
        return (f"tool {self.setup.tool.name}, on the plane's normal at a lead of "
                f"{np.degrees(self.setup.orientation.lead):g} deg.")

    def declarations(self, name: str) -> list[str]:
        return [tooldata_line(name, self.setup.tool)]

    def targets(self, model, path, placement, prefix, points):
        return held_targets(model, path, placement, prefix, self.setup, points)


# ------------------------------------------------------------------- module


@dataclasses.dataclass(frozen=True)
class RapidStyle:
    """How the module is written (execution.yaml's ``rapid``, in SI): speed,
    zone and tool data names, the tool's tilt [rad], the chord tolerance [m],
    the controller's zones: name -> radius [m] (``zone`` one of them), and a
    cycle's joint chord tolerance [rad]."""
    speed: str
    zone: str
    tool: str
    tool_tilt: float
    tolerance: float
    zones: dict
    joint_tolerance: float

    @staticmethod
    def of(r: RapidData) -> "RapidStyle":
        """The style execution.yaml's ``rapid`` section ``r`` gives (its units
        converted)."""
        return RapidStyle(speed=r.speed, zone=r.zone, tool=r.tool,
                          tool_tilt=np.radians(r.tool_tilt_deg),
                          tolerance=r.chord_tolerance_mm * MM,
                          zones={name: radius * MM for name, radius in r.zones_mm.items()},
                          joint_tolerance=np.radians(r.joint_chord_tolerance_deg))


#: a RAPID identifier: a letter, then letters, digits and underscores, at most 32
IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,31}")
#: the longest prefix that keeps every name the module declares a RAPID identifier
PREFIX_LENGTH = 16
#: each baseline's part of the names the module declares
BASELINE_NAMES = {SAME_PLANE: "same_plane", HORIZONTAL: "horizontal",
                  FLAT_LEAST_ENERGY: "flat_least", CURRENT: "current"}


def rapid_prefix(task_name: str) -> str:
    """The prefix of every name a task's module declares: the task's name
    with every other character an underscore, a leading 'T' before a
    digit, at most PREFIX_LENGTH characters."""
    name = re.sub(r"[^A-Za-z0-9_]", "_", task_name) or "task"
    if not name[0].isalpha():
        name = "T" + name
    return name[:PREFIX_LENGTH]


def lap_points(path: Path, moves: list[Move]) -> tuple[np.ndarray, list[tuple]]:
    """The targets of one lap of ``moves`` -- the start (``path.local(0)``),
    then each move's via (circular moves) and end, the last end (the start
    again) dropped -- and each move's (via index or None, end index)."""
    start = path.local(np.array([0.0])).p[0]
    points, indices = [start], []
    for k, move in enumerate(moves):
        via = None
        if move.via is not None:
            points.append(move.via)
            via = len(points) - 1
        if k == len(moves) - 1:     # the lap closes where it started
            indices.append((via, 0))
        else:
            points.append(move.to)
            indices.append((via, len(points) - 1))
    return np.array(points), indices


def move_times(lengths: np.ndarray, lap_time: float) -> np.ndarray:
    """Each move's \\T [s] at constant TCP speed: its share of the lap's length,
    rounded to 0.1 ms so that the rounded values add up to the lap (the
    cumulative times are rounded, not each share)."""
    ends = np.round(np.cumsum(lengths) / np.sum(lengths) * lap_time, 4)
    ends[-1] = round(lap_time, 4)
    return np.diff(np.concatenate([[0.0], ends]))


def move_zones(lengths: np.ndarray, style: RapidStyle) -> list[str]:
    """The zone of each move's end: the style's zone, or the largest of the
    controller's zones within half of the shorter of the moves it joins
    (this one and the next; the last joins the next lap's first); ``fine``
    where none is."""
    out = []
    for k, length in enumerate(lengths):
        limit = min(style.zones[style.zone], 0.5 * min(length, lengths[(k + 1) % len(lengths)]))
        fitting = [(radius, name) for name, radius in style.zones.items() if radius <= limit]
        out.append(max(fitting)[1] if fitting else "fine")
    return out


@dataclasses.dataclass(frozen=True)
class Lap:
    """One lap of a path as RAPID moves (:func:`lap_of`): the moves, the
    target points (path frame [m]), each move's (via, end) index into them,
    its \\T [s] and its zone."""
    moves: list
    points: np.ndarray
    indices: list
    times: np.ndarray
    zones: list


def lap_of(path: Path, style: RapidStyle, lap_time: float) -> Lap:
    """The lap of ``path`` at constant TCP speed in ``lap_time`` [s]
    (:func:`lap_points`, :func:`move_times`, :func:`move_zones`)."""
    moves = path.moves(style.tolerance)
    points, indices = lap_points(path, moves)
    starts = [points[0]] + [m.to for m in moves[:-1]]
    lengths = np.array([m.length(a) for m, a in zip(moves, starts)])
    return Lap(moves, points, indices, move_times(lengths, lap_time), move_zones(lengths, style))


def lap_lines(lap: Lap, targets: list[RobTarget], speed: str, tool: str,
              zones: list[str] | None = None) -> list[str]:
    """The MoveC/MoveL of ``lap`` through ``targets``, each with its \\T, its
    zone (or ``zones``' where given) and ``tool`` (with its work object)."""
    out = []
    for move, (via, to), time, zone in zip(lap.moves, lap.indices, lap.times,
                                           zones or lap.zones):
        timed = f"{speed} \\T:={time:.4f}"
        if move.kind is MoveKind.CIRCULAR:
            out.append(f"        MoveC {targets[via].name}, {targets[to].name}, {timed}, "
                       f"{zone}, {tool};")
        else:
            out.append(f"        MoveL {targets[to].name}, {timed}, {zone}, {tool};")
    return out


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


def _check_names(names: list[str]) -> None:
    """Raises ValueError naming the first name that is no RAPID identifier."""
    for name in names:
        if not IDENTIFIER.fullmatch(name):
            raise ValueError(f"{name!r} is no RAPID identifier (a letter, then letters, "
                             f"digits and _, at most 32): choose a shorter --name")


def rapid_module(model: RobotModel, path: Path, placements: dict, style: RapidStyle,
                 lap_time: float, prefix: str, with_main: bool = True,
                 held: ToolSetup | None = None) -> str:
    """The RAPID module text (module docstring): a work object, the targets
    and two procedures per baseline placement (``placements``: baseline name
    -> placement), ``lap_time`` [s] a lap, every declared name starting with
    ``prefix``; with a ``main`` that runs the first baseline's laps unless
    ``with_main`` is False; the tool ``held`` by the task's arm, where it
    holds one, declared and held as the plan holds it (else the style's
    tool, tilted).

    Raises:
        ValueError: a declared name is no RAPID identifier, or a target has
            no solution within the joint ranges.
        UnreachableError: a target the arm cannot reach.
    """
    lap = lap_of(path, style, lap_time)
    points = lap.points
    module = f"{prefix}_baseline"
    procedures = {name: f"{prefix}_{BASELINE_NAMES[name]}" for name in placements}
    # The one place that tells a held tool from tool0 (planning/problem/arm.py's Arm.held).
    rule = TiltedTool0(style) if held is None else HeldTool(held)
    tool_name = rule.tool_name(prefix)
    _check_names([module, tool_name, *(f"wobj_{p}" for p in procedures.values()),
                  *(f"{p}_lap" for p in procedures.values()),
                  *(f"{p}_{len(points) - 1}" for p in procedures.values())])
    lines = [f"MODULE {module}",
             "    ! Generated by irb_drake (irb-drake export-rapid): the ABB baseline of a "
             f"{path.kind} path,",
             f"    ! {path.length() * 1e3:.1f} mm a lap in {lap_time:g} s "
             f"({path.length() * 1e3 / lap_time:.2f} mm/s), {len(lap.moves)} moves; "
             + rule.header(),
             "    ! Each baseline: PROC <name> goes to its start once and runs laps of "
             "PROC <name>_lap without stopping."]
    lines += rule.declarations(tool_name)
    body = []
    for name, placement in placements.items():
        proc, wobj = procedures[name], f"wobj_{procedures[name]}"
        lines.append(f"    ! {proc}: {name}")
        lines.append(_wobj_line(wobj, placement))
        targets = rule.targets(model, path, placement, proc, points)
        for t in targets:
            lines.append(_robtarget_line(t))
            if t.singular:
                lines.append(f"    ! {t.name}: wrist singular (q5 = 0)")
        tool = f"{tool_name}\\WObj:={wobj}"
        body += [f"    PROC {proc}_lap()", *lap_lines(lap, targets, style.speed, tool)]
        body += ["    ENDPROC",
                 f"    PROC {proc}()",
                 f"        MoveJ {targets[0].name}, {style.speed}, fine, {tool};",
                 "        WHILE TRUE DO",
                 f"            {proc}_lap;",
                 "        ENDWHILE",
                 "    ENDPROC"]
    if with_main and placements:
        body += ["    PROC main()", f"        {procedures[next(iter(placements))]};",
                 "    ENDPROC"]
    return "\n".join(lines + body + ["ENDMODULE", ""])


def joint_run_module(name: str, q: np.ndarray, spacing: float, zone: str) -> str:
    """A RAPID module that runs joint positions ``q`` (N, 6) [rad], one
    every ``spacing`` [s], as MoveAbsJ to each with its time (\\T) and
    ``zone``: procedure ``name``_run from the first row (reached with a fine
    stop) to the last. The excitation run's module (docs/user_guide.md)."""
    lines = [f"MODULE {name}", f"  ! Written by irb-drake excitation: {len(q)} joint targets, "
             f"one every {spacing * 1e3:.0f} ms (extax not used)."]
    for k, row in enumerate(q):
        joints = ", ".join(f"{v:.4f}" for v in np.degrees(row))
        lines.append(f"  CONST jointtarget {name}_{k} := [[{joints}], "
                     f"[9E9, 9E9, 9E9, 9E9, 9E9, 9E9]];")
    lines.append(f"  PROC {name}_run()")
    lines.append(f"    MoveAbsJ {name}_0, v100, fine, tool0;")
    for k in range(1, len(q)):
        last = k == len(q) - 1
        lines.append(f"    MoveAbsJ {name}_{k}, v1000 \\T:={spacing:.4f}, "
                     f"{'fine' if last else zone}, tool0;")
    lines += ["  ENDPROC", "ENDMODULE"]
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------- work cycle

# The most joint targets a planned move is written as (move_targets).
MOST_MOVE_TARGETS = 64
# Points of s on which a move's chords are measured against its path.
CHORD_CHECK_POINTS = 1001


def move_targets(path, tolerance: float) -> int:
    """How many joint targets K write the move of ``path`` r(s): at s = k /
    K, k = 1..K, each MoveAbsJ taking T / K (the plan runs r(t / T), uniform
    in s); the fewest (a power of two, at most MOST_MOVE_TARGETS) whose
    straight joint-space chords stay within ``tolerance`` [rad] of r."""
    s = np.linspace(0.0, 1.0, CHORD_CHECK_POINTS)
    r = np.array([path.value(x).ravel() for x in s])
    count = 1
    while count < MOST_MOVE_TARGETS:
        knots = np.linspace(0.0, 1.0, count + 1)
        at = np.array([path.value(x).ravel() for x in knots])
        chords = np.column_stack([np.interp(s, knots, at[:, j]) for j in range(r.shape[1])])
        if np.max(np.abs(chords - r)) <= tolerance:
            break
        count *= 2
    return count


def _jointtarget_line(name: str, q: np.ndarray) -> str:
    joints = ",".join(f"{v:.4f}" for v in np.degrees(q))
    return f"    CONST jointtarget {name}:=[[{joints}],{_EXTAX}];"


def cycle_module(cycle: Cycle, placement: Placement, segments: tuple, style: RapidStyle,
                 prefix: str, with_main: bool = True) -> str:
    """The RAPID module of a planned work cycle (docs/user_guide.md, *Work
    cycles*): the tool's ``tooldata``, the part's ``wobjdata`` (the path
    frame of every bead), the home pose and each move as ``jointtarget``s,
    each bead's robtargets; a procedure per bead (one lap from its start
    back to it, as a task's module writes a lap: MoveL/MoveC at constant
    TCP speed in the plan's lap time of the bead, the last move to a fine
    point) and ``<prefix>_cycle``: home, then every segment in the plan's
    order (a move as MoveAbsJ through joint targets on its planned path,
    :func:`move_targets`, each with its share of the move's time), then the wait
    at home (WaitTime). ``main`` runs the cycle unless ``with_main`` is
    False. Every declared name starts with ``prefix``.

    Raises:
        ValueError: the cycle's arm holds no tool to the path (a three-joint
            cycle plans no wrist angles for its moves), a declared name is no
            RAPID identifier, or a target has no solution within the joint
            ranges.
        UnreachableError: a target the arm cannot reach.
    """
    task = cycle.beads[0].task
    held = task.arm.held
    if held is None:
        raise ValueError(f"{cycle.source}: a {task.arm.name} cycle plans no wrist angles for "
                         f"its moves; plan it with model: arm6 for a RAPID module")
    rule, model = HeldTool(held), task.robot
    tool = rule.tool_name(prefix)
    wobj = f"wobj_{prefix}"
    home, module, run = f"{prefix}_home", f"{prefix}_cycle_module", f"{prefix}_cycle"
    names = [b.name for b in cycle.beads]
    lines = [f"MODULE {module}",
             f"    ! Generated by irb_drake (irb-drake export-rapid): the work cycle {cycle.name},",
             f"    ! {time_of(segments):.2f} s, planned {energy_of(segments):.1f} J; "
             + rule.header(),
             f"    ! Moves: MoveAbsJ through joint targets on each planned path, within "
             f"{np.degrees(style.joint_tolerance):g} deg of it (zone {style.zone}, a fine point "
             f"at its end);",
             "    ! beads: MoveL/MoveC at constant TCP speed in the plan's lap time, from a fine "
             "point to a fine point."]
    lines += rule.declarations(tool)
    lines.append(_wobj_line(wobj, placement))
    lines.append(_jointtarget_line(home, cycle.home))
    body, steps = [], [f"        MoveAbsJ {home}, {style.speed}, fine, {tool};"]
    declared = [module, tool, wobj, home, run]
    for k, s in enumerate(segments):
        if s.profile is not None:                       # a bead
            p = s.profile
            i = names.index(p.name)
            path = run_task(cycle.bead(p.name).task, p.direction).path
            proc = f"{prefix}_bead{i}"
            lap = lap_of(path, style, p.lap_time)
            targets = rule.targets(model, path, placement, f"{prefix}_b{i}", lap.points)
            lines.append(f"    ! {proc}: bead {p.name}, {p.direction.value}, "
                         f"{p.lap_time:.3f} s a lap")
            lines += [_robtarget_line(t) for t in targets]
            declared += [proc, targets[-1].name]
            # The lap ends at rest, where the bead started.
            body += [f"    PROC {proc}()",
                     *lap_lines(lap, targets, style.speed, f"{tool}\\WObj:={wobj}",
                                lap.zones[:-1] + ["fine"]),
                     "    ENDPROC"]
            steps.append(f"        {proc};")
        elif s.points is not None:                      # a planned move
            path = AirPath.of(s.points).path
            count = move_targets(path, style.joint_tolerance)
            steps.append(f"        ! {s.name}: {s.duration:.3f} s")
            for j in range(1, count + 1):
                name = f"{prefix}_m{k}_{j}"
                lines.append(_jointtarget_line(name, path.value(j / count).ravel()))
                zone = "fine" if j == count else style.zone
                steps.append(f"        MoveAbsJ {name}, {style.speed} "
                             f"\\T:={s.duration / count:.4f}, {zone}, {tool};")
                declared.append(name)
        elif s.duration > 0:                            # the wait at home
            steps.append(f"        WaitTime {s.duration:.3f};")
    _check_names(declared)
    body += [f"    PROC {run}()", *steps, "    ENDPROC"]
    if with_main:
        body += ["    PROC main()", f"        {run};", "    ENDPROC"]
    return "\n".join(lines + body + ["ENDMODULE", ""])
