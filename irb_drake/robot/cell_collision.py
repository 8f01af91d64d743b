"""The six-axis arm and its tool among the cell's obstacles and against
itself, by Drake's geometry queries (docs/method.md §6.5), with their
derivatives.

The arm6 plant carries the data file's collision boxes of every link and the
plinth; the tool is a cylinder of the task's tool radius from the flange to
its TCP; the floor is robot/collision.py's slab; the obstacles are boxes: the
task's fixtures, fixed in the base frame, and the workpiece plate, on a free
body whose pose each query is given (it moves with the placement). The
watched pairs (:func:`cell_pairs`) are the arm's own (:data:`ARM_PAIRS`),
every owner of the arm (a link or the tool) against every obstacle, and the
workpiece against the fixed boxes, each pair's clearance the signed distance
of their closest geometries from ``ComputeSignedDistancePairwiseClosestPoints``
(negative: penetration). The tool touches the part at the TCP by design: its
tip (the task's ``tool.tip_mm`` from the TCP) may; the rest of it, a second
cylinder of the same radius (:func:`body_cylinder`), is watched against the
workpiece.

Derivatives, as robot/collision.py's: with n the unit normal from B's
closest point to A's, d clearance = n . (d p_A - d p_B), each closest point
moving with its body: d p = J(q) dq on the arm; on the plate, p = R c + o
for its pose (R, o) and the point c in the plate's frame, so d p = dR c + do.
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
from pydrake.multibody.tree import JacobianWrtVariable, SpatialInertia
from pydrake.systems.framework import DiagramBuilder

from irb_drake.robot import dual
from irb_drake.robot.collision import (
    BASE,
    FLOOR,
    FLOOR_SLAB,
    QUERY_DISTANCE,
    TOOL,
    PointAcceleration,
    floor_pose,
)
from irb_drake.robot.data import COLLISION_LINKS, RobotModel
from irb_drake.robot.plant import _add_arm, _urdf_source
from irb_drake.robot.tool import Tool
from irb_drake.robot.urdf import PLINTH, TCP_FRAME

WORKPIECE = "workpiece"
TOOL_BODY = "tool body"    # the tool less its tip: what must keep clear of the workpiece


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


#: the six-joint arm's own watched pairs, as robot/collision.py's PAIRS are
#: the three joints': the tool against every link it does not ride on but
#: link 4 (the forearm's rolling tube, next to it over link 5), the plinth
#: and the floor; the wrist's end (links 5 and 6) against the base, link 1
#: and the plinth; links 2 and 3 against the base and the plinth. CHOICE, as
#: there: link 1 against the forearm (links 3 and 4) is left to joint 3's
#: range, where the coarse boxes overlap.
ARM_PAIRS = tuple([(TOOL, link) for link in (BASE, "link_1", "link_2", "link_3", PLINTH, FLOOR)]
                  + [(link, other) for link in ("link_5", "link_6")
                     for other in (BASE, "link_1", PLINTH)]
                  + [(BASE, "link_2"), (BASE, "link_3"), ("link_2", PLINTH), ("link_3", PLINTH)])


# How far [m] a fixed box may seem to reach into the base or the plinth and
# still only touch it: the signed distance's rounding (-1e-16 m measured).
TOUCHING = 1e-6


def cell_pairs(model: RobotModel, obstacles: tuple[str, ...],
               tool_body: bool = False) -> tuple[tuple[str, str], ...]:
    """The watched pairs of the six-joint arm (module docstring): its own
    (:data:`ARM_PAIRS`), every arm owner (the links with collision boxes,
    and the tool) against every obstacle named in ``obstacles``, but the
    tool against the workpiece; where the workpiece is among them, the
    tool's body (``tool_body``: the tool less its tip) against it, and it
    against every other obstacle (the part in a fixture or on a table)."""
    arm = sorted({COLLISION_LINKS[b.link] for b in model.collision_boxes} | {TOOL})
    pairs = ARM_PAIRS + tuple((a, b) for b in sorted(obstacles) for a in arm
                              if not (a == TOOL and b == WORKPIECE))
    if WORKPIECE in obstacles:
        pairs += (((TOOL_BODY, WORKPIECE),) if tool_body else ()) + tuple(
            (WORKPIECE, b) for b in sorted(obstacles) if b != WORKPIECE)
    return pairs


def body_cylinder(tool: Tool, tip: float) -> tuple[RigidTransform, float] | None:
    """The tool less the ``tip`` [m] at its TCP end (the part that may touch
    the workpiece): the pose of its centre in the flange frame (z along
    flange -> TCP) and its length [m]; None where the tip is the whole tool."""
    whole = tool.cylinder()
    if whole is None or whole[1] <= tip:
        return None
    X_FC, length = whole
    axis = X_FC.rotation().col(2)
    return RigidTransform(X_FC.rotation(), axis * (length - tip) / 2), length - tip


class CellCollision:
    """The six-joint arm with ``tool`` (a cylinder of ``tool_radius`` [m]
    from the flange to the TCP) among the fixed ``boxes`` and, given its
    ``workpiece`` size (3,) [m], the workpiece plate (module docstring)."""

    def __init__(self, model: RobotModel, tool: Tool, tool_radius: float,
                 boxes: tuple[Obstacle, ...], workpiece: np.ndarray | None = None,
                 max_distance: float = QUERY_DISTANCE, tip: float = 0.0):
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
        instance = _add_arm(plant, Parser(plant), model, _urdf_source(model, "arm6"), 0.0)
        flange = plant.GetFrameByName(TCP_FRAME, instance)
        owners = {}
        if tool.cylinder() is not None:
            X_FC, length = tool.cylinder()
            owners[plant.RegisterCollisionGeometry(
                flange.body(), flange.GetFixedPoseInBodyFrame() @ X_FC,
                Cylinder(tool_radius, length), TOOL, ProximityProperties())] = TOOL
        body = body_cylinder(tool, tip) if workpiece is not None else None
        if body is not None:
            X_FB, length = body
            owners[plant.RegisterCollisionGeometry(
                flange.body(), flange.GetFixedPoseInBodyFrame() @ X_FB,
                Cylinder(tool_radius, length), TOOL_BODY, ProximityProperties())] = TOOL_BODY
        owners[plant.RegisterCollisionGeometry(plant.world_body(), floor_pose(model),
                                               Box(*FLOOR_SLAB), FLOOR,
                                               ProximityProperties())] = FLOOR
        for box in boxes:
            g = plant.RegisterCollisionGeometry(plant.world_body(), box.X_world, Box(*box.size),
                                                box.name, ProximityProperties())
            owners[g] = box.name
        self._plate = None
        if workpiece is not None:
            # A free body only to be posed (never simulated): its mass is immaterial.
            self._plate = plant.AddRigidBody(
                WORKPIECE, plant.AddModelInstance(WORKPIECE),
                SpatialInertia.SolidBoxWithMass(1.0, *workpiece))
            owners[plant.RegisterCollisionGeometry(self._plate, RigidTransform(),
                                                   Box(*workpiece), WORKPIECE,
                                                   ProximityProperties())] = WORKPIECE
        plant.Finalize()
        self._diagram = builder.Build()
        context = self._diagram.CreateDefaultContext()
        self._plant, self._scene_graph, self._instance = plant, scene_graph, instance
        self._plant_context = plant.GetMyMutableContextFromRoot(context)
        self._sg_context = scene_graph.GetMyContextFromRoot(context)
        self.max_distance = max_distance
        inspector = scene_graph.model_inspector()
        self._inspector = inspector
        for g in inspector.GetAllGeometryIds(Role.kProximity):
            if g not in owners:
                owners[g] = (PLINTH if inspector.GetName(g).endswith(PLINTH)
                             else plant.GetBodyFromFrameId(inspector.GetFrameId(g)).name())
        self._owners = owners
        self.pairs = cell_pairs(model, tuple(b.name for b in boxes)
                                + ((WORKPIECE,) if workpiece is not None else ()),
                                tool_body=body is not None)
        self._index = {pair: k for k, pair in enumerate(self.pairs)}
        # The arm's columns of a Jacobian over all positions (the plate's free
        # body has seven more).
        self._arm_columns = np.array([plant.get_joint(j).position_start()
                                      for j in plant.GetJointIndices(instance)
                                      if plant.get_joint(j).num_positions() == 1])

        def owned_by(name):
            return GeometrySet([g for g, owner in owners.items() if owner == name])
        declaration = CollisionFilterDeclaration().ExcludeWithin(
            GeometrySet(inspector.GetAllGeometryIds(Role.kProximity)))
        for a, b in self.pairs:
            declaration.AllowBetween(owned_by(a), owned_by(b))
        scene_graph.collision_filter_manager(self._sg_context).Apply(declaration)
        self._accelerations = PointAcceleration(plant, inspector, owners, self.pairs, instance)

    def pair_accelerations(self, q: np.ndarray, v: np.ndarray, vdot: np.ndarray) -> np.ndarray:
        """A bound (N, P) [m/s^2] on the relative acceleration of any two
        points of each watched pair at joint rows q, q_dot, q_ddot (N, 6)
        each (robot/collision.py's PointAcceleration; the plate and the
        boxes stand still through a lap)."""
        return self._accelerations(self._plant_context, q, v, vdot)

    def fixed_overlaps(self) -> list[tuple[str, str, float]]:
        """(box, base or plinth, signed distance [m] < 0) of every fixed box
        that reaches into the robot's base or plinth: what no joint motion
        or placement changes (the box touching them, distance 0 to within
        TOUCHING, is not)."""
        query = self._scene_graph.get_query_output_port().Eval(self._sg_context)
        robot = [g for g, owner in self._owners.items() if owner in (BASE, PLINTH)]
        boxes = [g for g, owner in self._owners.items()
                 if self._plant.GetBodyFromFrameId(self._inspector.GetFrameId(g)).index()
                 == self._plant.world_body().index() and owner not in (FLOOR, BASE, PLINTH)]
        overlaps = []
        for box in boxes:
            for part in robot:
                distance = query.ComputeSignedDistancePairClosestPoints(box, part).distance
                # Touching to within rounding is touching (a table against the plinth).
                if distance < -TOUCHING:
                    overlaps.append((self._owners[box], self._owners[part], float(distance)))
        return overlaps

    def column_overlaps(self, link: str, q1: np.ndarray) -> list[tuple[str, float]]:
        """(box, its least penetration depth [m]) of every fixed box that
        ``link`` -- one that only joint 1 moves -- reaches into at every
        angle of ``q1`` [rad]: what no motion of the arm leaves. The other
        joints are held at 0; the plate, which no such pair reads, at the
        origin."""
        rows = [self.at(np.concatenate([[angle], np.zeros(len(self._arm_columns) - 1)]),
                        RigidTransform() if self._plate is not None else None) for angle in q1]
        boxes = [b for (a, b) in self.pairs if a == link and b not in (FLOOR, WORKPIECE)]
        overlaps = []
        for box in boxes:
            depth = max(row[(link, box)] for row in rows)
            if depth < -TOUCHING:
                overlaps.append((box, -depth))
        return overlaps

    def _query(self, q: np.ndarray, X_workpiece: RigidTransform | None):
        plant, context = self._plant, self._plant_context
        plant.SetPositions(context, self._instance, q)
        if self._plate is not None:
            plant.SetFreeBodyPose(context, self._plate, X_workpiece)
        query = self._scene_graph.get_query_output_port().Eval(self._sg_context)
        return query.ComputeSignedDistancePairwiseClosestPoints(self.max_distance)

    def at(self, q: np.ndarray, X_workpiece: RigidTransform | None = None
           ) -> dict[tuple[str, str], float]:
        """Clearance [m] of every watched pair at joints q (6,), the plate at
        ``X_workpiece``; a pair farther apart than max_distance reads as
        max_distance."""
        values, _, _ = self._rows(q, X_workpiece, derivatives=False)
        return dict(zip(self.pairs, values))

    def _rows(self, q: np.ndarray, X_workpiece: RigidTransform | None, derivatives: bool):
        """Clearances (P,) at q (6,); with ``derivatives``, d/dq (P, 6) and
        d/d[R | o] of the plate's pose (P, 3, 4)."""
        P = len(self.pairs)
        values = np.full(P, self.max_distance)
        d_q, d_plate = np.zeros((P, len(q))), np.zeros((P, 3, 4))
        plant, context, world = self._plant, self._plant_context, self._plant.world_frame()
        for result in self._query(q, X_workpiece):
            a, b = self._owners[result.id_A], self._owners[result.id_B]
            k = self._index.get((a, b), self._index.get((b, a)))
            if k is None or result.distance >= values[k]:
                continue
            values[k] = result.distance
            if not derivatives:
                continue
            d_q[k], d_plate[k] = 0.0, 0.0
            for geometry, point, sign in ((result.id_A, result.p_ACa, 1.0),
                                          (result.id_B, result.p_BCb, -1.0)):
                normal = sign * result.nhat_BA_W
                if self._owners[geometry] == WORKPIECE:   # the plate's frame is its geometry's
                    d_plate[k] += np.outer(normal, np.append(point, 1.0))
                    continue
                body = plant.GetBodyFromFrameId(self._inspector.GetFrameId(geometry))
                if body.index() == plant.world_body().index():
                    continue                            # a fixed box
                X_BG = self._inspector.GetPoseInFrame(geometry)
                J = plant.CalcJacobianTranslationalVelocity(
                    context, JacobianWrtVariable.kQDot, body.body_frame(), X_BG @ point,
                    world, world)
                d_q[k] += normal @ J[:, self._arm_columns]
        return values, d_q, d_plate

    def clearances(self, q, R_workpiece=None, o_workpiece=None):
        """Clearances (N, P) [m] of joint rows q (N, 6), the plate's pose
        rotation ``R_workpiece`` (3, 3) and origin ``o_workpiece`` (3,)
        [m]; floats, or Duals with their derivatives chained through."""
        X = None
        if self._plate is not None:
            X = RigidTransform(RotationMatrix(dual.value(R_workpiece)), dual.value(o_workpiece))
        duals = [x for x in (q, R_workpiece, o_workpiece) if isinstance(x, dual.Dual)]
        rows = [self._rows(qk, X, bool(duals)) for qk in dual.value(q)]
        values = np.array([r[0] for r in rows])
        if not duals:
            return values
        k = duals[0].size
        grad = np.einsum("npj,njz->npz", np.array([r[1] for r in rows]), dual.gradient(q, k))
        if self._plate is not None:
            pose = np.concatenate([dual.gradient(R_workpiece, k),
                                   dual.gradient(o_workpiece, k)[:, None, :]], axis=1)
            grad += np.einsum("npij,ijz->npz", np.array([r[2] for r in rows]), pose)
        return dual.Dual(values, grad)

    def closest(self, q_rows: np.ndarray, X_workpiece: RigidTransform | None = None
                ) -> CellClearance:
        """The closest watched pair over joint rows ``q_rows`` (N, 6)."""
        best = CellClearance("", np.inf, -1)
        for k, q in enumerate(q_rows):
            for (a, b), d in self.at(q, X_workpiece).items():
                if d < best.clearance:
                    best = CellClearance(f"{a} vs {b}", float(d), k)
        return best
