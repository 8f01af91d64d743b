"""The docs/method.md §2.4 joint friction as a Drake system, evaluated in C++.

The plant's friction (the force the joints feel, -tau_f) and the
controller's feed-forward (+tau_f, the torque that overcomes it) are the
same expression, built from robot/friction.py's own in the smooth variant
(sign regularised at the stiction velocity: execution/settings.py,
execution_friction).
"""

from __future__ import annotations

import enum

import numpy as np
from pydrake.symbolic import MakeVectorVariable
from pydrake.systems.primitives import SymbolicVectorSystem

from irb_drake.robot.data import Friction
from irb_drake.robot.friction import FrictionModel, friction_torque


class FrictionSign(enum.Enum):
    """Which side of the friction a system outputs."""
    RESISTING = -1.0      # -tau_f: the generalized force on the plant's joints
    FEED_FORWARD = 1.0    # +tau_f: the controller's torque against it


def friction_system(friction: Friction, n: int, input_size: int, velocity_start: int,
                    sign: FrictionSign) -> SymbolicVectorSystem:
    """Input a vector of ``input_size`` whose entries ``velocity_start`` ..
    ``velocity_start + n - 1`` are the joint velocities [rad/s]; output
    sign * tau_f [N m] for the n joints (0 for joints without friction data)."""
    u = MakeVectorVariable(input_size, "u")
    v = u[velocity_start:velocity_start + n]
    # numpy raises spurious floating-point flags when its ufuncs build symbolic
    # expressions (object arrays); no number is computed here.
    with np.errstate(all="ignore"):
        force = sign.value * friction_torque(friction.over(n), v, FrictionModel.SMOOTH)
    # One constant dummy state: Drake 1.51's SymbolicVectorSystem without state
    # fails an assertion in DoCalcTimeDerivatives inside a continuous diagram.
    dummy = MakeVectorVariable(1, "unused")
    return SymbolicVectorSystem(state=dummy, input=u, dynamics=[0.0 * dummy[0]], output=force)
