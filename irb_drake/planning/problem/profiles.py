"""The velocity profile along the path: theta_dot = h(theta), two kinds.

* ``fourier`` (4.16)-(4.18), the method's: with ``order`` n,
  h(theta) = a0/2 + sum_{i=1}^{n-1} a_i cos(i theta).
* ``spline`` (not in the method): the periodic cubic B-spline of ``order``
  N uniform knots theta_k = 2 pi k / N, h(theta) = sum_k a_k B((theta -
  theta_k) / D), D = 2 pi / N, B the cardinal cubic B-spline. h is C2
  (the jerk needs h''), the B_k sum to one (equal a_k: constant speed
  exactly), and each a_k moves h only near its knot: the free-form bound on
  what the few Fourier terms leave on the table.

For either, theta_ddot = h'(theta) h(theta), theta_dddot = h'' h^2 + h'^2 h.
h, h', h'' are linear in the coefficients a: on a fixed theta grid they are
basis matrices times a (:class:`ProfileBasis`), which is what the planner
differentiates.
"""

from __future__ import annotations

import dataclasses
import enum

import numpy as np

from irb_drake.robot import dual


def periodic_grid(num_points: int) -> np.ndarray:
    """theta_k = 2 pi k / N, k = 0..N-1 [rad]: one lap, no repeated end."""
    return 2 * np.pi * np.arange(num_points) / num_points


def periodic_weights(theta: np.ndarray) -> np.ndarray:
    """The periodic trapezoid rule's weights on an increasing grid of one lap,
    theta in [0, 2 pi) [rad]: w_k = (theta_{k+1} - theta_{k-1}) / 2, the
    neighbours taken around the lap; 2 pi / N each on a uniform grid."""
    theta = np.asarray(theta, float)
    ahead = np.append(theta[1:], theta[0] + 2 * np.pi)
    behind = np.insert(theta[:-1], 0, theta[-1] - 2 * np.pi)
    return 0.5 * (ahead - behind)


@dataclasses.dataclass(frozen=True)
class ProfileBasis:
    """h = H0 a, h' = H1 a, h'' = H2 a on a theta grid; each (N, n). The lap
    time is sum(weights / (Q0 a)): a quadrature of integral d theta / h that
    does not depend on the grid's coarseness where h is only piecewise smooth."""
    theta: np.ndarray
    H0: np.ndarray
    H1: np.ndarray
    H2: np.ndarray
    Q0: np.ndarray
    weights: np.ndarray


SPLINE_QUADRATURE = 4   # Gauss-Legendre points per knot interval for the lap time


class ProfileKind(enum.Enum):
    FOURIER = "fourier"
    SPLINE = "spline"


