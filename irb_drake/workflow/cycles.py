"""What simulate, compare and export-rapid do with a cycle's folder (one
that holds cycle.yaml, from ``irb-drake cycle``): read it back, execute the
planned cycle and each programmer's cycle the arm can make in the Diagram
(execution/cycle_run.py), print each segment."""

from __future__ import annotations

from pathlib import Path

from irb_drake.execution.cycle_run import CycleExecution, execute_cycle
from irb_drake.execution.settings import ExecutionData
from irb_drake.formats.cycle_result_file import CycleRecord, is_cycle_folder
from irb_drake.output.cycle_execution_report import segment_table
from irb_drake.robot.typed_yaml import ConfigError


def cycle_given(result: Path | None) -> bool:
    """Whether --result names a cycle's folder."""
    return result is not None and is_cycle_folder(result)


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
