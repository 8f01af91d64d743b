"""A process tool on the flange (docs/method.md §6.1), SI.

The flange frame is ABB's tool0, which is DH frame 6 of robot/kinematics.py:
at q = 0 its z axis points forward out of the flange and its x axis down. A
tool is what RAPID's tooldata holds: the TCP frame in the flange frame
(``tframe``), the tool's mass and its centre of mass in the flange frame.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.math import RigidTransform


@dataclasses.dataclass(frozen=True)
class Tool:
    """A tool on the flange: ``X_flange_tcp`` the TCP frame in the flange
    frame, ``mass`` [kg], ``com`` its centre of mass in the flange frame [m]."""
    name: str
    X_flange_tcp: RigidTransform
    mass: float
    com: np.ndarray

    def flange_pose(self, X_base_tcp: np.ndarray) -> np.ndarray:
        """The flange poses (N, 4, 4) that put the TCP at ``X_base_tcp``
        (N, 4, 4): X_base_flange = X_base_tcp X_flange_tcp^-1."""
        X_tcp_flange = self.X_flange_tcp.inverse().GetAsMatrix4()
        return np.asarray(X_base_tcp) @ X_tcp_flange
