"""Where a task sits: the placement (docs/method.md §4.1, (4.1)-(4.4), (7.1)).

    P(theta) = P0 + R_x(gamma) R_y(-alpha) R_z(beta) s(theta),   P0 = (x_c, y_c, z_c)

and, in the six-axis cell, the tool's spin about its axis in the work
object (docs/method.md §6.2), a variable of the same kind.

:class:`Placement` holds the seven values (SI: rad, m); its fields are the one
declaration of the placement variables. Each has one spelling in every file
the project reads or writes (:data:`COORDINATES`): the angles in degrees
(``alpha_deg``), the centre in metres (``x_c_m``). A task says which are
free and in what range (:class:`PlacementSpace`, keyed by name).

A :class:`Placement` holds floats, or :class:`~irb_drake.robot.dual.Dual`
values when the planner differentiates with respect to it.

CHOICE: gamma turns the tilted plane about the world x axis through P0,
after alpha; beta turns the shape in its own plane first, about its normal.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from irb_drake.robot import dual
from irb_drake.robot.units import scale_of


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
    """Where the task sits: tilts and in-plane turn [rad], centre [m]; and
    the tool's spin [rad] (the six-axis cell's: three joints hold no tool).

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
    spin: object = 0.0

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


#: the placement variables, in Placement's field order
PLACEMENT_NAMES = tuple(f.name for f in dataclasses.fields(Placement))
_ANGLES = ("alpha", "beta", "gamma", "spin")
#: variables a placement record may leave out, and their value then: the
#: spin (a record from before it was a variable, or of the three joints: 0)
RECORD_DEFAULTS = {"spin": 0.0}


@dataclasses.dataclass(frozen=True)
class Coordinate:
    """One placement variable as files spell it: ``key`` in ``unit``,
    ``scale`` SI units per file unit."""
    name: str
    key: str
    unit: str
    scale: float

    def to_file(self, value: float) -> float:
        return float(value) / self.scale

    def to_si(self, value: float) -> float:
        return float(value) * self.scale


#: name -> its file spelling: degrees for the angles, metres for the centre
COORDINATES = {name: Coordinate(name, key, key.rsplit("_", 1)[1], scale_of(key))
               for name, key in ((n, f"{n}_deg" if n in _ANGLES else f"{n}_m")
                                 for n in PLACEMENT_NAMES)}


def placement_record(placement: Placement) -> dict:
    """The placement in files' keys and units (degrees, metres)."""
    return {c.key: c.to_file(getattr(placement, name)) for name, c in COORDINATES.items()}


def placement_from_record(record: dict) -> Placement:
    """The inverse of :func:`placement_record` (KeyError for a missing key,
    but the spin's, which is then 0)."""
    return Placement(**{name: c.to_si(record[c.key] if c.key in record
                                      or name not in RECORD_DEFAULTS
                                      else RECORD_DEFAULTS[name])
                        for name, c in COORDINATES.items()})


@dataclasses.dataclass(frozen=True)
class PlacementVariable:
    """One placement variable in SI: fixed at ``value`` or free in [lower,
    upper], its search starts drawn from [start_lower, start_upper]."""
    name: str
    free: bool
    value: float
    lower: float
    upper: float
    start_lower: float
    start_upper: float

    @property
    def coordinate(self) -> Coordinate:
        return COORDINATES[self.name]


@dataclasses.dataclass(frozen=True)
class PlacementSpace:
    """A task's placement variables, keyed by name (iterated in
    PLACEMENT_NAMES order)."""
    variables: tuple          # PlacementVariable, one per PLACEMENT_NAMES entry, in order

    def __post_init__(self):
        if tuple(v.name for v in self.variables) != PLACEMENT_NAMES:
            raise ValueError(f"a placement space needs {PLACEMENT_NAMES} in that order")

    def __iter__(self):
        return iter(self.variables)

    def __getitem__(self, name: str) -> PlacementVariable:
        return self.variables[PLACEMENT_NAMES.index(name)]

    @property
    def free(self) -> tuple:
        """The free variables, in order."""
        return tuple(v for v in self.variables if v.free)

    def fixed(self) -> Placement:
        """The placement of every variable's fixed value."""
        return Placement(**{v.name: v.value for v in self.variables})

    def with_free(self, values) -> Placement:
        """The fixed values, the free variables at ``values`` (in order: floats,
        Duals, or arrays (M,) for a batch of M placements)."""
        return Placement(**({v.name: v.value for v in self.variables}
                            | {v.name: x for v, x in zip(self.free, values)}))

    def draw_starts(self, count: int, seed: int) -> np.ndarray:
        """``count`` values of the free variables (count, k), each uniform in
        its start box, from a generator seeded by ``seed``."""
        return _uniform([v.start_lower for v in self.free], [v.start_upper for v in self.free],
                        count, seed)

    def draw_in_range(self, count: int, seed: int) -> np.ndarray:
        """As :meth:`draw_starts`, each uniform in its whole range [lower, upper]."""
        return _uniform([v.lower for v in self.free], [v.upper for v in self.free], count, seed)

    def start_box_is_range(self) -> bool:
        """Whether every free variable's start box is its whole range."""
        return all(v.start_lower == v.lower and v.start_upper == v.upper for v in self.free)

    def replaced(self, **variables: PlacementVariable) -> "PlacementSpace":
        """The space with some variables replaced (by name)."""
        return PlacementSpace(tuple(variables.get(v.name, v) for v in self.variables))

    def flat(self) -> "PlacementSpace":
        """The space of the flat placements a baseline is searched in: alpha =
        gamma = 0 held, the in-plane turn free over a whole turn, the centre's
        x_c and z_c free in the start box (over their bounds where held)."""
        def variable(v: PlacementVariable) -> PlacementVariable:
            if v.name in ("alpha", "gamma"):
                return dataclasses.replace(v, free=False, value=0.0)
            if v.name == "beta":
                return dataclasses.replace(v, free=True, lower=-math.pi, upper=math.pi,
                                           start_lower=-math.pi, start_upper=math.pi)
            if v.name in ("x_c", "z_c") and not v.free:
                return dataclasses.replace(v, free=True, start_lower=v.lower,
                                           start_upper=v.upper)
            return v
        return PlacementSpace(tuple(variable(v) for v in self.variables))

    def held_at(self, placement: Placement) -> "PlacementSpace":
        """Every variable fixed at ``placement``."""
        return PlacementSpace(tuple(
            dataclasses.replace(v, free=False, value=float(getattr(placement, v.name)))
            for v in self.variables))


def _uniform(lower: list[float], upper: list[float], count: int, seed: int) -> np.ndarray:
    """``count`` rows uniform in the box [lower, upper], seeded by ``seed``."""
    lower, upper = np.array(lower), np.array(upper)
    return lower + (upper - lower) * np.random.default_rng(seed).random((count, len(lower)))
