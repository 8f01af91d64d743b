"""Task paths: the TCP path as an object, and where the task is placed.

The path protocol (:class:`Path`) is what every part of irb_drake asks of a
path. A path kind gives its shape in its own frame -- the point and its first
three derivatives in the path parameter theta, :meth:`Path.local` -- whether
it is closed, its length, and the parameter of the shape point nearest to a
point in its frame (:meth:`Path.project_local`). The placement then puts the
path frame into the robot's base frame (4.1)-(4.4), (7.1):

    P(theta) = P0 + R_x(gamma) R_y(-alpha) R_z(beta) s(theta),   P0 = (x_c, y_c, z_c)

:meth:`Path.tcp` and :meth:`Path.project` do that for every kind. A new
kind is one subclass of :class:`Path` plus one entry in :data:`PATH_KINDS`.

A :class:`Placement` holds floats, or :class:`~irb_drake.robot.dual.Dual`
values when the planner differentiates with respect to it.

The kinds:

* ``circle`` (4.1)-(4.4): s(theta) = r (cos theta, sin theta, 0), so with
  beta = gamma = 0, x = x_c + r cos(theta) cos(alpha), y = y_c + r sin(theta),
  z = z_c + r cos(theta) sin(alpha).
* ``rounded_polygon``, ``spline``, ``contour_csv``: polynomial pieces
  (planning/splines.py) parameterised by normalised arc length,
  theta = 2 pi s / L, so that the periodic Fourier profile applies to every
  kind unchanged and a constant theta_dot is a constant TCP speed.

CHOICE: gamma turns the tilted plane about the world x axis through P0,
after alpha; beta turns the shape in its own plane first, about its normal.
"""

from __future__ import annotations

import abc
import csv
import dataclasses
import enum
import math
from pathlib import Path as FilePath

import numpy as np

from irb_drake.planning import splines
from irb_drake.robot import dual

PLACEMENT_NAMES = ("alpha", "beta", "gamma", "x_c", "y_c", "z_c")
TWO_PI = 2 * np.pi
#: a projection kept continuous looks this far [rad] either side of its last theta
NEAR_WINDOW = np.pi / 8
#: points closer than this [m] are "the same point"
SAME_POINT = 1e-6


class PathError(ValueError):
    """A path's data is wrong: ``field`` names it within the task's ``path`` section."""

    def __init__(self, field: str, message: str):
        super().__init__(f"{field}: {message}")
        self.field = field


def _matrix(rows: list) -> np.ndarray:
    """A (..., 3, 3) array from a 3 x 3 nest of entries of one shape (...)."""
    m = np.array(rows, float)
    return m if m.ndim == 2 else np.moveaxis(m, (0, 1), (-2, -1))


def _rot_x(t, derivative: int = 0) -> np.ndarray:
    """R_x(t) (..., 3, 3) for an angle or an array of angles t (...), or its
    derivative in t when ``derivative`` is 1."""
    c, s = np.cos(t), np.sin(t)
    o = 0.0 * c     # 0 and 1 of the angles' shape
    i = o + 1.0
    if derivative:
        return _matrix([[o, o, o], [o, -s, -c], [o, c, -s]])
    return _matrix([[i, o, o], [o, c, -s], [o, s, c]])


def _rot_y(t, derivative: int = 0) -> np.ndarray:
    """R_y(t) (..., 3, 3), or its derivative in t when ``derivative`` is 1."""
    c, s = np.cos(t), np.sin(t)
    o = 0.0 * c
    i = o + 1.0
    if derivative:
        return _matrix([[-s, o, c], [o, o, o], [-c, o, -s]])
    return _matrix([[c, o, s], [o, i, o], [-s, o, c]])


def _rot_z(t, derivative: int = 0) -> np.ndarray:
    """R_z(t) (..., 3, 3), or its derivative in t when ``derivative`` is 1."""
    c, s = np.cos(t), np.sin(t)
    o = 0.0 * c
    i = o + 1.0
    if derivative:
        return _matrix([[-s, -c, o], [c, -s, o], [o, o, o]])
    return _matrix([[c, -s, o], [s, c, o], [o, o, i]])


