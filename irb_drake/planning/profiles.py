"""The Fourier velocity profile along the path (4.16)-(4.18).

    theta_dot = h(theta) = a0/2 + sum_{i=1}^{n-1} a_i cos(i theta)
    theta_ddot = h'(theta) h(theta),  theta_dddot = h''(theta) h^2 + h'^2 h

h, h', h'' are linear in the coefficients a: on a fixed theta grid they are
basis matrices times a (:class:`ProfileBasis`), which is what the planner
differentiates.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from irb_drake.robot import dual


def periodic_grid(num_points: int) -> np.ndarray:
    """theta_k = 2 pi k / N, k = 0..N-1 [rad]: one lap, no repeated end."""
    return 2 * np.pi * np.arange(num_points) / num_points


@dataclasses.dataclass(frozen=True)
class ProfileBasis:
    """h = H0 a, h' = H1 a, h'' = H2 a on a theta grid; each (N, n)."""
    theta: np.ndarray
    H0: np.ndarray
    H1: np.ndarray
    H2: np.ndarray

    @staticmethod
    def on(theta: np.ndarray, order: int) -> "ProfileBasis":
        i = np.arange(order)
        cos = np.cos(np.outer(theta, i))
        sin = np.sin(np.outer(theta, i))
        H0 = cos.copy()
        H0[:, 0] = 0.5
        return ProfileBasis(theta=theta, H0=H0, H1=-sin * i, H2=-cos * i ** 2)


@dataclasses.dataclass(frozen=True)
class ProfileSample:
    """h, h', h'' at N grid points (floats or Duals), and from them
    theta_dot, theta_ddot, theta_dddot (4.16)-(4.18)."""
    h: object
    dh: object
    ddh: object

    @property
    def theta_dot(self) -> np.ndarray:
        return self.h

    @property
    def theta_ddot(self) -> np.ndarray:
        return self.dh * self.h

    @property
    def theta_dddot(self) -> np.ndarray:
        return self.ddh * self.h ** 2 + self.dh ** 2 * self.h


def profile_at(a: np.ndarray, theta: float) -> tuple[float, float, float]:
    """h, h', h'' at one theta (the controller's per-sample evaluation)."""
    i = np.arange(len(a))
    c, s = np.cos(i * theta), np.sin(i * theta)
    h = 0.5 * a[0] + a[1:] @ c[1:]
    return float(h), float(-(i * a) @ s), float(-(i ** 2 * a) @ c)


def sample(basis: ProfileBasis, a: np.ndarray) -> ProfileSample:
    """The profile of coefficients ``a`` (floats or a Dual) on the basis's grid."""
    if not isinstance(a, dual.Dual):
        a = np.asarray(a, float)
    return ProfileSample(h=basis.H0 @ a, dh=basis.H1 @ a, ddh=basis.H2 @ a)


def lap_time(a: np.ndarray, num_points: int = 512) -> float:
    """T = integral_0^{2 pi} d theta / h(theta) [s], for h > 0.

    Quadrature by the periodic trapezoid rule, which converges geometrically
    for a smooth periodic integrand (h is a trigonometric polynomial).
    """
    h = sample(ProfileBasis.on(periodic_grid(num_points), len(a)), a).h
    if np.any(h <= 0):
        raise ValueError("lap time is undefined: the profile stops or reverses")
    return float(np.sum(2 * np.pi / num_points / h))


def lap_times(h: np.ndarray) -> np.ndarray:
    """Time at each point of a uniform periodic grid from the values h [s].

    t_k = integral_0^{theta_k} d theta / h by the trapezoid rule; the lap
    time is ``lap_times(h)[-1] + (2 pi / N) (1/h_{N-1} + 1/h_0) / 2``.
    """
    step = 2 * np.pi / len(h)
    inv = 1.0 / h
    return np.concatenate([[0.0], np.cumsum(0.5 * step * (inv[:-1] + inv[1:]))])


def constant_speed(lap_time_s: float, order: int) -> np.ndarray:
    """The coefficients of h = 2 pi / T (a0 = 4 pi / T, others 0)."""
    a = np.zeros(order)
    a[0] = 4 * np.pi / lap_time_s
    return a
