"""A Monte Carlo robustness run's files: robustness.yaml, samples.csv and
robustness.png (execution/robustness.py)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from irb_drake.execution.robustness import (  # noqa: E402
    QUANTITIES,
    UNITS,
    Measure,
    Sample,
    saving,
    summary,
)
from irb_drake.execution.settings import Spread  # noqa: E402
from irb_drake.output.files import table_text  # noqa: E402


def samples_table(samples: list[Sample], results: list[list[Measure]]) -> str:
    """samples.csv: one row per sample, its draw and every motion's measures
    (SI, each column's unit in its name; ``_stalled`` 1 where the simulation
    stalled and the measures are nan)."""
    names = [m.motion for m in results[0]]
    header = (["sample", "friction_scale", "payload_kg"]
              + [f"mass_scale_{k + 1}" for k in range(len(samples[0].mass_scale))]
              + [f"{name}_{q}_{UNITS[q].replace(' ', '')}" for name in names for q in QUANTITIES]
              + [f"{name}_stalled" for name in names])
    rows = [[s.index, s.friction_scale, s.payload, *s.mass_scale,
             *[getattr(m, q) for m in r for q in QUANTITIES], *[m.stalled for m in r]]
            for s, r in zip(samples, results)]
    return table_text(header, np.array(rows, float))


def robustness_dict(task_name: str, settings: Spread, seed: int, count: int,
                    results: list[list[Measure]], wall_time: float, backend: str) -> dict:
    """The content of robustness.yaml: the settings, the sample statistics."""
    return {"task": task_name, "samples": count, "seed": seed, "laps": settings.laps,
            "drawn": {"mass_relative_std": settings.mass_relative_std,
                      "com_std_mm": settings.com_std * 1e3,
                      "friction_scale_log_std": settings.friction_scale_log_std,
                      "friction_parameter_relative_std":
                          settings.friction_parameter_relative_std,
                      "payload_kg": [settings.payload_min, settings.payload_max]},
            **summary(results), "wall_time_s": round(wall_time, 1), "backend": backend}


def plot_robustness(samples: list[Sample], results: list[list[Measure]], path: Path) -> None:
    """Histograms of the executed energy per lap of each motion and of the
    saving against the first baseline (the same-plane one); the saving
    against each baseline over the friction scale of each sample."""
    names = [m.motion for m in results[0]]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2), layout="constrained")
    for k, name in enumerate(names):
        axes[0].hist([r[k].energy_per_lap for r in results], bins=20, alpha=0.6, label=name)
    axes[0].set_xlabel("executed energy per lap [J]")
    axes[0].set_ylabel("samples")
    axes[0].legend(fontsize=8)
    baselines = names[1:]
    savings = {against: saving(results, against, "energy_per_lap") for against in baselines}
    if baselines:
        axes[1].hist(savings[baselines[0]], bins=20, color="C1")
        axes[1].set_xlabel(f"saving vs {baselines[0]} per lap [%]")
    axes[1].axvline(0.0, color="black", lw=0.8)
    axes[1].set_ylabel("samples")
    scale = [s.friction_scale for s in samples]
    for k, against in enumerate(baselines):
        axes[2].plot(scale, savings[against], "o", ms=4, color=f"C{k + 1}", label=f"vs {against}")
    axes[2].set_xlabel("friction scale of the sample")
    axes[2].set_ylabel("saving per lap [%]")
    axes[2].set_yscale("symlog", linthresh=1.0)
    axes[2].legend(fontsize=8)
    axes[2].grid(True, alpha=0.3)
    fig.suptitle(f"Monte Carlo: {len(samples)} robots drawn around the data file's")
    fig.savefig(path, dpi=110)
    plt.close(fig)
