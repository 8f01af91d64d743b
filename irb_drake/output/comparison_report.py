"""The comparison (execution/comparison.py) as console text and as a chart:
energy per lap of each motion, and the waterfall of where the saving comes from."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from irb_drake.execution.comparison import KINDS  # noqa: E402
from irb_drake.execution.settings import EconomicsBasis  # noqa: E402


def _plot_energies(ax, table: dict) -> None:
    names = list(table["motions"])
    x = np.arange(len(names))
    for k, kind in enumerate(KINDS):
        values = [table["motions"][n][kind]["energy_J"] for n in names]
        bars = ax.bar(x + (k - 0.5) * 0.38, values, 0.38, label=kind)
        ax.bar_label(bars, fmt="%.1f", fontsize=8)
    ax.set_xticks(x, [n.replace("_", "\n", 1) for n in names], fontsize=8)
    ax.set_ylabel("energy per lap [J]")
    ax.set_ylim(0, 1.15 * max(m["executed"]["energy_J"] for m in table["motions"].values()))
    ax.set_title("energy per lap (motions the arm can make)", fontsize=10)
    ax.legend(fontsize=8)


def _plot_waterfall(ax, steps: dict, kind: str) -> None:
    """Floating bars: the first step's energy, then each step's saving down
    to the plan, then the plan's energy."""
    rows = steps["steps"]
    labels = [r["step"] for r in rows] + ["plan"]
    level = rows[0]["energy_J"]
    ax.bar(0, level, color="grey")
    ax.text(0, level, f"{level:.1f} J", ha="center", va="bottom", fontsize=8)
    for i, r in enumerate(rows[1:], start=1):
        ax.bar(i, -r["saving_J"], bottom=level, color="tab:green" if r["saving_J"] >= 0
               else "tab:red")
        ax.text(i, level, f"-{r['saving_J']:.2f} J\n{r['saving_percent_per_lap']:.1f} %",
                ha="center", va="bottom", fontsize=8)
        level -= r["saving_J"]
    ax.bar(len(rows), level, color="tab:blue")
    ax.text(len(rows), level, f"{level:.1f} J", ha="center", va="bottom", fontsize=8)
    ax.set_xticks(range(len(labels)), [t.replace(", ", ",\n") for t in labels], fontsize=8)
    ax.set_ylabel("energy per lap [J]")
    ax.set_ylim(0, 1.15 * max(rows[0]["energy_J"], level))
    total = steps["total"]
    ax.set_title(f"where the saving comes from ({kind})\n{total['saving_percent_per_lap']:.1f} "
                 f"% per lap, {total['saving_percent_per_second']:.1f} % per second",
                 fontsize=10)


def plot_comparison(table: dict, filename: Path) -> None:
    """comparison.png: the energy bars, and beside them the executed waterfall."""
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8), layout="constrained")
    _plot_energies(axes[0], table)
    if table["waterfall"]:
        _plot_waterfall(axes[1], table["waterfall"]["executed"], "executed")
    else:
        axes[1].text(0.5, 0.5, "no flat baseline the arm can make", ha="center",
                     transform=axes[1].transAxes)
        axes[1].set_axis_off()
    fig.suptitle(f"{table.get('task', '')}: the plan against the ABB baselines")
    fig.savefig(filename, dpi=100)
    plt.close(fig)


def comparison_table(table: dict) -> str:
    """The comparison as console text."""
    eco = table["economics"]
    lines = [f"{'motion':28s} {'lap s':>7s} {'planned J':>10s} {'executed J':>11s} "
             f"{'executed W':>11s} {'kWh/year':>9s} {'NOK/year':>9s} {'kg CO2/year':>12s}"]
    for name, row in table["motions"].items():
        ex = row["executed"]
        lines.append(f"{name:28s} {ex['lap_time_s']:7.3f} {row['planned']['energy_J']:10.3f} "
                     f"{ex['energy_J']:11.3f} {ex['power_W']:11.3f} "
                     f"{ex['yearly_energy_kWh']:9.2f} {ex['yearly_cost_NOK']:9.2f} "
                     f"{ex['yearly_co2_kg']:12.2f}")
    for name, row in table["motions"].items():
        if row["what"]:
            lines.append(f"  {name}: {row['what']}")
    for name, s in table["savings_percent"].items():
        lines.append(f"savings {name:34s} per lap: planned {s['planned_per_lap']:6.2f} %, "
                     f"executed {s['executed_per_lap']:6.2f} %;  per second: planned "
                     f"{s['planned_per_second']:6.2f} %, "
                     f"executed {s['executed_per_second']:6.2f} %")
    if not table["waterfall"]:
        lines.append("no flat baseline the arm can make was found: no waterfall")
    else:
        lines.append("where the saving comes from (executed; each step a motion the arm can "
                     "make):")
        steps = table["waterfall"]["executed"]
        for r in steps["steps"]:
            if "saving_J" not in r:
                lines.append(f"  {r['step']:38s} {r['motion']:28s} {r['energy_J']:9.3f} J")
            else:
                lines.append(f"  {r['step']:38s} {r['motion']:28s} {-r['saving_J']:+9.3f} J "
                             f"{r['saving_percent_per_lap']:6.2f} % per lap "
                             f"{r['saving_percent_per_second']:6.2f} % per second")
        t = steps["total"]
        lines.append(f"  {'total':38s} {'':28s} {-t['saving_J']:+9.3f} J "
                     f"{t['saving_percent_per_lap']:6.2f} % per lap "
                     f"{t['saving_percent_per_second']:6.2f} % per second")
    lines.append(f"yearly figures ({eco['basis']}): {eco['energy_is']}; "
                 + (f"{eco['operating_hours_per_year']:g} h a year, "
                    if eco["basis"] == EconomicsBasis.OWN_POWER.value else
                    f"the thesis's {eco['reference_kwh_per_day']:g} kWh a day given to "
                    f"{eco['scaled_from']}, ")
                 + f"{eco['price_nok_per_kwh']:g} NOK/kWh, {eco['co2_kg_per_kwh']:g} kg "
                 f"CO2/kWh")
    if table.get("robustness"):
        rob = table["robustness"]
        stalled = ", ".join(f"{n} {k}" for n, k in rob["stalled"].items() if k)
        lines.append(f"Monte Carlo, {rob['samples']} robots (seed {rob['seed']}): executed "
                     f"saving, mean and p5-p95"
                     + (f"; simulations stalled, left out: {stalled}" if stalled else ""))
        for key, row in rob["savings_percent"].items():
            lines.append(f"  {key:50s} {row['mean']:+7.2f} % ({row['p5']:+.2f} to "
                         f"{row['p95']:+.2f}); better in {100 * row['beats_fraction']:.0f} %")
    return "\n".join(lines)
