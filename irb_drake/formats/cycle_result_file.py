"""cycle.yaml: what ``irb-drake cycle`` planned (docs/user_guide.md, *Work
cycles*), in the files' units (degrees, metres, seconds, joules)."""

import math
from pathlib import Path

import numpy as np
import yaml

from irb_drake.planning.problem.cycle import Cycle
from irb_drake.planning.problem.placement import placement_record
from irb_drake.planning.studies.cycle import CyclePlan, Segment, SegmentKind
from irb_drake.planning.studies.cycle_baseline import CycleBaseline, savings
from irb_drake.robot.typed_yaml import file_digest

CYCLE_RESULT_FILE = "cycle.yaml"


def cycle_dict(cycle: Cycle, plan: CyclePlan, baselines: dict[str, CycleBaseline]) -> dict:
    """The plan of ``cycle`` and its ``baselines`` as cycle.yaml holds them."""
    best = plan.chosen
    task = cycle.beads[0].task
    moves = [s for s in plan.segments if s.kind is not SegmentKind.BEAD]
    return {
        "cycle_file": cycle.source,
        "inputs": {"cycle_file": {"file": cycle.source, "sha256": file_digest(cycle.source)}},
        "model": task.arm.name,
        "assumed": list(task.robot.assumed),
        "feasible": True,
        "energy_J": plan.energy,
        "cycle_time_s": plan.cycle_time,
        "cycle_time_window_s": cycle.window.record(),
        "order": list(plan.order),
        "placement": placement_record(best.placement),
        "beads": {b.name: {"direction": b.direction.value, "lap_time_s": b.lap_time,
                           "energy_J": b.energy, "coefficients": [float(a) for a in
                                                                  b.coefficients]}
                  for b in best.beads},
        "beads_energy_J": float(sum(b.energy for b in best.beads)),
        "moves_energy_J": float(sum(s.energy for s in moves)),
        "segments": [_segment_record(s) for s in plan.segments],
        "user_order": {"order": [b.name for b in cycle.beads], "energy_J": plan.user_energy,
                       "cycle_time_s": float(sum(s.duration for s in plan.user_segments))},
        "baselines": {name: _baseline_record(b) for name, b in baselines.items()},
        "savings": savings(plan, baselines),
        "planning_time_s": plan.wall_time,
    }


def _segment_record(segment: Segment) -> dict:
    """A segment as cycle.yaml holds it; a move with its path's cubic
    B-spline control points on the clamped uniform basis over s in [0, 1]
    (one row per joint [deg]; air_moves.AirPath.of) and q(t) = r(t / T)."""
    record = {"kind": segment.kind.value, "name": segment.name,
              "duration_s": segment.duration, "energy_J": segment.energy}
    if segment.points is not None:
        record["control_points_deg"] = np.degrees(segment.points).round(6).tolist()
    return record


def _baseline_record(baseline: CycleBaseline) -> dict:
    """A baseline as cycle.yaml holds it (no energy where the arm cannot make it)."""
    record = {"feasible": baseline.feasible}
    if baseline.feasible:
        record |= {"energy_J": baseline.energy, "cycle_time_s": baseline.cycle_time,
                   "placement": placement_record(baseline.placement),
                   "segments": [_segment_record(s) for s in baseline.segments]}
    else:
        record["breaks"] = list(baseline.breaks)
    return record


def cycle_text(cycle: Cycle, plan: CyclePlan, baselines: dict[str, CycleBaseline]) -> str:
    """The text of cycle.yaml (every number finite: a plan that is not is no plan)."""
    record = cycle_dict(cycle, plan, baselines)
    if not all(math.isfinite(s["energy_J"]) for s in record["segments"]):
        raise ValueError("a cycle plan with a segment of no finite energy")
    return yaml.safe_dump(record, sort_keys=False)


def recorded_cycle_file(result_dir: Path) -> str | None:
    """The cycle file cycle.yaml in ``result_dir`` says it is a plan of, or
    None (no cycle.yaml, or one that does not say)."""
    path = Path(result_dir) / CYCLE_RESULT_FILE
    if not path.is_file():
        return None
    try:
        return yaml.safe_load(path.read_text()).get("cycle_file")
    except (yaml.YAMLError, AttributeError):
        return None
