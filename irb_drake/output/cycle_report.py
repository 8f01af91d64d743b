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
from irb_drake.planning.problem.cycle import Cycle  # noqa: E402
from irb_drake.planning.studies.cycle import (  # noqa: E402
    CycleMotion,
    CyclePlan,
    SegmentKind,
    cycle_motion,
)

WATERFALL = "waterfall.png"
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
        if html:
            from irb_drake.output.animation import FRAME_RATE, cycle_animation_html
            placement = plan.chosen.placement
            motion = cycle_motion(cycle, placement, plan.segments, 1.0 / FRAME_RATE)
            folder.write_text(ANIMATION, cycle_animation_html(cycle, motion.t, motion.q,
                                                              placement))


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
