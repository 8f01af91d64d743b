"""Task paths: the TCP path as an object, and where the task is placed.

The path protocol (:class:`Path`) is what every part of irb_drake asks of a
path. A path kind gives its shape in its own frame -- the point and its first
three derivatives in the path parameter theta, :meth:`Path.local` -- whether
it is closed, its length, the parameter of the shape point nearest to a
point in its frame (:meth:`Path.project_local`), and one lap as a robot
programmer's moves (:meth:`Path.moves`). The placement (placement.py) then
puts the path frame into the robot's base frame (4.1)-(4.4), (7.1):

    P(theta) = P0 + R_x(gamma) R_y(-alpha) R_z(beta) s(theta),   P0 = (x_c, y_c, z_c)

:meth:`Path.tcp` and :meth:`Path.project` do that for every kind. Every
kind takes SI values (points and lengths in metres); a task file's ``path``
section is read into one by formats/task_file.py. A new kind is one
subclass of :class:`Path` plus its reader there.

The kinds:

* ``circle`` (4.1)-(4.4): s(theta) = r (cos theta, sin theta, 0), so with
  beta = gamma = 0, x = x_c + r cos(theta) cos(alpha), y = y_c + r sin(theta),
  z = z_c + r cos(theta) sin(alpha).
* ``rounded_polygon``, ``spline``, ``contour_csv``: polynomial pieces
  (planning/problem/splines.py) parameterised by normalised arc length,
  theta = 2 pi s / L, so that the periodic Fourier profile applies to every
  kind unchanged and a constant theta_dot is a constant TCP speed.

:class:`OnPart` puts a path of any kind on a part (turned and moved in the
part's plane, run either way): the beads of a work cycle share one placement.
"""

from __future__ import annotations

import abc
import dataclasses
import enum
import math

import numpy as np

from irb_drake.planning.problem import splines
from irb_drake.planning.problem.placement import Placement
from irb_drake.robot import dual

TWO_PI = 2 * np.pi
#: a projection kept continuous looks this far [rad] either side of its last theta
NEAR_WINDOW = np.pi / 8
#: points a lap at which Path.bend_grid samples the curvature it follows
BEND_SAMPLES = 4096
#: points closer than this [m] are "the same point"
SAME_POINT = 1e-6


class PathError(ValueError):
    """A path's data is wrong: ``parameter`` names the constructor argument,
    with an index where one entry is wrong (``vertices[2]``); the task file's
    reader names its field."""

    def __init__(self, parameter: str, message: str):
        super().__init__(f"{parameter}: {message}")
        self.parameter = parameter
        self.message = message


class MoveKind(enum.Enum):
    """A controller's move instruction along a path."""
    LINEAR = "MoveL"      # a straight line to ``to``
    CIRCULAR = "MoveC"    # the circle through ``via`` to ``to``


@dataclasses.dataclass(frozen=True)
class Move:
    """One move of a lap as a robot programmer writes it: to the point ``to``
    (path frame [m]), through ``via`` on its circle for a circular move.
    ``theta`` [rad] is the path parameter ``to`` stands for (the point of
    the path there, or the nearest, for a point a biarc adds)."""
    kind: MoveKind
    to: np.ndarray
    theta: float
    via: np.ndarray | None = None

    def length(self, start: np.ndarray) -> float:
        """The length [m] of the move from ``start``: the line's, or the arc's
        through ``via``."""
        if self.kind is MoveKind.LINEAR:
            return float(np.linalg.norm(self.to - start))
        centre, radius, normal = circle_through(start, self.via, self.to)
        a, b = start - centre, self.to - centre
        # The arc runs from start through via: the angle from a to b that way.
        turn = math.atan2(np.cross(a, b) @ normal, a @ b) % TWO_PI
        return float(radius * turn)


def circle_through(a: np.ndarray, m: np.ndarray, b: np.ndarray) -> tuple:
    """The circle through a, m and b (in that order): (centre, radius, unit
    normal of its plane, oriented so that a -> m -> b turns positively)."""
    u, v = m - a, b - a
    w = np.cross(u, v)
    centre = a + (np.cross(w, u) * (v @ v) + np.cross(v, w) * (u @ u)) / (2 * (w @ w))
    return centre, float(np.linalg.norm(a - centre)), w / np.linalg.norm(w)


def _arc_points(a: np.ndarray, m: np.ndarray, b: np.ndarray, count: int) -> np.ndarray:
    """``count`` points of the arc from a through m to b, a and b included."""
    centre, radius, normal = circle_through(a, m, b)
    r = a - centre
    turn = Move(MoveKind.CIRCULAR, to=b, theta=0.0, via=m).length(a) / radius
    angles = np.linspace(0.0, turn, count)
    c, s = np.cos(angles)[:, None], np.sin(angles)[:, None]
    return centre + c * r + s * np.cross(normal, r)


