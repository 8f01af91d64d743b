"""Plans the energy-optimal (or time-optimal) placement and velocity profile of a task.

    python scripts/optimize.py [--task NAME|FILE] [--out DIR] [--objective energy|time]
                               [--profile KIND:ORDER] [--starts N] [--seed S]
                               [--solver snopt|ipopt] [--jobs J] [--scheduler tcp://HOST:PORT]

Writes DIR/result.yaml, DIR/trajectory.csv and plots (default DIR:
results/<task>/, results/<task>_time/ for the time objective), each file
atomically and nothing else in DIR. The local solves run on J local
processes, or on the Dask cluster of the scheduler given. Exit 0: a
feasible plan; 1: no feasible plan (earlier results are left as they were);
2: bad input; 130: interrupted (nothing written).
"""

import argparse
import dataclasses
import sys
from pathlib import Path

from irb_drake.commands.arguments import (
    RESULTS,
    add_backend_arguments,
    add_task_argument,
    backend,
    declared_by,
    exit_codes,
)
from irb_drake.formats.task_file import OBJECTIVES, PROFILE_KINDS, SOLVERS, SolverData, load_task
from irb_drake.output.files import OutputError
from irb_drake.output.plan_report import summary, write_results
from irb_drake.planning.optimiser.evaluation import violated
from irb_drake.planning.optimiser.search import PlanningError, plan, profile_hint
from irb_drake.planning.optimiser.sweep import BackendError, Sweeper, SweepError
from irb_drake.planning.problem.profiles import Profile, ProfileKind
from irb_drake.planning.problem.task import (
    Objective,
    SolverName,
    TaskError,
    with_overrides,
    with_profile,
)
from irb_drake.planning.studies.time_optimal import ToppraError, toppra_lap
from irb_drake.workflow.plans import plan_folder, progress_line


def profile_option(text: str) -> Profile:
    """KIND:ORDER, e.g. spline:48 -> a Profile (its range checked with the task's)."""
    kind, _, order = text.partition(":")
    if kind not in PROFILE_KINDS or not order.isdigit():
        raise argparse.ArgumentTypeError(f"expected KIND:ORDER with KIND one of {PROFILE_KINDS}, "
                                         f"got {text!r}")
    return Profile(ProfileKind(kind), int(order))


def toppra_line(task, result) -> str:
    """Drake's Toppra on the plan's joint path, for comparison with its lap time."""
    try:
        lap = toppra_lap(task, result.placement)
    except ToppraError as e:
        return f"toppra             no lap: {e}"
    return (f"toppra             {lap.lap_time:.4f} s on the same joint path and limits "
            f"(rigid-body torque, {lap.grid_points} points; the plan is "
            f"{100 * (result.lap_time / lap.lap_time - 1):+.2f} %)")


def main() -> int:
    parser = argparse.ArgumentParser(
        description="Plans the energy-optimal (or time-optimal) placement and velocity "
                    "profile of a task.")
    add_task_argument(parser)
    parser.add_argument("--out", type=Path,
                        help="output folder (default results/<task name>); a folder that "
                             "irb_drake did not make must be empty")
    parser.add_argument("--objective", choices=OBJECTIVES,
                        help="minimise the energy per lap or the lap time (default: the task's "
                             "objective)")
    parser.add_argument("--profile", type=profile_option,
                        help="the velocity profile as KIND:ORDER, fourier:5 or spline:N "
                             "(default: the task's; a spline's grids are raised to 2.5 "
                             "points a knot)")
    parser.add_argument("--starts", type=declared_by(SolverData, "starts"),
                        help="local solves from the best screened placements (default: the "
                             "task's solver.starts)")
    parser.add_argument("--seed", type=declared_by(SolverData, "seed"),
                        help="seed of the screened placements (default: the task's)")
    parser.add_argument("--solver", choices=SOLVERS,
                        help="local solver (default: the task's solver.name)")
    add_backend_arguments(parser, "local solves")
    args = parser.parse_args()
    with exit_codes(bad_input=(TaskError, OutputError, BackendError),
                    failed=(PlanningError, SweepError)):
        task = with_overrides(load_task(args.task), starts=args.starts, seed=args.seed,
                              name=args.solver and SolverName(args.solver))
        if args.objective:
            task = dataclasses.replace(task, objective=Objective(args.objective))
        if args.profile:
            task = with_profile(task, args.profile)
        default = task.name + ("_time" if task.objective is Objective.TIME else "")
        folder = plan_folder(args.out or RESULTS / default, task)
        with Sweeper(backend(args)) as sweeper:
            result = plan(task, sweeper,
                          progress=lambda event: print(progress_line(event), flush=True))
    print(summary(result))
    if task.objective is Objective.TIME:
        print(toppra_line(task, result))
    if not result.feasible:
        print(f"error: the plan violates {violated(result.checks)} on the dense grid"
              f"{profile_hint(result.task, result.checks)}; "
              f"nothing written to {folder.path}", file=sys.stderr)
        return 1
    with exit_codes(bad_input=(OutputError,)):
        write_results(result, folder)
    print(f"wrote {folder.path}/")
    return 0