@dataclasses.dataclass(frozen=True)
class Placement:
    """Where the task sits: tilts and in-plane turn [rad], centre [m].

    Each field a float or a Dual; or, for a batch of M placements (floats
    only, e.g. the search's screening), some fields arrays (M,) and the
    others floats shared by all.
    """
    alpha: object = 0.0
    beta: object = 0.0
    gamma: object = 0.0
    x_c: object = 0.0
    y_c: object = 0.0
    z_c: object = 0.0

    @staticmethod
    def from_array(values) -> "Placement":
        return Placement(**dict(zip(PLACEMENT_NAMES, values)))

    def rotation(self):
        """R_x(gamma) R_y(-alpha) R_z(beta): the path-frame axes in the base
        frame, 3x3 ((M, 3, 3) for a batch); a Dual when an angle is, its
        gradient from the three matrices' own derivatives (what the planner
        asks every evaluation)."""
        angles = (self.alpha, self.beta, self.gamma)
        alpha, beta, gamma = np.broadcast_arrays(*(dual.value(x) for x in angles))
        Rx, Ry, Rz = _rot_x(gamma), _rot_y(-alpha), _rot_z(beta)
        R = Rx @ Ry @ Rz
        duals = [x for x in angles if isinstance(x, dual.Dual)]
        if not duals:
            return R
        # d/d alpha R_y(-alpha) = -R_y'(-alpha).
        partials = (-Rx @ _rot_y(-alpha, 1) @ Rz, Rx @ Ry @ _rot_z(beta, 1),
                    _rot_x(gamma, 1) @ Ry @ Rz)
        k = duals[0].size
        return dual.Dual(R, sum(P[..., None] * dual.gradient(x, k)
                                for P, x in zip(partials, angles)))

    def centre(self):
        """(x_c, y_c, z_c) [m], (3,) ((M, 3) for a batch)."""
        if any(isinstance(x, dual.Dual) for x in (self.x_c, self.y_c, self.z_c)):
            return dual.stack([self.x_c, self.y_c, self.z_c])
        return np.stack(np.broadcast_arrays(self.x_c, self.y_c, self.z_c), axis=-1)


class MoveKind(enum.Enum):
    """A controller's move instruction along a path."""
    LINEAR = "MoveL"      # a straight line to ``to``
    CIRCULAR = "MoveC"    # the circle through ``via`` to ``to``


@dataclasses.dataclass(frozen=True)
class Move:
    """One move of a lap as a robot programmer writes it: to theta ``to``
    [rad] (<= 2 pi), through ``via`` for a circular move."""
    kind: MoveKind
    to: float
    via: float | None = None


@dataclasses.dataclass(frozen=True)
class TcpJet:
    """TCP position and its theta-derivatives at N points, each (N, 3) [m]."""
    p: object
    dp: object
    ddp: object
    dddp: object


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
        return TcpJet(p=p, dp=turned(local.dp), ddp=turned(local.ddp), dddp=turned(local.dddp))
    # A batch whose angles are shared turns each placement's derivatives alike.
    return TcpJet(p, *(np.broadcast_to(turned(x), p.shape)
                       for x in (local.dp, local.ddp, local.dddp)))