def _distance_to(points: np.ndarray, curve: np.ndarray) -> float:
    """The largest distance [m] of ``points`` from the densely sampled ``curve``."""
    d2 = np.sum((points[:, None, :] - curve[None, :, :]) ** 2, axis=-1)
    return float(np.sqrt(np.max(np.min(d2, axis=1))))


def _arc_middle(p: np.ndarray, tangent: np.ndarray, q: np.ndarray,
                normal: np.ndarray) -> np.ndarray:
    """The middle point of the circular arc that leaves p along the unit
    ``tangent`` (in the plane of ``normal``) and ends at q."""
    inward = np.cross(normal, tangent)          # toward the centre of a left turn
    chord = q - p
    curvature = 2.0 * (inward @ chord) / (chord @ chord)   # signed: < 0 turns right
    if abs(curvature) * np.linalg.norm(chord) < 1e-9:      # a straight arc
        return 0.5 * (p + q)
    centre = p + inward / curvature
    # The arc turns by twice the angle between the tangent and the chord.
    half_turn = math.atan2(np.cross(tangent, chord) @ normal, tangent @ chord)
    c, s = math.cos(half_turn), math.sin(half_turn)
    r = p - centre
    return centre + c * r + s * np.cross(normal, r) + (1 - c) * (normal @ r) * normal


def biarc(p0: np.ndarray, t0: np.ndarray, p1: np.ndarray, t1: np.ndarray,
          normal: np.ndarray) -> tuple:
    """The equal-arm biarc from p0 (unit direction t0) to p1 (t1) in the
    plane of ``normal``: two circular arcs, tangent to t0 at p0, to each
    other at their junction j and to t1 at p1 (arms d t0 and d t1 of equal
    length d from either end; the junction tangent runs from the end of one
    arm to the other's). (j, the middle of the first arc, that of the second.)"""
    v = p1 - p0
    t = t0 + t1
    c = 1.0 - t0 @ t1
    if c < 1e-12:   # parallel tangents
        d = (v @ v) / (4.0 * (v @ t0))
    else:
        d = (-(v @ t) + math.sqrt((v @ t) ** 2 + 2.0 * c * (v @ v))) / (2.0 * c)
    a, b = p0 + d * t0, p1 - d * t1
    j = 0.5 * (a + b)
    tj = (b - a) / np.linalg.norm(b - a)
    return j, _arc_middle(p0, t0, j, normal), _arc_middle(j, tj, p1, normal)


@dataclasses.dataclass(frozen=True)
class TcpJet:
    """TCP position and its first four theta-derivatives at N points, each (N, 3) [m]."""
    p: object
    dp: object
    ddp: object
    dddp: object
    ddddp: object


def place(local: TcpJet, placement: Placement) -> TcpJet:
    """A path-frame jet put into the base frame: P = P0 + R s, P^(k) = R s^(k);
    each (N, 3), or (M, N, 3) for a batch of M placements."""
    R = placement.rotation()
    centre = placement.centre()
    if isinstance(R, dual.Dual):
        R_T = R.T
    else:   # one placement or a batch: the last two axes are the matrix's
        R_T = np.swapaxes(R, -1, -2)
        centre = centre[..., None, :]

    def turned(x):   # R x for each row x of (N, 3)
        return x @ R_T

    p = turned(local.p) + centre
    if isinstance(p, dual.Dual):
        return TcpJet(p, *(turned(x) for x in (local.dp, local.ddp, local.dddp, local.ddddp)))
    # A batch whose angles are shared turns each placement's derivatives alike.
    return TcpJet(p, *(np.broadcast_to(turned(x), p.shape)
                       for x in (local.dp, local.ddp, local.dddp, local.ddddp)))


