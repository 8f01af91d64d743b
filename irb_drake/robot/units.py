"""The units the project's files spell lengths, angles and poses in, converted
to SI once here.

A file's field names its unit by its last part: ``radius_mm`` is in
millimetres, ``lead_deg`` in degrees; every other field (``_m``, ``_s``,
``_kg``, ``_rad_s``, ``_W``, ...) is in SI already. :func:`si` reads a field
of a loaded file section in SI and :func:`file_value` writes an SI value back
as the field spells it, so a new field is converted by its name alone. A
pose is a position [mm] with Drake's roll-pitch-yaw [deg] (about the frame's
x, then y, then z axis).
"""

import math

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw

#: a file's lengths are in millimetres
MM = 1e-3
#: SI units per file unit, by the last part of a field's name
_SCALES = {"mm": MM, "deg": math.pi / 180}


def scale_of(name: str) -> float:
    """SI units per file unit of the field called ``name``."""
    return _SCALES.get(name.rsplit("_", 1)[-1], 1.0)


def si(section, name: str):
    """Field ``name`` of a loaded file section in SI: a float, or an array of
    a list's values."""
    value = getattr(section, name)
    if isinstance(value, (list, tuple)):
        return np.asarray(value, float) * scale_of(name)
    return float(value) * scale_of(name)


def file_value(name: str, value):
    """The SI ``value`` as the field ``name`` spells it: a float, or a list of
    floats for an array."""
    if np.ndim(value):
        return [float(x) for x in np.asarray(value, float) / scale_of(name)]
    return float(value) / scale_of(name)


def pose_from_file(position_mm: list[float], rpy_deg: list[float]) -> RigidTransform:
    """The pose a file gives as a position [mm] and roll-pitch-yaw [deg]."""
    return RigidTransform(RollPitchYaw(*np.radians(rpy_deg)), np.array(position_mm) * MM)


def pose_record(X: RigidTransform) -> tuple[list[float], list[float]]:
    """(position [mm], roll-pitch-yaw [deg]) of ``X``, as a file spells it."""
    return ([float(x) for x in X.translation() / MM],
            [float(a) for a in np.degrees(RollPitchYaw(X.rotation()).vector())])
