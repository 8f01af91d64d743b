"""The cycle file: a work cycle's schema, checks, units, and its reading into a
:class:`~irb_drake.planning.problem.cycle.Cycle` (SI) (docs/user_guide.md,
*Work cycles*).

A cycle file gives the cycle's own fields (name, home pose, approach and
retract distances, the cycle's time window), a ``task`` section -- any task
file field but a task's own name, description, path and lap window: the
model, tool, cell, limits, solver and the part's placement, shared by every
bead -- and its ``beads``, each a name, a path of any kind a task file knows
and its lap window, and where it lies on the part (``offset_mm`` in the
part's plane, ``turn_deg`` about its normal). Each bead is read as the task
file the ``task`` section and its own fields make (formats/task_file.py).
"""

import dataclasses
import math
from pathlib import Path
from typing import List

import numpy as np
import yaml

from irb_drake.formats.task_file import TASK_NAME, LapTimeData, task_from
from irb_drake.planning.problem.cycle import Bead, Cycle, on_one_part
from irb_drake.planning.problem.paths import OnPart
from irb_drake.planning.problem.task import LapWindow, TaskError
from irb_drake.robot.typed_yaml import (
    Checker,
    ConfigError,
    Range,
    check_declared,
    declared,
    load_typed,
    read_mapping,
    read_text,
)
from irb_drake.robot.units import MM

CYCLES_DIR = Path(__file__).resolve().parents[1] / "planning" / "cycles"
DEFAULT_CYCLE = "demo_part"
# The most beads a cycle may have: their order is searched exhaustively up to
# 6 (6! 2^6 = 46 080 orders and directions) and by a heuristic beyond.
MAX_BEADS = 12
#: a bead's own fields; the rest of its task is the cycle's ``task`` section
BEAD_FIELDS = ("name", "path", "lap_time_s", "offset_mm", "turn_deg")
#: the task fields a ``task`` section may not give (each bead's, or the cycle's)
OWN_FIELDS = ("name", "description", "path", "lap_time_s")
# A bead farther than this from the part's origin is a millimetre typed for
# a metre, not a part an IRB 1600 holds or reaches.
MAX_OFFSET_MM = 2000.0


class CycleError(TaskError):
    """A cycle file is wrong; one line naming the file and the field."""


@dataclasses.dataclass
class CycleData:
    """A cycle file's own fields (the ``task`` and ``beads`` sections apart)."""
    REQUIRED = ("name", "home_deg", "cycle_time_s")
    name: str = ""
    description: str = ""
    home_deg: List[float] = dataclasses.field(default_factory=list)
    approach_mm: float = declared(50.0, Range(0.0, 500.0))
    retract_mm: float = declared(50.0, Range(0.0, 500.0))
    # Each bead starts and ends at rest: its speed ramps up over its first
    # ramp_s and down over its last (planning/studies/bead_laps.py).
    ramp_s: float = declared(0.5, Range(0.05, 5.0))
    cycle_time_s: LapTimeData = dataclasses.field(default_factory=LapTimeData)


@dataclasses.dataclass
class BeadData:
    """A bead's own fields but its path and lap window (which its task file
    holds): where it lies on the part."""
    REQUIRED = ("name",)
    name: str = ""
    offset_mm: List[float] = declared([0.0, 0.0])     # within MAX_OFFSET_MM: _placed
    turn_deg: float = declared(0.0, Range(-360.0, 360.0))


def cycle_file(name_or_file: str) -> Path:
    """The shipped cycle called ``name_or_file``, or that path."""
    shipped = CYCLES_DIR / f"{name_or_file}.yaml"
    return shipped if shipped.is_file() else Path(name_or_file)


def shipped_cycles() -> list[str]:
    return sorted(p.stem for p in CYCLES_DIR.glob("*.yaml"))


def load_cycle(name_or_file: str = DEFAULT_CYCLE) -> Cycle:
    """Reads and validates a cycle (a shipped name or a YAML path).

    Raises:
        CycleError: one line naming the file and the field.
    """
    path = cycle_file(name_or_file)
    if not path.is_file():
        raise CycleError(f"{name_or_file}: no such cycle file, and not a shipped cycle "
                         f"({', '.join(shipped_cycles())})")
    try:
        raw = read_mapping(path, read_text(path))
        shared = raw.pop("task", {})
        beads = raw.pop("beads", None)
        data = load_typed(CycleData, path, defaults=CycleData(),
                          text=yaml.safe_dump(raw, sort_keys=False))
    except ConfigError as e:
        raise CycleError(str(e)) from None
    check = Checker(path, CycleError)
    check_declared(data, check)
    _validate(data, shared, beads, check)
    made = on_one_part(tuple(_bead(path, data.name, i, _placed(path, i, b), b, shared)
                             for i, b in enumerate(beads)))
    task = made[0].task
    check.vector("home_deg", data.home_deg, task.joints)
    lower, upper = task.arm.joint_range(task.robot)
    home = np.radians(np.asarray(data.home_deg, float))
    for j in range(task.joints):
        if not lower[j] <= home[j] <= upper[j]:
            check.fail(f"home_deg[{j}]", f"{data.home_deg[j]:g} is outside joint {j + 1}'s "
                       f"range [{math.degrees(lower[j]):g}, {math.degrees(upper[j]):g}] deg")
    for i, bead in enumerate(made):
        if data.ramp_s > bead.task.lap_window.min:
            check.fail("ramp_s", f"{data.ramp_s:g} s is longer than the shortest lap of "
                       f"beads[{i}] ({bead.name}, {bead.task.lap_window.min:g} s)")
    window = data.cycle_time_s
    return Cycle(name=data.name, description=data.description, source=str(path), beads=made,
                 home=home, approach=data.approach_mm * MM, retract=data.retract_mm * MM,
                 ramp=data.ramp_s,
                 window=LapWindow(window.min_s, window.max_s))


