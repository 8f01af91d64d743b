"""The limits of docs/method.md §3.4 as constraint objects, in one registry.

Each :class:`Constraint` says, once, its name and unit; built from a task
(:meth:`Constraint.of`, as TOPP-RA's constraints are built with their
limits) it holds its own bounds, and gives them on a grid and its values on
a sampled lap (a :class:`~irb_drake.planning.problem.energy.Trajectory`):
a flat vector g with lower <= g <= upper, in its own unit. The values are
written in numpy arithmetic, so the same method gives

* the exact values on any float lap: the dense check, ``evaluate.py``, the
  report (:func:`check_trajectory`);
* values and Jacobian on the optimiser's grid, when the lap holds Duals
  (planning/optimiser/program.py binds every active constraint as one vector).

A new limit is one subclass here and one entry in :data:`REGISTRY`.
"""

from __future__ import annotations

import abc
import dataclasses

import numpy as np

from irb_drake.planning.problem.energy import Trajectory
from irb_drake.planning.problem.task import LapWindow, Objective, Task
from irb_drake.robot import dual
from irb_drake.robot.collision import QUERY_DISTANCE
from irb_drake.robot.data import RobotModel
from irb_drake.robot.kinematics import shoulder_distance


@dataclasses.dataclass(frozen=True)
class Bounds:
    lower: np.ndarray
    upper: np.ndarray

    def tightened(self, margin: float) -> "Bounds":
        """Bounds moved inwards by ``margin`` (infinite sides stay)."""
        return Bounds(self.lower + margin, self.upper - margin)

    def margin(self, g: np.ndarray) -> np.ndarray:
        """Elementwise distance of float values g inside the bounds (< 0: outside)."""
        return np.minimum(g - self.lower, self.upper - g)

    def scale(self) -> np.ndarray:
        """Elementwise size of the bounds, to compare violations of limits
        in different units: the range upper - lower; for a one-sided
        bound, the finite bound's magnitude, or 1 (in the limit's unit)
        where it is 0."""
        lower, upper = np.broadcast_arrays(np.asarray(self.lower, float),
                                           np.asarray(self.upper, float))
        width = upper - lower
        side = np.where(np.isfinite(lower), np.abs(lower), np.abs(upper))
        one_sided = np.where(side > 0, side, 1.0)
        return np.where(np.isfinite(width), width, one_sided)


@dataclasses.dataclass(frozen=True)
class Check:
    """Worst margin (>= 0 inside the bounds) and largest violation (>= 0);
    ``detail`` names the worst entry where the constraint can (a pair of bodies)."""
    worst_margin: float
    max_violation: float
    detail: str = ""


def _flat(x):
    return x.reshape(-1) if isinstance(x, dual.Dual) else np.reshape(x, -1)


class Constraint(abc.ABC):
    """One limit, built from a task with its own bounds (:meth:`of`): name,
    unit, bounds on a grid and values on a lap."""

    name: str
    unit: str
    #: one value per grid point (or per joint and point); False: one per lap
    per_point: bool = True
    #: evaluated for every screened placement (search.py); False: too costly,
    #: checked only for the placements the screening picks
    screened: bool = True
    #: the values depend on the joint path alone, not on the profile: with the
    #: placement held fixed they are constants, checked but not optimised over
    geometric: bool = False
    #: the values come from the collision model's clearances (the lap's
    #: ``clearance``): the program computes them only while it has this limit
    uses_clearance: bool = False
    #: a limit of the arm itself (its joints, reach, drives and bodies), which
    #: any motion it makes keeps -- a baseline is judged by these; False: the
    #: planner's own (smoothing bounds, the task's jerk bounds and lap window)
    physical: bool = False

    @classmethod
    @abc.abstractmethod
    def of(cls, task: Task) -> "Constraint | None":
        """The limit of ``task`` with its bounds; None where the task has none."""

    @abc.abstractmethod
    def bounds(self, num_points: int) -> Bounds:
        """Bounds of :meth:`values` on a grid of ``num_points``."""

    @abc.abstractmethod
    def values(self, lap: Trajectory):
        """The constrained quantity on ``lap``, flat (float or Dual)."""

    def detail(self, lap: Trajectory, index: int) -> str:
        """What entry ``index`` of :meth:`checked` is, for a report ('' if plain)."""
        return ""

    def checked(self, lap: Trajectory) -> np.ndarray:
        """What a check of the float lap ``lap`` holds to :meth:`bounds`: its
        values, flat; where a limit knows more than its grid points, the
        least it can be around each (Collision)."""
        return np.reshape(dual.value(self.values(lap)), -1)

    def idle(self, values: np.ndarray) -> bool:
        """Whether float ``values`` of this limit tell a solver nothing: each
        one constant near this point (zero derivative) and inside the
        bounds. A local solve then leaves the limit out and checks it at
        its end (solver.py). Only a limit whose values saturate can be."""
        return False