class Path(abc.ABC):
    """The path protocol: a TCP path in its own frame, parameterised by theta."""

    #: a closed path: theta runs over [0, 2 pi) and the lap repeats
    closed: bool = True
    #: the kind's fields in a task file's ``path`` section
    FIELDS: tuple = ()

    @classmethod
    @abc.abstractmethod
    def from_fields(cls, fields: dict, folder: FilePath) -> "Path":
        """The path from its FIELDS as the file gives them (mm); a relative
        file name is read from ``folder``. Raises PathError naming the field."""

    @abc.abstractmethod
    def local(self, theta: np.ndarray) -> TcpJet:
        """s(theta) and its first three derivatives in the path frame [m]."""

    @abc.abstractmethod
    def length(self) -> float:
        """Length of the path over one lap [m]."""

    @abc.abstractmethod
    def record(self) -> dict:
        """The path as a task file gives it (kind and its fields), for result.yaml;
        a kind may add what it derived from them (a contour's fit)."""

    @abc.abstractmethod
    def project_local(self, point: np.ndarray, near: float | None = None) -> float:
        """theta in [0, 2 pi) of the shape point nearest to ``point`` (path frame)
        [rad]; with ``near``, the nearest within NEAR_WINDOW of theta = near (a
        projection kept continuous along a path that crosses itself)."""

    @abc.abstractmethod
    def moves(self, tolerance: float) -> list[Move]:
        """One lap from theta = 0 as MoveL/MoveC moves, each within ``tolerance``
        [m] of the path where the move is not exact."""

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

    FIELDS = ("radius_mm",)

    @classmethod
    def from_fields(cls, fields: dict, folder: FilePath) -> "Circle":
        return cls(fields["radius_mm"] * 1e-3)

    def __init__(self, radius: float):
        if not (np.isfinite(radius) and radius > 0):
            raise PathError("radius_mm", f"must be finite and > 0, got {radius * 1e3:g}")
        self.radius = radius

    def local(self, theta: np.ndarray) -> TcpJet:
        c, s = np.cos(theta), np.sin(theta)
        r = self.radius

        def xy(u, w):   # r (u, w, 0) per point, (N, 3)
            out = np.zeros(np.shape(theta) + (3,))
            out[..., 0], out[..., 1] = r * u, r * w
            return out

        return TcpJet(p=xy(c, s), dp=xy(-s, c), ddp=xy(-c, -s), dddp=xy(s, -c))

    def length(self) -> float:
        return TWO_PI * self.radius

    def record(self) -> dict:
        return {"kind": "circle", "radius_mm": float(self.radius * 1e3)}

    def moves(self, tolerance: float) -> list[Move]:
        """Two MoveC, through 90 to 180 deg and through 270 to 360 deg (exact)."""
        return [Move(MoveKind.CIRCULAR, via=np.pi / 2, to=np.pi),
                Move(MoveKind.CIRCULAR, via=3 * np.pi / 2, to=TWO_PI)]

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
                      ddp=(k ** 2 * jet.d2).reshape(shape), dddp=(k ** 3 * jet.d3).reshape(shape))

    def length(self) -> float:
        return self.curve.length

    def moves(self, tolerance: float) -> list[Move]:
        """MoveL through points at equal arc length, as many as keep each chord
        within ``tolerance`` of the curve (sagitta kappa h^2 / 8 at the largest
        curvature kappa), at least 8."""
        return [Move(MoveKind.LINEAR, to=theta) for theta in self._chords(0.0, TWO_PI, tolerance)]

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


