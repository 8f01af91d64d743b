"""Piecewise-polynomial curves for the path kinds, and their arc length.

Every non-circular path kind (planning/problem/paths.py) is a closed curve made of
polynomial pieces of degree <= 5 in 3-D, piece k being

    c_k(u) = sum_j C[k, j] u^j,   u in [0, 1].

This module builds such curves -- straight lines, quintic Bezier corner
blends, periodic quintic splines through points (interpolating or smoothing)
-- and re-parameterises them by arc length s:

    P_s   = c' u_s,                              u_s = 1 / |c'|
    P_ss  = c'' u_s^2 + c' u_ss,                 u_ss = -(c'.c'') / |c'|^4
    P_sss = c''' u_s^3 + 3 c'' u_s u_ss + c' u_sss,
    u_sss = -[(c''.c'' + c'.c''') / |c'|^4 - 4 (c'.c'')^2 / |c'|^6] u_s

(the chain rule for u(s), whose derivative is 1 / |c'(u)|). So the
derivatives in s are exact functions of c's own derivatives at u(s); only
u(s) itself is found numerically, by Newton's method on the arc-length
integral (Gauss-Legendre quadrature), to about 1e-15 in u. No second
dynamics or optimiser here: this is geometry.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

DEGREE = 5
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(8)   # on [-1, 1]
NODES_PER_PIECE = 32          # arc-length table: Newton starts within 1/32 of a piece
NEWTON_STEPS = 1              # from the table's cubic: error ~1e-9 -> 1e-16 in u

# Quintic Bezier -> power basis: C = BEZIER_TO_POWER @ control points.
BEZIER_TO_POWER = np.array(
    [[(-1) ** (j - i) * math.comb(DEGREE, j) * math.comb(j, i) if i <= j else 0
      for i in range(DEGREE + 1)] for j in range(DEGREE + 1)], float)


def _derivative(C: np.ndarray) -> np.ndarray:
    """Power coefficients (K, 6, 3) of the u-derivative, padded to 6."""
    D = np.zeros_like(C)
    D[:, :-1] = C[:, 1:] * np.arange(1, C.shape[1])[None, :, None]
    return D


@dataclasses.dataclass(frozen=True)
class Jet:
    """A curve's value and first four derivatives at N points, each (N, 3)."""
    p: np.ndarray
    d1: np.ndarray
    d2: np.ndarray
    d3: np.ndarray
    d4: np.ndarray


