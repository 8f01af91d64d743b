"""What a cycle's execution reports (docs/user_guide.md, *Work cycles*):
for simulate, execution/execution.yaml with each executed cycle's segments,
a CSV log per cycle, and tracking.png (the TCP's distance from the planned
TCP over the cycle, the segments shaded); for compare, comparison.yaml and
comparison.png (the planned cycle's saving against the programmer's,
executed)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

from irb_drake.execution.cycle_run import CycleExecution  # noqa: E402
from irb_drake.execution.motions import EXECUTED_POWER  # noqa: E402
from irb_drake.execution.settings import ExecutionData  # noqa: E402
from irb_drake.formats.result_file import versions  # noqa: E402
from irb_drake.output.cycle_report import SEGMENT_COLOURS  # noqa: E402
from irb_drake.output.files import ResultFolder, table_text  # noqa: E402
from irb_drake.planning.problem.cycle import Cycle  # noqa: E402
from irb_drake.planning.studies.cycle import SegmentKind  # noqa: E402

TRACKING = "tracking.png"


def cycle_execution_dict(cycle: Cycle, settings: ExecutionData,
                         executions: list[CycleExecution], plan_breaks: tuple = ()) -> dict:
    """The content of a cycle's execution.yaml (files' units: mm, deg, J, s);
    a planned cycle executed though it breaks a limit (``plan_breaks``,
    simulate --allow-infeasible) says what."""
    out = {"cycle_file": cycle.source, "plan_breaks": list(plan_breaks),
           "plant": {"mass_scale": settings.plant.mass_scale,
                     "friction_scale": settings.plant.friction_scale},
           "power_model": EXECUTED_POWER.name,
           "assumed": list(cycle.beads[0].task.robot.assumed),
           "cycles": {}, "versions": versions()}
    for e in executions:
        out["cycles"][e.name] = {
            "planned_energy_J": e.planned_energy,
            "energy_J": e.energy,
            "energy_shift_percent": 100 * (e.energy / e.planned_energy - 1),
            "cycle_time_s": e.cycle_time,
            "max_tcp_error_mm": e.max_tcp_error * 1e3,
            "torque_bound_exceeded": e.torque_bound_exceeded,
            "torque_excess_Nm": [float(x) for x in e.torque_excess],
            "wall_time_s": e.wall_time,
            "segments": [{"kind": s.kind.value, "name": s.name, "start_s": s.start,
                          "end_s": s.end, "planned_energy_J": s.planned_energy,
                          "energy_J": s.energy, "rms_tcp_error_mm": s.rms_tcp_error * 1e3,
                          "max_tcp_error_mm": s.max_tcp_error * 1e3,
                          "max_joint_error_deg": float(np.degrees(s.max_joint_error))}
                         for s in e.segments]}
    return out


def segment_table(e: CycleExecution) -> str:
    """The executed segments of ``e``, a line each."""
    lines = [f"{e.name}: {e.energy:.3f} J executed, {e.planned_energy:.3f} J planned, in "
             f"{e.cycle_time:.2f} s; torque bounds "
             + ("EXCEEDED by " + ", ".join(f"{x:.1f}" for x in e.torque_excess) + " N m"
                if e.torque_bound_exceeded else "kept"),
             f"  {'segment':9s} {'':28s} {'planned J':>10s} {'executed J':>11s} "
             f"{'RMS mm':>7s} {'max mm':>7s} {'max deg':>8s}"]
    for s in e.segments:
        lines.append(f"  {s.kind.value:9s} {s.name:28s} {s.planned_energy:10.3f} "
                     f"{s.energy:11.3f} {s.rms_tcp_error * 1e3:7.3f} "
                     f"{s.max_tcp_error * 1e3:7.3f} {np.degrees(s.max_joint_error):8.4f}")
    return "\n".join(lines)


def log_table(e: CycleExecution) -> tuple[list[str], np.ndarray]:
    """Header and rows of a cycle's CSV log (SI)."""
    n = e.q.shape[1]
    header = (["t_s"] + [f"q{j + 1}_rad" for j in range(n)]
              + [f"q_ref{j + 1}_rad" for j in range(n)] + [f"tau{j + 1}_Nm" for j in range(n)]
              + ["tcp_error_m"])
    return header, np.hstack([e.t[:, None], e.q, e.q_ref, e.torque, e.tcp_error[:, None]])


def plot_tracking(executions: list[CycleExecution], filename: Path) -> None:
    """Each cycle's TCP error over its time, its segments shaded by kind."""
    fig, axes = plt.subplots(len(executions), 1, figsize=(11, 2.6 * len(executions) + 0.6),
                             squeeze=False)
    for ax, e in zip(axes[:, 0], executions):
        for s in e.segments:
            ax.axvspan(s.start, s.end, color=SEGMENT_COLOURS[s.kind], alpha=0.15, lw=0)
        ax.plot(e.t, e.tcp_error * 1e3, color="k", lw=0.8)
        ax.set_ylabel("TCP error [mm]")
        ax.set_title(f"{e.name}: {e.energy:.1f} J executed ({e.planned_energy:.1f} J planned)",
                     fontsize=10)
    axes[-1, 0].set_xlabel("t [s]")
    handles = [plt.Rectangle((0, 0), 1, 1, color=c, alpha=0.3) for c in SEGMENT_COLOURS.values()]
    axes[0, 0].legend(handles, [k.value for k in SEGMENT_COLOURS], fontsize=8, ncol=5,
                      loc="upper right")
    fig.tight_layout()
    fig.savefig(filename, dpi=100)
    plt.close(fig)


