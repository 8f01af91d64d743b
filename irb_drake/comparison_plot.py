"""Bar chart of the SPEC 4.3 comparison: energy per lap, planned and executed."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_comparison(table: dict, filename: Path) -> None:
    names = list(table["motions"])
    x = np.arange(len(names))
    fig, ax = plt.subplots(figsize=(7, 4))
    for k, kind in enumerate(("planned", "executed")):
        values = [table["motions"][n][kind]["energy_J"] for n in names]
        bars = ax.bar(x + (k - 0.5) * 0.38, values, 0.38, label=kind)
        ax.bar_label(bars, fmt="%.1f", fontsize=8)
    ax.set_xticks(x, names)
    ax.set_ylabel("energy per lap [J]")
    ax.set_title(f"{table.get('task', '')}: energy per lap")
    ax.legend()
    fig.tight_layout()
    fig.savefig(filename, dpi=100)
    plt.close(fig)