class Path(abc.ABC):
    """The path protocol: a TCP path in its own frame, parameterised by theta."""

    #: a closed path: theta runs over [0, 2 pi) and the lap repeats
    closed: bool = True
    #: the kind's name, as a task file's ``path.kind`` gives it
    kind: str

    @abc.abstractmethod
    def local(self, theta: np.ndarray) -> TcpJet:
        """s(theta) and its first four derivatives in the path frame [m]."""

    @abc.abstractmethod
    def length(self) -> float:
        """Length of the path over one lap [m]."""

    @abc.abstractmethod
    def project_local(self, point: np.ndarray, near: float | None = None) -> float:
        """theta in [0, 2 pi) of the shape point nearest to ``point`` (path frame)
        [rad]; with ``near``, the nearest within NEAR_WINDOW of theta = near (a
        projection kept continuous along a path that crosses itself)."""

    @abc.abstractmethod
    def moves(self, tolerance: float) -> list[Move]:
        """One lap from theta = 0 (the start, ``local(0)``) as MoveL/MoveC
        moves, each within ``tolerance`` [m] of the path where the move is
        not exact; a MoveC is tangent to its neighbours (MoveL chords of a
        curve meet at an angle: the controller's zones round those)."""

    def curvature(self, theta: np.ndarray) -> np.ndarray:
        """kappa = |s' x s''| / |s'|^3 at each theta [1/m] (any parameterisation)."""
        jet = self.local(np.atleast_1d(np.asarray(theta, float)))
        return (np.linalg.norm(np.cross(jet.dp, jet.ddp), axis=1)
                / np.linalg.norm(jet.dp, axis=1) ** 3)

    def bend_grid(self, num_points: int, bend_weight: float) -> np.ndarray:
        """A periodic grid of ``num_points`` thetas from 0 [rad] whose density
        follows 1 + bend_weight kappa / mean(kappa): uniform where the path's
        curvature kappa is (a circle; bend_weight 0), up to 1 + bend_weight
        kappa / mean(kappa) times denser at corners and tight bends, where
        the joint accelerations and jerks peak (docs/method.md §4, refinement).

        theta_k = F^{-1}(k / N), F the density's normalised integral, taken on
        BEND_SAMPLES points a lap.
        """
        fine = np.linspace(0.0, TWO_PI, BEND_SAMPLES + 1)
        kappa = self.curvature(fine[:-1])
        mean = float(np.mean(kappa))
        density = 1.0 + (bend_weight * kappa / mean if mean > 0 else 0.0)
        density = np.append(density, density[0])
        cumulative = np.concatenate([[0.0], np.cumsum(
            0.5 * (density[1:] + density[:-1]) * np.diff(fine))])
        return np.interp(cumulative[-1] * np.arange(num_points) / num_points, cumulative, fine)

    def tcp(self, theta: np.ndarray, placement: Placement) -> TcpJet:
        """P(theta) and its derivatives in the base frame [m] (4.1)-(4.4)."""
        return place(self.local(np.atleast_1d(np.asarray(theta, float))), placement)

    def projector(self, placement: Placement):
        """The projection at ``placement``: a function (point, near) -> theta of
        the path point nearest to ``point`` in the base frame [rad] (near:
        as :meth:`project_local`); the placement's frame computed once (the
        controller projects every sample)."""
        R_T = dual.value(placement.rotation()).T
        centre = dual.value(placement.centre())

        def project(point: np.ndarray, near: float | None = None) -> float:
            return self.project_local(R_T @ (np.asarray(point, float) - centre), near)

        return project


class Circle(Path):
    """The circle of radius ``radius`` [m] about the path-frame origin (4.1)."""

    kind = "circle"

    def __init__(self, radius: float):
        if not (np.isfinite(radius) and radius > 0):
            raise PathError("radius", f"must be finite and > 0, got {radius * 1e3:g} mm")
        self.radius = radius

    def local(self, theta: np.ndarray) -> TcpJet:
        c, s = np.cos(theta), np.sin(theta)
        r = self.radius

        def xy(u, w):   # r (u, w, 0) per point, (N, 3)
            out = np.zeros(np.shape(theta) + (3,))
            out[..., 0], out[..., 1] = r * u, r * w
            return out

        return TcpJet(p=xy(c, s), dp=xy(-s, c), ddp=xy(-c, -s), dddp=xy(s, -c), ddddp=xy(c, s))

    def length(self) -> float:
        return TWO_PI * self.radius

    def moves(self, tolerance: float) -> list[Move]:
        """Two MoveC, through 90 to 180 deg and through 270 to 360 deg (exact)."""
        p = self.local(np.array([np.pi / 2, np.pi, 3 * np.pi / 2, 0.0])).p
        return [Move(MoveKind.CIRCULAR, to=p[1], theta=np.pi, via=p[0]),
                Move(MoveKind.CIRCULAR, to=p[3], theta=TWO_PI, via=p[2])]

    def project_local(self, point: np.ndarray, near: float | None = None) -> float:
        # Exact and unique (a circle does not cross itself): ``near`` is not needed.
        # The plane's normal component does not change the nearest angle.
        return math.atan2(float(point[1]), float(point[0])) % TWO_PI


