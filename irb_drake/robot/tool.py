"""A process tool on the flange (docs/method.md §6.1), SI.

The flange frame is ABB's tool0, which is DH frame 6 of robot/kinematics.py:
at q = 0 its z axis points forward out of the flange and its x axis down. A
tool is what RAPID's tooldata holds: the TCP frame in the flange frame
(``tframe``), the tool's mass and its centre of mass in the flange frame.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix


@dataclasses.dataclass(frozen=True)
class Tool:
    """A tool on the flange: ``X_flange_tcp`` the TCP frame in the flange
    frame, ``mass`` [kg], ``com`` its centre of mass in the flange frame [m],
    ``inertia`` its rotational inertia about the centre of mass in flange
    axes [kg m^2] (zero: a point mass)."""
    name: str
    X_flange_tcp: RigidTransform
    mass: float
    com: np.ndarray
    inertia: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((3, 3)))

    def flange_pose(self, X_base_tcp: np.ndarray) -> np.ndarray:
        """The flange poses (N, 4, 4) that put the TCP at ``X_base_tcp``
        (N, 4, 4): X_base_flange = X_base_tcp X_flange_tcp^-1."""
        X_base_tcp = np.asarray(X_base_tcp, float)
        R, p = self.flange_frames(X_base_tcp[:, :3, :3], X_base_tcp[:, :3, 3])
        X = np.tile(np.eye(4), (len(R), 1, 1))
        X[:, :3, :3], X[:, :3, 3] = R, p
        return X

    def cylinder(self) -> tuple[RigidTransform, float] | None:
        """The tool as a cylinder from the flange to the TCP: the pose of its
        centre in the flange frame, Drake's cylinder axis (its frame's z)
        along flange -> TCP, and its length [m]; None for a TCP at the flange."""
        tcp = self.X_flange_tcp.translation()
        length = float(np.linalg.norm(tcp))
        if length == 0:
            return None
        return RigidTransform(RotationMatrix.MakeFromOneVector(tcp / length, 2), tcp / 2), length

    def flange_frames(self, R_base_tcp, p_base_tcp):
        """The flange rotations (N, 3, 3) and positions (N, 3) [m] that put
        the TCP at rotations ``R_base_tcp`` and positions ``p_base_tcp``
        (floats or Duals): R_f = R R_tcp_flange, p_f = p + R p_tcp_flange."""
        X_tcp_flange = self.X_flange_tcp.inverse()
        offset = X_tcp_flange.translation()[:, None]
        return (R_base_tcp @ X_tcp_flange.rotation().matrix(),
                p_base_tcp + (R_base_tcp @ offset)[..., 0])
