"""Command-line arguments shared by the scripts (argparse ``type=`` and
groups), and their exit codes: 0 done, 1 a run that failed, 2 bad input,
130 interrupted."""

import argparse
import contextlib
import dataclasses
import os
import sys
from pathlib import Path

import numpy as np

from irb_drake.formats.settings_files import DEFAULT_EXECUTION_FILE
from irb_drake.formats.task_file import DEFAULT_TASK, PlacementValuesData
from irb_drake.output.files import OutputError, ResultFolder, interrupted_line
from irb_drake.planning.optimiser.sweep import Backend
from irb_drake.planning.problem.placement import (
    COORDINATES,
    RECORD_DEFAULTS,
    Placement,
    placement_from_record,
)
from irb_drake.planning.problem.task import Task

RESULTS = Path("results")   # where the scripts write, unless told: RESULTS / <task name>


def positive_int(text: str) -> int:
    """An integer >= 1 (a count: starts, jobs, knots)."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def declared_by(schema: type, name: str):
    """An argparse type: a number of the kind of ``schema``'s field ``name``
    within the range the field declares (robot/typed_yaml.py): an option
    that stands for a file's field takes what the file may hold."""
    field = next(f for f in dataclasses.fields(schema) if f.name == name)
    kind, values = (int if field.type is int else float), field.metadata["range"]

    def value(text: str):
        number = kind(text)
        problem = values.problem(number)
        if problem:
            raise argparse.ArgumentTypeError(problem)
        return number
    return value


def count_up_to(most: int):
    """An argparse type: an integer in 1..most (a count with a bound that keeps
    a run within minutes)."""
    def count(text: str) -> int:
        value = positive_int(text)
        if value > most:
            raise argparse.ArgumentTypeError(f"must be <= {most}, got {value}")
        return value
    return count


def positive_float(text: str) -> float:
    """A finite number > 0 (a scale, a time)."""
    value = float(text)
    if not (np.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value


def non_negative_int(text: str) -> int:
    """An integer >= 0 (a count where 0 means none)."""
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def grid_range(text: str) -> np.ndarray:
    """A:B:N -> N values from A to B, finite, A < B, N >= 2."""
    try:
        a, b, n = text.split(":")
        a, b, n = float(a), float(b), int(n)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected A:B:N, got {text!r}") from None
    if not (np.isfinite(a) and np.isfinite(b) and a < b and n >= 2):
        raise argparse.ArgumentTypeError(f"need A < B and N >= 2, got {text!r}")
    return np.linspace(a, b, n)


def positive_grid_range(text: str) -> np.ndarray:
    """:func:`grid_range` with A > 0 (lap times, speeds)."""
    values = grid_range(text)
    if values[0] <= 0:
        raise argparse.ArgumentTypeError(f"need 0 < A < B and N >= 2, got {text!r}")
    return values


def placement_values(text: str) -> Placement:
    """KEY=VALUE,... with each of result.yaml's placement keys once (alpha_deg,
    beta_deg, gamma_deg in degrees; x_c_m, y_c_m, z_c_m in metres; the
    tool's spin_deg may be left out: 0)."""
    keys = [f.name for f in dataclasses.fields(PlacementValuesData)]
    values = {}
    for item in text.split(","):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in keys or key in values:
            raise argparse.ArgumentTypeError(
                f"expected each of {', '.join(keys)} once as KEY=VALUE, got {item!r}")
        try:
            values[key] = float(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{key}: expected a number, got {value!r}") \
                from None
        if not np.isfinite(values[key]):
            raise argparse.ArgumentTypeError(f"{key}: must be finite, got {value!r}")
    optional = {COORDINATES[name].key for name in RECORD_DEFAULTS}
    missing = [k for k in keys if k not in values and k not in optional]
    if missing:
        raise argparse.ArgumentTypeError(f"missing {', '.join(missing)}")
    return placement_from_record(values)


def add_task_argument(parser: argparse.ArgumentParser) -> None:
    """--task: a shipped task's name or a task YAML file."""
    parser.add_argument("--task", default=DEFAULT_TASK,
                        help=f"shipped task name or YAML file (default {DEFAULT_TASK})")


def add_execution_argument(parser: argparse.ArgumentParser, what: str = "") -> None:
    """--execution: the execution settings file (default the package's
    execution.yaml); ``what``: what the command reads of it."""
    parser.add_argument("--execution", default=str(DEFAULT_EXECUTION_FILE),
                        help=f"execution settings file{what} (default: the package's "
                             f"execution.yaml)")


def add_allow_infeasible_argument(parser: argparse.ArgumentParser, what: str) -> None:
    """--allow-infeasible: ``what`` a plan the arm cannot make (one that breaks a
    physical limit on the dense grid), which is otherwise refused."""
    parser.add_argument("--allow-infeasible", action="store_true",
                        help=f"{what} a plan that breaks a physical limit on the dense grid "
                             f"(refused otherwise)")


def add_result_argument(parser: argparse.ArgumentParser, planned_first: bool = False,
                        what: str = "result.yaml") -> None:
    """--result: the folder of a plan's ``what``, default results/<task name>;
    ``planned_first``: the script plans there first when it has none."""
    suffix = "; planned first when it has none" if planned_first else ""
    parser.add_argument("--result", type=Path,
                        help=f"folder of {what} (default {RESULTS}/<task name>){suffix}")


def result_folder(given: Path | None, task: Task) -> Path:
    """The folder --result names, or results/<task name>."""
    return given or RESULTS / task.name


def add_backend_arguments(parser: argparse.ArgumentParser, what: str) -> None:
    """--jobs and --scheduler: where the sweep of ``what`` runs (planning/optimiser/sweep.py)."""
    parser.add_argument("--jobs", type=positive_int, default=os.cpu_count() or 1,
                        help=f"local processes for the {what} (default: all cores)")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                        help=f"run the {what} on the Dask cluster of this scheduler instead "
                             f"(needs the cluster extra)")


def backend(args: argparse.Namespace) -> Backend:
    """The sweep backend the parsed --jobs and --scheduler ask for."""
    return Backend(jobs=args.jobs, scheduler=args.scheduler)


@contextlib.contextmanager
def exit_codes(bad_input: tuple, failed: tuple = ()):
    """Around a script's run: an error of ``bad_input`` types ends it with one
    line ``error: ...`` on stderr and exit code 2, one of ``failed`` types
    (the run could not finish) with 1, Ctrl-C with ``interrupted: ...``
    (output/files.py, interrupted_line) and 130 -- by SystemExit, no traceback."""
    try:
        yield
    except bad_input as e:
        print(f"error: {e}", file=sys.stderr)
        raise SystemExit(2) from None
    except failed as e:
        print(f"error: {e}", file=sys.stderr)
        raise SystemExit(1) from None
    except KeyboardInterrupt:
        # A progress line on a terminal may be mid-line (output/progress.py).
        fresh = "\n" if sys.stdout.isatty() else ""
        print(f"{fresh}{interrupted_line()}", file=sys.stderr)
        raise SystemExit(130) from None


@contextlib.contextmanager
def writing(folder: ResultFolder):
    """A command's write phase: ``folder``'s new set of files, swapped in whole
    at the end (ResultFolder.replacing). A folder that cannot be written is
    one line and exit 2; Ctrl-C is one line and exit 130, the earlier set
    as it was (or, once swapped in, the new one whole)."""
    with exit_codes(bad_input=(OutputError,)):
        with folder.replacing():
            yield folder