class ArcLengthPath(Path):
    """A closed polynomial curve (splines.PolyCurve) by normalised arc length:
    s(theta) = c(u(L theta / 2 pi)), derivatives exact (splines module docstring)."""

    #: projection table: at least this many points a lap, and this many a piece
    TABLE_POINTS, TABLE_PER_PIECE = 720, 24
    PROJECTION_NEWTON_STEPS = 3

    def __init__(self, curve: splines.PolyCurve):
        self.curve = curve
        points = max(self.TABLE_POINTS, self.TABLE_PER_PIECE * curve.pieces)
        self._table_theta = np.arange(points) * TWO_PI / points
        self._table_piece, self._table_u = curve.locate(self._table_theta / TWO_PI * curve.length)
        self._table_p = curve.jet(self._table_piece, self._table_u).p

    def local(self, theta: np.ndarray) -> TcpJet:
        theta = np.asarray(theta, float)
        k = self.curve.length / TWO_PI                      # ds / dtheta
        jet = self.curve.arc_jet(np.mod(theta.ravel(), TWO_PI) * k)
        shape = theta.shape + (3,)
        return TcpJet(p=jet.p.reshape(shape), dp=(k * jet.d1).reshape(shape),
                      ddp=(k ** 2 * jet.d2).reshape(shape), dddp=(k ** 3 * jet.d3).reshape(shape),
                      ddddp=(k ** 4 * jet.d4).reshape(shape))

    def length(self) -> float:
        return self.curve.length

    def moves(self, tolerance: float) -> list[Move]:
        """MoveL through points at equal arc length, as many as keep each chord
        within ``tolerance`` of the curve (sagitta kappa h^2 / 8 at the largest
        curvature kappa), at least 8."""
        return self._lines(self._chords(0.0, TWO_PI, tolerance))

    def _lines(self, thetas: np.ndarray) -> list[Move]:
        """MoveL to the path's point at each of ``thetas``."""
        points = self.local(np.mod(thetas, TWO_PI)).p
        return [Move(MoveKind.LINEAR, to=p, theta=float(t)) for p, t in zip(points, thetas)]

    def _chords(self, start: float, end: float, tolerance: float) -> np.ndarray:
        """The ends of the equal chords from theta ``start`` to ``end`` (rule above)."""
        k = self.curve.length / TWO_PI
        theta = np.linspace(start, end, 257)
        kappa = np.max(np.linalg.norm(self.local(theta).ddp, axis=1)) / k ** 2
        span = (end - start) * k
        count = max(8, int(np.ceil(span / np.sqrt(8 * tolerance / max(kappa, 1e-12)))))
        return np.linspace(start, end, count + 1)[1:]

    def project_local(self, point: np.ndarray, near: float | None = None) -> float:
        point = np.asarray(point, float)
        points = len(self._table_theta)
        if near is None:
            candidates = np.arange(points)
        else:   # the table is uniform in theta: the window's entries by index
            step = TWO_PI / points
            candidates = np.arange(math.ceil((near - NEAR_WINDOW) / step),
                                   math.floor((near + NEAR_WINDOW) / step) + 1) % points
        d2 = np.sum((self._table_p[candidates] - point) ** 2, axis=1)
        best = candidates[np.argmin(d2)]
        # Newton in the curve's own parameter (no arc-length inversion), then back to s.
        piece, u = self.curve.nearest(point, int(self._table_piece[best]),
                                      float(self._table_u[best]), self.PROJECTION_NEWTON_STEPS)
        s = self.curve.arc_length(np.array([piece]), np.array([u]))[0]
        return float(np.mod(s / self.curve.length * TWO_PI, TWO_PI))


# ---------------------------------------------------------------- input checks


def check_loop(parameter: str, points: np.ndarray) -> None:
    """A closed loop of points (n, 3) [m]: at least 3, each listed once.

    Raises:
        PathError: naming ``parameter``.
    """
    if len(points) < 3:
        raise PathError(parameter, f"needs at least 3 points, got {len(points)}")
    gaps = splines.chord_lengths(points)
    if np.any(gaps < SAME_POINT):
        i = int(np.argmax(gaps < SAME_POINT))
        raise PathError(parameter, f"points {i} and {(i + 1) % len(points)} are the same "
                        f"point (a closed loop lists each point once)")


def _segments_cross(a, b, c, d) -> bool:
    """Whether the 2-D segments ab and cd intersect (proper or touching)."""
    def orient(p, q, r):
        return np.sign((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))

    def on(p, q, r):   # r on segment pq, given collinear
        return min(p[0], q[0]) <= r[0] <= max(p[0], q[0]) and \
            min(p[1], q[1]) <= r[1] <= max(p[1], q[1])
    o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
    if o1 != o2 and o3 != o4:
        return True
    return any(o == 0 and on(p, q, r) for o, p, q, r in
               ((o1, a, b, c), (o2, a, b, d), (o3, c, d, a), (o4, c, d, b)))


