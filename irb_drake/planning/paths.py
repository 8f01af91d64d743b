"""Task paths: the TCP path as an object, and where the task is placed.

The path protocol (:class:`Path`) is what every part of irb_drake asks of a
path. A path kind gives its shape in its own frame -- the point and its first
three derivatives in the path parameter theta, :meth:`Path.local` -- whether
it is closed, its length, and the parameter of the shape point nearest to a
point in its frame (:meth:`Path.project_local`). The placement then puts the
path frame into the robot's base frame (4.1)-(4.4), (7.1):

    P(theta) = P0 + R_x(gamma) R_y(-alpha) s(theta),   P0 = (x_c, y_c, z_c)

:meth:`Path.tcp` and :meth:`Path.project` do that for every kind. A new
kind is one subclass of :class:`Path` plus one line in :data:`PATH_KINDS`;
:func:`make_path` builds the task's path from ``path.kind``.

A :class:`Placement` holds floats, or :class:`~irb_drake.robot.dual.Dual`
values when the planner differentiates with respect to it.

First kind: the circle (4.1)-(4.4): s(theta) = r (cos theta, sin theta, 0),
so with gamma = 0, x = x_c + r cos(theta) cos(alpha), y = y_c + r sin(theta),
z = z_c + r cos(theta) sin(alpha). CHOICE: gamma turns the tilted plane
about the world x axis through P0, after alpha.
"""

from __future__ import annotations

import abc
import dataclasses

import numpy as np

from irb_drake.robot import dual

PLACEMENT_NAMES = ("alpha", "gamma", "x_c", "y_c", "z_c")


@dataclasses.dataclass(frozen=True)
class Placement:
    """Where the task sits: tilts [rad] and centre [m] (floats or Duals)."""
    alpha: object = 0.0
    gamma: object = 0.0
    x_c: object = 0.0
    y_c: object = 0.0
    z_c: object = 0.0

    def as_array(self) -> np.ndarray:
        return np.array([getattr(self, name) for name in PLACEMENT_NAMES])

    @staticmethod
    def from_array(values) -> "Placement":
        return Placement(**dict(zip(PLACEMENT_NAMES, values)))

    def rotation(self):
        """R_x(gamma) R_y(-alpha): the path-frame axes in the base frame, 3x3."""
        ca, sa = np.cos(self.alpha), np.sin(self.alpha)
        cg, sg = np.cos(self.gamma), np.sin(self.gamma)
        if not isinstance(self.alpha, dual.Dual) and not isinstance(self.gamma, dual.Dual):
            # Floats: one array (the controller asks for this every sample).
            return np.array([[ca, 0.0, -sa], [-sg * sa, cg, -sg * ca], [cg * sa, sg, cg * ca]])
        # The product written out, so that it works for Duals too.
        return dual.stack([dual.stack([ca, 0.0, -sa]),
                           dual.stack([-sg * sa, cg, -sg * ca]),
                           dual.stack([cg * sa, sg, cg * ca])])

    def centre(self):
        return dual.stack([self.x_c, self.y_c, self.z_c])


@dataclasses.dataclass(frozen=True)
class TcpJet:
    """TCP position and its theta-derivatives at N points, each (N, 3) [m]."""
    p: object
    dp: object
    ddp: object
    dddp: object


def place(local: TcpJet, placement: Placement) -> TcpJet:
    """A path-frame jet put into the base frame: P = P0 + R s, P^(k) = R s^(k)."""
    R_T = placement.rotation().T

    def turned(x):   # R x for each row x of (N, 3)
        return x @ R_T

    return TcpJet(p=turned(local.p) + placement.centre(), dp=turned(local.dp),
                  ddp=turned(local.ddp), dddp=turned(local.dddp))


class Path(abc.ABC):
    """The path protocol: a TCP path in its own frame, parameterised by theta."""

    #: a closed path: theta runs over [0, 2 pi) and the lap repeats
    closed: bool = True

    @abc.abstractmethod
    def local(self, theta: np.ndarray) -> TcpJet:
        """s(theta) and its first three derivatives in the path frame [m]."""

    @abc.abstractmethod
    def length(self) -> float:
        """Length of the path over one lap [m]."""

    @abc.abstractmethod
    def record(self) -> dict:
        """The path as a task file gives it (kind and its fields), for result.yaml."""

    @abc.abstractmethod
    def project_local(self, point: np.ndarray) -> float:
        """theta in [0, 2 pi) of the shape point nearest to ``point`` (path frame) [rad]."""

    def tcp(self, theta: np.ndarray, placement: Placement) -> TcpJet:
        """P(theta) and its derivatives in the base frame [m] (4.1)-(4.4)."""
        return place(self.local(np.atleast_1d(np.asarray(theta, float))), placement)

    def project(self, point: np.ndarray, placement: Placement) -> float:
        """theta of the path point nearest to ``point`` in the base frame [rad]."""
        R = dual.value(placement.rotation())
        local = R.T @ (np.asarray(point, float) - dual.value(placement.centre()))
        return self.project_local(local)


class Circle(Path):
    """The circle of radius ``radius`` [m] about the path-frame origin (4.1)."""

    def __init__(self, radius: float):
        if not radius > 0:
            raise ValueError(f"circle radius must be > 0, got {radius}")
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
        return 2 * np.pi * self.radius

    def record(self) -> dict:
        return {"kind": "circle", "radius_m": float(self.radius)}

    def project_local(self, point: np.ndarray) -> float:
        # The plane's normal component does not change the nearest angle.
        return float(np.mod(np.arctan2(point[1], point[0]), 2 * np.pi))


#: path.kind in a task file -> the class that implements it
PATH_KINDS = {"circle": Circle}


def make_path(kind: str, radius: float) -> Path:
    """The path of a task's ``path`` section (see planning/task.py)."""
    return PATH_KINDS[kind](radius)