def _points(field: str, values, dims: tuple, scale: float = 1e-3) -> np.ndarray:
    """A list of points [mm] as an (n, 3) array [m] (2-D points get z = 0)."""
    rows = []
    for i, v in enumerate(values):
        if len(v) not in dims:
            raise PathError(f"{field}[{i}]", f"needs {' or '.join(map(str, dims))} "
                            f"coordinates, got {len(v)}")
        if not np.all(np.isfinite(v)):
            raise PathError(f"{field}[{i}]", f"must be finite, got {list(v)}")
        rows.append(list(v) + [0.0] * (3 - len(v)))
    if len(rows) < 3:
        raise PathError(field, f"needs at least 3 points, got {len(rows)}")
    points = np.array(rows, float) * scale
    gaps = splines.chord_lengths(points)
    if np.any(gaps < SAME_POINT):
        i = int(np.argmax(gaps < SAME_POINT))
        raise PathError(field, f"points {i} and {(i + 1) % len(points)} are the same point "
                        f"(a closed loop lists each point once)")
    return points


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

    FIELDS = ("vertices_mm", "corner_radius_mm")

    @classmethod
    def from_fields(cls, fields: dict, folder: FilePath) -> "RoundedPolygon":
        return cls(_points("vertices_mm", fields["vertices_mm"], (2,)),
                   fields["corner_radius_mm"] * 1e-3)

    def __init__(self, vertices: np.ndarray, corner_radius: float):
        self.vertices = vertices
        self.corner_radius = corner_radius
        n = len(vertices)
        for i in range(n):
            for j in range(i + 2, n):
                if (j + 1) % n == i:
                    continue   # adjacent through the closing edge
                if _segments_cross(vertices[i], vertices[(i + 1) % n], vertices[j],
                                   vertices[(j + 1) % n]):
                    raise PathError("vertices_mm", f"the polygon crosses itself (edges "
                                    f"{i}-{(i + 1) % n} and {j}-{(j + 1) % n})")
        if not (np.isfinite(corner_radius) and corner_radius > 0):
            raise PathError("corner_radius_mm", f"must be > 0 (a sharp corner has infinite "
                            f"curvature), got {corner_radius * 1e3:g}")
        edges = np.roll(vertices, -1, axis=0) - vertices     # edge i: vertex i -> i + 1
        edge_length = np.linalg.norm(edges, axis=1)
        direction = edges / edge_length[:, None]
        pieces, tangent, turns, corner = [], [], [], []
        for i in range(n):
            t_in, t_out = direction[i - 1], direction[i]
            turn = np.arccos(np.clip(t_in @ t_out, -1.0, 1.0))
            if turn < 1e-9:
                raise PathError(f"vertices_mm[{i}]", "lies on the line through its neighbours")
            d = corner_radius * np.tan(turn / 2)
            shorter = min(edge_length[i - 1], edge_length[i])
            if corner_radius > shorter / 2 or d > shorter / 2:
                raise PathError("corner_radius_mm", f"{corner_radius * 1e3:g} mm at vertices_mm"
                                f"[{i}] needs {d * 1e3:.1f} mm of each adjacent edge, more "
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

    def moves(self, tolerance: float) -> list[Move]:
        """MoveL along each edge; each corner one MoveC through its blend's middle,
        or MoveL chords if that circle strays further than ``tolerance``."""
        breaks = self.curve.piece_starts / self.curve.length * TWO_PI
        out = []
        for k, is_corner in enumerate(self._corner):
            start, end = breaks[k], breaks[k + 1]
            if not is_corner:
                out.append(Move(MoveKind.LINEAR, to=float(end)))
            elif self._arc_deviation(start, end) <= tolerance:
                out.append(Move(MoveKind.CIRCULAR, via=float(0.5 * (start + end)), to=float(end)))
            else:
                out += [Move(MoveKind.LINEAR, to=float(t))
                        for t in self._chords(start, end, tolerance)]
        return out

    def _arc_deviation(self, start: float, end: float) -> float:
        """Largest distance [m] of the blend from the circle through its ends and middle."""
        a, m, b = self.local(np.array([start, 0.5 * (start + end), end])).p
        u, v = m - a, b - a
        w = np.cross(u, v)
        centre = a + (np.cross(w, u) * (v @ v) + np.cross(v, w) * (u @ u)) / (2 * (w @ w))
        radius = np.linalg.norm(a - centre)
        blend = self.local(np.linspace(start, end, 65)).p
        return float(np.max(np.abs(np.linalg.norm(blend - centre, axis=1) - radius)))

    def record(self) -> dict:
        return {"kind": "rounded_polygon",
                "vertices_mm": (self.vertices[:, :2] * 1e3).tolist(),
                "corner_radius_mm": float(self.corner_radius * 1e3)}


def _check_regular(path: ArcLengthPath, field: str) -> None:
    """A spline whose points bunch up can turn back on itself (a cusp): refuse it."""
    C = path.curve
    pieces = np.repeat(np.arange(C.pieces), 64)
    u = np.tile(np.linspace(0, 1, 64), C.pieces)
    speed = C.speed(pieces, u)
    typical = C.length / C.pieces
    if np.min(speed) < 1e-3 * typical:
        k = int(pieces[np.argmin(speed)])
        raise PathError(field, f"the spline nearly stops between points {k} and "
                        f"{k + 1} (a cusp): space the points more evenly")


class Spline(ArcLengthPath):
    """The periodic quintic spline (C4) through ``waypoints`` (n, 3) [m], knots
    at chord lengths; theta = 0 at the first waypoint."""

    FIELDS = ("waypoints_mm",)

    @classmethod
    def from_fields(cls, fields: dict, folder: FilePath) -> "Spline":
        return cls(_points("waypoints_mm", fields["waypoints_mm"], (2, 3)))

    def __init__(self, waypoints: np.ndarray):
        self.waypoints = waypoints
        knots = splines.PeriodicQuintic.on_knots(splines.chord_lengths(waypoints))
        super().__init__(splines.PolyCurve(knots.coefficients(waypoints)))
        _check_regular(self, "waypoints_mm")

    def record(self) -> dict:
        return {"kind": "spline", "waypoints_mm": (self.waypoints * 1e3).tolist()}


class ContourCsv(ArcLengthPath):
    """A measured closed loop: the periodic smoothing spline of ``points``
    (n, 3) [m] within ``tolerance`` [m] (splines.smoothed_knots); its largest
    deviation from the points is ``fit_deviation`` [m]. ``file`` is read
    relative to the task file's folder unless absolute."""

    FIELDS = ("file", "tolerance_mm")

    @classmethod
    def from_fields(cls, fields: dict, folder: FilePath) -> "ContourCsv":
        tolerance = fields["tolerance_mm"] * 1e-3
        if not (np.isfinite(tolerance) and tolerance > 0):
            raise PathError("tolerance_mm", f"must be > 0, got {fields['tolerance_mm']}")
        file = FilePath(fields["file"])
        return cls(read_contour(file if file.is_absolute() else folder / file, tolerance),
                   tolerance, fields["file"])

    def __init__(self, points: np.ndarray, tolerance: float, file: str):
        self.points, self.tolerance, self.file = points, tolerance, file
        knots, spline, self.fit_deviation = splines.smoothed_knots(points, tolerance)
        super().__init__(splines.PolyCurve(spline.coefficients(knots)))
        _check_regular(self, "file")

    def record(self) -> dict:
        return {"kind": "contour_csv", "file": self.file,
                "tolerance_mm": float(self.tolerance * 1e3),
                "points": len(self.points), "fit_deviation_mm": float(self.fit_deviation * 1e3)}


def read_contour(file: FilePath, tolerance: float) -> np.ndarray:
    """The loop of a contour CSV (rows x, y, z [mm]; '#' comment lines and a
    header before the data allowed) in metres, its closing row (within
    ``tolerance`` [m] of the first) dropped."""
    if not file.is_file():
        raise PathError("file", f"{file}: file not found")
    rows = []
    with open(file, newline="") as f:
        for number, row in enumerate(csv.reader(f), start=1):
            if not row or all(not cell.strip() for cell in row) or \
                    row[0].lstrip().startswith("#"):
                continue
            try:
                values = [float(cell) for cell in row]
            except ValueError:
                if rows:
                    raise PathError("file", f"{file}: row {number} is not three numbers: "
                                    f"{','.join(row)}") from None
                continue   # a header
            if len(values) != 3 or not np.all(np.isfinite(values)):
                raise PathError("file", f"{file}: row {number} must be three finite numbers "
                                f"x, y, z [mm], got {','.join(row)}")
            rows.append(values)
    if len(rows) < 4:
        raise PathError("file", f"{file}: needs at least 3 points and the closing row, "
                        f"got {len(rows)} rows")
    gap = np.linalg.norm(np.subtract(rows[-1], rows[0])) * 1e-3     # rows are in mm
    if gap > tolerance:
        raise PathError("file", f"{file}: the loop does not close: the last row is "
                        f"{gap * 1e3:.3f} mm from the first (tolerance {tolerance * 1e3:g} mm)")
    try:
        return _points("file", rows[:-1], (3,))
    except PathError as e:
        raise PathError("file", f"{file}: {str(e).split(': ', 1)[1]}") from None


#: path.kind in a task file -> the class that implements it
PATH_KINDS = {"circle": Circle, "rounded_polygon": RoundedPolygon, "spline": Spline,
              "contour_csv": ContourCsv}


def make_path(kind: str, fields: dict, folder: FilePath) -> Path:
    """The path of a task's ``path`` section: ``fields`` as the file gives them
    (mm; every one of the kind's FIELDS, no other), ``folder`` the task file's.

    Raises:
        PathError: naming the field.
    """
    if kind not in PATH_KINDS:
        raise PathError("kind", f"must be one of {tuple(PATH_KINDS)}, got {kind!r}")
    wanted = PATH_KINDS[kind].FIELDS
    for name, value in fields.items():
        if value is None and name in wanted:
            raise PathError(name, f"missing: a {kind} needs {', '.join(wanted)}")
        if value is not None and name not in wanted:
            raise PathError(name, f"not a field of kind {kind} (which takes "
                            f"{', '.join(wanted)})")
    return PATH_KINDS[kind].from_fields(fields, folder)
