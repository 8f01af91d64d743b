"""Periodic joint trajectories as finite Fourier series (docs/method.md §7.1),
the excitation run's shape.

Joint j over harmonics l = 1..L of the base frequency w = 2 pi / T:

    q_j(t) = q0_j + sum_l [a_jl sin(l w t) + b_jl (1 - cos(l w t))]

so q(0) = q0 for any coefficients. q_dot and q_ddot are as linear in (a, b);
at rest at t = 0 (and so at every whole period) when
sum_l l a_jl = 0 and sum_l l^2 b_jl = 0 (:meth:`FourierTrajectory.rest_rows`).
Everything here is linear in the coefficients, so joint ranges, speeds and
accelerations on a time grid are linear constraints on them.
"""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True)
class FourierShape:
    """The trajectory's frame: start pose ``q0`` [rad] (n,), ``harmonics`` L,
    base ``period`` T [s], run for ``periods`` whole periods."""
    q0: np.ndarray
    harmonics: int
    period: float
    periods: int

    @property
    def joints(self) -> int:
        return len(self.q0)

    @property
    def size(self) -> int:
        """Coefficients: (a, b) per joint and harmonic."""
        return 2 * self.joints * self.harmonics

    @property
    def duration(self) -> float:
        return self.period * self.periods

    def basis(self, t: np.ndarray, order: int) -> np.ndarray:
        """(N, 2L): the ``order``-th time derivative of [sin(l w t), 1 - cos(l w t)]."""
        w = 2.0 * np.pi / self.period
        lw = w * np.arange(1, self.harmonics + 1)
        phase = np.outer(t, lw)
        # d^k/dt^k sin(x) = sin(x + k pi/2); 1 - cos(x) is -cos(x) plus its constant.
        s = np.sin(phase + order * np.pi / 2) * lw ** order
        c = -np.cos(phase + order * np.pi / 2) * lw ** order
        if order == 0:
            c = c + 1.0
        return np.hstack([s, c])

    def rest_rows(self) -> np.ndarray:
        """(2n, size): the rows A with A x = 0 exactly when the run starts
        (and ends) at rest: q_dot(0) = q_ddot(0) = 0 per joint."""
        rows = []
        for order in (1, 2):
            B = self.basis(np.zeros(1), order)[0]
            for j in range(self.joints):
                row = np.zeros(self.size)
                row[self.joint_slice(j)] = B
                rows.append(row)
        return np.array(rows)

    def joint_slice(self, j: int) -> slice:
        """Joint j's coefficients in x."""
        return slice(2 * self.harmonics * j, 2 * self.harmonics * (j + 1))

    def matrices(self, t: np.ndarray, order: int) -> np.ndarray:
        """(N, n, size): the linear map from coefficients to the ``order``-th
        derivative of q at times t (without q0)."""
        B = self.basis(t, order)
        M = np.zeros((len(t), self.joints, self.size))
        for j in range(self.joints):
            M[:, j, self.joint_slice(j)] = B
        return M

    def states(self, x: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q [rad], q_dot [rad/s], q_ddot [rad/s^2] (N, n) at times t for coefficients x."""
        q, v, a = (self.matrices(t, k) @ x for k in range(3))
        return q + self.q0, v, a