@dataclasses.dataclass(frozen=True, eq=False)
class _PerJoint(Constraint):
    """lower <= x <= upper for each bounded joint at each point: the first
    len(lower) joints of the lap (the positioning joints' limits, or, for
    the range and the speed, every joint the task's arm moves)."""
    lower: np.ndarray
    upper: np.ndarray

    def bounds(self, num_points):
        return Bounds(np.tile(self.lower, num_points), np.tile(self.upper, num_points))

    def bounded(self, x):
        """The bounded joints' columns of per-point joint values x (N, n), flat."""
        return _flat(x[:, :len(self.lower)])


@dataclasses.dataclass(frozen=True, eq=False)
class _PerPoint(Constraint):
    """lower <= x <= upper at each point (an infinite side: one-sided)."""
    lower: float
    upper: float

    def bounds(self, num_points):
        return Bounds(np.full(num_points, self.lower), np.full(num_points, self.upper))


class JointRange(_PerJoint):
    name, unit, geometric, physical = "joint_range", "rad", True, True

    @classmethod
    def of(cls, task):
        return cls(*task.arm.joint_range(task.robot))

    def values(self, lap):
        return self.bounded(lap.q)


class JointSpeed(_PerJoint):
    """|q_dot| <= min(datasheet speed, the planner's cap) (docs/method.md
    §2.2); the wrist's, the datasheet speed (§6.7)."""
    name, unit, physical = "joint_speed", "rad/s", True

    @classmethod
    def of(cls, task):
        bound = task.robot.speed_bounds(task.joints)
        return cls(-bound, bound)

    def values(self, lap):
        return self.bounded(lap.q_dot)


class JointAcceleration(_PerJoint):
    """The smoothing bounds on q_ddot (5.7)-(5.9); the wrist's where the robot
    file gives them."""
    name, unit = "joint_acceleration", "rad/s^2"

    @classmethod
    def of(cls, task):
        bound = task.robot.accel_bound[:task.joints]
        return cls(-bound, bound)

    def values(self, lap):
        return self.bounded(lap.q_ddot)


class JointJerk(_PerJoint):
    """Optional jerk bounds (4.15): only when the task gives them (joints 1-3,
    or every joint of a six-axis arm)."""
    name, unit = "joint_jerk", "rad/s^3"

    @classmethod
    def of(cls, task):
        return None if task.jerk_bound is None else cls(-task.jerk_bound, task.jerk_bound)

    def values(self, lap):
        return self.bounded(lap.q_dddot)


class JointTorque(_PerJoint):
    """The torque bounds of docs/method.md §2.2 (5.1)-(5.2), the exact form of
    (5.3)-(5.4); the wrist's where the robot file gives them."""
    name, unit, physical = "joint_torque", "N m", True

    @classmethod
    def of(cls, task):
        return cls(task.robot.torque_min[:task.joints], task.robot.torque_max[:task.joints])

    def values(self, lap):
        return self.bounded(lap.tau)


