"""Joint friction, docs/method.md §2.4: Coulomb + viscous + Stribeck, three variants.

    tau_f = (Fc + (Fs - Fc) exp(-(q_dot/ws)^2)) sign(q_dot) + Fv q_dot      (3.57)

* ``exact``: with sign(); what execution applies and every reported energy uses.
* ``smooth``: sign(q_dot) -> tanh(q_dot / eps); differentiable, for optimisation.
* ``penalised``: ``smooth`` plus the low-velocity penalty of thesis 5.1.2,
  Tp (1 - (q_dot/vp)^2)^2 tanh(q_dot/eps) for |q_dot| < vp, so that slow joint
  motion costs energy in the optimiser (the penalty's shape is this project's
  choice, documented in the robot data file).

Velocities [rad/s] are arrays over the joints that have friction data (1-3);
:func:`friction_torque` accepts float arrays, AutoDiffXd arrays (except
``exact``) and :class:`~irb_drake.robot.dual.Dual` arrays (its derivative
chained by :func:`friction_derivative`).
"""

from __future__ import annotations

import enum

import numpy as np

from irb_drake.robot import dual
from irb_drake.robot.data import Friction


class FrictionModel(enum.Enum):
    """Which of the three friction variants (module docstring) a torque uses."""
    EXACT = "exact"
    SMOOTH = "smooth"
    PENALISED = "penalised"


def friction_torque(fr: Friction, v, variant: FrictionModel = FrictionModel.EXACT,
                    direction=None):
    """tau_f(q_dot) [N m] of ``variant`` (see the module docstring).

    ``direction`` (shaped like v, e.g. q_ddot) gives sign() at q_dot = 0 for
    ``exact``: the limit from the direction of motion, so that a joint that
    starts moving at a sample point pulls its Coulomb friction against that
    motion rather than jumping through 0.
    """
    if isinstance(v, dual.Dual):
        return dual.apply(v, friction_torque(fr, v.value, variant, dual.value(direction)
                                             if direction is not None else None),
                          friction_derivative(fr, v.value, variant))
    v = np.asarray(v)
    stribeck = fr.Fc + (fr.Fs - fr.Fc) * np.exp(-(v / fr.ws) ** 2)
    if variant is FrictionModel.EXACT:
        sign = np.sign(v)
        if direction is not None:
            sign = np.where(v == 0, np.sign(direction), sign)
        return stribeck * sign + fr.Fv * v
    sign = _smooth_sign(fr, v)
    tau = stribeck * sign + fr.Fv * v
    if variant is FrictionModel.PENALISED:
        tau = tau + _penalty_shape(fr, v) * fr.penalty_torque * sign
    return tau


def friction_derivative(fr: Friction, v, variant: FrictionModel = FrictionModel.SMOOTH):
    """d tau_f / d q_dot [N m s/rad], per joint, of ``variant``.

    For ``exact`` this is the derivative away from q_dot = 0 (the jump of
    sign() at 0 has none).
    """
    v = np.asarray(v)
    gauss = np.exp(-(v / fr.ws) ** 2)
    stribeck = fr.Fc + (fr.Fs - fr.Fc) * gauss
    d_stribeck = (fr.Fs - fr.Fc) * gauss * (-2.0 * v / fr.ws ** 2)
    if variant is FrictionModel.EXACT:
        return d_stribeck * np.sign(v) + fr.Fv
    sign = _smooth_sign(fr, v)
    d_sign = (1.0 - sign ** 2) / fr.smoothing
    d_tau = d_stribeck * sign + stribeck * d_sign + fr.Fv
    if variant is FrictionModel.PENALISED:
        shape = _penalty_shape(fr, v)
        u = v / fr.penalty_speed
        d_shape = np.where(np.abs(u) < 1.0,
                           -4.0 * u * (1.0 - u ** 2) / fr.penalty_speed, 0.0)
        d_tau = d_tau + fr.penalty_torque * (d_shape * sign + shape * d_sign)
    return d_tau


def _smooth_sign(fr: Friction, v):
    """tanh(v / eps). Drake's AutoDiffXd tanh warns of an overflow in its
    derivative far from 0, where the derivative correctly comes out 0."""
    with np.errstate(over="ignore"):
        return np.tanh(v / fr.smoothing)


def _penalty_shape(fr: Friction, v):
    """(1 - (v/vp)^2)^2 inside |v| < vp, 0 outside (C1 at |v| = vp)."""
    u = v / fr.penalty_speed
    return np.where(np.abs(u) < 1.0, (1.0 - u ** 2) ** 2, 0.0)
