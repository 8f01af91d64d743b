"""The robot as a Drake MultibodyPlant, built from the committed URDFs."""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.geometry import Cylinder, SceneGraph
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    Frame,
    ModelInstanceIndex,
    RotationalInertia,
    SpatialInertia,
)
from pydrake.systems.framework import DiagramBuilder

from irb_drake.robot.data import RobotModel
from irb_drake.robot.tool import Tool
from irb_drake.robot.urdf import BASE_LINK, TCP_FRAME, make_urdf, urdf_path

PAYLOAD_BODY = "payload"
TOOL_TCP_FRAME = "tool_tcp"   # a tool's TCP, fixed to the flange
TOOL_COLOUR = np.array([0.9, 0.5, 0.1, 1.0])   # RGBA of the tool's visual (a cylinder)


@dataclasses.dataclass
class Robot:
    """A finalized plant with the handles the rest of irb_drake needs:
    ``tcp`` is the flange, or the TCP of the tool the plant was built with."""
    plant: MultibodyPlant
    instance: ModelInstanceIndex
    tcp: Frame
    model: RobotModel
    variant: str

    @property
    def num_joints(self) -> int:
        return self.plant.num_positions()


def _urdf_source(model: RobotModel, variant: str) -> tuple[str, str | None]:
    """(URDF text, committed file or None): the committed file when it is this
    model's (the default data file), otherwise the text generated from the data."""
    text, path = make_urdf(model, variant), urdf_path(variant)
    if path.is_file() and path.read_text() == text:
        return text, str(path)
    return text, None


def _add_arm(plant: MultibodyPlant, parser: Parser, model: RobotModel, source: tuple,
             payload_kg: float | None, tool: Tool | None = None) -> ModelInstanceIndex:
    """One arm from ``source`` (_urdf_source) welded to the world at the origin,
    with its payload (a point mass) -- or, given a ``tool``, with the tool in
    its place: its mass, centre of mass and inertia, and its TCP frame
    (docs/method.md §6.1)."""
    text, filename = source
    if filename is not None:
        (instance,) = parser.AddModels(filename)
    else:
        (instance,) = parser.AddModelsFromString(text, "urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(BASE_LINK, instance),
                     RigidTransform())
    flange = plant.GetFrameByName(TCP_FRAME, instance)
    if tool is not None:
        plant.AddFrame(FixedOffsetFrame(TOOL_TCP_FRAME, flange, tool.X_flange_tcp))
        mass, com, central = tool.mass, tool.com, tool.inertia
    else:
        mass = model.payload_mass if payload_kg is None else payload_kg
        com, central = model.payload_com, np.zeros((3, 3))
    if mass > 0:
        # About the flange, in flange axes (docs/method.md §2.3): a point mass at
        # com, and the tool's own inertia about com where its file gives one.
        I = central
        inertia = SpatialInertia.MakeFromCentralInertia(mass, com, RotationalInertia(
            I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]))
        body = plant.AddRigidBody(PAYLOAD_BODY, instance, inertia)
        plant.WeldFrames(flange, body.body_frame(), RigidTransform())
    return instance


def _populate(plant: MultibodyPlant, model: RobotModel, variant: str,
              payload_kg: float | None, tool: Tool | None = None,
              tool_radius: float | None = None) -> Robot:
    """The arm in ``plant``, finalized; given ``tool_radius`` [m], the tool
    is seen as a cylinder of it from the flange to the TCP (a plant with a
    SceneGraph, for visualisation)."""
    instance = _add_arm(plant, Parser(plant), model, _urdf_source(model, variant), payload_kg,
                        tool)
    if tool is not None and tool_radius is not None and tool.cylinder() is not None:
        flange = plant.GetFrameByName(TCP_FRAME, instance)
        X_FC, length = tool.cylinder()
        plant.RegisterVisualGeometry(flange.body(), flange.GetFixedPoseInBodyFrame() @ X_FC,
                                     Cylinder(tool_radius, length), "tool", TOOL_COLOUR)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -model.gravity])
    plant.Finalize()
    tcp = TOOL_TCP_FRAME if tool is not None else TCP_FRAME
    return Robot(plant=plant, instance=instance, tcp=plant.GetFrameByName(tcp, instance),
                 model=model, variant=variant)


def make_grid_plant(model: RobotModel, instances: int, variant: str = "planning3",
                    tool: Tool | None = None) -> MultibodyPlant:
    """A finalized plant of ``instances`` independent arms of ``variant``
    (with ``tool`` on each flange in place of the payload, as make_robot),
    all at the origin: arm k is the robot at grid point k, so one plant call
    evaluates a whole grid (robot/dynamics.py's GridDynamics)."""
    plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    parser.SetAutoRenaming(True)   # the same URDF, loaded again and again
    source = _urdf_source(model, variant)
    for _ in range(instances):
        _add_arm(plant, parser, model, source, None, tool)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -model.gravity])
    plant.Finalize()
    return plant


def make_robot(model: RobotModel, variant: str = "planning3", time_step: float = 0.0,
               payload_kg: float | None = None, tool: Tool | None = None) -> Robot:
    """A finalized plant of ``variant`` ('planning3' or 'arm6').

    Args:
        time_step: 0 for a continuous plant (default), > 0 for a discrete one [s].
        payload_kg: overrides the data file's payload mass (at the flange).
        tool: a tool on the flange in place of the payload; the robot's
            ``tcp`` is then the tool's TCP.
    """
    return _populate(MultibodyPlant(time_step), model, variant, payload_kg, tool)


def add_robot_with_scene_graph(builder: DiagramBuilder, model: RobotModel,
                               variant: str = "planning3", time_step: float = 0.0,
                               payload_kg: float | None = None, tool: Tool | None = None,
                               tool_radius: float | None = None
                               ) -> tuple[Robot, SceneGraph]:
    """Adds the plant with a SceneGraph to ``builder`` (for visualisation),
    with ``tool`` on the flange seen as a cylinder of ``tool_radius`` [m]."""
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step)
    return _populate(plant, model, variant, payload_kg, tool, tool_radius), scene_graph


def tcp_position(robot: Robot, context, q: np.ndarray) -> np.ndarray:
    """TCP position in the world [m] by Drake's kinematics, at joints ``q``."""
    robot.plant.SetPositions(context, robot.instance, q)
    return robot.tcp.CalcPoseInWorld(context).translation()
