"""The six-axis arm and its tool among the cell's obstacles, by Drake's
geometry queries (docs/method.md §6.5).

The arm6 plant carries the data file's collision boxes of every link; the
tool is a cylinder of the task's tool radius from the flange to its TCP; the
obstacles are boxes fixed in the world (the workpiece plate under the path,
and the task's fixtures). Each watched pair is one owner of the arm (a link
or the tool) against one obstacle, its clearance the signed distance of
their closest geometries from ``ComputeSignedDistancePairwiseClosestPoints``
(negative: penetration). The plinth stands on the floor beside the fixtures
and is not watched. The tool against the workpiece is not watched either:
its nozzle touches the part at the TCP by design.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.geometry import (
    Box,
    CollisionFilterDeclaration,
    Cylinder,
    GeometrySet,
    ProximityProperties,
    Role,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from irb_drake.robot.collision import QUERY_DISTANCE, TOOL
from irb_drake.robot.data import RobotModel
from irb_drake.robot.plant import _add_arm, _urdf_source
from irb_drake.robot.tool import Tool
from irb_drake.robot.urdf import PLINTH, TCP_FRAME

WORKPIECE = "workpiece"


@dataclasses.dataclass(frozen=True)
class Obstacle:
    """A box fixed in the cell: ``size`` (3,) [m], its centre's pose in the
    base frame ``X_world``."""
    name: str
    size: np.ndarray
    X_world: RigidTransform


@dataclasses.dataclass(frozen=True)
class CellClearance:
    """The closest watched pair over a lap: its label, clearance [m] and the
    index of the joint row where it is closest."""
    pair: str
    clearance: float
    index: int


class CellCollision:
    """The six-joint arm with ``tool`` (a cylinder of ``tool_radius`` [m]
    from the flange to the TCP) among ``obstacles`` (module docstring)."""

    def __init__(self, model: RobotModel, tool: Tool, tool_radius: float,
                 obstacles: tuple[Obstacle, ...], max_distance: float = QUERY_DISTANCE):
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
        instance = _add_arm(plant, Parser(plant), model, _urdf_source(model, "arm6"), 0.0)
        flange = plant.GetFrameByName(TCP_FRAME, instance)
        tcp = tool.X_flange_tcp.translation()
        length = float(np.linalg.norm(tcp))
        owners = {}
        if length > 0:
            # Drake's cylinder lies along its frame's z: turned onto flange -> TCP.
            axis = RotationMatrix.MakeFromOneVector(tcp / length, 2)
            X_FC = flange.GetFixedPoseInBodyFrame() @ RigidTransform(axis, tcp / 2)
            owners[plant.RegisterCollisionGeometry(flange.body(), X_FC,
                                                   Cylinder(tool_radius, length), TOOL,
                                                   ProximityProperties())] = TOOL
        for obstacle in obstacles:
            g = plant.RegisterCollisionGeometry(plant.world_body(), obstacle.X_world,
                                                Box(*obstacle.size), obstacle.name,
                                                ProximityProperties())
            owners[g] = obstacle.name
        plant.Finalize()
        self._diagram = builder.Build()
        context = self._diagram.CreateDefaultContext()
        self._plant, self._scene_graph = plant, scene_graph
        self._plant_context = plant.GetMyMutableContextFromRoot(context)
        self._sg_context = scene_graph.GetMyContextFromRoot(context)
        self.max_distance = max_distance
        inspector = scene_graph.model_inspector()
        for g in inspector.GetAllGeometryIds(Role.kProximity):
            if g not in owners and not inspector.GetName(g).endswith(PLINTH):
                owners[g] = plant.GetBodyFromFrameId(inspector.GetFrameId(g)).name()
        self._owners = owners
        names = {o.name for o in obstacles}
        arm = sorted({o for o in owners.values() if o not in names})
        self.pairs = [(a, b) for b in sorted(names) for a in arm
                      if not (a == TOOL and b == WORKPIECE)]

        def owned_by(name):
            return GeometrySet([g for g, owner in owners.items() if owner == name])
        declaration = CollisionFilterDeclaration().ExcludeWithin(
            GeometrySet(inspector.GetAllGeometryIds(Role.kProximity)))
        for a, b in self.pairs:
            declaration.AllowBetween(owned_by(a), owned_by(b))
        scene_graph.collision_filter_manager(self._sg_context).Apply(declaration)

    def at(self, q: np.ndarray) -> dict[tuple[str, str], float]:
        """Clearance [m] of every watched pair at joints q (6,); a pair
        farther apart than max_distance reads as max_distance."""
        self._plant.SetPositions(self._plant_context, q)
        query = self._scene_graph.get_query_output_port().Eval(self._sg_context)
        clearances = dict.fromkeys(self.pairs, self.max_distance)
        for result in query.ComputeSignedDistancePairwiseClosestPoints(self.max_distance):
            a, b = self._owners[result.id_A], self._owners[result.id_B]
            key = (a, b) if (a, b) in clearances else (b, a)
            clearances[key] = min(clearances[key], result.distance)
        return clearances

    def closest(self, q_rows: np.ndarray) -> CellClearance:
        """The closest watched pair over joint rows ``q_rows`` (N, 6)."""
        best = CellClearance("", np.inf, -1)
        for k, q in enumerate(q_rows):
            for (a, b), d in self.at(q).items():
                if d < best.clearance:
                    best = CellClearance(f"{a} vs {b}", float(d), k)
        return best
