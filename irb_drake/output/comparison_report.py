"""The SPEC 4.3 comparison as console text and as a bar chart of energy per lap."""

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


def comparison_table(table: dict) -> str:
    """The comparison as console text."""
    lines = [f"{'motion':16s} {'lap s':>7s} {'planned J':>10s} {'executed J':>11s} "
             f"{'executed W':>11s} {'NOK/year':>10s} {'t CO2/year':>11s}   "
             f"(cost and CO2 from executed mean power)"]
    for name, row in table["motions"].items():
        ex = row["executed"]
        lines.append(f"{name:16s} {ex['lap_time_s']:7.3f} {row['planned']['energy_J']:10.3f} "
                     f"{ex['energy_J']:11.3f} {ex['power_W']:11.3f} "
                     f"{ex['yearly_cost_NOK']:10.0f} {ex['co2_t_per_year']:11.1f}")
    for name, s in table["savings_percent"].items():
        lines.append(f"savings {name:18s} per lap: planned {s['planned_per_lap']:6.2f} %, "
                     f"executed {s['executed_per_lap']:6.2f} %;  per second: planned "
                     f"{s['planned_per_second']:6.2f} %, "
                     f"executed {s['executed_per_second']:6.2f} %")
    return "\n".join(lines)