class RoundedPolygon(ArcLengthPath):
    """A closed polygon (vertices in the path plane [m]) with curvature-
    continuous corners.

    Each corner is a quintic Bezier blend from the point where a circular
    fillet of ``corner_radius`` would start, at distance d = r tan(phi / 2)
    from the vertex (phi the turning angle), to where it would end. Its
    control points are (T1, T1 + a t_in, T1 + 2a t_in, T2 - 2a t_out,
    T2 - a t_out, T2): the first three on the incoming edge and the last
    three on the outgoing one, so the blend's curvature is zero where it
    meets the straight edges and the path is C2 in arc length (finite jerk).
    The spread a = 0.35 sqrt(cos(phi / 2)) d is a fit to the a that gives the
    smallest largest curvature (scanned per turning angle): about 1.18 / r
    for every turn up to 150 deg (a fillet's is 1 / r; a = d / 2 would give
    4.3 / r at a right angle), 1.6 / r at 170 deg. theta = 0 is the end of
    the first vertex's corner, the start of the edge to the second.
    """

    kind = "rounded_polygon"

    def __init__(self, vertices: np.ndarray, corner_radius: float):
        """``vertices`` (n, 3) [m] in the path plane (z = 0), ``corner_radius`` [m]."""
        check_loop("vertices", vertices)
        self.vertices = vertices
        self.corner_radius = corner_radius
        n = len(vertices)
        for i in range(n):
            for j in range(i + 2, n):
                if (j + 1) % n == i:
                    continue   # adjacent through the closing edge
                if _segments_cross(vertices[i], vertices[(i + 1) % n], vertices[j],
                                   vertices[(j + 1) % n]):
                    raise PathError("vertices", f"the polygon crosses itself (edges "
                                    f"{i}-{(i + 1) % n} and {j}-{(j + 1) % n})")
        if not (np.isfinite(corner_radius) and corner_radius > 0):
            raise PathError("corner_radius", f"must be > 0 (a sharp corner has infinite "
                            f"curvature), got {corner_radius * 1e3:g}")
        edges = np.roll(vertices, -1, axis=0) - vertices     # edge i: vertex i -> i + 1
        edge_length = np.linalg.norm(edges, axis=1)
        direction = edges / edge_length[:, None]
        pieces, tangent, turns, corner = [], [], [], []
        for i in range(n):
            t_in, t_out = direction[i - 1], direction[i]
            turn = np.arccos(np.clip(t_in @ t_out, -1.0, 1.0))
            if turn < 1e-9:
                raise PathError(f"vertices[{i}]", "lies on the line through its neighbours")
            # The blend takes d of each adjacent edge: the two blends of an edge
            # must not overlap (a gentle turn takes little, whatever the radius).
            d = corner_radius * np.tan(turn / 2)
            shorter = min(edge_length[i - 1], edge_length[i])
            if d > shorter / 2:
                raise PathError("corner_radius", f"{corner_radius * 1e3:g} mm at vertex "
                                f"{i} needs {d * 1e3:.1f} mm of each adjacent edge, more "
                                f"than half the shorter one ({shorter * 1e3 / 2:.1f} mm)")
            tangent.append(d)
            turns.append(turn)
        for i in range(n):
            j = (i + 1) % n
            start = vertices[i] + tangent[i] * direction[i]
            end = vertices[j] - tangent[j] * direction[i]
            if np.linalg.norm(end - start) > SAME_POINT:
                pieces.append(splines.line(start, end))
                corner.append(False)
            V, d, t_in, t_out = vertices[j], tangent[j], direction[i], direction[j]
            T1, T2, a = V - d * t_in, V + d * t_out, 0.35 * np.sqrt(np.cos(turns[j] / 2)) * d
            pieces.append(splines.bezier([T1, T1 + a * t_in, T1 + 2 * a * t_in,
                                          T2 - 2 * a * t_out, T2 - a * t_out, T2]))
            corner.append(True)
        self._corner = corner
        super().__init__(splines.PolyCurve(np.array(pieces)))

    #: the most biarcs a corner is split into before it gets MoveL chords instead
    MAX_CORNER_BIARCS = 8
    #: points a corner's arcs and blend are sampled at to measure their distance
    ARC_SAMPLES, BLEND_SAMPLES = 24, 2000

    def moves(self, tolerance: float) -> list[Move]:
        """MoveL along each edge; each corner as few biarcs (two MoveC each,
        :func:`biarc`) as keep every arc within ``tolerance`` of the blend.
        A biarc is tangent to the blend where it starts and ends and to
        itself at its junction, so the moves meet the edges and each other
        tangentially. (One circle through a blend's ends and middle leaves
        the straight edge at an angle, 4.4 deg at rectangle_glue's corners;
        the fillet circle tangent to both edges strays 1.3 mm from the
        blend.) Where MAX_CORNER_BIARCS do not do, MoveL chords."""
        breaks = self.curve.piece_starts / self.curve.length * TWO_PI
        out = []
        for k, is_corner in enumerate(self._corner):
            start, end = breaks[k], breaks[k + 1]
            if not is_corner:
                out += self._lines(np.array([end]))
                continue
            arcs = self._corner_biarcs(start, end, tolerance)
            out += arcs if arcs is not None else self._lines(self._chords(start, end, tolerance))
        return out

    def _corner_biarcs(self, start: float, end: float, tolerance: float) -> list[Move] | None:
        """The MoveC pairs of the fewest equal biarcs over the blend [start,
        end] each within ``tolerance`` of it, or None."""
        blend = self.local(np.linspace(start, end, self.BLEND_SAMPLES)).p
        normal = np.array([0.0, 0.0, 1.0])     # the polygon's plane
        for count in range(1, self.MAX_CORNER_BIARCS + 1):
            ends = np.linspace(start, end, count + 1)
            jet = self.local(ends)
            tangents = jet.dp / np.linalg.norm(jet.dp, axis=1)[:, None]
            moves, worst = [], 0.0
            for i in range(count):
                p0, p1 = jet.p[i], jet.p[i + 1]
                j, m0, m1 = biarc(p0, tangents[i], p1, tangents[i + 1], normal)
                for a, m, b in ((p0, m0, j), (j, m1, p1)):
                    worst = max(worst, _distance_to(_arc_points(a, m, b, self.ARC_SAMPLES),
                                                    blend))
                moves += [Move(MoveKind.CIRCULAR, to=j, via=m0,
                               theta=self.project_local(j, near=float(ends[i]))),
                          Move(MoveKind.CIRCULAR, to=p1, via=m1, theta=float(ends[i + 1]))]
            if worst <= tolerance:
                return moves
        return None


