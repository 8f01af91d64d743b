"""What an execution reports: execution.yaml, a CSV log per motion and a plot
of q, q_dot, tau and power of each joint, the motions on shared axes."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

from irb_drake.execution.diagram import Execution  # noqa: E402
from irb_drake.execution.motions import EXECUTED_POWER  # noqa: E402
from irb_drake.execution.settings import ExecutionData  # noqa: E402
from irb_drake.output.files import atomic_directory, versions, write_table  # noqa: E402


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


def execution_dict(settings: ExecutionData, executions: list[Execution]) -> dict:
    """The content of execution.yaml."""
    out = {"plant": {"mass_scale": settings.plant.mass_scale,
                     "friction_scale": settings.plant.friction_scale},
           "power_model": EXECUTED_POWER.name, "motions": {}, "versions": versions()}
    for e in executions:
        per_lap = [float(x) for x in e.energy_per_lap]
        mean = float(np.mean(per_lap)) if per_lap else float("nan")
        out["motions"][e.name] = {
            "planned_energy_J": float(e.planned_energy),
            "executed_energy_per_lap_J": per_lap,
            "executed_energy_per_joint_J": [[float(x) for x in lap]
                                            for lap in e.energy_per_lap_per_joint],
            "energy_shift_percent": float(100 * (mean / e.planned_energy - 1)),
            "laps_completed": len(per_lap),
            "lap_end_times_s": [float(x) for x in e.lap_ends],
            "rms_tcp_error_mm": e.rms_tcp_error * 1e3,
            "max_tcp_error_mm": e.max_tcp_error * 1e3,
            "max_joint_error_rad": e.max_joint_error,
            "peak_torque_Nm": [float(x) for x in e.peak_torque],
            "torque_bound_exceeded": e.torque_bound_exceeded,
            "torque_excess_Nm": [float(x) for x in e.torque_excess],
            "wall_time_s": e.wall_time,
            "real_time_factor": e.real_time_factor,
        }
    return out


def log_table(e: Execution) -> tuple[list[str], np.ndarray]:
    """Header and rows of a motion's CSV log (SI)."""
    n = e.q.shape[1]
    header = ["t_s", "theta_rad"]
    header += [f"q{j + 1}_rad" for j in range(n)] + [f"q_dot{j + 1}_rad_s" for j in range(n)]
    header += [f"tau{j + 1}_Nm" for j in range(n)] + [f"power{j + 1}_W" for j in range(n)]
    header += [f"energy{j + 1}_J" for j in range(n)] + ["tcp_error_m"]
    rows = np.hstack([e.t[:, None], e.theta[:, None], e.q, e.q_dot, e.torque,
                      e.torque * e.q_dot, e.energy, e.tcp_error[:, None]])
    return header, rows


def write_execution(settings: ExecutionData, executions: list[Execution], out_dir: Path,
                    html: str | None = None) -> None:
    """execution.yaml, logs and plot into ``out_dir``/execution, atomically."""
    with atomic_directory(Path(out_dir) / "execution") as tmp:
        (tmp / "execution.yaml").write_text(
            yaml.safe_dump(execution_dict(settings, executions), sort_keys=False))
        for e in executions:
            write_table(tmp / f"log_{e.name}.csv", *log_table(e))
        plot_executions(executions, tmp / "execution.png")
        if html is not None:
            (tmp / "animation.html").write_text(html)
