"""The units the project's files spell lengths and poses in, converted to SI
once here: millimetres, and a pose as a position [mm] with Drake's
roll-pitch-yaw [deg] (about the frame's x, then y, then z axis).
"""

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw

#: a file's lengths are in millimetres
MM = 1e-3


def pose_from_file(position_mm: list[float], rpy_deg: list[float]) -> RigidTransform:
    """The pose a file gives as a position [mm] and roll-pitch-yaw [deg]."""
    return RigidTransform(RollPitchYaw(*np.radians(rpy_deg)), np.array(position_mm) * MM)


def pose_record(X: RigidTransform) -> tuple[list[float], list[float]]:
    """(position [mm], roll-pitch-yaw [deg]) of ``X``, as a file spells it."""
    return ([float(x) for x in X.translation() / MM],
            [float(a) for a in np.degrees(RollPitchYaw(X.rotation()).vector())])