def _validate(data: CycleData, shared, beads, check: Checker) -> None:
    """What the typed load does not check: the name, the window, the task
    section's and each bead's fields."""
    if not TASK_NAME.fullmatch(data.name):
        check.fail("name", f"must be a plain identifier (letters, digits, _; it names the "
                   f"results folder), got {data.name!r}")
    # (cycle_time_s.min_s > 0 is declared on the field and checked with it.)
    check.ordered("cycle_time_s.min_s", data.cycle_time_s.min_s, "cycle_time_s.max_s",
                  data.cycle_time_s.max_s)
    if not isinstance(shared, dict):
        check.fail("task", "must be a mapping of task-file fields")
    for key in OWN_FIELDS:
        if key in shared:
            check.fail(f"task.{key}", "a bead's own field or the cycle's: give it there")
    if not isinstance(beads, list) or not beads:
        check.fail("beads", "must list at least one bead")
    if len(beads) > MAX_BEADS:
        check.fail("beads", f"at most {MAX_BEADS} beads, got {len(beads)}")
    names = []
    for i, bead in enumerate(beads):
        field = f"beads[{i}]"
        if not isinstance(bead, dict):
            check.fail(field, "must be a mapping (name, path, lap_time_s, offset_mm, turn_deg)")
        unknown = sorted(set(bead) - set(BEAD_FIELDS))
        if unknown:
            check.fail(f"{field}.{unknown[0]}", f"not a bead's field (a bead gives "
                       f"{', '.join(BEAD_FIELDS)}; what all beads share goes in task)")
        for key in ("name", "path", "lap_time_s"):
            if key not in bead:
                check.fail(f"{field}.{key}", "missing")
        name = bead["name"]
        if not (isinstance(name, str) and TASK_NAME.fullmatch(name)):
            check.fail(f"{field}.name", f"must be a plain identifier, got {name!r}")
        if name in names:
            check.fail(f"{field}.name", f"{name!r} is the name of beads[{names.index(name)}] too")
        names.append(name)


def _placed(path: Path, index: int, bead: dict) -> BeadData:
    """Bead ``index``'s own fields, typed and their declared ranges checked.

    Raises:
        CycleError: naming the field as beads[index].<field>.
    """
    where = f"{path}: beads[{index}]."
    own = {k: v for k, v in bead.items() if k in BeadData.__dataclass_fields__}
    try:
        data = load_typed(BeadData, path, defaults=BeadData(), text=yaml.safe_dump(own))
    except ConfigError as e:
        raise CycleError(where + str(e).removeprefix(f"{path}: ")) from None
    check = Checker(path, CycleError)
    try:
        check_declared(data, check)
        check.vector("offset_mm", data.offset_mm, 2)
        if max(abs(x) for x in data.offset_mm) > MAX_OFFSET_MM:
            check.fail("offset_mm", f"must be within +-{MAX_OFFSET_MM:g} mm of the part's "
                       f"origin, got {data.offset_mm}")
    except CycleError as e:
        raise CycleError(where + str(e).removeprefix(f"{path}: ")) from None
    return data

def _bead(path: Path, cycle: str, index: int, placed: BeadData, bead: dict, shared: dict
          ) -> Bead:
    """Bead ``index`` of the cycle file ``path``: the task its fields and the
    ``task`` section make, its path put on the part where ``placed`` says.

    Raises:
        CycleError: the bead's task is wrong, the field named where the
            cycle file gives it (beads[i]. or task.).
    """
    # The part turns in its plane whatever its beads are (a task file holds a
    # lone circle's turn fixed: it moves no point of it): one placement space.
    # (A section of another shape is left to the task file's own message.)
    placement = shared.get("placement", {})
    if isinstance(placement, dict) and isinstance(placement.get("beta_deg", {}), dict):
        placement = dict(placement, beta_deg={"free": True} | placement.get("beta_deg", {}))
    text = yaml.safe_dump(dict(shared, name=f"{cycle}_{bead['name']}", path=bead["path"],
                               lap_time_s=bead["lap_time_s"], placement=placement),
                          sort_keys=False)
    try:
        task = task_from(path, text=text)
    except TaskError as e:
        message = str(e).removeprefix(f"{path}: ")
        field = message.split(":", 1)[0]
        owner = f"beads[{index}]" if field.split(".")[0] in BEAD_FIELDS else "task"
        raise CycleError(f"{path}: {owner}.{message}") from None
    on_part = OnPart(task.path, np.asarray(placed.offset_mm, float) * MM,
                     math.radians(placed.turn_deg))
    return Bead(name=placed.name, task=dataclasses.replace(task, path=on_part))
