"""Energy of one lap (4.20) and the sampled motion it is computed on.

    E = integral over one lap of P dt,  dt = d theta / h(theta)
    tau = m(theta) theta_ddot + c(theta) theta_dot^2 + g(theta) + tau_f(q_dot)

Power models (SPEC 3.3), with p_j = tau_j q_dot_j the power of joint j:

* ``abs_per_joint`` (default, the thesis's): P = sum_j |p_j|; no energy flows back.
* ``abs_total``: P = |sum_j p_j|; the drives share a DC bus.
* ``regenerative``: P = max(S, 0) + eta min(S, 0) with S = sum_j p_j; negative
  power is returned to the bus with efficiency eta. Written as
  P = (1 + eta)/2 S + (1 - eta)/2 |S|.

Reported energies use the exact |.| and the exact friction; the optimiser uses
|x| ~ sqrt(x^2 + delta^2) (:func:`power` with ``smoothing``), which is within
delta of |x| and within delta^2 / (2 |x|) of it away from zero.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from irb_drake.planning.paths import JointPath
from irb_drake.planning.profiles import ProfileBasis, lap_times, periodic_grid, sample
from irb_drake.robot.dynamics import Dynamics

POWER_MODELS = ("abs_per_joint", "abs_total", "regenerative")


@dataclasses.dataclass(frozen=True)
class PowerModel:
    """A power model by name; ``efficiency`` is used by ``regenerative`` only."""
    name: str = "abs_per_joint"
    efficiency: float = 0.0

    def __post_init__(self):
        if self.name not in POWER_MODELS:
            raise ValueError(f"unknown power model {self.name!r}; use one of {POWER_MODELS}")


def power(p_joint: np.ndarray, model: PowerModel, smoothing: float = 0.0):
    """Electrical-side power P (N,) [W] from joint powers p_joint (N, n) [W].

    With ``smoothing`` delta > 0, |x| is replaced by sqrt(x^2 + delta^2).
    Returns (P, dP/dp_joint) with the derivative shaped like ``p_joint``.
    """
    def absolute(x):
        if smoothing > 0:
            root = np.sqrt(x * x + smoothing * smoothing)
            return root, x / root
        return np.abs(x), np.sign(x)

    if model.name == "abs_per_joint":
        value, slope = absolute(p_joint)
        return value.sum(axis=1), slope
    total = p_joint.sum(axis=1)
    value, slope = absolute(total)
    if model.name == "abs_total":
        return value, np.repeat(slope[:, None], p_joint.shape[1], axis=1)
    eta = model.efficiency
    P = 0.5 * (1 + eta) * total + 0.5 * (1 - eta) * value
    dP = 0.5 * (1 + eta) + 0.5 * (1 - eta) * slope
    return P, np.repeat(dP[:, None], p_joint.shape[1], axis=1)


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """A lap sampled on a uniform theta grid of N points (SI units).

    Per-point arrays are (N,) or (N, n); ``step`` is the theta spacing [rad].
    """
    theta: np.ndarray
    t: np.ndarray
    h: np.ndarray
    q: np.ndarray
    q_dot: np.ndarray
    q_ddot: np.ndarray
    q_dddot: np.ndarray
    tau: np.ndarray
    p_joint: np.ndarray
    tcp: np.ndarray
    lap_time: float

    @property
    def step(self) -> float:
        return 2 * np.pi / len(self.theta)

    def dt(self) -> np.ndarray:
        """dt = d theta / h at each point [s] (rectangle = periodic trapezoid)."""
        return self.step / self.h

    def energy(self, model: PowerModel) -> float:
        """E (4.20) [J] under ``model``, exact |.|."""
        P, _ = power(self.p_joint, model)
        return float(np.sum(P * self.dt()))

    def energy_per_joint(self) -> np.ndarray:
        """integral |tau_j q_dot_j| dt per joint [J]."""
        return np.abs(self.p_joint).T @ self.dt()


def sample_trajectory(dynamics: Dynamics, path: JointPath, a: np.ndarray,
                      friction: str = "exact") -> Trajectory:
    """The lap of profile ``a`` along ``path`` (sampled on a periodic grid)."""
    n_points = len(path.q)
    theta = periodic_grid(n_points)
    s = sample(ProfileBasis.on(theta, len(a)), a)
    if np.any(s.h <= 0):
        raise ValueError("the profile stops or reverses (h <= 0 somewhere)")
    coefficients = dynamics.path_coefficients(path.q, path.dq, path.ddq)
    h = s.h[:, None]
    q_dot = path.dq * h
    q_ddot = path.ddq * h ** 2 + path.dq * s.theta_ddot[:, None]
    q_dddot = (path.dddq * h ** 3 + 3 * path.ddq * h * s.theta_ddot[:, None]
               + path.dq * s.theta_dddot[:, None])
    tau = coefficients.torque(s.h, s.theta_ddot) + dynamics.friction_torque(q_dot, friction)
    t = lap_times(s.h)
    step = 2 * np.pi / n_points
    return Trajectory(theta=theta, t=t, h=s.h, q=path.q, q_dot=q_dot, q_ddot=q_ddot,
                      q_dddot=q_dddot, tau=tau, p_joint=tau * q_dot, tcp=path.tcp.p,
                      lap_time=float(t[-1] + 0.5 * step * (1 / s.h[-1] + 1 / s.h[0])))
