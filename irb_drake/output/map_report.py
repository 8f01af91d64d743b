"""A placement map's files: map.yaml and map.png (planning/studies/placement_map.py)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from irb_drake.planning.problem.placement import Placement  # noqa: E402
from irb_drake.planning.problem.placement import placement_record  # noqa: E402
from irb_drake.planning.studies.placement_map import (  # noqa: E402
    REASON_ORDER,
    Cell,
    MapProfile,
    PlacementMap,
)
from irb_drake.planning.problem.task import Task  # noqa: E402

#: the region "near the optimum": cells within this of the free optimum's energy
NEAR_OPTIMUM = 0.02
#: contour lines: energy this much above the free optimum [fraction]
CONTOUR_LEVELS = (0.01, 0.02, 0.05, 0.10, 0.20, 0.50)
_HATCHES = ("xxx", "///", "\\\\\\", "...", "ooo", "+++", "---", "|||", "**", "OO", "..", "xx",
            "//", "oo")
HATCH = dict(zip(REASON_ORDER, _HATCHES, strict=True))   # a new reason needs its hatch
_HELD = ("beta_deg", "gamma_deg", "y_c_m")
FREE_MARK = dict(marker="*", color="red", mec="black", ms=14, ls="none")
BEST_MARK = dict(marker="o", mfc="none", mec="white", mew=2, ms=11, ls="none")
ABB_MARK = dict(marker="s", color="magenta", mec="black", ms=9, ls="none")


def _deg(x) -> list[float]:
    return [float(v) for v in np.degrees(x)]


def _nested(values: np.ndarray) -> list:
    """An array as nested lists, nan as None (YAML null)."""
    if values.ndim == 0:
        v = float(values)
        return None if np.isnan(v) else v
    return [_nested(v) for v in values]


def _cell_record(cell: Cell) -> dict:
    return {"alpha_deg": float(np.degrees(cell.alpha)), "x_c_m": float(cell.x_c),
            "z_c_m": float(cell.z_c), "energy_J": float(cell.energy),
            "lap_time_s": float(cell.lap_time)}


def near_region(m: PlacementMap, energy: float, fraction: float = NEAR_OPTIMUM) -> list[dict]:
    """Per alpha, the cells within ``fraction`` of ``energy`` [J]: how many,
    and the x_c and z_c they span [m]."""
    out = []
    for k, plane in enumerate(m.grid("energy")):
        near = np.argwhere(plane <= (1 + fraction) * energy)
        entry = {"alpha_deg": float(np.degrees(m.alpha[k])), "cells": int(len(near))}
        if len(near):
            entry["x_c_m"] = [float(m.x_c[near[:, 1].min()]), float(m.x_c[near[:, 1].max()])]
            entry["z_c_m"] = [float(m.z_c[near[:, 0].min()]), float(m.z_c[near[:, 0].max()])]
        out.append(entry)
    return out


def _reason_counts(m: PlacementMap) -> dict:
    counts = {}
    for c in m.flat():
        if not c.feasible:
            counts[c.reason] = counts.get(c.reason, 0) + 1
    return {r: counts[r] for r in REASON_ORDER if r in counts}


def _map_record(m: PlacementMap) -> dict:
    best = m.best()
    return {"grid": {"alpha_deg": _deg(m.alpha), "x_c_m": [float(x) for x in m.x_c],
                     "z_c_m": [float(z) for z in m.z_c]},
            "energy_J": _nested(m.grid("energy")),
            "lap_time_s": _nested(m.grid("lap_time")),
            "reason": [[[c.reason for c in row] for row in plane] for plane in m.cells],
            "masked": _reason_counts(m),
            "best_cell": _cell_record(best) if best else None,
            "wall_time_s": round(m.wall_time, 2)}


def map_dict(task: Task, xz: PlacementMap, alpha_z: PlacementMap | None,
             free: Placement, free_energy: float, free_lap_time: float,
             backend: str) -> dict:
    """The content of map.yaml (plain types; energies J, lengths m, angles deg).

    Arrays are indexed [alpha][z_c][x_c]; a masked cell has energy null and
    the primary limit it violates as its reason ('' where feasible).
    """
    best = xz.best()
    record = placement_record(xz.base)
    out = {
        "task": task.name,
        "task_file": str(Path(task.source).resolve()),
        "profile": xz.profile.value,
        **({"constant_lap_time_s": float(xz.lap_time)} if xz.lap_time is not None
           else {"lap_time_s": task.lap_window.record()}),
        "held": {k: record[k] for k in _HELD},
        "free_optimum": {"placement": placement_record(free), "energy_J": float(free_energy),
                         "lap_time_s": float(free_lap_time)},
        **_map_record(xz),
        "best_vs_free_optimum_percent": (100 * (best.energy / free_energy - 1) if best
                                         else None),
        f"within_{100 * NEAR_OPTIMUM:.0f}_percent_of_free_optimum": near_region(xz,
                                                                                free_energy),
        "backend": backend,
    }
    if alpha_z is not None:
        out["alpha_z_map"] = {"x_c_m": float(alpha_z.x_c[0]), **_map_record(alpha_z)}
    return out


# --------------------------------------------------------------------- figure


def _panel(ax, x: np.ndarray, y: np.ndarray, energy: np.ndarray, reasons: list,
           free_energy: float, norm) -> object:
    """Energy heat map with contours above the free optimum, the masked
    cells hatched by reason; returns the image (for the colour bar)."""
    image = ax.pcolormesh(x, y, energy, shading="nearest", cmap="viridis", norm=norm)
    if np.isfinite(energy).sum() >= 4 and min(energy.shape) >= 2:
        levels = [(1 + f) * free_energy for f in CONTOUR_LEVELS]
        lines = ax.contour(x, y, np.ma.masked_invalid(energy), levels=levels, colors="white",
                           linewidths=0.8)
        ax.clabel(lines, fmt={lv: f"+{100 * f:.0f} %" for lv, f in zip(levels, CONTOUR_LEVELS)},
                  fontsize=7)
    grid = np.array(reasons)
    for reason in REASON_ORDER:
        mask = (grid == reason).astype(float)
        if mask.any() and min(mask.shape) >= 2:
            ax.contourf(x, y, mask, levels=[0.5, 1.5], colors="none", hatches=[HATCH[reason]])
    return image


def plot_map(xz: PlacementMap, alpha_z: PlacementMap | None, free: Placement,
             free_energy: float, abb_horizontal: Placement, path: Path) -> None:
    """map.png: one x_c-z_c panel per alpha, and the alpha-z_c map at the
    best cell's x_c; the free optimum, the best cell and the ABB horizontal
    placement marked."""
    panels = len(xz.alpha) + (alpha_z is not None)
    fig, axes = plt.subplots(1, panels, figsize=(5.6 * panels + 1.0, 5.6), squeeze=False,
                             layout="constrained")
    axes = axes[0]
    xz_energy = xz.grid("energy")
    energies = [xz_energy] + ([alpha_z.grid("energy")] if alpha_z else [])
    finite = np.concatenate([e[np.isfinite(e)] for e in energies] + [np.array([free_energy])])
    # From the free optimum to the 95th percentile: a few extreme cells do
    # not wash out the rest (the contours resolve the region near the optimum).
    top = max(np.percentile(finite, 95), 1.01 * free_energy)
    norm = matplotlib.colors.Normalize(vmin=free_energy, vmax=top)
    image = None
    best = xz.best()
    for k, ax in enumerate(axes[:len(xz.alpha)]):
        energy = xz_energy[k]
        reasons = [[c.reason for c in row] for row in xz.cells[k]]
        image = _panel(ax, xz.x_c, xz.z_c, energy, reasons, free_energy, norm)
        alpha = xz.alpha[k]
        ax.plot(free.x_c, free.z_c, **FREE_MARK,
                label=f"free optimum (alpha {np.degrees(free.alpha):.1f} deg)")
        if best is not None and np.isclose(best.alpha, alpha):
            ax.plot(best.x_c, best.z_c, **BEST_MARK, label="best cell")
        if np.isclose(alpha, abb_horizontal.alpha):
            ax.plot(abb_horizontal.x_c, abb_horizontal.z_c, **ABB_MARK, label="ABB horizontal")
        ax.set_title(f"alpha = {np.degrees(alpha):.1f} deg")
        ax.set_xlabel("x_c [m]")
        ax.set_ylabel("z_c [m]")
        ax.legend(loc="lower right", fontsize=7)
    if alpha_z is not None:
        ax = axes[-1]
        energy = energies[-1][:, :, 0].T            # (Z, A)
        reasons = [[alpha_z.cells[a][z][0].reason for a in range(len(alpha_z.alpha))]
                   for z in range(len(alpha_z.z_c))]
        image = _panel(ax, np.degrees(alpha_z.alpha), alpha_z.z_c, energy, reasons, free_energy,
                       norm)
        ax.plot(np.degrees(free.alpha), free.z_c, **FREE_MARK, label="free optimum")
        ax.plot(np.degrees(abb_horizontal.alpha), abb_horizontal.z_c, **ABB_MARK,
                label="ABB horizontal")
        ax.set_title(f"x_c = {alpha_z.x_c[0]:.3f} m (best cell)")
        ax.set_xlabel("alpha [deg]")
        ax.set_ylabel("z_c [m]")
        ax.legend(loc="lower right", fontsize=7)
    fig.colorbar(image, ax=list(axes), label="energy per lap [J]", extend="max")
    shown = {c.reason for m in (xz, alpha_z) if m for c in m.flat() if not c.feasible}
    handles = [Patch(facecolor="white", edgecolor="black", hatch=HATCH[r], label=r)
               for r in REASON_ORDER if r in shown]
    if handles:
        fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=8,
                   title="masked: the first limit violated", title_fontsize=8)
    what = ("profile optimised per cell" if xz.profile is MapProfile.OPTIMISED
            else f"constant speed, lap {xz.lap_time:.2f} s")
    fig.suptitle(f"Placement map: energy per lap, {what}")
    fig.savefig(path, dpi=110)
    plt.close(fig)
