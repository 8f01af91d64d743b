"""A plan's folder and the plan in it: planned first where a command needs
one and there is none (printing the progress), then read back and checked
on the dense grid.
"""

from __future__ import annotations

from pathlib import Path

from irb_drake.execution.motions import plan_breaks
from irb_drake.formats.cycle_result_file import recorded_cycle_file
from irb_drake.formats.result_file import RESULT_FILE, read_plan, recorded_task_file
from irb_drake.output.files import OutputError, ResultFolder
from irb_drake.output.plan_report import write_results
from irb_drake.planning.optimiser import search
from irb_drake.planning.optimiser.evaluation import PlanRecord, violated
from irb_drake.planning.optimiser.search import Progress
from irb_drake.planning.optimiser.sweep import Sweeper
from irb_drake.planning.problem.cycle import Cycle
from irb_drake.planning.problem.task import Task
from irb_drake.robot.typed_yaml import ConfigError


def plan_folder(out_dir: Path, task: Task) -> ResultFolder:
    """The result folder for ``task``, claimed for this run (output/files.py:
    checked, and its lock taken before any work; not yet created).

    Raises:
        OutputError: the folder may not be written (files.py), or it holds the
            result of another task file (two task files of the same name must
            not share a folder silently).
    """
    folder = ResultFolder(out_dir).claim()
    recorded = recorded_task_file(out_dir)
    if recorded and Path(recorded).resolve() != Path(task.source).resolve():
        raise OutputError(f"{out_dir}: holds the result of {recorded}, not of "
                          f"{task.source}; give that task (--task) or another folder")
    return folder


def cycle_folder(out_dir: Path, cycle: Cycle) -> ResultFolder:
    """The result folder for ``cycle``, claimed for this run as
    :func:`plan_folder` claims a task's.

    Raises:
        OutputError: the folder may not be written (files.py), or it holds a
            task's plan or the plan of another cycle file.
    """
    folder = ResultFolder(out_dir).claim()
    if (Path(out_dir) / RESULT_FILE).is_file():
        raise OutputError(f"{out_dir}: holds a task's plan ({RESULT_FILE}); give another folder")
    recorded = recorded_cycle_file(out_dir)
    if recorded and Path(recorded).resolve() != Path(cycle.source).resolve():
        raise OutputError(f"{out_dir}: holds the plan of {recorded}, not of {cycle.source}; "
                          f"give that cycle (--cycle) or another folder")
    return folder


def plan_unless_present(task: Task, result_dir: Path, folder: ResultFolder,
                        sweeper: Sweeper | None = None) -> None:
    """Plans ``task`` into ``folder`` when ``result_dir`` has no result.yaml yet
    (printing the progress; the local solves on ``sweeper``).

    Raises:
        TaskError, PlanningError: as planning.search.plan; PlanningError too
            when the new plan is infeasible (then nothing is written).
    """
    if (Path(result_dir) / RESULT_FILE).is_file():
        return
    print(f"no plan in {result_dir}: planning {task.name} first")
    planned = search.plan(task, sweeper,
                          progress=lambda event: print(progress_line(event), flush=True))
    if not planned.feasible:
        raise search.PlanningError(f"the plan of {task.name} is not feasible on the dense "
                                   f"grid: nothing written")
    write_results(planned, folder)


class PlanRefused(ConfigError):
    """A plan that is no motion the arm can make, given where one must be
    (one line: the limits it breaks and by how much)."""


def read_back(task: Task, result_dir: Path, folder: ResultFolder | None = None,
              sweeper: Sweeper | None = None, allow_infeasible: bool = False
              ) -> tuple[PlanRecord, dict]:
    """The plan of ``task`` in ``result_dir``, planned into ``folder`` first
    where it has none and a folder is given (:func:`plan_unless_present`),
    checked on the dense grid as a baseline is (execution/motions.py,
    plan_breaks): (the plan, the physical limits it breaks, limit -> Check).
    A plan that breaks one is refused unless ``allow_infeasible``; the
    planner's own limits it breaks are a warning line.

    Raises:
        PlanRefused: the plan breaks a physical limit, not allowed.
        ConfigError: no result there, or one of another task (result_file.read_plan).
        TaskError, PlanningError: planning first failed.
        UnreachableError: a point of the plan's path is out of reach.
    """
    if folder is not None:
        plan_unless_present(task, result_dir, folder, sweeper)
    record = read_plan(result_dir, task)
    broken, information = plan_breaks(task, record)
    if broken and not allow_infeasible:
        raise PlanRefused(f"{result_dir / RESULT_FILE}: the plan breaks {violated(broken)} on "
                          f"the dense grid: no motion the arm can make, not used (give "
                          f"--allow-infeasible to run it anyway)")
    if broken or information:
        print(f"warning: the plan in {result_dir} breaks {violated(broken | information)} on "
              f"the dense grid")
    return record, broken


def progress_line(event: Progress) -> str:
    """One line per step of the search. A local solve shows the optimiser's
    own cost (penalised friction, smoothed |.|), labelled as such; the true
    energy is the summary's."""
    stage = f"{event.stage.value} {event.index}/{event.total}" if event.total > 1 \
        else event.stage.value
    r = event.result
    if r is None:
        return f"{stage:18s} {event.detail}"
    if not r.success:
        return f"{stage:18s} FAILED: {r.reason()}  ({r.wall_time:.2f} s)"
    return (f"{stage:18s} optimiser cost {r.cost:9.3f} {r.minimised.unit} "
            f"({r.minimised.label})  "
            f"{r.iterations} iterations  {r.wall_time:.2f} s")