def _cardinal_cubic(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cardinal cubic B-spline B(x) on [-2, 2] and its first two derivatives."""
    u = np.abs(x)
    sign = np.sign(x)
    inner, outer = u < 1, (u >= 1) & (u < 2)
    b = np.where(inner, 2 / 3 - u ** 2 + u ** 3 / 2, np.where(outer, (2 - u) ** 3 / 6, 0.0))
    db = sign * np.where(inner, -2 * u + 1.5 * u ** 2, np.where(outer, -(2 - u) ** 2 / 2, 0.0))
    ddb = np.where(inner, -2 + 3 * u, np.where(outer, 2 - u, 0.0))
    return b, db, ddb


@dataclasses.dataclass(frozen=True)
class Profile:
    """A profile kind and its number of coefficients (module docstring)."""
    kind: ProfileKind
    order: int

    def basis(self, theta: np.ndarray) -> ProfileBasis:
        """The basis matrices on ``theta`` [rad]."""
        theta = np.asarray(theta, float)
        if self.kind is ProfileKind.FOURIER:
            i = np.arange(self.order)
            cos = np.cos(np.outer(theta, i))
            sin = np.sin(np.outer(theta, i))
            H0 = cos.copy()
            H0[:, 0] = 0.5
            # 1/h is smooth and periodic: the trapezoid rule on a uniform grid
            # converges geometrically, so the lap time is taken on the uniform
            # grid of as many points (the grid itself, where it is uniform).
            nodes = periodic_grid(len(theta))
            Q0 = np.cos(np.outer(nodes, i))
            Q0[:, 0] = 0.5
            return ProfileBasis(theta=theta, H0=H0, H1=-sin * i, H2=-cos * i ** 2, Q0=Q0,
                                weights=np.full(len(theta), 2 * np.pi / max(len(theta), 1)))
        b, db, ddb = self._splines(theta)
        step = 2 * np.pi / self.order
        # 1/h is smooth between knots only: Gauss-Legendre in each knot interval.
        x, w = np.polynomial.legendre.leggauss(SPLINE_QUADRATURE)
        nodes = (step * (np.arange(self.order)[:, None] + 0.5 * (x[None, :] + 1))).ravel()
        return ProfileBasis(theta=theta, H0=b, H1=db / step, H2=ddb / step ** 2,
                            Q0=self._splines(nodes)[0],
                            weights=np.tile(0.5 * step * w, self.order))

    def _splines(self, theta: np.ndarray):
        """B_k, and d/dx, d^2/dx^2 in knot spacings, at ``theta`` (N, order)."""
        step = 2 * np.pi / self.order
        knots = step * np.arange(self.order)
        # Periodic distance to each knot, in knot spacings, in [-N/2, N/2).
        x = (np.mod(theta[:, None] - knots[None, :] + np.pi, 2 * np.pi) - np.pi) / step
        return _cardinal_cubic(x)

    def constant(self, lap_time_s: float) -> np.ndarray:
        """The coefficients of h = 2 pi / T [rad/s]."""
        speed = 2 * np.pi / lap_time_s
        if self.kind is ProfileKind.FOURIER:
            a = np.zeros(self.order)
            a[0] = 2 * speed           # h = a0 / 2
            return a
        return np.full(self.order, speed)   # the B-splines sum to one

    def at(self, a: np.ndarray, theta: float) -> tuple[float, float, float]:
        """h, h', h'' at one theta (the controller's per-sample evaluation)."""
        if self.kind is ProfileKind.FOURIER:
            i = np.arange(len(a))
            c, s = np.cos(i * theta), np.sin(i * theta)
            h = 0.5 * a[0] + a[1:] @ c[1:]
            return float(h), float(-(i * a) @ s), float(-(i ** 2 * a) @ c)
        basis = self.basis(np.array([theta]))
        return (float(basis.H0[0] @ a), float(basis.H1[0] @ a), float(basis.H2[0] @ a))

    def record(self) -> dict:
        return {"kind": self.kind.value, "order": int(self.order)}


@dataclasses.dataclass(frozen=True)
class ProfileSample:
    """h, h', h'' at N grid points (floats or Duals), and from them
    theta_dot, theta_ddot, theta_dddot (4.16)-(4.18)."""
    h: object
    dh: object
    ddh: object
    lap_time: object = None    # integral d theta / h [s] by the basis's quadrature (inf: stops)
    theta: np.ndarray | None = None   # the grid [rad] (None: uniform, as many points as h)

    @property
    def theta_dot(self) -> np.ndarray:
        return self.h

    @property
    def theta_ddot(self) -> np.ndarray:
        return self.dh * self.h

    @property
    def theta_dddot(self) -> np.ndarray:
        return self.ddh * self.h ** 2 + self.dh ** 2 * self.h


def sample(basis: ProfileBasis, a: np.ndarray) -> ProfileSample:
    """The profile of coefficients ``a`` (floats or a Dual) on the basis's grid."""
    if not isinstance(a, dual.Dual):
        a = np.asarray(a, float)
    nodes = basis.Q0 @ a
    # A profile that stops or reverses at a quadrature node has no lap time.
    lap = (basis.weights / nodes).sum() if np.all(dual.value(nodes) > 0) else float("inf")
    return ProfileSample(h=basis.H0 @ a, dh=basis.H1 @ a, ddh=basis.H2 @ a, lap_time=lap,
                         theta=basis.theta)


def time_law(profile: Profile, a: np.ndarray, num_points: int = 2048
             ) -> tuple[np.ndarray, np.ndarray]:
    """The profile's time law over one lap: theta_k = 2 pi k / N, k = 0..N
    (the lap's end included) and t_k = integral_0^{theta_k} d theta / h [s]
    by the trapezoid rule; t_N is the lap time. For h > 0.

    The periodic trapezoid rule converges geometrically for a smooth periodic
    integrand (a trigonometric polynomial h) and as N^-2 or better for a C2
    spline.

    Raises:
        ValueError: the profile stops or reverses.
    """
    theta = periodic_grid(num_points)
    h = sample(profile.basis(theta), a).h
    if np.any(h <= 0):
        raise ValueError("lap time is undefined: the profile stops or reverses")
    t = lap_times(h)
    lap = t[-1] + 0.5 * (2 * np.pi / num_points) * (1 / h[-1] + 1 / h[0])
    return np.append(theta, 2 * np.pi), np.append(t, lap)


def lap_time(profile: Profile, a: np.ndarray, num_points: int = 2048) -> float:
    """T = integral_0^{2 pi} d theta / h(theta) [s] (:func:`time_law`)."""
    return float(time_law(profile, a, num_points)[1][-1])


def lap_times(h: np.ndarray, theta: np.ndarray | None = None) -> np.ndarray:
    """Time at each point of a periodic grid ``theta`` (default uniform) from
    the values h there [s], from t_0 = 0 at theta_0.

    t_k = integral_{theta_0}^{theta_k} d theta / h by the trapezoid rule; on
    the uniform grid the lap time is ``lap_times(h)[-1] + (2 pi / N)
    (1/h_{N-1} + 1/h_0) / 2``.
    """
    step = np.diff(theta) if theta is not None else 2 * np.pi / len(h)
    inv = 1.0 / h
    return np.concatenate([[0.0], np.cumsum(0.5 * step * (inv[:-1] + inv[1:]))])
