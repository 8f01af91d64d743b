"""The six-axis cell's obstacles at a placement, and the check of a lap
among them (docs/method.md §6.5).

The workpiece is a plate under the path: the bounding rectangle of the
path's outline in its own plane, grown by the task's ``cell.workpiece_margin``
on every side, ``cell.workpiece_thickness`` deep, its top face in the
path's plane and the plate behind it (the path frame's -z side, away from
the tool: planning/orientation.py). It moves with the placement; the task's
boxes stay where the task puts them.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from irb_drake.planning.paths import BEND_SAMPLES
from irb_drake.planning.placement import Placement
from irb_drake.planning.profiles import periodic_grid
from irb_drake.planning.task import Task
from irb_drake.robot import dual
from irb_drake.robot.cell_collision import WORKPIECE, CellClearance, CellCollision, Obstacle


class CellCollisionError(ValueError):
    """A lap that brings a link or the tool closer to an obstacle than the
    task's clearance (one line: the pair, the distance, the point)."""


def workpiece_plate(task: Task, placement: Placement) -> Obstacle:
    """The workpiece plate (module docstring) at ``placement`` (floats)."""
    outline = task.path.local(periodic_grid(BEND_SAMPLES)).p[:, :2]
    margin, thickness = task.cell.workpiece_margin, task.cell.workpiece_thickness
    low, high = outline.min(axis=0) - margin, outline.max(axis=0) + margin
    centre = np.array([*(low + high) / 2, -thickness / 2])
    R = np.asarray(dual.value(placement.rotation()), float)
    P0 = np.asarray(dual.value(placement.centre()), float)
    return Obstacle(WORKPIECE, np.array([*(high - low), thickness]),
                    RigidTransform(RotationMatrix(R), P0 + R @ centre))


def cell_model(task: Task, placement: Placement) -> CellCollision:
    """The six-joint arm with the task's tool among the plate and the task's boxes."""
    obstacles = (workpiece_plate(task, placement), *task.cell.boxes)
    return CellCollision(task.robot, task.tool.tool, task.tool_radius, obstacles)


def check_cell(task: Task, placement: Placement, q: np.ndarray) -> CellClearance:
    """The closest pair of the lap's joint rows ``q`` (N, 6) among the cell.

    Raises:
        CellCollisionError: it is closer than the task's clearance.
    """
    closest = cell_model(task, placement).closest(q)
    if closest.clearance < task.clearance:
        raise CellCollisionError(
            f"collision: {closest.pair}, {closest.clearance * 1e3:.0f} mm at point "
            f"{closest.index} of {len(q)} (clearance asked: {task.clearance * 1e3:g} mm)")
    return closest
