"""Energy of one lap (4.20) and the sampled motion it is computed on.

    E = integral over one lap of P dt,  dt = d theta / h(theta)
    tau = M(q) q_ddot + C(q, q_dot) q_dot + G(q) + tau_f(q_dot)             (3.57)

with the joint motion (4.13)-(4.15) of the profile along the joint path.

Power models (docs/method.md §3.3), with p_j = tau_j q_dot_j the power of joint j
(:class:`PowerModel`):

* ``ABS_PER_JOINT`` (default, the thesis's): P = sum_j |p_j|; no energy flows back.
* ``ABS_TOTAL``: P = |sum_j p_j|; the drives share a DC bus.
* ``REGENERATIVE``: P = max(S, 0) + eta min(S, 0) with S = sum_j p_j; negative
  power is returned to the bus with efficiency eta. Written as
  P = (1 + eta)/2 S + (1 - eta)/2 |S|.

Reported energies use the exact |.| and the exact friction; the optimiser uses
|x| ~ sqrt(x^2 + delta^2) (``smoothing`` delta), which is within delta of |x|
and within delta^2 / (2 |x|) of it away from zero.

Everything here works on floats and on :class:`~irb_drake.robot.dual.Dual`
arrays alike: the planner's grid evaluation is the same code as the dense
check and the report, with gradients carried along.
"""

from __future__ import annotations

import dataclasses
import enum

import numpy as np

from irb_drake.planning.problem.joint_path import JointPath
from irb_drake.planning.problem.profiles import (
    ProfileSample,
    lap_times,
    periodic_grid,
    periodic_weights,
)
from irb_drake.robot import dual
from irb_drake.robot.collision import CollisionModel
from irb_drake.robot.data import Friction
from irb_drake.robot.dynamics import GridDynamics, PathTorque
from irb_drake.robot.friction import FrictionModel, friction_torque


class PowerModelName(enum.Enum):
    ABS_PER_JOINT = "abs_per_joint"
    ABS_TOTAL = "abs_total"
    REGENERATIVE = "regenerative"


POWER_MODELS = tuple(m.value for m in PowerModelName)


@dataclasses.dataclass(frozen=True)
class PowerModel:
    """A power model by name; ``efficiency`` is used by ``regenerative`` only."""
    name: str = "abs_per_joint"
    efficiency: float = 0.0

    def __post_init__(self):
        if self.name not in POWER_MODELS:
            raise ValueError(f"unknown power model {self.name!r}; use one of {POWER_MODELS}")


def _absolute(x, smoothing: float):
    """|x|, or sqrt(x^2 + smoothing^2) with smoothing > 0 (float or Dual)."""
    xv = dual.value(x)
    if smoothing > 0:
        root = np.sqrt(xv * xv + smoothing * smoothing)
        return dual.apply(x, root, xv / root)
    return dual.apply(x, np.abs(xv), np.sign(xv))


def power(p_joint, model: PowerModel, smoothing: float = 0.0):
    """Electrical-side power P (N,) [W] from joint powers p_joint (N, n) [W]."""
    name = PowerModelName(model.name)
    if name is PowerModelName.ABS_PER_JOINT:
        return _absolute(p_joint, smoothing).sum(axis=1)
    total = p_joint.sum(axis=1)
    if name is PowerModelName.ABS_TOTAL:
        return _absolute(total, smoothing)
    eta = model.efficiency
    return 0.5 * (1 + eta) * total + 0.5 * (1 - eta) * _absolute(total, smoothing)


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """A lap sampled on a periodic theta grid of N points (SI units): uniform,
    or denser where the path bends (the refinement's, Path.bend_grid).

    Per-point arrays are (N,) or (N, n), floats or Duals; ``weights`` are
    the grid's trapezoid weights [rad].
    """
    theta: np.ndarray
    h: object
    q: object
    q_dot: object
    q_ddot: object
    q_dddot: object
    tau: object
    p_joint: object
    tcp: object
    lap_time: object
    clearance: object = None     # (N, P) [m] of the watched pairs (robot/collision.py)
    # (N, P) [m/s^2] a bound on the relative acceleration of any two points of
    # each watched pair, where a check bounds the clearance between its points
    # (constraints.Collision)
    pair_acceleration: np.ndarray | None = None

    @property
    def weights(self) -> np.ndarray:
        return periodic_weights(self.theta)

    @property
    def t(self) -> np.ndarray:
        """Time at each grid point [s] (float)."""
        return lap_times(dual.value(self.h), self.theta)

    def dt(self):
        """dt = w_k / h at each point [s]: the periodic trapezoid rule."""
        return self.weights / self.h

    def energy(self, model: PowerModel, smoothing: float = 0.0):
        """E (4.20) [J] under ``model``; exact |.| unless ``smoothing`` > 0."""
        return (power(self.p_joint, model, smoothing) * self.dt()).sum()

    def energy_per_joint(self) -> np.ndarray:
        """integral |tau_j q_dot_j| dt per joint [J] (float)."""
        return np.abs(dual.value(self.p_joint)).T @ dual.value(self.dt())


