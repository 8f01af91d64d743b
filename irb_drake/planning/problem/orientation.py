"""The tool's orientation along the path (docs/method.md §6.2).

The TCP frame at each path point: its z axis (the tool axis, from the
tool into the work) along the placed plane's normal, pointing into the
workpiece, tilted by the ``lead`` angle toward the direction of travel; its
x axis the work object's direction at the placement's angle ``spin`` about
the normal from the path frame's x axis, made normal to the tool axis. The workpiece lies on
the path frame's -z side: the tool works from +z, as the RAPID baselines'
tool does (output/rapid.py).

A positive lead pushes (the tip points ahead of the tool's body along the
path), a negative one drags. The spin is held in the work object, so with
no lead the tool's orientation is constant through the lap; it is a
placement variable (planning/problem/placement.py): fixed, or left free for the
optimiser to choose, one value for the whole lap.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from irb_drake.planning.problem.paths import Path
from irb_drake.planning.problem.placement import Placement
from irb_drake.robot import dual


@dataclasses.dataclass(frozen=True)
class ToolOrientation:
    """The orientation rule (module docstring): the ``lead`` [rad]."""
    lead: float = 0.0

    def __post_init__(self):
        if not abs(self.lead) < math.pi / 2:
            raise ValueError(f"lead: {math.degrees(self.lead):g} deg; a tool axis must point "
                             f"into the workpiece (|lead| < 90 deg)")


def tcp_rotations(R_placement, spin, tangent, orientation: ToolOrientation):
    """The TCP frames' rotations (N, 3, 3) in the base frame at points whose
    path tangents are ``tangent`` (N, 3) (any length), the path placed by
    the rotation ``R_placement`` (3, 3), the tool spun by ``spin`` [rad],
    under ``orientation`` (module docstring); floats or Duals (a placement
    being differentiated)."""
    normal = R_placement[:, 2]
    length = np.sqrt((tangent * tangent).sum(axis=1))
    z = (-math.cos(orientation.lead) * normal[None, :]
         + math.sin(orientation.lead) * tangent / length[:, None])
    reference = np.cos(spin) * R_placement[:, 0] + np.sin(spin) * R_placement[:, 1]
    # |x| >= cos(lead) > 0: the reference lies in the plane, z leans out of it by lead.
    x = reference[None, :] - (reference[None, :] * z).sum(axis=1)[:, None] * z
    x = x / np.sqrt((x * x).sum(axis=1))[:, None]
    return dual.stack([x, _cross(z, x), z], axis=-1)


def _cross(a, b):
    """Row-wise a x b of (N, 3) arrays, floats or Duals."""
    return dual.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
                       a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                       a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=-1)


def tcp_poses(path: Path, placement: Placement, theta: np.ndarray,
              orientation: ToolOrientation) -> np.ndarray:
    """The TCP frames (N, 4, 4) in the base frame at path parameters
    ``theta`` (N,) [rad] of ``path`` at ``placement`` (floats), under
    ``orientation`` (:func:`tcp_rotations`)."""
    jet = path.tcp(theta, placement)
    R = np.asarray(dual.value(placement.rotation()), float)
    X = np.tile(np.eye(4), (len(jet.p), 1, 1))
    X[:, :3, :3] = tcp_rotations(R, float(dual.value(placement.spin)), np.asarray(jet.dp, float),
                                 orientation)
    X[:, :3, 3] = jet.p
    return X