@dataclasses.dataclass(frozen=True, eq=False)
class LapTime(Constraint):
    """The task's lap window: one value a lap."""
    window: LapWindow
    name, unit, per_point = "lap_time", "s", False

    @classmethod
    def of(cls, task):
        # Minimising the lap time, the window is what the plan answers, not a limit.
        if task.objective is not Objective.ENERGY:
            return None
        return cls(task.lap_window)

    def bounds(self, num_points):
        return Bounds(np.array([self.window.min]), np.array([self.window.max]))

    def values(self, lap):
        return _flat(lap.lap_time)


class PathSpeed(_PerPoint):
    """theta_dot >= the task's minimum: never stop, never reverse."""
    name, unit = "path_speed", "rad/s"

    @classmethod
    def of(cls, task):
        return cls(task.min_path_speed, np.inf)

    def values(self, lap):
        return lap.h


@dataclasses.dataclass(frozen=True, eq=False)
class Reach(_PerPoint):
    """Shoulder (joint 2) to TCP distance of every path point (4.28)-(4.31)."""
    robot: RobotModel
    name, unit, geometric, physical = "reach", "m", True, True

    @classmethod
    def of(cls, task):
        # None where the arm's IK refuses what it cannot reach (docs/method.md §6.3).
        reach = task.arm.reach()
        return None if reach is None else cls(*reach, task.robot)

    def values(self, lap):
        return shoulder_distance(self.robot, lap.tcp)


@dataclasses.dataclass(frozen=True, eq=False)
class Plinth(_PerPoint):
    """max(x - x_min, z) >= 0: below z = 0 the TCP is in front of the plinth
    (4.32)-(4.33); x_min is the robot's plinth front clearance [m]."""
    x_min: float
    name, unit, geometric, physical = "plinth", "m", True, True

    @classmethod
    def of(cls, task):
        return cls(0.0, np.inf, task.robot.plinth_front_clearance)

    def values(self, lap):
        ahead = lap.tcp[:, 0] - self.x_min
        height = lap.tcp[:, 2]
        return dual.where(dual.value(ahead) >= dual.value(height), ahead, height)


class Floor(_PerPoint):
    """The TCP never goes below the floor, z >= -plinth height."""
    name, unit, geometric, physical = "floor", "m", True, True

    @classmethod
    def of(cls, task):
        return cls(-task.robot.plinth_height, np.inf)

    def values(self, lap):
        return lap.tcp[:, 2]


