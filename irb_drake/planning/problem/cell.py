"""The six-axis cell's obstacles at a placement, and the check of a lap
among them (docs/method.md §6.5).

The workpiece is a plate under the path: the bounding rectangle of the
path's outline in its own plane (of every bead's, for a work cycle's part),
grown by the task's ``cell.workpiece_margin``
on every side, ``cell.workpiece_thickness`` deep, its top face in the
path's plane and the plate behind it (the path frame's -z side, away from
the tool: planning/problem/orientation.py). It moves with the placement; the task's
boxes stay where the task puts them.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from irb_drake.planning.problem.paths import BEND_SAMPLES
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.profiles import periodic_grid
from irb_drake.planning.problem.task import Task
from irb_drake.robot import dual
from irb_drake.robot.cache import cached, digest
from irb_drake.robot.cell_collision import WORKPIECE, CellClearance, CellCollision, Obstacle


class CellCollisionError(ValueError):
    """A lap that brings a link or the tool closer to an obstacle than the
    task's clearance (one line: the pair, the distance, the point)."""


def _plate_box(task: Task) -> tuple[np.ndarray, np.ndarray]:
    """The plate's size (3,) and its centre in the path frame (3,) [m]: over
    the path's outline, and a work cycle's whole part (Cell.part_bounds)."""
    outline = task.path.local(periodic_grid(BEND_SAMPLES)).p[:, :2]
    cell = task.arm.cell
    margin, thickness = cell.workpiece_margin, cell.workpiece_thickness
    low, high = outline.min(axis=0), outline.max(axis=0)
    if cell.part_bounds is not None:
        low = np.minimum(low, cell.part_bounds[:2])
        high = np.maximum(high, cell.part_bounds[2:])
    low, high = low - margin, high + margin
    return np.array([*(high - low), thickness]), np.array([*(low + high) / 2, -thickness / 2])


def _plate_frame(placement: Placement, centre: np.ndarray):
    """The pose at ``placement`` of a plate whose centre is ``centre`` (3,)
    in the path frame: its rotation (3, 3) and the origin of its centre
    (3,) [m] in the base frame, floats or Duals."""
    R = placement.rotation()
    return R, placement.centre() + (R @ centre[:, None])[:, 0]


def _plate_pose(placement: Placement, centre: np.ndarray) -> RigidTransform:
    """:func:`_plate_frame` of a float placement, as a pose."""
    R, origin = (np.asarray(dual.value(x), float) for x in _plate_frame(placement, centre))
    return RigidTransform(RotationMatrix(R), origin)


def workpiece_plate(task: Task, placement: Placement) -> Obstacle:
    """The workpiece plate (module docstring) at ``placement`` (floats)."""
    size, centre = _plate_box(task)
    return Obstacle(WORKPIECE, size, _plate_pose(placement, centre))


class TaskCell:
    """The six-joint arm with the task's tool among the task's boxes and its
    workpiece plate, the plate where a placement puts it: the collision
    model of a six-axis plan (the Collision limit's clearances,
    planning/problem/constraints.py)."""

    def __init__(self, task: Task):
        size, self._centre = _plate_box(task)   # the outline's box: once, not per lap
        arm = task.arm
        self.model = CellCollision(task.robot, arm.tool.tool, arm.tool_radius, arm.cell.boxes, size,
                                   tip=arm.tool.tip)
        self.pairs = self.model.pairs

    def clearances(self, q, placement: Placement):
        """Clearances (N, P) [m] of joint rows q (N, 6) at ``placement``
        (floats or Duals, the derivatives carried through)."""
        return self.model.clearances(q, *_plate_frame(placement, self._centre))

    def pair_accelerations(self, q: np.ndarray, v: np.ndarray, vdot: np.ndarray) -> np.ndarray:
        """A bound (N, P) [m/s^2] on the relative acceleration of any two
        points of each watched pair at joint rows q, q_dot, q_ddot (N, 6) each."""
        return self.model.pair_accelerations(q, v, vdot)

    def closest(self, q: np.ndarray, placement: Placement) -> CellClearance:
        """The closest watched pair over joint rows ``q`` (N, 6) at ``placement``."""
        return self.model.closest(q, _plate_pose(placement, self._centre))


def cell_collision(task: Task) -> TaskCell:
    """The :class:`TaskCell` of ``task``, built once per process (robot/cache.py)."""
    arm = task.arm
    # The plate's size and its centre in the path frame: what of the path it reads.
    return cached(digest("task cell", task.robot, arm.tool.tool, arm.tool_radius, arm.tool.tip,
                         *_plate_box(task), [(b.name, b.size, b.X_world.GetAsMatrix4())
                                             for b in arm.cell.boxes]),
                  lambda: TaskCell(task))


def check_cell(task: Task, placement: Placement, q: np.ndarray,
               cell: TaskCell | None = None) -> CellClearance:
    """The closest pair of the lap's joint rows ``q`` (N, 6) among the cell
    (``cell``, the task's, built here when not given).

    Raises:
        CellCollisionError: a pair closer than its least clearance (the
            arm's pair_clearances: the task's, or touching for the part on a
            fixture), the one furthest inside named.
    """
    cell = cell or TaskCell(task)
    values = np.asarray(cell.clearances(q, placement), float)      # (N, P)
    least = task.arm.pair_clearances(task)
    row, k = np.unravel_index(np.argmin(values - least), values.shape)
    if values[row, k] < least[k]:
        a, b = cell.pairs[k]
        raise CellCollisionError(
            f"collision: {a} vs {b}, {values[row, k] * 1e3:.0f} mm at point {row} of {len(q)} "
            f"(clearance asked: {max(least[k], 0.0) * 1e3:g} mm)")
    return cell.closest(q, placement)


def crossed_box(boxes: tuple[Obstacle, ...], points: np.ndarray) -> list[str | None]:
    """Per path (M paths of points (M, N, 3) [m] in the base frame), the
    name of the first of ``boxes`` one of its points lies inside (the tool's
    tip inside a fixture: no motion along that path keeps clear of it), or
    None."""
    names: list[str | None] = [None] * len(points)
    for box in boxes:
        X = box.X_world
        local = (points - X.translation()) @ X.rotation().matrix()   # R^T (p - o), row-wise
        inside = np.any(np.all(np.abs(local) < 0.5 * np.asarray(box.size), axis=-1), axis=-1)
        for m in np.flatnonzero(inside):
            names[m] = names[m] or box.name
    return names