class PolyCurve:
    """A closed chain of polynomial pieces (K, 6, 3), with its arc length."""

    def __init__(self, coefficients: np.ndarray):
        C = np.asarray(coefficients, float)
        if C.ndim != 3 or C.shape[1] != DEGREE + 1 or C.shape[2] != 3:
            raise ValueError(f"coefficients must be (K, {DEGREE + 1}, 3), got {C.shape}")
        self._C = [C]
        for _ in range(4):
            self._C.append(_derivative(self._C[-1]))
        self.pieces = C.shape[0]
        # Arc-length table: NODES_PER_PIECE sub-intervals a piece, Gauss-Legendre each.
        u = np.linspace(0.0, 1.0, NODES_PER_PIECE + 1)
        piece = np.repeat(np.arange(self.pieces), NODES_PER_PIECE)
        a = np.tile(u[:-1], self.pieces)
        lengths = self._integral(piece, a, a + 1.0 / NODES_PER_PIECE)
        self._s_nodes = np.concatenate([[0.0], np.cumsum(lengths)])
        self.length = float(self._s_nodes[-1])
        # du/ds = 1 / |c'| at both ends of each sub-interval: the table's cubic in s.
        self._slope_start = 1.0 / self.speed(piece, a)
        self._slope_end = 1.0 / self.speed(piece, a + 1.0 / NODES_PER_PIECE)
        #: arc length [m] at which each piece starts, and the end of the last
        self.piece_starts = self._s_nodes[::NODES_PER_PIECE].copy()
        self._node_u = a

    def jet(self, piece: np.ndarray, u: np.ndarray) -> Jet:
        """c and its first four u-derivatives of ``piece`` at ``u`` (each (N,))."""
        powers = u[:, None] ** np.arange(DEGREE + 1)[None, :]
        values = [np.einsum("nj,njd->nd", powers, C[piece]) for C in self._C]
        return Jet(*values)

    def point(self, piece: np.ndarray, u: np.ndarray) -> np.ndarray:
        """c of ``piece`` at ``u`` (each of any one shape), (..., 3)."""
        powers = u[..., None] ** np.arange(DEGREE + 1)
        return np.einsum("...j,...jd->...d", powers, self._C[0][piece])

    def speed(self, piece: np.ndarray, u: np.ndarray) -> np.ndarray:
        """|c'(u)| of ``piece`` at ``u``."""
        powers = u[..., None] ** np.arange(DEGREE + 1)
        return np.linalg.norm(np.einsum("...j,...jd->...d", powers, self._C[1][piece]), axis=-1)

    def _integral(self, piece: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """int_a^b |c'(u)| du on each ``piece`` (8-point Gauss-Legendre)."""
        half = 0.5 * (b - a)
        u = (a + half)[:, None] + half[:, None] * _GAUSS_X[None, :]
        return half * (self.speed(np.broadcast_to(piece[:, None], u.shape), u) @ _GAUSS_W)

    def locate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(piece, u) of arc length ``s`` in [0, length] along the chain."""
        s = np.clip(np.asarray(s, float), 0.0, self.length)
        node = np.clip(np.searchsorted(self._s_nodes, s, side="right") - 1,
                       0, len(self._node_u) - 1)
        piece = node // NODES_PER_PIECE
        u0 = self._node_u[node]
        h = 1.0 / NODES_PER_PIECE
        ds = self._s_nodes[node + 1] - self._s_nodes[node]
        # Cubic Hermite of u(s) on the sub-interval (ends and slopes known), then Newton.
        x = (s - self._s_nodes[node]) / ds
        m0, m1 = self._slope_start[node] * ds, self._slope_end[node] * ds
        u = u0 + (x ** 2 * (3 - 2 * x)) * h + (x * (1 - x) ** 2) * m0 - (x ** 2 * (1 - x)) * m1
        for _ in range(NEWTON_STEPS):
            u = u - (self._s_nodes[node] + self._integral(piece, u0, u) - s) / \
                self.speed(piece, u)
        return piece, u

    def arc_length(self, piece: np.ndarray, u: np.ndarray) -> np.ndarray:
        """s [m] of the points (piece, u) along the chain."""
        node = piece * NODES_PER_PIECE + np.minimum(np.floor(u * NODES_PER_PIECE),
                                                    NODES_PER_PIECE - 1).astype(int)
        return self._s_nodes[node] + self._integral(piece, self._node_u[node], u)

    def nearest(self, point: np.ndarray, piece: int, u: float, steps: int) -> tuple[int, float]:
        """(piece, u) of the curve point nearest to ``point``, by Newton's method on
        f(u) = (c - x) . c' = 0 from (piece, u). A step past either end of a
        piece carries on in the next (previous) piece of the closed chain, from
        its start (end): the nearest point may lie just across a junction."""
        exponents = np.arange(DEGREE + 1)
        for _ in range(steps):
            # c, c', c'' of one point: three (6,) @ (6, 3) products (the
            # controller projects every sample; jet() is for many points).
            powers = u ** exponents
            c, d1, d2 = (powers @ C[piece] for C in self._C[:3])
            e = c - point
            slope = d1 @ d1 + e @ d2
            if slope <= 0:      # not in a minimum's basin: keep the start
                break
            u = u - (e @ d1) / slope
            if u > 1.0:
                piece, u = (piece + 1) % self.pieces, 0.0
            elif u < 0.0:
                piece, u = (piece - 1) % self.pieces, 1.0
        return piece, float(u)

    def arc_jet(self, s: np.ndarray) -> Jet:
        """P and its first four derivatives in arc length s [m] (module docstring).

        u(s) inverts the arc length: with n2 = c1.c1, a = c1.c2 (ck the k-th
        u-derivative of c), a1 = c2.c2 + c1.c3 and a2 = 3 c2.c3 + c1.c4 (a's
        u-derivatives), f = a1 / n2^2 - 4 a^2 / n2^3 and its u-derivative
        f1 = a2 / n2^2 - 12 a a1 / n2^3 + 24 a^3 / n2^4, the s-derivatives of u
        are u1 = n2^(-1/2), u2 = -a / n2^2, u3 = -f u1, u4 = -(f1 / n2 - f a / n2^2);
        the chain rule (Faa di Bruno's) then gives P's from c's."""
        piece, u = self.locate(s)
        c = self.jet(piece, u)

        def dot(x, y):
            return np.einsum("nd,nd->n", x, y)
        n2, a = dot(c.d1, c.d1), dot(c.d1, c.d2)
        a1 = dot(c.d2, c.d2) + dot(c.d1, c.d3)
        a2 = 3 * dot(c.d2, c.d3) + dot(c.d1, c.d4)
        f = a1 / n2 ** 2 - 4 * a ** 2 / n2 ** 3
        f1 = a2 / n2 ** 2 - 12 * a * a1 / n2 ** 3 + 24 * a ** 3 / n2 ** 4
        u1 = 1.0 / np.sqrt(n2)
        u2 = -a / n2 ** 2
        u3 = -f * u1
        u4 = -(f1 / n2 - f * a / n2 ** 2)
        u1, u2, u3, u4 = (x[:, None] for x in (u1, u2, u3, u4))   # per point, over x, y, z
        return Jet(p=c.p, d1=c.d1 * u1, d2=c.d2 * u1 ** 2 + c.d1 * u2,
                   d3=c.d3 * u1 ** 3 + 3 * c.d2 * u1 * u2 + c.d1 * u3,
                   d4=(c.d4 * u1 ** 4 + 6 * c.d3 * u1 ** 2 * u2
                       + c.d2 * (3 * u2 ** 2 + 4 * u1 * u3) + c.d1 * u4))


def line(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Power coefficients (6, 3) of the segment from a to b."""
    C = np.zeros((DEGREE + 1, 3))
    C[0], C[1] = a, b - a
    return C


def bezier(control: np.ndarray) -> np.ndarray:
    """Power coefficients (6, 3) of the quintic Bezier curve with 6 control points."""
    return BEZIER_TO_POWER @ np.asarray(control, float)


# ---------------------------------------------------------- periodic quintic splines


def _hermite_inverse(h: float) -> np.ndarray:
    """M (6x6): power coefficients in t in [0, h] = M @ (p0, p0', p0'', p1, p1', p1'')."""
    rows = []
    for t in (0.0, h):
        rows += [[t ** j for j in range(6)],
                 [j * t ** (j - 1) if j >= 1 else 0.0 for j in range(6)],
                 [j * (j - 1) * t ** (j - 2) if j >= 2 else 0.0 for j in range(6)]]
    return np.linalg.inv(np.array(rows))


def _row(order: int, t: float) -> np.ndarray:
    """d^order/dt^order of the power basis t^j at t, (6,)."""
    return np.array([math.perm(j, order) * t ** (j - order) if j >= order else 0.0
                     for j in range(6)])


@dataclasses.dataclass(frozen=True)
class PeriodicQuintic:
    """The periodic quintic spline, C4, with knots at chord lengths ``h`` [m].

    The knot values p (n, d) determine it linearly: the first and second
    derivatives at the knots are ``G @ p`` (2n, n), found from continuity of
    the third and fourth derivatives at every knot.
    """
    h: np.ndarray          # (n,) length parameter of segment i, knot i -> i + 1
    G: np.ndarray          # (2n, n): (p'_0..p'_{n-1}, p''_0..p''_{n-1}) = G p

    @staticmethod
    def on_knots(h: np.ndarray) -> "PeriodicQuintic":
        n = len(h)
        E = np.zeros((2 * n, 2 * n))     # acting on the unknowns (p', p'')
        F = np.zeros((2 * n, n))         # acting on p
        for i in range(n):
            prev = (i - 1) % n
            # Segment prev ends at knot i, segment i starts there.
            for eq, order in enumerate((3, 4)):
                end = _row(order, h[prev]) @ _hermite_inverse(h[prev])
                start = _row(order, 0.0) @ _hermite_inverse(h[i])
                r = 2 * i + eq
                for sign, coeffs, k0, k1 in ((1.0, end, prev, i), (-1.0, start, i, (i + 1) % n)):
                    F[r, k0] += sign * coeffs[0]
                    E[r, k0] += sign * coeffs[1]
                    E[r, n + k0] += sign * coeffs[2]
                    F[r, k1] += sign * coeffs[3]
                    E[r, k1] += sign * coeffs[4]
                    E[r, n + k1] += sign * coeffs[5]
        return PeriodicQuintic(h=np.asarray(h, float), G=-np.linalg.solve(E, F))

    def coefficients(self, p: np.ndarray) -> np.ndarray:
        """Power coefficients (n, 6, 3) in u = t / h_i of the spline through p (n, 3)."""
        n = len(self.h)
        derivatives = self.G @ p
        d1, d2 = derivatives[:n], derivatives[n:]
        out = np.zeros((n, DEGREE + 1, 3))
        for i in range(n):
            j = (i + 1) % n
            data = np.array([p[i], d1[i], d2[i], p[j], d1[j], d2[j]])
            out[i] = (_hermite_inverse(self.h[i]) @ data) * \
                (self.h[i] ** np.arange(DEGREE + 1))[:, None]
        return out

    def roughness(self) -> np.ndarray:
        """R (n, n): int |p'''(t)|^2 dt over the loop = sum over d of p_d^T R p_d."""
        n = len(self.h)
        rows = []
        x3, w3 = np.polynomial.legendre.leggauss(3)   # exact for the quartic |p'''|^2
        for i in range(n):
            j = (i + 1) % n
            M = _hermite_inverse(self.h[i])
            for x, w in zip(x3, w3):
                t = 0.5 * self.h[i] * (x + 1)
                c = _row(3, t) @ M * math.sqrt(0.5 * self.h[i] * w)
                row = np.zeros(n)
                row[i] += c[0]
                row[j] += c[3]
                row += c[1] * self.G[i] + c[2] * self.G[n + i] + c[4] * self.G[j] + \
                    c[5] * self.G[n + j]
                rows.append(row)
        D = np.array(rows)
        return D.T @ D


def chord_lengths(points: np.ndarray) -> np.ndarray:
    """|p_{i+1} - p_i| around the closed loop of ``points`` (n, 3)."""
    return np.linalg.norm(np.roll(points, -1, axis=0) - points, axis=1)


def smoothed_knots(points: np.ndarray, tolerance: float,
                   bisections: int = 60) -> tuple[np.ndarray, PeriodicQuintic, float]:
    """The periodic smoothing spline of ``points`` within ``tolerance`` [m].

    Minimises sum |y_i - p_i|^2 + lambda int |y'''|^2 over the knot values y
    (the smoothing spline for a third-derivative penalty is a quintic spline
    with knots at the data), with the largest lambda whose largest deviation
    max |y_i - p_i| stays within the tolerance (bisection in log lambda).
    R = V diag(mu) V^T is decomposed once, so each lambda costs two
    matrix-vector products: y = V diag(1 / (1 + lambda mu)) V^T p.

    Returns (knot values y, the spline's knots, the largest deviation [m]).
    """
    spline = PeriodicQuintic.on_knots(chord_lengths(points))
    R = spline.roughness()
    n = len(points)
    unit = np.trace(R) / n                # lambda in units where R is O(1)

    mu, V = np.linalg.eigh(R)
    projected = V.T @ points

    def fit(log_lambda):
        y = V @ (projected / (1.0 + 10.0 ** log_lambda / unit * mu)[:, None])
        return y, float(np.linalg.norm(y - points, axis=1).max())

    low, high = -12.0, 12.0
    best = (points.copy(), 0.0)
    y, deviation = fit(low)
    if deviation <= tolerance:
        best = (y, deviation)
    for _ in range(bisections):
        middle = 0.5 * (low + high)
        y, deviation = fit(middle)
        if deviation <= tolerance:
            best, low = (y, deviation), middle
        else:
            high = middle
    return best[0], spline, best[1]