#: samples a piece is checked at (:func:`_check_regular`)
REGULARITY_SAMPLES = 64
# Adjacent samples' tangents turning by more than this is the curve turning
# back on itself: a regular curve through the points turns a few degrees
# between samples (at most ~15 deg at the shipped tasks' sharpest bends).
REVERSAL_ANGLE = np.pi / 2
# The curve strays no further than this many times the longest gap between
# its points from the nearest point (a loop through collinear points shoots
# off by kilometres).
STRAY_FACTOR = 2.0


def _averaged(points: np.ndarray, most: int) -> tuple[np.ndarray, np.ndarray | None]:
    """``points`` (n, 3) as at most ``most`` points: themselves (and None),
    or the means of ``most`` runs of consecutive points and the runs' edges
    (indices, most + 1)."""
    if len(points) <= most:
        return points, None
    edges = np.linspace(0, len(points), most + 1).astype(int)
    sums = np.add.reduceat(points, edges[:-1], axis=0)
    return sums / np.diff(edges)[:, None], edges


def _check_regular(path: ArcLengthPath, parameter: str, points: np.ndarray) -> None:
    """Refuses a spline through ``points`` (n, 3) [m] that is no regular
    closed curve: one that nearly stops or turns back on itself (a cusp, a
    line walked out and back) or strays far from its points."""
    C = path.curve
    pieces = np.repeat(np.arange(C.pieces), REGULARITY_SAMPLES)
    u = np.tile(np.linspace(0, 1, REGULARITY_SAMPLES), C.pieces)
    speed = C.speed(pieces, u)
    typical = C.length / C.pieces
    if np.min(speed) < 1e-3 * typical:
        k = int(pieces[np.argmin(speed)])
        raise PathError(parameter, f"the spline nearly stops between points {k} and "
                        f"{k + 1} (a cusp): space the points more evenly")
    jet = C.jet(pieces, u)
    tangent = jet.d1 / np.linalg.norm(jet.d1, axis=1)[:, None]
    turn = np.arccos(np.clip(np.sum(tangent * np.roll(tangent, -1, axis=0), axis=1), -1, 1))
    if np.max(turn) > REVERSAL_ANGLE:
        k = int(pieces[np.argmax(turn)])
        raise PathError(parameter, f"the spline turns back on itself between points {k} and "
                        f"{(k + 1) % len(points)} (points on one line, or a hairpin): a "
                        f"closed path needs points around a loop")
    # Each sample against the two points its piece joins (the nearest of all
    # points is no further, so this is the stricter test, and O(n)).
    gap = np.max(splines.chord_lengths(points))
    ends = np.stack([points[pieces], points[(pieces + 1) % len(points)]])
    stray = np.min(np.linalg.norm(jet.p[None, :, :] - ends, axis=-1), axis=0)
    if np.max(stray) > STRAY_FACTOR * gap:
        k = int(pieces[np.argmax(stray)])
        raise PathError(parameter, f"the spline strays {np.max(stray) * 1e3:.0f} mm from "
                        f"points {k} and {(k + 1) % len(points)} (more than {STRAY_FACTOR:g} "
                        f"x the points' largest gap, {gap * 1e3:.0f} mm): space the points "
                        f"more evenly")


