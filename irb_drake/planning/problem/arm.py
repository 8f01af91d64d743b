"""The arm a task moves: one interface, one class per arm (docs/method.md
§2, §6; docs/user_guide.md, "Arms").

A task's ``model`` names its arm (:data:`ARMS`):

* :class:`PlanningArm` (``planning3``): the method's positioning joints, the
  wrist locked at 0 and the TCP at the flange with the robot file's payload;
  a tool sphere of ``tool_radius`` at the TCP among the plinth, the base and
  the links (robot/collision.py); the closed-form IK's reach bounds;
* :class:`CellArm` (``arm6``): all six joints with the task's tool held to
  the path by the orientation rule (orientation.py), q5 a margin clear of
  its singularity, among the workpiece plate and the cell's boxes (cell.py).

What differs between arms lives here -- the joints, the plants and the tool
on the flange, the joint range and the reach, the joint path
(arm_path.py), the collision model and its pairs, the scene drawn around
the arm, what it refuses when a task loads, and the task file's sections it
reads (result.yaml records them as loaded, formats/result_file.py). The rest
of the package asks the task's arm, never which arm it is. A new arm is one
subclass here and its entry in :data:`ARMS`.
"""

from __future__ import annotations

import abc
import dataclasses
import math
from typing import Callable, ClassVar, Protocol

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from irb_drake.planning.problem.arm_path import ArmPath, SixJointPath, ThreeJointPath
from irb_drake.planning.problem.cell import TaskCell, cell_collision, workpiece_plate
from irb_drake.planning.problem.orientation import ToolOrientation
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.task import Task, TaskError
from irb_drake.robot.cache import collision_model, grid_dynamics
from irb_drake.robot.cell_collision import (
    TOUCHING,
    WORKPIECE,
    Obstacle,
    body_cylinder,
    cell_pairs,
)
from irb_drake.robot.collision import PAIRS, box_corners
from irb_drake.robot.data import RobotModel
from irb_drake.robot.dynamics import GridDynamics
from irb_drake.robot.plant import Robot, add_robot_with_scene_graph, make_robot
from irb_drake.robot.tool import Tool
from irb_drake.robot.units import file_value, pose_from_file, si
from irb_drake.robot.urdf import link_name


class ArmCollision(Protocol):
    """The collision model of an arm: its watched pairs' clearances."""
    pairs: tuple

    def clearances(self, q, placement: Placement):
        """Clearances (N, P) [m] of joint rows q (N, n) at ``placement``
        (floats or Duals, the derivatives carried through)."""

    def pair_accelerations(self, q: np.ndarray, v: np.ndarray, vdot: np.ndarray) -> np.ndarray:
        """A bound (N, P) [m/s^2] on the relative acceleration of any two
        points of each watched pair at joint rows q, q_dot, q_ddot (N, n)
        each (floats)."""


@dataclasses.dataclass(frozen=True)
class ToolSetup:
    """The tool an arm holds to the path (read from ``file``) and how it
    holds it (docs/method.md §6): the orientation rule, the least |q5|
    [rad] and the wrist branch."""
    tool: Tool
    file: str
    orientation: ToolOrientation
    q5_margin: float
    wrist_flip: bool
    tip: float = 0.0      # [m] of the tool from its TCP that may touch the workpiece


@dataclasses.dataclass(frozen=True)
class Cell:
    """The six-axis cell's obstacles (docs/method.md §6.5): the workpiece
    plate's margin around the path's outline and its thickness [m], and
    fixed boxes in the base frame."""
    workpiece_margin: float
    workpiece_thickness: float
    boxes: tuple[Obstacle, ...] = ()
    # A work cycle's part (planning/problem/cycle.py): the rectangle (x_min,
    # y_min, x_max, y_max) [m] in the path frame that every bead's outline
    # lies in, which the plate spans too; None: the path's own outline.
    part_bounds: tuple[float, float, float, float] | None = None


