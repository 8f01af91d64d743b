"""The robot as a Drake MultibodyPlant, built from the committed URDFs."""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import (
    Frame,
    ModelInstanceIndex,
    SpatialInertia,
    UnitInertia,
)
from pydrake.systems.framework import DiagramBuilder

from irb_drake.robot.data import RobotModel
from irb_drake.robot.urdf import BASE_LINK, TCP_FRAME, make_urdf, urdf_path

PAYLOAD_BODY = "payload"


@dataclasses.dataclass
class Robot:
    """A finalized plant with the handles the rest of irb_drake needs."""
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
             payload_kg: float | None) -> ModelInstanceIndex:
    """One arm from ``source`` (_urdf_source) welded to the world at the origin,
    with its payload."""
    text, filename = source
    if filename is not None:
        (instance,) = parser.AddModels(filename)
    else:
        (instance,) = parser.AddModelsFromString(text, "urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(BASE_LINK, instance),
                     RigidTransform())
    mass = model.payload_mass if payload_kg is None else payload_kg
    if mass > 0:
        # A point mass at payload_com from the flange, in flange axes (docs/method.md §2.3).
        inertia = SpatialInertia(mass, model.payload_com, UnitInertia(0.0, 0.0, 0.0))
        body = plant.AddRigidBody(PAYLOAD_BODY, instance, inertia)
        plant.WeldFrames(plant.GetFrameByName(TCP_FRAME, instance), body.body_frame(),
                         RigidTransform())
    return instance


def _populate(plant: MultibodyPlant, model: RobotModel, variant: str,
              payload_kg: float | None) -> Robot:
    instance = _add_arm(plant, Parser(plant), model, _urdf_source(model, variant), payload_kg)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -model.gravity])
    plant.Finalize()
    return Robot(plant=plant, instance=instance, tcp=plant.GetFrameByName(TCP_FRAME, instance),
                 model=model, variant=variant)


def make_grid_plant(model: RobotModel, instances: int) -> MultibodyPlant:
    """A finalized plant of ``instances`` independent planning arms, all at
    the origin: arm k is the robot at grid point k, so one plant call
    evaluates a whole grid (robot/dynamics.py's GridDynamics)."""
    plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    parser.SetAutoRenaming(True)   # the same URDF, loaded again and again
    source = _urdf_source(model, "planning3")
    for _ in range(instances):
        _add_arm(plant, parser, model, source, None)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -model.gravity])
    plant.Finalize()
    return plant


def make_robot(model: RobotModel, variant: str = "planning3", time_step: float = 0.0,
               payload_kg: float | None = None) -> Robot:
    """A finalized plant of ``variant`` ('planning3' or 'arm6').

    Args:
        time_step: 0 for a continuous plant (default), > 0 for a discrete one [s].
        payload_kg: overrides the data file's payload mass (at the TCP).
    """
    return _populate(MultibodyPlant(time_step), model, variant, payload_kg)


def add_robot_with_scene_graph(builder: DiagramBuilder, model: RobotModel,
                               variant: str = "planning3", time_step: float = 0.0,
                               payload_kg: float | None = None
                               ) -> tuple[Robot, SceneGraph]:
    """Adds the plant with a SceneGraph to ``builder`` (for visualisation)."""
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step)
    return _populate(plant, model, variant, payload_kg), scene_graph


def tcp_position(robot: Robot, context, q: np.ndarray) -> np.ndarray:
    """TCP position in the world [m] by Drake's kinematics, at joints ``q``."""
    robot.plant.SetPositions(context, robot.instance, q)
    return robot.tcp.CalcPoseInWorld(context).translation()