class Spline(ArcLengthPath):
    """The periodic quintic spline (C4) through ``waypoints`` (n, 3) [m], knots
    at chord lengths; theta = 0 at the first waypoint."""

    kind = "spline"

    def __init__(self, waypoints: np.ndarray):
        check_loop("waypoints", waypoints)
        self.waypoints = waypoints
        knots = splines.PeriodicQuintic.on_knots(splines.chord_lengths(waypoints))
        super().__init__(splines.PolyCurve(knots.coefficients(waypoints)))
        _check_regular(self, "waypoints", waypoints)


class Contour(ArcLengthPath):
    """A measured closed loop: the periodic smoothing spline of ``points``
    (n, 3) [m] within ``tolerance`` [m] (splines.smoothed_knots); its largest
    deviation from the points is ``fit_deviation`` [m]."""

    kind = "contour_csv"
    #: the largest tolerance, as a fraction of the loop's size (its bounding
    #: box's diagonal): a looser one lets the fit shrink the loop (1e6 mm
    #: turned an 800 mm contour into a 55 mm one)
    MAX_TOLERANCE_FRACTION = 0.01
    #: at most this many points are fitted: a fit of n points costs O(n^3)
    #: (2.3 s at 1000 on 2 cores, measured); a longer contour (a laser scan) is
    #: averaged into this many runs of consecutive points first, and the fit
    #: is then held to the tolerance against every point
    MAX_FIT_POINTS = 800
    #: refits of the averages, each tighter by what the points stray beyond it
    REFITS = 4
    #: samples of each piece for a point's distance (:meth:`_deviation`)
    DEVIATION_SAMPLES = 16

    def __init__(self, points: np.ndarray, tolerance: float):
        if not (np.isfinite(tolerance) and tolerance > 0):
            raise PathError("tolerance", f"must be > 0, got {tolerance * 1e3:g} mm")
        if len(points) < 3:
            raise PathError("points", f"needs at least 3 points, got {len(points)}")
        size = float(np.linalg.norm(np.ptp(points, axis=0)))
        if tolerance > self.MAX_TOLERANCE_FRACTION * size:
            raise PathError("tolerance", f"{tolerance * 1e3:g} mm is more than "
                            f"{self.MAX_TOLERANCE_FRACTION:.0%} of the contour's size "
                            f"({size * 1e3:.0f} mm): the fit could leave the points")
        self.points, self.tolerance = points, tolerance
        fitted, edges = _averaged(points, self.MAX_FIT_POINTS)
        # A dense scan's neighbours may coincide; its averages may not.
        check_loop("points", fitted)
        goal, last = tolerance, np.inf
        for _ in range(self.REFITS):
            knots, spline, deviation = splines.smoothed_knots(fitted, goal)
            super().__init__(splines.PolyCurve(spline.coefficients(knots)))
            self.fit_deviation = deviation if edges is None else self._deviation(points, edges)
            excess = self.fit_deviation - tolerance
            # Done, or a tighter fit of the averages no longer brings the points in
            # (they scatter about as much as the tolerance).
            if excess <= 1e-9 * tolerance or goal - 1.1 * excess <= 0 or excess > 0.5 * last:
                break
            goal, last = goal - 1.1 * excess, excess   # tighter by what the points stray
        if self.fit_deviation > tolerance * (1 + 1e-9):
            raise PathError("tolerance", f"the smoothest fit strays {self.fit_deviation * 1e3:.3f}"
                            f" mm from the points, more than the tolerance (the points scatter "
                            f"more than it)")
        _check_regular(self, "points", fitted)

    def _deviation(self, points: np.ndarray, edges: np.ndarray) -> float:
        """The largest distance [m] of ``points`` from the curve fitted to their
        averages over the runs ``edges`` (:func:`_averaged`): each point of
        run b against the two pieces around average b (from average b - 1 to
        b + 1), sampled finely enough that the chords between samples lie
        within a micrometre of the curve."""
        runs = np.repeat(np.arange(len(edges) - 1), np.diff(edges))
        u = np.linspace(0.0, 1.0, self.DEVIATION_SAMPLES)
        # Piece k runs from average k to k + 1: pieces b - 1 and b, end to end.
        pieces = np.concatenate([np.full(len(u), -1), np.zeros(len(u), int)])
        along = np.concatenate([u, u])
        worst = 0.0
        for chunk in np.array_split(np.arange(len(points)), max(1, len(points) // 20000)):
            piece = (runs[chunk, None] + pieces[None, :]) % self.curve.pieces
            curve = self.curve.point(piece, np.broadcast_to(along, piece.shape))   # (m, k, 3)
            a, b = curve[:, :-1], curve[:, 1:]
            d = b - a
            p = points[chunk, None, :]
            t = np.clip(np.sum((p - a) * d, axis=-1) / np.maximum(np.sum(d * d, axis=-1), 1e-300),
                        0.0, 1.0)
            gap = np.linalg.norm(p - (a + t[..., None] * d), axis=-1).min(axis=1)
            worst = max(worst, float(gap.max()))
        return worst


class OnPart(Path):
    """A bead on a part: the path ``inner`` turned by ``turn`` [rad] about
    the part's normal (the path frame's z) and moved by ``offset`` (x, y)
    [m] in the part's plane, so that several beads share one placement of
    the part (a work cycle); ``reverse`` runs it the other way round,
    s(theta) = inner(2 pi - theta), from the same start point."""

    def __init__(self, inner: Path, offset: np.ndarray = np.zeros(2), turn: float = 0.0,
                 reverse: bool = False):
        self.inner, self.reverse = inner, reverse
        self.offset = np.array([*np.asarray(offset, float), 0.0])
        self.turn = float(turn)
        c, s = math.cos(self.turn), math.sin(self.turn)
        self.rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        self.kind = inner.kind
        self.closed = inner.closed

    def reversed(self) -> "OnPart":
        """The same bead run the other way round."""
        return OnPart(self.inner, self.offset[:2], self.turn, not self.reverse)

    def _to_part(self, x: np.ndarray) -> np.ndarray:   # a vector of the inner frame, (N, 3)
        return x @ self.rotation.T

    def local(self, theta: np.ndarray) -> TcpJet:
        theta = np.asarray(theta, float)
        jet = self.inner.local(TWO_PI - theta if self.reverse else theta)
        # d/dtheta of inner(2 pi - theta): each odd derivative changes sign.
        sign = -1.0 if self.reverse else 1.0
        return TcpJet(p=self._to_part(jet.p) + self.offset, dp=sign * self._to_part(jet.dp),
                      ddp=self._to_part(jet.ddp), dddp=sign * self._to_part(jet.dddp),
                      ddddp=self._to_part(jet.ddddp))

    def length(self) -> float:
        return self.inner.length()

    def curvature(self, theta: np.ndarray) -> np.ndarray:
        theta = np.atleast_1d(np.asarray(theta, float))
        return self.inner.curvature(TWO_PI - theta if self.reverse else theta)

    def project_local(self, point: np.ndarray, near: float | None = None) -> float:
        inner_point = self.rotation.T @ (np.asarray(point, float) - self.offset)
        if not self.reverse:
            return self.inner.project_local(inner_point, near)
        theta = self.inner.project_local(inner_point, None if near is None else TWO_PI - near)
        return (TWO_PI - theta) % TWO_PI

    def moves(self, tolerance: float) -> list[Move]:
        inner = self.inner.moves(tolerance)

        def placed(m: Move) -> Move:
            return Move(m.kind, to=self.rotation @ m.to + self.offset, theta=m.theta,
                        via=None if m.via is None else self.rotation @ m.via + self.offset)
        if not self.reverse:
            return [placed(m) for m in inner]
        # Run backwards: the move that ended at point i now starts there and
        # ends where its predecessor ended (the start, for the first), through
        # the same via.
        start = self.inner.local(np.array([0.0])).p[0]
        ends = [start] + [m.to for m in inner[:-1]]
        thetas = [TWO_PI] + [m.theta for m in inner[:-1]]
        backwards = [Move(m.kind, to=end, theta=(TWO_PI - theta) if theta < TWO_PI else TWO_PI,
                          via=m.via) for m, end, theta in zip(inner, ends, thetas)]
        return [placed(m) for m in reversed(backwards)]
