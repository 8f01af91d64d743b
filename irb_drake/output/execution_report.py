"""What an execution reports: execution.yaml, a CSV log per motion and a plot
of q, q_dot, tau and power of each joint, the motions on shared axes."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

from irb_drake.execution.comparison import limits_record  # noqa: E402
from irb_drake.execution.diagram import Execution  # noqa: E402
from irb_drake.execution.motions import EXECUTED_POWER  # noqa: E402
from irb_drake.execution.settings import ExecutionData  # noqa: E402
from irb_drake.formats.result_file import versions  # noqa: E402
from irb_drake.output.files import ResultFolder, table_text  # noqa: E402
from irb_drake.output.plan_report import label_joint_grid  # noqa: E402
from irb_drake.planning.problem.task import Task  # noqa: E402


def plot_executions(executions: list[Execution], filename: Path) -> None:
    n = executions[0].q.shape[1]
    rows = (("q [rad]", lambda e: e.q), ("q_dot [rad/s]", lambda e: e.q_dot),
            ("tau [N m]", lambda e: e.torque), ("power [W]", lambda e: e.torque * e.q_dot))
    fig, axes = plt.subplots(len(rows), n, figsize=(13, 10), sharex=True)
    for r, (_, get) in enumerate(rows):
        for j in range(n):
            for k, e in enumerate(executions):
                axes[r, j].plot(e.t, get(e)[:, j], color=f"C{k}", lw=1, label=e.name)
    label_joint_grid(axes, [row[0] for row in rows])
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("executed motions")
    fig.tight_layout()
    fig.savefig(filename, dpi=100)
    plt.close(fig)


def execution_dict(task: Task, settings: ExecutionData, executions: list[Execution],
                   plan_breaks: dict | None = None) -> dict:
    """The content of execution.yaml; each motion's executed lap time is
    reported against the task's lap window, flagged when outside it; a plan
    executed though it breaks physical limits (``plan_breaks``: limit ->
    Check, simulate --allow-infeasible) says which and by how much."""
    c = settings.controller
    out = {"plant": {"mass_scale": settings.plant.mass_scale,
                     "friction_scale": settings.plant.friction_scale},
           "time_keeping_gain": c.time_keeping_gain,
           "lap_time_s": task.lap_window.record(),
           "power_model": EXECUTED_POWER.name,
           "plan_breaks": limits_record(plan_breaks or {}),
           "motions": {}, "versions": versions()}
    for e in executions:
        per_lap = [float(x) for x in e.energy_per_lap]
        laps = [float(x) for x in e.lap_times]
        out["motions"][e.name] = {
            "planned_energy_J": float(e.planned_energy),
            "planned_lap_time_s": float(e.planned_lap_time),
            "executed_energy_per_lap_J": per_lap,
            "executed_energy_per_second_W": e.energy_per_second,
            "executed_energy_per_joint_J": [[float(x) for x in lap]
                                            for lap in e.energy_per_lap_per_joint],
            "energy_shift_percent": float(100 * (e.mean_energy_per_lap / e.planned_energy - 1)),
            "laps_completed": len(per_lap),
            "lap_end_times_s": [float(x) for x in e.lap_ends],
            "executed_lap_times_s": laps,
            "lap_time_shift_percent": float(100 * (e.mean_lap_time / e.planned_lap_time - 1)),
            "within_lap_window": e.within(task.lap_window,
                                          settings.simulation.lap_window_tolerance_s),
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


def write_execution(task: Task, settings: ExecutionData, executions: list[Execution],
                    folder: ResultFolder, html: str | None = None,
                    plan_breaks: dict | None = None) -> Path:
    """execution.yaml, logs and plot into ``folder``/execution: one set,
    replacing the earlier one whole (files.py; animation.html only when
    given, an earlier one stays)."""
    with folder.replacing():
        out = folder.sub("execution")
        out.write_text("execution.yaml", yaml.safe_dump(
            execution_dict(task, settings, executions, plan_breaks), sort_keys=False))
        for e in executions:
            out.write_text(f"log_{e.name}.csv", table_text(*log_table(e)))
        out.write_with("execution.png", lambda path: plot_executions(executions, path))
        if html is not None:
            out.write_text("animation.html", html)
    return out.path
