"""A self-contained Meshcat HTML recording of executed motions, or of a
work cycle's planned motion.

The logged (or planned) joint trajectories are replayed, one motion after
the other, into a visualisation diagram (the task's arm with its arm and
plinth visuals -- for a model arm6 task with its tool, a cylinder, and the
cell's workpiece plate and boxes drawn beside it -- a SceneGraph and a
MeshcatVisualizer) while Meshcat records; each motion's path (each bead of
a cycle) is drawn as a line. ``Meshcat.StaticHtml`` then gives one HTML
file with the recording and the viewer's scripts inlined.
"""

from __future__ import annotations

import logging

import numpy as np
from pydrake.geometry import (
    Box,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Rgba,
    Role,
    StartMeshcat,
)
from pydrake.systems.framework import DiagramBuilder

from irb_drake.execution.diagram import Execution
from irb_drake.planning.problem.cycle import Cycle
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.profiles import periodic_grid
from irb_drake.planning.problem.task import Task

FRAME_RATE = 30.0   # recorded frames per second of motion
_COLOURS = (Rgba(0.85, 0.1, 0.1, 1), Rgba(0.1, 0.4, 0.9, 1), Rgba(0.1, 0.6, 0.2, 1))
_CELL_COLOUR = Rgba(0.55, 0.45, 0.35, 0.5)
_meshcat = None


def _shared_meshcat():
    """One Meshcat server per process (it listens on a local port). It only
    records; its "Meshcat listening ... localhost:7000" notice would point
    the user to a server that is gone when the command ends, so Drake's
    logger is held at warnings while it starts."""
    global _meshcat
    if _meshcat is None:
        drake_log = logging.getLogger("drake")
        level = drake_log.level
        drake_log.setLevel(logging.WARNING)
        try:
            _meshcat = StartMeshcat()
        finally:
            drake_log.setLevel(level)
    return _meshcat


# The camera looks at the arm and the paths from the front left, a little
# above, from this many times their extent away.
CAMERA_DIRECTION = np.array([1.0, -1.3, 0.7])
CAMERA_DISTANCE = 1.6


def _frame_camera(meshcat, task: Task, path_points: np.ndarray) -> None:
    """Frames the recording on the arm (base to shoulder height, its reach
    toward the paths) and the paths, whatever their placement."""
    model = task.robot
    arm = np.array([[0.0, 0.0, -model.plinth_height], [0.0, 0.0, model.dh_d[0] + model.dh_a[1]]])
    points = np.vstack([arm, path_points])
    lower, upper = points.min(axis=0), points.max(axis=0)
    target = 0.5 * (lower + upper)
    extent = float(np.linalg.norm(upper - lower))
    direction = CAMERA_DIRECTION / np.linalg.norm(CAMERA_DIRECTION)
    meshcat.SetCameraPose(target + CAMERA_DISTANCE * extent * direction, target)


def _draw_cell(meshcat, task: Task, placement) -> None:
    """The arm's obstacles at ``placement``, fixed through the recording and
    translucent (the six-axis cell's workpiece plate and boxes)."""
    for box in task.arm.obstacles(task, placement):
        meshcat.SetObject(f"cell/{box.name}", Box(*box.size), _CELL_COLOUR)
        meshcat.SetTransform(f"cell/{box.name}", box.X_world)


def animation_html(task: Task, executions: list[Execution], placements: dict) -> str:
    """The HTML recording of ``executions`` (played one after the other)."""
    lines = {e.name: _closed_line(task, placements[e.name]) for e in executions}
    return recording_html(task, placements[executions[0].name], lines,
                          [(e.t, e.q) for e in executions])


def cycle_animation_html(cycle: Cycle, t: np.ndarray, q: np.ndarray,
                         placement: Placement) -> str:
    """The HTML recording of a work cycle's joint motion q (N, n) at times t
    (N,) [s] (planning/studies/cycle.py, cycle_motion), its beads drawn at
    the part's ``placement``."""
    lines = {b.name: _closed_line(b.task, placement) for b in cycle.beads}
    return recording_html(cycle.beads[0].task, placement, lines, [(t, q)])


def _closed_line(task: Task, placement: Placement) -> np.ndarray:
    """The task's path at ``placement``, 200 points and back to the first (201, 3) [m]."""
    loop = periodic_grid(200)
    return task.path.tcp(np.append(loop, loop[0]), placement).p


def recording_html(task: Task, placement: Placement, lines: dict, runs: list) -> str:
    """The HTML recording of ``runs`` ((t (N,) [s], q (N, n) [rad]) each,
    played one after the other) of ``task``'s arm, the cell at
    ``placement``, each of ``lines`` (name -> points (M, 3) [m]) drawn."""
    meshcat = _shared_meshcat()
    meshcat.Delete()
    # Meshcat's grid lies at z = 0, the robot's mounting surface, and would
    # cut through the plinth.
    meshcat.SetProperty("/Grid", "visible", False)
    builder = DiagramBuilder()
    robot, scene_graph = task.arm.add_to(builder, task.robot)
    visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat)
    # The collision boxes, translucent, over the visual geometry.
    collision = MeshcatVisualizer.AddToBuilder(
        builder, scene_graph, meshcat, MeshcatVisualizerParams(
            role=Role.kProximity, prefix="collision", default_color=Rgba(0.3, 0.3, 0.9, 0.25)))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = robot.plant.GetMyMutableContextFromRoot(context)
    _draw_cell(meshcat, task, placement)
    for k, (name, points) in enumerate(lines.items()):
        meshcat.SetLine(f"paths/{name}", points.T, 3.0, _COLOURS[k % len(_COLOURS)])
    _frame_camera(meshcat, task, np.vstack(list(lines.values())))
    for v in (visualizer, collision):
        v.StartRecording(set_transforms_while_recording=False)
    offset = 0.0
    for times, joints in runs:
        for t in np.arange(0.0, times[-1], 1.0 / FRAME_RATE):
            q = np.array([np.interp(t, times, joints[:, j]) for j in range(joints.shape[1])])
            robot.plant.SetPositions(plant_context, q)
            context.SetTime(offset + t)
            for v in (visualizer, collision):
                v.ForcedPublish(v.GetMyContextFromRoot(context))
        offset += times[-1]
    for v in (visualizer, collision):
        v.StopRecording()
        v.PublishRecording()
    return meshcat.StaticHtml()