@dataclasses.dataclass(frozen=True)
class Arm(abc.ABC):
    """The arm of a task: the IK's elbow branch and the tool's radius [m]
    (a sphere at the TCP, or the cylinder from the flange to it), and what
    the subclass adds."""
    elbow: str
    tool_radius: float

    #: the task file's ``model``, and the URDF variant of robot/urdf.py
    name: ClassVar[str]
    #: whether the arm turns a tool about its axis: placement.spin_deg may be free
    spins_tool: ClassVar[bool]
    #: what the plot of a plan calls the boxes of :meth:`drawn_boxes`
    boxes_label: ClassVar[str]
    #: the task file's sections only this arm reads (a task of another arm may not give them)
    sections: ClassVar[tuple[str, ...]]

    # ------------------------------------------------------------ reading

    @classmethod
    @abc.abstractmethod
    def from_file(cls, limits, collision, tool, cell,
                  load_tool: Callable[[], tuple[Tool, str]]) -> "Arm":
        """The arm of a task file's ``limits``, ``collision``, ``tool`` and
        ``cell`` sections (formats/task_file.py's, checked there, in the
        file's units); ``load_tool`` reads the tool file (only an arm that
        holds a tool calls it)."""

    # ------------------------------------------------------------ joints

    @abc.abstractmethod
    def joints(self, robot: RobotModel) -> int:
        """How many joints the plan moves."""

    def joint_range(self, robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
        """The moved joints' lower and upper bounds [rad]."""
        n = self.joints(robot)
        return robot.q_lower[:n].copy(), robot.q_upper[:n].copy()

    def reach(self) -> tuple[float, float] | None:
        """The shoulder-to-TCP distance bounds [m], or None where the IK
        refuses what it cannot reach."""
        return None

    @abc.abstractmethod
    def path(self, task: Task, theta: np.ndarray) -> ArmPath:
        """The joint path of ``task`` on the grid ``theta`` (arm_path.py)."""

    # ------------------------------------------------------------ plants

    @property
    def flange_tool(self) -> Tool | None:
        """The tool on the flange in place of the robot file's payload, if any."""
        return None

    @property
    def held(self) -> ToolSetup | None:
        """The tool held to the path by the orientation rule, if any (the
        RAPID module's tooldata and targets, output/rapid.py)."""
        return None

    def on_part(self, bounds: tuple[float, float, float, float]) -> "Arm":
        """This arm among a work cycle's whole part, whose beads' outlines
        lie in ``bounds`` (x_min, y_min, x_max, y_max) [m] in the path frame:
        an arm with a workpiece in its collision model holds the whole part
        there (Cell.part_bounds); one without is itself."""
        return self

    def robot(self, model: RobotModel, time_step: float = 0.0) -> Robot:
        """A finalized plant of this arm of ``model`` (robot/plant.py)."""
        return make_robot(model, self.name, time_step, tool=self.flange_tool)

    def grid_dynamics(self, model: RobotModel, instances: int) -> GridDynamics:
        """The grid plant of ``instances`` of this arm, built once per process."""
        return grid_dynamics(model, instances, self.name, self.flange_tool)

    def add_to(self, builder: DiagramBuilder, model: RobotModel):
        """This arm's plant with a SceneGraph in ``builder`` (to visualise):
        (Robot, SceneGraph)."""
        return add_robot_with_scene_graph(builder, model, self.name, tool=self.flange_tool,
                                          tool_radius=self.tool_radius)

    # ------------------------------------------------------------ collision

    @abc.abstractmethod
    def collision(self, task: Task) -> ArmCollision:
        """The collision model of ``task``, built once per process."""

    @abc.abstractmethod
    def collision_pairs(self, robot: RobotModel) -> tuple[str, ...]:
        """The labels of the watched pairs, in the order of the clearances."""

    def pair_clearances(self, task: Task) -> np.ndarray:
        """The least clearance [m] of each watched pair: the task's."""
        return np.full(len(self.collision_pairs(task.robot)), task.clearance)

    def obstacles(self, task: Task, placement: Placement) -> tuple[Obstacle, ...]:
        """The obstacles around the arm at ``placement`` besides the robot's
        own plinth and floor (the animation draws them)."""
        return ()

    def fixtures(self) -> tuple[Obstacle, ...]:
        """The cell's fixed boxes, which no placement moves."""
        return ()

    @abc.abstractmethod
    def drawn_boxes(self, task: Task, placement: Placement, q: np.ndarray) -> list[np.ndarray]:
        """The corners (8, 3) [m] of each box the plot of a plan draws at
        joints ``q`` (n,) and ``placement``."""

    def check(self, task: Task) -> None:
        """Refuses a task this arm cannot make at any placement, once when it
        is loaded (formats/task_file.py).

        Raises:
            TaskError: one line naming what is wrong.
        """


@dataclasses.dataclass(frozen=True, kw_only=True)
class PlanningArm(Arm):
    """The method's positioning joints, the wrist locked at 0 and the TCP
    at the flange (docs/method.md §2.3), within the shoulder-to-TCP reach
    ``reach_min`` .. ``reach_max`` [m] (4.28)-(4.31)."""
    reach_min: float = 0.0
    reach_max: float = math.inf

    name = "planning3"
    spins_tool = False
    boxes_label = "collision boxes at theta = 0"
    sections = ()

    @classmethod
    def from_file(cls, limits, collision, tool, cell, load_tool):
        return cls(elbow=limits.elbow, tool_radius=si(collision, "tool_radius_mm"),
                   reach_min=si(limits, "reach_min_m"), reach_max=si(limits, "reach_max_m"))

    def joints(self, robot):
        return robot.num_positioning_joints

    def reach(self):
        return self.reach_min, self.reach_max

    def path(self, task, theta):
        return ThreeJointPath(task, theta)

    def collision(self, task):
        return collision_model(task.robot, self.tool_radius)

    def collision_pairs(self, robot):
        return tuple(p.label for p in PAIRS)

    def drawn_boxes(self, task, placement, q):
        # The collision geometry at q: the plinth, the base and the link boxes.
        return [corners for _, corners in self.collision(task).boxes_at(q)]


@dataclasses.dataclass(frozen=True, kw_only=True)
class CellArm(Arm):
    """All six joints with ``tool`` held to the path (docs/method.md §6),
    among the workpiece plate and the ``cell``'s boxes (§6.5)."""
    tool: ToolSetup
    cell: Cell

    name = "arm6"
    spins_tool = True
    boxes_label = "workpiece plate and cell boxes"
    sections = ("tool", "cell")

    @classmethod
    def from_file(cls, limits, collision, tool, cell, load_tool):
        gun, file = load_tool()
        return cls(
            elbow=limits.elbow, tool_radius=si(collision, "tool_radius_mm"),
            tool=ToolSetup(tool=gun, file=file,
                           orientation=ToolOrientation(lead=si(tool, "lead_deg")),
                           q5_margin=si(tool, "q5_margin_deg"), wrist_flip=tool.wrist_flip,
                           tip=si(tool, "tip_mm")),
            cell=Cell(workpiece_margin=si(cell, "workpiece_margin_mm"),
                      workpiece_thickness=si(cell, "workpiece_thickness_mm"),
                      boxes=tuple(Obstacle(b.name, si(b, "size_mm"),
                                           pose_from_file(b.centre_mm, b.rpy_deg))
                                  for b in cell.boxes)))

    def on_part(self, bounds):
        return dataclasses.replace(self, cell=dataclasses.replace(self.cell, part_bounds=bounds))

    def joints(self, robot):
        return len(robot.dh_d)

    def joint_range(self, robot):
        lower, upper = super().joint_range(robot)
        # q5 clear of the wrist singularity by the margin, on its branch (§6.3).
        if self.tool.wrist_flip:
            upper[4] = min(upper[4], -self.tool.q5_margin)
        else:
            lower[4] = max(lower[4], self.tool.q5_margin)
        return lower, upper

    def path(self, task, theta):
        return SixJointPath(task, theta)

    @property
    def flange_tool(self):
        return self.tool.tool

    @property
    def held(self):
        return self.tool

    def collision(self, task) -> TaskCell:
        return cell_collision(task)

    def collision_pairs(self, robot):
        names = (WORKPIECE,) + tuple(b.name for b in self.cell.boxes)
        body = body_cylinder(self.tool.tool, self.tool.tip) is not None
        return tuple(f"{a} vs {b}" for a, b in cell_pairs(robot, names, tool_body=body))

    def pair_clearances(self, task):
        # The part may rest on a table or in a fixture (touching, to rounding),
        # never sink into it; every other pair keeps the task's clearance.
        return np.array([-TOUCHING if label.startswith(f"{WORKPIECE} vs ") else task.clearance
                         for label in self.collision_pairs(task.robot)])

    def obstacles(self, task, placement):
        return (workpiece_plate(task, placement), *self.cell.boxes)

    def fixtures(self):
        return self.cell.boxes

    def check(self, task):
        # A fixed box in the robot's base or plinth: no placement or motion moves it out.
        overlaps = cell_collision(task).model.fixed_overlaps()
        if overlaps:
            box, part, distance = overlaps[0]
            index = [b.name for b in self.cell.boxes].index(box)
            raise TaskError(f"{task.source}: cell.boxes[{index}] ({box}): reaches "
                            f"{file_value('depth_mm', -distance):.0f} mm into the robot's "
                            f"{part} (move or shrink the box)")
        # A fixed box that link 1 meets at every angle of joint 1 (sampled by
        # the degree): the column turns through it whatever the arm does.
        lower, upper = self.joint_range(task.robot)
        q1 = np.linspace(lower[0], upper[0], 1 + math.ceil(math.degrees(upper[0] - lower[0])))
        column = cell_collision(task).model.column_overlaps(link_name(1), q1)
        if column:
            box, depth = column[0]
            index = [b.name for b in self.cell.boxes].index(box)
            raise TaskError(f"{task.source}: cell.boxes[{index}] ({box}): link 1 reaches "
                            f"at least {file_value('depth_mm', depth):.0f} mm into it at every "
                            f"angle of joint 1 (move or shrink the box)")

    def drawn_boxes(self, task, placement, q):
        return [box_corners(b.X_world, b.size) for b in self.obstacles(task, placement)]


#: every arm by the task file's ``model``; the first is the default
ARMS: dict[str, type[Arm]] = {a.name: a for a in (PlanningArm, CellArm)}
DEFAULT_ARM = PlanningArm.name