@dataclasses.dataclass(frozen=True, eq=False)
class Collision(Constraint):
    """Clearance of every watched pair >= ``clearance`` [m], at every point.
    The three joints' (robot/collision.py): the tool against the bodies it
    is not mounted on, the plinth and the floor; non-adjacent links against
    each other and the plinth. The six-axis cell's (robot/cell_collision.py,
    docs/method.md §6.5): the arm's own pairs, and every link and the tool
    against the workpiece plate and the task's boxes, the tool's body against
    the plate, the plate against the boxes. ``pairs`` labels them in the
    lap's order, ``clearance`` gives each its least value (the arm's
    pair_clearances)."""
    clearance: np.ndarray
    pairs: tuple[str, ...]
    name, unit, screened, geometric, uses_clearance = "collision", "m", False, True, True
    physical = True

    @classmethod
    def of(cls, task):
        return cls(task.arm.pair_clearances(task), task.arm.collision_pairs(task.robot))

    def bounds(self, num_points):
        size = num_points * len(self.pairs)
        return Bounds(np.tile(self.clearance, num_points), np.full(size, np.inf))

    def values(self, lap):
        if lap.clearance is None:
            raise ValueError("the lap was sampled without the collision model")
        return _flat(lap.clearance)

    def checked(self, lap):
        """The clearances at the check points; with the lap's point
        accelerations, the least each pair can have from a check point to
        the next instead (docs/method.md §3.5): for two material points
        whose distance f is positive, f'' >= -|relative acceleration|, so
        f dips below the chord of its two ends by at most A dt^2 / 8; the
        pair's clearance, the least such f, is then at least
        min(d_k, d_k+1) - A dt_k^2 / 8, with A the pair's bound on its
        points' relative acceleration, the larger at either end."""
        d = np.asarray(dual.value(lap.clearance), float)
        if lap.pair_acceleration is None:
            return d.reshape(-1)
        return (np.minimum(d, np.roll(d, -1, axis=0)) - self.dip(lap)).reshape(-1)

    @staticmethod
    def dip(lap: Trajectory) -> np.ndarray:
        """Per check point and pair (N, P) [m]: how far below the lesser
        clearance at it and the next the pair can come between them
        (:meth:`checked`)."""
        t = lap.t
        dt = np.diff(np.append(t, float(dual.value(lap.lap_time)) + t[0]))
        a = np.asarray(lap.pair_acceleration, float)
        return np.maximum(a, np.roll(a, -1, axis=0)) * (dt ** 2 / 8)[:, None]

    def detail(self, lap, index):
        pair, k = self.pairs[index % len(self.pairs)], index // len(self.pairs)
        distance = float(np.asarray(dual.value(lap.clearance))[k, index % len(self.pairs)])
        if distance >= QUERY_DISTANCE:
            return f"every pair {QUERY_DISTANCE * 1e3:.0f} mm or more apart"
        text = f"{pair}, {distance * 1e3:.0f} mm"
        # Between the check points is worth saying only where the points keep the clearance.
        if lap.pair_acceleration is None or distance < self.clearance[index % len(self.pairs)]:
            return text
        least = float(self.checked(lap)[index])
        dip = float(self.dip(lap)[k, index % len(self.pairs)])
        return (f"{text}; at least {least * 1e3:.3f} mm up to the next check point (it can dip "
                f"{dip * 1e3:.3f} mm below the nearer end between them)")

    def idle(self, values):
        # Every pair at least QUERY_DISTANCE apart reads as exactly that far,
        # with zero derivative (robot/collision.py); the task's clearance is
        # less than that (task.py), so such values are inside the bounds.
        return bool(np.all(values >= QUERY_DISTANCE))


#: every limit, in the order the program stacks them
REGISTRY: tuple[type[Constraint], ...] = (
    JointRange, JointSpeed, JointAcceleration, JointJerk, JointTorque,
    LapTime, PathSpeed, Reach, Plinth, Floor, Collision)

UNITS = {c.name: c.unit for c in REGISTRY}
#: the limits of the arm itself (Constraint.physical)
PHYSICAL = frozenset(c.name for c in REGISTRY if c.physical)


def active_constraints(task: Task) -> list[Constraint]:
    """The limits ``task`` has, each built with its bounds, in registry order."""
    built = (kind.of(task) for kind in REGISTRY)
    return [c for c in built if c is not None]


def per_point(name: str) -> bool:
    """Whether constraint ``name`` holds at each grid point (not one number a lap)."""
    return next(c for c in REGISTRY if c.name == name).per_point


def bound_width(task: Task, name: str, num_points: int) -> float:
    """The narrowest range upper - lower of constraint ``name`` of ``task`` on
    a grid of ``num_points`` (inf for a one-sided limit)."""
    c = next(c for c in active_constraints(task) if c.name == name)
    b = c.bounds(num_points)
    return float(np.min(np.asarray(b.upper) - np.asarray(b.lower)))


def check_trajectory(task: Task, lap: Trajectory) -> dict:
    """name -> :class:`Check` of every active constraint on the float lap ``lap``."""
    checks = {}
    for c in active_constraints(task):
        b = c.bounds(len(lap.theta))
        margins = b.margin(c.checked(lap))
        k = int(np.argmin(margins))
        worst = float(margins[k])
        checks[c.name] = Check(worst_margin=worst, max_violation=max(0.0, -worst),
                               detail=c.detail(lap, k))
    return checks
