"""cycle.yaml: what ``irb-drake cycle`` planned (docs/user_guide.md, *Work
cycles*), in the files' units (degrees, metres, seconds, joules), and its
reading back (:func:`read_cycle`) for the commands that take a cycle's
folder (simulate, compare, export-rapid).

Each segment is whole in the file: a move's B-spline control points, a
bead's direction, lap time and profile coefficients; with the cycle file it
names, the segments are the motion (planning/studies/cycle.py, cycle_motion).
"""

import dataclasses

import math
from pathlib import Path

import numpy as np
import yaml

from irb_drake.formats.cycle_file import load_cycle
from irb_drake.planning.problem.cycle import Cycle
from irb_drake.planning.problem.placement import (
    Placement,
    placement_from_record,
    placement_record,
)
from irb_drake.planning.studies.air_moves import CONTROL_POINTS
from irb_drake.planning.studies.cycle import (
    BeadProfile,
    CyclePlan,
    Direction,
    Segment,
    SegmentKind,
    energy_of,
    time_of,
)
from irb_drake.planning.studies.cycle_baseline import CycleBaseline, savings
from irb_drake.robot.typed_yaml import ConfigError, file_digest

CYCLE_RESULT_FILE = "cycle.yaml"


def cycle_dict(cycle: Cycle, plan: CyclePlan, baselines: dict[str, CycleBaseline]) -> dict:
    """The plan of ``cycle`` and its ``baselines`` as cycle.yaml holds them."""
    best = plan.chosen
    beads = [s.profile for s in plan.segments if s.kind is SegmentKind.BEAD]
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
        "ramp_s": cycle.ramp,
        "delivered": plan.delivered or "planned",
        "beads": {b.name: {"direction": b.direction.value, "lap_time_s": b.lap_time,
                           "periodic_lap_energy_J": b.energy} for b in beads},
        "beads_energy_J": energy_of(s for s in plan.segments if s.kind is SegmentKind.BEAD),
        "moves_energy_J": energy_of(moves),
        "segments": [_segment_record(s) for s in plan.segments],
        "user_order": {"order": [b.name for b in cycle.beads], "energy_J": plan.user_energy,
                       "cycle_time_s": time_of(plan.user_segments)},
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
    if segment.profile is not None:
        p = segment.profile
        record |= {"direction": p.direction.value, "lap_time_s": p.lap_time,
                   "coefficients": [float(a) for a in p.coefficients]}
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


#: the name of the planned cycle among the runs a cycle's folder holds
PLANNED = "planned_cycle"


@dataclasses.dataclass(frozen=True)
class CycleRun:
    """A cycle the folder holds, planned or a programmer's (SI units)."""
    name: str
    placement: Placement
    segments: tuple              # Segment, in the order run

    @property
    def energy(self) -> float:
        """The planned true energy [J]."""
        return energy_of(self.segments)

    @property
    def cycle_time(self) -> float:
        return time_of(self.segments)


@dataclasses.dataclass(frozen=True)
class CycleRecord:
    """A cycle's folder read back: the cycle file it is the plan of, the plan
    and the baselines the arm can make (those it cannot: name -> what they
    break)."""
    cycle: Cycle
    plan: CycleRun
    baselines: tuple             # CycleRun
    infeasible: dict

    @property
    def runs(self) -> tuple:
        """The plan, then each baseline the arm can make."""
        return (self.plan, *self.baselines)


def is_cycle_folder(result_dir: Path) -> bool:
    """Whether ``result_dir`` holds a cycle's plan (cycle.yaml)."""
    return (Path(result_dir) / CYCLE_RESULT_FILE).is_file()


def read_cycle(result_dir: Path) -> CycleRecord:
    """The cycle plan in ``result_dir`` and its baselines.

    Raises:
        ConfigError: no cycle.yaml there, one that is not whole or not of
            finite numbers, or one whose cycle file is gone or has changed
            since it was planned (one line naming the file and the field).
    """
    path = Path(result_dir) / CYCLE_RESULT_FILE
    if not path.is_file():
        raise ConfigError(f"{result_dir}: no {CYCLE_RESULT_FILE} (plan the cycle first: "
                          f"irb-drake cycle --out {result_dir})")
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as e:
        raise ConfigError(f"{path}: not YAML ({str(e).splitlines()[0]})") from None
    field = "cycle_file"
    try:
        source = raw[field]
        cycle = load_cycle(source)
        field = "inputs.cycle_file.sha256"
        if raw["inputs"]["cycle_file"]["sha256"] != file_digest(cycle.source):
            raise ConfigError(f"{path}: {field}: {source} has changed since this cycle was "
                              f"planned: plan it again")
        field = "placement"
        placement = placement_from_record(raw["placement"])
        field = "segments"
        plan = CycleRun(PLANNED, placement, _segments(cycle, raw["segments"]))
        runs, infeasible = [], {}
        for name, b in raw["baselines"].items():
            field = f"baselines.{name}"
            if b["feasible"]:
                runs.append(CycleRun(name, placement_from_record(b["placement"]),
                                     _segments(cycle, b["segments"])))
            else:
                infeasible[name] = tuple(b["breaks"])
    except ConfigError as e:
        raise ConfigError(str(e) if str(e).startswith(str(path)) else f"{path}: {e}") from None
    except ValueError as e:            # a value _segments or the enums refuse
        raise ConfigError(f"{path}: {field}: {e}") from None
    except (KeyError, TypeError, AttributeError, IndexError) as e:
        raise ConfigError(f"{path}: {field}: not as irb-drake cycle writes it "
                          f"({type(e).__name__}: {e})") from None
    return CycleRecord(cycle, plan, tuple(runs), infeasible)


def _segments(cycle: Cycle, records: list) -> tuple:
    """The segments of records as cycle.yaml holds them (ValueError where one is not whole)."""
    out = []
    n = len(cycle.home)
    for i, r in enumerate(records):
        kind = SegmentKind(r["kind"])
        duration, energy = float(r["duration_s"]), float(r["energy_J"])
        if not (math.isfinite(duration) and duration >= 0 and math.isfinite(energy)):
            raise ValueError(f"segment {i}: duration_s and energy_J must be finite, "
                             f"duration_s >= 0")
        points = profile = None
        if "control_points_deg" in r:
            points = np.radians(np.asarray(r["control_points_deg"], float))
            if points.shape != (n, CONTROL_POINTS) or not np.all(np.isfinite(points)):
                raise ValueError(f"segment {i}: control_points_deg must be {n} rows of "
                                 f"{CONTROL_POINTS} finite angles")
            if duration <= 0:
                raise ValueError(f"segment {i}: a move must take a positive duration_s")
        if kind is SegmentKind.BEAD:
            task = cycle.bead(r["name"]).task
            a = np.asarray(r["coefficients"], float)
            if a.shape != (task.profile.order,) or not np.all(np.isfinite(a)):
                raise ValueError(f"segment {i}: coefficients must be {task.profile.order} "
                                 f"finite numbers")
            # (Its periodic lap's energy is not read back: the segment's energy
            # is the bead's from rest to rest, what every reader uses.)
            profile = BeadProfile(r["name"], Direction(r["direction"]), math.nan,
                                  float(r["lap_time_s"]), (), a)
        out.append(Segment(kind, str(r["name"]), duration, energy, points, profile))
    return tuple(out)
