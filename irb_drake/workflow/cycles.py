"""What simulate, compare and export-rapid do with a cycle's folder (one
that holds cycle.yaml, from ``irb-drake cycle``): read it back and check it
(planning/studies/cycle_check.py), execute the planned cycle and each
programmer's cycle the arm can make in the Diagram (execution/cycle_run.py),
print each segment."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from irb_drake.execution.cycle_run import CycleExecution, execute_cycle
from irb_drake.execution.settings import ExecutionData
from irb_drake.formats.cycle_result_file import (
    CYCLE_RESULT_FILE,
    CycleRecord,
    is_cycle_folder,
    read_cycle,
)
from irb_drake.output.cycle_execution_report import segment_table
from irb_drake.planning.studies.cycle_check import cycle_breaks
from irb_drake.robot.typed_yaml import ConfigError


def cycle_given(result: Path | None) -> bool:
    """Whether --result names a cycle's folder."""
    return result is not None and is_cycle_folder(result)


class CycleRefused(ConfigError):
    """A cycle's folder whose planned cycle is no motion the arm can make,
    given where one must be (one line: the first thing it breaks)."""


def read_checked(result_dir: Path, allow_infeasible: bool | None = None
                 ) -> tuple[CycleRecord, tuple[str, ...]]:
    """The cycle in ``result_dir`` (formats/cycle_result_file.py), each of its
    cycles checked again (cycle_check.py): (the record, what the planned
    cycle breaks). The planned cycle is refused where it breaks something,
    unless ``allow_infeasible`` (then a warning line; None: the command has
    no --allow-infeasible, and the refusal names none); a programmer's cycle
    that does is listed with what it breaks and never executed.

    Raises:
        CycleRefused: the planned cycle breaks a limit, not allowed.
        ConfigError: no cycle there, or one not as ``irb-drake cycle`` writes it.
    """
    record = read_cycle(result_dir)
    broken = cycle_breaks(record.cycle, record.plan.placement, record.plan.segments)
    if broken:
        more = f" (and {len(broken) - 1} more)" if len(broken) > 1 else ""
        if not allow_infeasible:
            hint = "" if allow_infeasible is None else " (give --allow-infeasible to run it anyway)"
            raise CycleRefused(f"{Path(result_dir) / CYCLE_RESULT_FILE}: the planned cycle "
                               f"breaks {broken[0]}{more}: no motion the arm can make, not "
                               f"used{hint}")
        print(f"warning: the planned cycle in {result_dir} breaks {broken[0]}{more}")
    kept, infeasible = [], dict(record.infeasible)
    for run in record.baselines:
        why = cycle_breaks(record.cycle, run.placement, run.segments)
        if why:
            infeasible[run.name] = why
        else:
            kept.append(run)
    return dataclasses.replace(record, baselines=tuple(kept), infeasible=infeasible), broken


def refuse_task_options(**given) -> None:
    """A task's option given with a cycle's folder is one line, bad input
    (``given``: option -> whether it was given).

    Raises:
        ConfigError: naming the first such option.
    """
    for option, used in given.items():
        if used:
            raise ConfigError(f"--{option.replace('_', '-')}: a task's option; a cycle's folder "
                              f"runs its cycle once, by the clock")


def executed(record: CycleRecord, settings: ExecutionData) -> list[CycleExecution]:
    """The planned cycle and each baseline the arm can make, executed and
    printed segment by segment; the others named with what they break.

    Raises:
        SimulationStalled: a simulation stalled.
    """
    out = []
    for run in record.runs:
        e = execute_cycle(record.cycle, settings, run.name, run.placement, run.segments)
        print(segment_table(e), flush=True)
        out.append(e)
    for name, breaks in record.infeasible.items():
        print(f"{name}: not executed, not a cycle the arm can make ({'; '.join(breaks)})")
    return out
