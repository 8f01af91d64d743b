"""Plot of executed motions: q, q_dot, tau and power of each joint, the
motions on shared axes."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from irb_drake.simulation import Execution  # noqa: E402


def plot_executions(executions: list[Execution], filename: Path) -> None:
    n = executions[0].q.shape[1]
    rows = (("q [rad]", lambda e: e.q), ("q_dot [rad/s]", lambda e: e.q_dot),
            ("tau [N m]", lambda e: e.torque), ("power [W]", lambda e: e.torque * e.q_dot))
    fig, axes = plt.subplots(len(rows), n, figsize=(13, 10), sharex=True)
    for r, (label, get) in enumerate(rows):
        for j in range(n):
            ax = axes[r, j]
            for k, e in enumerate(executions):
                ax.plot(e.t, get(e)[:, j], color=f"C{k}", lw=1, label=e.name)
            if r == 0:
                ax.set_title(f"joint {j + 1}")
            if j == 0:
                ax.set_ylabel(label)
            if r == len(rows) - 1:
                ax.set_xlabel("t [s]")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("executed motions")
    fig.tight_layout()
    fig.savefig(filename, dpi=100)
    plt.close(fig)
