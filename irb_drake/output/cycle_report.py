"""What a work cycle's plan reports: cycle.yaml (formats/cycle_result_file.py)
and the waterfall of its energy by segment, written as one set."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from irb_drake.formats.cycle_result_file import CYCLE_RESULT_FILE, cycle_text  # noqa: E402
from irb_drake.output.files import ResultFolder  # noqa: E402
from irb_drake.output.plan_report import BOX_EDGES  # noqa: E402
from irb_drake.planning.problem.cycle import Cycle  # noqa: E402
from irb_drake.robot.kinematics import dh_frames  # noqa: E402
from irb_drake.planning.studies.cycle import (  # noqa: E402
    CycleMotion,
    CyclePlan,
    SegmentKind,
    cycle_motion,
)

WATERFALL = "waterfall.png"
VIEW = "cycle_view.png"
ANIMATION = "animation.html"
CYCLE_MODULE = "cycle.mod"
CYCLE_JOINT_TABLE = "cycle_joint_table.csv"
SEGMENT_COLOURS = {SegmentKind.AIR: "tab:blue", SegmentKind.APPROACH: "tab:cyan",
            SegmentKind.BEAD: "tab:red", SegmentKind.RETRACT: "tab:olive",
            SegmentKind.WAIT: "tab:gray"}


def write_cycle(cycle: Cycle, plan: CyclePlan, baselines: dict, folder: ResultFolder,
                html: bool = False) -> None:
    """cycle.yaml (the plan and its ``baselines``), the waterfall and, with
    ``html``, the Meshcat recording of the planned cycle into ``folder``,
    replacing its earlier set whole."""
    with folder.replacing():
        folder.write_text(CYCLE_RESULT_FILE, cycle_text(cycle, plan, baselines))
        folder.write_with(WATERFALL, lambda path: _waterfall(cycle, plan, path))
        folder.write_with(VIEW, lambda path: _view(cycle, plan, path))
        if html:
            from irb_drake.output.animation import FRAME_RATE, cycle_animation_html
            placement = plan.chosen.placement
            motion = cycle_motion(cycle, placement, plan.segments, 1.0 / FRAME_RATE)
            folder.write_text(ANIMATION, cycle_animation_html(cycle, motion.t, motion.q,
                                                              placement))


# Time between the points of the TCP's trace in the view [s].
VIEW_STEP = 0.02


def _view(cycle: Cycle, plan: CyclePlan, filename: Path) -> None:
    """The cycle in 3-D: the part's plate and the cell's boxes at the plan's
    placement, each bead's path, the TCP's trace through every move coloured
    by its kind, the arm at home."""
    placement = plan.chosen.placement
    task = cycle.beads[0].task
    motion = cycle_motion(cycle, placement, plan.segments, VIEW_STEP)
    tcp = task.arm.path(task, np.zeros(1)).tcp_position(motion.q)
    fig = plt.figure(figsize=(8, 7))
    ax = fig.add_subplot(projection="3d")
    boxes = task.arm.drawn_boxes(task, placement, motion.q[0])
    for k, corners in enumerate(boxes):
        for i, j in BOX_EDGES:
            ax.plot(*corners[[i, j]].T, color="grey", lw=0.7,
                    label=task.arm.boxes_label if k == 0 and (i, j) == BOX_EDGES[0] else None)
    for k, s in enumerate(plan.segments):
        inside = motion.segment == k
        if s.kind in (SegmentKind.BEAD, SegmentKind.WAIT) or not inside.any():
            continue
        # The trace from the segment's first sample to the next segment's first.
        last = min(np.flatnonzero(inside)[-1] + 2, len(tcp))
        trace = tcp[np.flatnonzero(inside)[0]:last]
        ax.plot(*trace.T, color=SEGMENT_COLOURS[s.kind], lw=1.2)
    theta = np.linspace(0.0, 2 * np.pi, 241)
    for b in cycle.beads:
        ax.plot(*b.task.path.tcp(theta, placement).p.T, color=SEGMENT_COLOURS[SegmentKind.BEAD],
                lw=2)
    arm = np.array([X[:3, 3] for X in dh_frames(task.robot, motion.q[0])] + [tcp[0]])
    ax.plot(*arm.T, "-o", color="tab:orange", lw=3, label="arm and tool at home")
    for kind in (SegmentKind.AIR, SegmentKind.APPROACH, SegmentKind.RETRACT, SegmentKind.BEAD):
        ax.plot([], [], color=SEGMENT_COLOURS[kind], label=kind.value)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    points = np.vstack([tcp, arm, *boxes])
    centre, half = points.mean(axis=0), 0.55 * np.max(np.ptp(points, axis=0))
    for axis, c in zip("xyz", centre):
        getattr(ax, f"set_{axis}lim")(c - half, c + half)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=25, azim=-125)   # facing the demo part, the robot behind it
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(f"{cycle.name}: order {', '.join(plan.order)}, {plan.energy:.1f} J in "
                 f"{plan.cycle_time:.1f} s", fontsize=10)
    fig.tight_layout()
    fig.savefig(filename, dpi=110)
    plt.close(fig)


def cycle_joint_table(motion: CycleMotion) -> tuple[list[str], np.ndarray]:
    """Header and rows of the planned cycle's joint table: t [s], each
    joint's angle [deg] and [rad] and speed [rad/s], the segment's index."""
    n = motion.q.shape[1]
    header = (["t_s"] + [f"q{j + 1}_deg" for j in range(n)] + [f"q{j + 1}_rad" for j in range(n)]
              + [f"q_dot{j + 1}_rad_s" for j in range(n)] + ["segment"])
    return header, np.hstack([motion.t[:, None], np.degrees(motion.q), motion.q, motion.q_dot,
                              motion.segment[:, None]])


def _waterfall(cycle: Cycle, plan: CyclePlan, filename: Path) -> None:
    """The cycle's energy segment by segment, in the order run: each bar
    starts where the ones before it end; the total at the right."""
    segments = plan.segments
    energy = np.array([s.energy for s in segments])
    below = np.concatenate([[0.0], np.cumsum(energy)[:-1]])
    fig, ax = plt.subplots(figsize=(max(7.0, 0.55 * len(segments) + 2), 4.5))
    x = np.arange(len(segments))
    ax.bar(x, energy, bottom=below, color=[SEGMENT_COLOURS[s.kind] for s in segments])
    ax.bar([len(segments)], [plan.energy], color="tab:gray")
    ax.set_xticks(list(x) + [len(segments)])
    ax.set_xticklabels([s.name for s in segments] + ["cycle"], rotation=60, ha="right",
                       fontsize=8)
    ax.set_ylabel("energy [J]")
    for kind, colour in SEGMENT_COLOURS.items():
        ax.bar([0], [0], color=colour, label=kind.value)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(f"{cycle.name}: {plan.energy:.1f} J in {plan.cycle_time:.1f} s "
                 f"(order {', '.join(plan.order)})", fontsize=10)
    fig.tight_layout()
    fig.savefig(filename, dpi=110)
    plt.close(fig)
