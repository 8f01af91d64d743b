"""The trade-off curve's files: pareto.yaml and pareto.png."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from irb_drake.planning.studies.pareto import CurvePoint, PlacementMode  # noqa: E402
from irb_drake.planning.problem.placement import Placement  # noqa: E402
from irb_drake.planning.problem.placement import placement_record  # noqa: E402
from irb_drake.planning.problem.profiles import Profile  # noqa: E402
from irb_drake.planning.problem.task import Task  # noqa: E402


def curve_of(points: list[CurvePoint], mode: PlacementMode, profile: Profile) -> list[CurvePoint]:
    return [p for p in points if p.mode is mode and p.profile == profile]


def _label(mode: PlacementMode, profile: Profile) -> str:
    return f"{profile.kind.value} ({profile.order}), placement {mode.value}"


def profile_gap(points: list[CurvePoint], mode: PlacementMode, fourier: Profile,
                spline: Profile) -> list[float]:
    """Per lap time, how much less energy the spline needs than the Fourier
    profile [%] (nan where either failed)."""
    f, s = curve_of(points, mode, fourier), curve_of(points, mode, spline)
    return [100 * (a.energy - b.energy) / a.energy for a, b in zip(f, s)]


def pareto_dict(task: Task, placement: Placement, plan_lap_time: float, plan_energy: float,
                time_optimal: dict, baselines: dict, points: list[CurvePoint],
                modes: list[PlacementMode], profiles: list[Profile], timings: dict) -> dict:
    """The content of pareto.yaml (plain types; energies J, times s, power W)."""
    curves = []
    for mode in modes:
        for profile in profiles:
            curves.append({
                "placement": mode.value, "profile": profile.record(),
                "points": [{"lap_time_s": p.lap_time, "energy_J": p.energy,
                            "energy_penalised_J": p.energy_penalised,
                            "mean_power_W": p.mean_power, "feasible": p.feasible,
                            **({"placement": placement_record(p.placement)} if p.placement
                               else {"reason": p.reason}),
                            "wall_time_s": round(p.wall_time, 3)} for p in
                           curve_of(points, mode, profile)]})
    fourier, spline = profiles[0], profiles[-1]
    return {
        "task": task.name,
        "lap_time_s": task.lap_window.record(),
        "plan": {"placement": placement_record(placement), "lap_time_s": float(plan_lap_time),
                 "energy_J": float(plan_energy)},
        "time_optimal_s": {k: float(v) for k, v in time_optimal.items()},
        "baselines": {name: {"lap_time_s": float(t), "energy_J": float(e)}
                      for name, (t, e) in baselines.items()},
        "curves": curves,
        "spline_saves_percent": {mode.value: profile_gap(points, mode, fourier, spline)
                                 for mode in modes} if len(profiles) > 1 else {},
        "wall_time_s": {k: round(float(v), 3) for k, v in timings.items()},
    }


def plot_pareto(task: Task, time_optimal: dict, baselines: dict, points: list[CurvePoint],
                modes: list[PlacementMode], profiles: list[Profile], filename: Path) -> None:
    """Energy per lap and mean power against lap time: one line per (placement
    mode, profile kind), the task's lap window shaded, the baselines and the
    time-optimal laps marked."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 8), sharex=True)
    styles = {PlacementMode.FIXED: "-", PlacementMode.FREE: "--"}
    markers = {profiles[0]: "o", profiles[-1]: "s"}
    for mode in modes:
        for profile in profiles:
            c = [p for p in curve_of(points, mode, profile) if p.feasible]
            T = np.array([p.lap_time for p in c])
            axes[0].plot(T, [p.energy for p in c], styles[mode], marker=markers[profile],
                         ms=4, label=_label(mode, profile))
            axes[1].plot(T, [p.mean_power for p in c], styles[mode], marker=markers[profile],
                         ms=4)
    for ax in axes:
        ax.axvspan(task.lap_window.min, task.lap_window.max, color="0.85", label="lap window")
        for k, (name, value) in enumerate(time_optimal.items()):
            ax.axvline(value, color=f"C{4 + k}", lw=1, ls=":", label=f"time-optimal, {name}")
        ax.grid(alpha=0.3)
    # The axes span the curves; a baseline far above them is named at the top.
    planned = [p for p in points if p.feasible]
    for ax, value in ((axes[0], lambda p: p.energy), (axes[1], lambda p: p.mean_power)):
        low, high = min(map(value, planned)), max(map(value, planned))
        pad = 0.1 * (high - low)
        ax.set_ylim(low - pad, high + 3 * pad)
    for k, (name, (T, E)) in enumerate(baselines.items()):
        for ax, y in ((axes[0], E), (axes[1], E / T)):
            top = ax.get_ylim()[1]
            if y <= top:
                ax.plot([T], [y], "*", ms=12, color=f"C{7 + k}", label=name)
            else:
                ax.annotate(f"{name}: {y:.1f} above", xy=(T, top), xytext=(0, -12 - 12 * k),
                            textcoords="offset points", ha="center", fontsize=8,
                            color=f"C{7 + k}", arrowprops=dict(arrowstyle="->",
                                                               color=f"C{7 + k}"))
    axes[0].set_ylabel("energy per lap [J]")
    axes[1].set_ylabel("mean power [W]")
    axes[1].set_xlabel("lap time [s]")
    axes[0].set_title(f"{task.name}: energy against cycle time")
    axes[0].legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(filename, dpi=100)
    plt.close(fig)
