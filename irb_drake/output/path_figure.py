"""The shapes of tasks' paths in their own frames: one panel per task."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from irb_drake.planning.problem.task import Task  # noqa: E402

POINTS = 2000
COLUMNS = 3


def plot_paths(tasks: list[Task], filename: Path) -> None:
    """Each task's shape s(theta) in the path frame [mm], with theta = 0 and
    the direction of travel marked, its kind and length in the title."""
    columns = min(COLUMNS, len(tasks))
    rows = -(-len(tasks) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(3.8 * columns, 3.6 * rows), squeeze=False)
    for ax in axes.flat[len(tasks):]:
        ax.set_visible(False)
    for ax, task in zip(axes.flat, tasks):
        path = task.path
        jet = path.local(np.linspace(0.0, 2 * np.pi, POINTS + 1))
        p = jet.p * 1e3
        ax.plot(p[:, 0], p[:, 1], lw=1.6)
        start, direction = p[0, :2], jet.dp[0, :2] / np.linalg.norm(jet.dp[0, :2])
        ax.plot(*start, "o", color="C3", ms=5, label="theta = 0")
        ax.annotate("", xy=start + 40 * direction, xytext=start,
                    arrowprops=dict(arrowstyle="->", color="C3"))
        record = task.path_record
        for key in ("vertices_mm", "waypoints_mm"):
            if key in record:
                marks = np.array(record[key])
                ax.plot(marks[:, 0], marks[:, 1], "k+", ms=7, label=key.split("_")[0])
        ax.set_title(f"{task.name}\n{record['kind']}, {path.length() * 1e3:.0f} mm", fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlabel("x [mm]")
        ax.grid(alpha=0.3)
        ax.set_ylabel("y [mm] (path frame)")
        ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(filename, dpi=100)
    plt.close(fig)