@dataclasses.dataclass(frozen=True)
class FixedPath:
    """A joint path with what depends on it alone, computed once: its
    rigid-body torque as a function of the path motion, and its clearances
    (N, P) [m] (None when not asked for). A placement held fixed leaves
    only the profile free: each lap along it is then closed-form arithmetic."""
    path: JointPath
    torque: PathTorque
    clearance: np.ndarray | None


def fix_path(dynamics: GridDynamics, path: JointPath,
             collision: CollisionModel | None = None) -> FixedPath:
    """The :class:`FixedPath` of a float joint path."""
    clearance = collision.clearances(path.q, path.placement) if collision is not None else None
    return FixedPath(path, dynamics.along_path(path.q, path.dq, path.ddq), clearance)


def sample_trajectories(dynamics: GridDynamics | None, friction: Friction,
                        path: JointPath | FixedPath, profile: ProfileSample,
                        variants: tuple[FrictionModel, ...],
                        collision: CollisionModel | None = None) -> dict:
    """The lap of ``profile`` along ``path``, one Trajectory per friction
    variant (robot/friction.py), sharing one rigid-body dynamics call; with
    ``collision``, the clearances of its watched pairs too. A
    :class:`FixedPath` brings its own torque and clearances: no plant call;
    ``dynamics`` None leaves the rigid-body torque out (a program that
    reads no torque: the search's feasibility phase).

    Raises:
        ValueError: the profile stops or reverses somewhere (h <= 0).
    """
    if np.any(dual.value(profile.h) <= 0) or (
            profile.lap_time is not None and not np.isfinite(dual.value(profile.lap_time))):
        raise ValueError("the profile stops or reverses (h <= 0 somewhere)")
    fixed = path if isinstance(path, FixedPath) else None
    path = fixed.path if fixed else path
    h = profile.h[:, None]
    tdd = profile.theta_ddot[:, None]
    q_dot = path.dq * h
    q_ddot = path.ddq * h ** 2 + path.dq * tdd
    q_dddot = (path.dddq * h ** 3 + 3 * path.ddq * h * tdd
               + path.dq * profile.theta_dddot[:, None])
    if fixed:
        rigid = fixed.torque.at(h, tdd)
    elif dynamics is None:      # no torque asked for: the laps' tau is friction only
        rigid = 0.0 * q_dot
    else:
        rigid = dynamics.inverse_dynamics(path.q, q_dot, q_ddot)
    theta = (profile.theta if profile.theta is not None
             else periodic_grid(len(dual.value(profile.h))))
    lap_time = (profile.lap_time if profile.lap_time is not None
                else (periodic_weights(theta) / profile.h).sum())
    if fixed:
        clearance = fixed.clearance
    else:
        clearance = (collision.clearances(path.q, path.placement) if collision is not None
                     else None)
    out = {}
    friction = friction.over(q_dot.shape[1])
    for variant in variants:
        tau = rigid + friction_torque(friction, q_dot, variant, direction=q_ddot)
        out[variant] = Trajectory(theta=theta, h=profile.h, q=path.q, q_dot=q_dot,
                                  q_ddot=q_ddot, q_dddot=q_dddot, tau=tau,
                                  p_joint=tau * q_dot, tcp=path.tcp.p, lap_time=lap_time,
                                  clearance=clearance)
    return out


def sample_trajectory(dynamics: GridDynamics, friction: Friction, path: JointPath | FixedPath,
                      profile: ProfileSample, variant: FrictionModel = FrictionModel.EXACT,
                      collision: CollisionModel | None = None) -> Trajectory:
    """The lap of ``profile`` along ``path`` with one friction variant."""
    return sample_trajectories(dynamics, friction, path, profile, (variant,),
                               collision)[variant]