def write_cycle_execution(cycle: Cycle, settings: ExecutionData,
                          executions: list[CycleExecution], folder: ResultFolder,
                          html: str | None = None, plan_breaks: tuple = ()) -> Path:
    """execution.yaml, the logs and tracking.png into ``folder``/execution:
    one set, replacing the earlier one whole (files.py)."""
    with folder.replacing():
        out = folder.sub("execution")
        out.write_text("execution.yaml", yaml.safe_dump(
            cycle_execution_dict(cycle, settings, executions, plan_breaks), sort_keys=False))
        for e in executions:
            out.write_text(f"log_{e.name}.csv", table_text(*log_table(e)))
        out.write_with(TRACKING, lambda path: plot_tracking(executions, path))
        if html is not None:
            out.write_text("animation.html", html)
    return out.path


def _kind_energy(e: CycleExecution, beads: bool) -> float:
    """The executed energy of ``e``'s beads (or of everything else) [J]."""
    return float(sum(s.energy for s in e.segments if (s.kind is SegmentKind.BEAD) == beads))


def cycle_comparison(cycle: Cycle, executions: list[CycleExecution], infeasible: dict) -> dict:
    """comparison.yaml of a cycle's folder: each executed cycle's energy
    (planned and executed, the beads' and the moves' part), and the planned
    cycle's saving against each programmer's cycle, executed and planned.
    A programmer's cycle the arm cannot make (``infeasible``: name -> what
    it breaks) gives none; one whose execution exceeds a torque bound (the
    controller's feedback on top of a move at its bounds) is flagged."""
    plan, *others = executions
    motions = {e.name: {"planned_energy_J": e.planned_energy, "executed_energy_J": e.energy,
                        "executed_beads_J": _kind_energy(e, True),
                        "executed_moves_J": _kind_energy(e, False),
                        "cycle_time_s": e.cycle_time,
                        "executed_within_torque_bounds": not e.torque_bound_exceeded}
               for e in executions}
    savings = {b.name: {"executed_J": b.energy - plan.energy,
                        "executed_percent": 100 * (1 - plan.energy / b.energy),
                        "planned_J": b.planned_energy - plan.planned_energy,
                        "planned_percent": 100 * (1 - plan.planned_energy / b.planned_energy),
                        "beads_J": _kind_energy(b, True) - _kind_energy(plan, True),
                        "moves_J": _kind_energy(b, False) - _kind_energy(plan, False),
                        "baseline_within_torque_bounds": not b.torque_bound_exceeded}
               for b in others}
    return {"cycle_file": cycle.source, "power_model": EXECUTED_POWER.name,
            "assumed": list(cycle.beads[0].task.robot.assumed), "motions": motions,
            "savings": savings, "not_compared": {n: list(w) for n, w in infeasible.items()},
            "versions": versions()}


def cycle_comparison_table(table: dict) -> str:
    """The comparison in lines: each cycle, then each saving."""
    lines = [f"{'cycle':28s} {'planned J':>10s} {'executed J':>11s} {'beads J':>8s} "
             f"{'moves J':>8s} {'cycle s':>8s}  torque bounds"]
    for name, m in table["motions"].items():
        lines.append(f"{name:28s} {m['planned_energy_J']:10.3f} {m['executed_energy_J']:11.3f} "
                     f"{m['executed_beads_J']:8.3f} {m['executed_moves_J']:8.3f} "
                     f"{m['cycle_time_s']:8.2f}  "
                     + ("kept" if m["executed_within_torque_bounds"] else "EXCEEDED (executed)"))
    for name, s in table["savings"].items():
        flag = "" if s["baseline_within_torque_bounds"] else \
            " (that cycle's execution exceeds a torque bound)"
        lines.append(f"against {name}: {s['executed_percent']:.1f} % saved executed "
                     f"({s['executed_J']:.1f} J: beads {s['beads_J']:.1f}, moves "
                     f"{s['moves_J']:.1f}), {s['planned_percent']:.1f} % planned{flag}")
    for name, why in table["not_compared"].items():
        lines.append(f"{name}: no saving, not a cycle the arm can make ({'; '.join(why)})")
    if table["assumed"]:
        lines.append(f"energies include assumed model data: {', '.join(table['assumed'])}")
    return "\n".join(lines)


def plot_cycle_comparison(table: dict, filename: Path) -> None:
    """Executed energy of each cycle, its beads and its moves stacked."""
    names = list(table["motions"])
    beads = [table["motions"][n]["executed_beads_J"] for n in names]
    moves = [table["motions"][n]["executed_moves_J"] for n in names]
    fig, ax = plt.subplots(figsize=(7, 4.2))
    x = np.arange(len(names))
    ax.bar(x, beads, color=SEGMENT_COLOURS[SegmentKind.BEAD], label="beads")
    ax.bar(x, moves, bottom=beads, color=SEGMENT_COLOURS[SegmentKind.AIR], label="moves")
    ax.set_xticks(x, [n.replace("_", "\n") for n in names], fontsize=8)
    ax.set_ylabel("executed energy per cycle [J]")
    ax.legend()
    fig.tight_layout()
    fig.savefig(filename, dpi=100)
    plt.close(fig)
