"""Clearances between the robot, its tool, the plinth and the floor, by
Drake's geometry queries (signed distance), with their derivatives.

The planning arm's plant carries the collision boxes of its URDF (from the
data file: robot/urdf.py), the plinth box under base_link, a slab for the
floor at the plinth's foot, and the tool: a sphere at the TCP. The
watched pairs (:data:`PAIRS`) are the tool against every body it is not
mounted on, the plinth and the floor, and the non-adjacent arm links against
each other and the plinth. Each pair's clearance is the signed distance of
its closest geometries (negative: penetration) from
``ComputeSignedDistancePairwiseClosestPoints``; its derivative with respect
to q is n^T (J_A(p_A) - J_B(p_B)), with n the unit normal of the closest
points p_A, p_B and J the translational Jacobians of those points on their
bodies (the standard first-order variation of a signed distance).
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
    Sphere,
)
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import DiagramBuilder

from irb_drake.robot import dual
from irb_drake.robot.data import RobotModel
from irb_drake.robot.plant import _add_arm, _urdf_source
from irb_drake.robot.urdf import PLINTH, TCP_FRAME, link_name

FLOOR_SLAB = (20.0, 20.0, 1.0)   # [m]: far wider than the arm reaches
# Pairs farther apart than this [m] read as this far (CollisionModel): far
# beyond any clearance a task asks, and the query then skips them.
QUERY_DISTANCE = 0.15
TOOL = "tool"
FLOOR = "floor"
BASE = "base_link"


@dataclasses.dataclass(frozen=True)
class Pair:
    """Two watched owners of geometry: a body name, or tool/plinth/floor."""
    a: str
    b: str

    @property
    def label(self) -> str:
        return f"{self.a} vs {self.b}"


#: the watched pairs of the planning arm (links 4-6 ride on link_3, which
#: carries the tool). CHOICE: link_1 vs link_3 is left to joint 3's range:
#: the bounding boxes, coarse around the shoulder, overlap by 41 mm at q3 =
#: 55 deg, the manufacturer's own limit, which exists to keep the forearm off
#: the base turret (the optimum of circle_r15 sits on that limit).
PAIRS = (Pair(TOOL, BASE), Pair(TOOL, link_name(1)), Pair(TOOL, link_name(2)),
         Pair(TOOL, PLINTH), Pair(TOOL, FLOOR),
         Pair(BASE, link_name(2)), Pair(BASE, link_name(3)),
         Pair(link_name(2), PLINTH), Pair(link_name(3), PLINTH))


def box_corners(X_world: RigidTransform, size) -> np.ndarray:
    """The 8 corners (8, 3) [m] in the world of a box of ``size`` (3,) [m]
    centred at the pose ``X_world``, x slowest, z fastest (for plots)."""
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    half = 0.5 * np.asarray(size, float)
    return (X_world.rotation().matrix() @ (signs * half).T).T + X_world.translation()


def bounding_radius(shape) -> float:
    """The radius [m] of the sphere about a Box's, Cylinder's or Sphere's
    centre that holds it."""
    if isinstance(shape, Box):
        return 0.5 * float(np.linalg.norm([shape.width(), shape.depth(), shape.height()]))
    if isinstance(shape, Cylinder):
        return float(np.hypot(shape.radius(), 0.5 * shape.length()))
    return float(shape.radius())


class PointAcceleration:
    """A bound on the relative acceleration [m/s^2] of any two points of each
    watched pair's geometry at given joint positions, velocities and
    accelerations (the clearance between check points, docs/method.md §3.5).

    A point r from its body's origin accelerates by a_o + alpha x r + omega
    x (omega x r), so no point of a body whose geometry lies within R of
    its origin accelerates by more than |a_o| + (|alpha| + |omega|^2) R
    (R: each geometry's centre distance plus its bounding radius, the
    largest on the body). A pair's bound is the sum of its two owners'
    (an owner's: the largest of its bodies'; a fixed one's: 0).
    """

    def __init__(self, plant, inspector, owners: dict, pairs, instance):
        """``owners``: geometry id -> owner name of every proximity geometry
        of ``plant``; ``pairs``: the watched (owner, owner) pairs, in order;
        ``instance``: the model instance whose joints move."""
        self._plant, self._instance = plant, instance
        radius, bodies = {}, {}
        for g, owner in owners.items():
            body = plant.GetBodyFromFrameId(inspector.GetFrameId(g))
            if body.model_instance() != instance:
                continue                    # the world's boxes, the plate: they stand still
            reach = (np.linalg.norm(inspector.GetPoseInFrame(g).translation())
                     + bounding_radius(inspector.GetShape(g)))
            radius[body.index()] = max(radius.get(body.index(), 0.0), reach)
            bodies.setdefault(owner, set()).add(body.index())
        self._radius = radius
        self._index = {index: k for k, index in enumerate(radius)}
        self._pairs = [[[self._index[b] for b in bodies.get(owner, ())] for owner in pair]
                       for pair in pairs]

    def __call__(self, context, q: np.ndarray, v: np.ndarray, vdot: np.ndarray) -> np.ndarray:
        """The bound (N, P) [m/s^2] per watched pair at joint rows q, q_dot,
        q_ddot (N, n) each (floats); ``context`` the plant's."""
        plant, instance = self._plant, self._instance
        indices = list(self._radius)
        bodies = [plant.get_body(i) for i in indices]
        # Per row and body: the origin's acceleration, the angular acceleration
        # and the angular velocity, (N, B, 3) each.
        a_o, alpha, omega = (np.empty((len(q), len(indices), 3)) for _ in range(3))
        full = np.zeros(plant.num_velocities())
        for k in range(len(q)):
            plant.SetPositions(context, instance, q[k])
            plant.SetVelocities(context, instance, v[k])
            plant.SetVelocitiesInArray(instance, vdot[k], full)
            accelerations = plant.CalcSpatialAccelerationsFromVdot(context, full)
            for b, (index, body) in enumerate(zip(indices, bodies)):
                A = accelerations[int(index)]
                a_o[k, b], alpha[k, b] = A.translational(), A.rotational()
                omega[k, b] = plant.EvalBodySpatialVelocityInWorld(context, body).rotational()
        R = np.array([self._radius[i] for i in indices])
        body = (np.linalg.norm(a_o, axis=2)
                + (np.linalg.norm(alpha, axis=2) + np.sum(omega ** 2, axis=2)) * R)
        out = np.zeros((len(q), len(self._pairs)))
        for p, owners in enumerate(self._pairs):
            for columns in owners:
                if columns:
                    out[:, p] += body[:, columns].max(axis=1)
        return out


def floor_pose(model: RobotModel) -> RigidTransform:
    """The pose of the floor slab (FLOOR_SLAB): its top the plinth's foot."""
    return RigidTransform([0.0, 0.0, -model.plinth_height - FLOOR_SLAB[2] / 2])


class CollisionModel:
    """The planning arm with its collision geometry and the tool sphere."""

    def __init__(self, model: RobotModel, tool_radius: float,
                 max_distance: float = QUERY_DISTANCE):
        """``max_distance`` [m]: a pair farther apart than this reads as this
        far, with zero derivative -- the exact derivative of min(distance,
        max_distance); the query then skips far pairs, which is most of them."""
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
        instance = _add_arm(plant, Parser(plant), model, _urdf_source(model, "planning3"), 0.0)
        tcp = plant.GetFrameByName(TCP_FRAME, instance)
        tool = plant.RegisterCollisionGeometry(
            tcp.body(), tcp.GetFixedPoseInBodyFrame(), Sphere(tool_radius), TOOL,
            ProximityProperties())
        # The floor: a slab whose top is the plinth's foot (a half-space would
        # do for the tool, but Drake has no box-to-half-space signed distance).
        floor = plant.RegisterCollisionGeometry(plant.world_body(), floor_pose(model),
                                                Box(*FLOOR_SLAB), FLOOR, ProximityProperties())
        plant.Finalize()
        self._diagram = builder.Build()
        self._context = self._diagram.CreateDefaultContext()
        self._plant, self._scene_graph = plant, scene_graph
        self._plant_context = plant.GetMyMutableContextFromRoot(self._context)
        self._sg_context = scene_graph.GetMyContextFromRoot(self._context)
        self.max_distance = max_distance
        inspector = scene_graph.model_inspector()
        self._owner = {}
        for g in inspector.GetAllGeometryIds(Role.kProximity):
            if g == tool:
                self._owner[g] = TOOL
            elif g == floor:
                self._owner[g] = FLOOR
            elif inspector.GetName(g).endswith(PLINTH):
                self._owner[g] = PLINTH
            else:
                self._owner[g] = plant.GetBodyFromFrameId(inspector.GetFrameId(g)).name()
        self._index = {frozenset((p.a, p.b)): k for k, p in enumerate(PAIRS)}
        self._inspector = inspector
        # Only the watched pairs are queried: everything excluded, then each allowed.
        def owned_by(name):
            return GeometrySet([g for g, owner in self._owner.items() if owner == name])
        declaration = CollisionFilterDeclaration().ExcludeWithin(GeometrySet(list(self._owner)))
        for p in PAIRS:
            declaration.AllowBetween(owned_by(p.a), owned_by(p.b))
        scene_graph.collision_filter_manager(self._sg_context).Apply(declaration)
        self._query_port = scene_graph.get_query_output_port()
        self._accelerations = PointAcceleration(plant, inspector, self._owner,
                                                [(p.a, p.b) for p in PAIRS], instance)

    def pair_accelerations(self, q: np.ndarray, v: np.ndarray, vdot: np.ndarray) -> np.ndarray:
        """A bound (N, P) [m/s^2] on the relative acceleration of any two
        points of each watched pair at joint rows q, q_dot, q_ddot (N, n)
        each (:class:`PointAcceleration`)."""
        return self._accelerations(self._plant_context, q, v, vdot)

    def _body(self, geometry):
        return self._plant.GetBodyFromFrameId(self._inspector.GetFrameId(geometry))

    def at(self, q: np.ndarray, derivatives: bool = True
           ) -> tuple[np.ndarray, np.ndarray | None]:
        """Clearance [m] of every watched pair (P,) and, with ``derivatives``,
        d clearance / dq (P, n) at joints q (n,)."""
        plant, context = self._plant, self._plant_context
        plant.SetPositions(context, q)
        query = self._query_port.Eval(self._sg_context)
        if not derivatives:
            return self._values(query), None
        n = len(q)
        values = np.full(len(PAIRS), self.max_distance)
        jacobian = np.zeros((len(PAIRS), n))
        world = plant.world_frame()
        for result in query.ComputeSignedDistancePairwiseClosestPoints(self.max_distance):
            key = frozenset((self._owner[result.id_A], self._owner[result.id_B]))
            k = self._index.get(key)
            if k is None or result.distance >= values[k]:
                continue
            values[k] = result.distance
            # d(distance)/dq = nhat_BA . (J_A(p_A) - J_B(p_B)), points fixed on their bodies.
            row = np.zeros(n)
            for geometry, point, sign in ((result.id_A, result.p_ACa, 1.0),
                                          (result.id_B, result.p_BCb, -1.0)):
                body = self._body(geometry)
                X_BG = self._inspector.GetPoseInFrame(geometry)
                J = plant.CalcJacobianTranslationalVelocity(
                    context, JacobianWrtVariable.kQDot, body.body_frame(), X_BG @ point,
                    world, world)
                row += sign * result.nhat_BA_W @ J
            jacobian[k] = row
        return values, jacobian

    def _values(self, query) -> np.ndarray:
        """The clearances (P,) of a query (the float path of :meth:`at`: the
        dense checks' many points)."""
        values = [self.max_distance] * len(PAIRS)
        owner, index = self._owner, self._index
        for result in query.ComputeSignedDistancePairwiseClosestPoints(self.max_distance):
            k = index.get(frozenset((owner[result.id_A], owner[result.id_B])))
            if k is not None and result.distance < values[k]:
                values[k] = result.distance
        return np.array(values)

    def boxes_at(self, q: np.ndarray) -> list[tuple[str, np.ndarray]]:
        """(owner, the 8 corners in the world (8, 3) [m]) of every box at q (for plots)."""
        self._plant.SetPositions(self._plant_context, q)
        query = self._scene_graph.get_query_output_port().Eval(self._sg_context)
        out = []
        for g, owner in self._owner.items():
            shape = self._inspector.GetShape(g)
            if owner == FLOOR or not isinstance(shape, Box):
                continue
            out.append((owner, box_corners(RigidTransform(query.GetPoseInWorld(g).GetAsMatrix4()),
                                           [shape.width(), shape.depth(), shape.height()])))
        return out

    def clearances(self, q, placement=None):
        """Clearances (N, P) [m] of joint rows q (N, n), floats or a Dual
        (the derivatives chained through dq); ``placement`` is not read:
        the plinth and the floor stay where they are."""
        with_derivatives = isinstance(q, dual.Dual)
        rows = [self.at(qk, with_derivatives) for qk in dual.value(q)]
        values = np.array([r[0] for r in rows])
        if not with_derivatives:
            return values
        jacobians = np.array([r[1] for r in rows])           # (N, P, n)
        return dual.Dual(values, np.einsum("kpj,kjz->kpz", jacobians, q.grad))
