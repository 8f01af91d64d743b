"""Cycle time against energy for a task: the time-optimal lap and the
energy-optimal lap at each lap time from there to twice it.

    python scripts/pareto.py [--task NAME|FILE] [--result DIR] [--lap-times A:B:N]
                             [--placement fixed|free] [--spline-order K]
                             [--time-spline-order K] [--jobs J] [--scheduler tcp://HOST:PORT]
                             [--execution FILE]

Uses the plan of DIR/result.yaml (default results/<task>; planned first if
there is none). At its placement: the time-optimal lap with the Fourier
profile and with the free-form spline (default 24 knots: the bang-bang
time-optimal profile needs them), and Drake's Toppra on the same joint path.
Then at each lap time (default 12 from the Fourier time-optimum to twice it)
the energy-optimal lap with the Fourier profile and the spline (default 12
knots: measured, the energy-optimal profile is smooth enough that 24 knots
save at most 0.05 % more, at twice the time), the placement held fixed and
re-optimised (both unless --placement says one), in parallel over J
processes or on the Dask cluster of the scheduler given. Prints each curve; writes
DIR/pareto.yaml and DIR/pareto.png, each atomically. Exit 0 done; 1
planning failed; 2 bad input; 130 interrupted (nothing written).
"""

import argparse
import time

import numpy as np
import yaml

from irb_drake.commands.arguments import (
    add_backend_arguments,
    add_execution_argument,
    add_result_argument,
    add_task_argument,
    backend,
    exit_codes,
    positive_grid_range,
    positive_int,
    result_folder,
    writing,
)
from irb_drake.execution.diagram import ProfileMotion, TimedMotion
from irb_drake.execution.motions import motions
from irb_drake.formats.result_file import read_plan
from irb_drake.formats.settings_files import load_execution
from irb_drake.formats.task_file import load_task
from irb_drake.output.files import OutputError
from irb_drake.output.pareto_report import (
    curve_of,
    pareto_dict,
    plot_pareto,
    profile_gap,
)
from irb_drake.output.progress import ProgressLine
from irb_drake.planning.optimiser.search import PlanningError
from irb_drake.planning.optimiser.sweep import BackendError, Sweeper, SweepError
from irb_drake.planning.problem.profiles import Profile, ProfileKind
from irb_drake.planning.problem.task import TaskError, with_profile
from irb_drake.planning.studies.pareto import PlacementMode, curves
from irb_drake.planning.studies.time_optimal import ToppraError, time_optimal_plan, toppra_lap
from irb_drake.robot.typed_yaml import ConfigError
from irb_drake.workflow.baselines import choose_baselines
from irb_drake.workflow.plans import plan_folder, plan_unless_present

CURVE_POINTS = 12


def main() -> int:
    parser = argparse.ArgumentParser(
        description="Cycle time against energy: the time-optimal lap and the energy-optimal "
                    "lap at each lap time.")
    add_task_argument(parser)
    add_result_argument(parser, planned_first=True)
    parser.add_argument("--lap-times", type=positive_grid_range,
                        help=f"A:B:N lap times [s] (default {CURVE_POINTS} from the time-optimal "
                             f"lap to twice it)")
    parser.add_argument("--placement", choices=[m.value for m in PlacementMode],
                        help="only the curve with the placement fixed, or only re-optimised "
                             "(default both)")
    parser.add_argument("--spline-order", type=positive_int, default=12,
                        help="knots of the free-form spline profile of the curve (default 12)")
    parser.add_argument("--time-spline-order", type=positive_int, default=24,
                        help="knots of the free-form spline of the time-optimal lap "
                             "(default 24)")
    add_backend_arguments(parser, "plans")
    add_execution_argument(parser, ": the baselines' lap time")
    args = parser.parse_args()
    with exit_codes(bad_input=(ConfigError, OutputError, BackendError),
                    failed=(PlanningError, ToppraError, SweepError)):
        task = load_task(args.task)
        settings = load_execution(args.execution)
        fourier = Profile(ProfileKind.FOURIER, task.profile.order)
        spline = Profile(ProfileKind.SPLINE, args.spline_order)
        timed_spline = Profile(ProfileKind.SPLINE, args.time_spline_order)
        for option, profile in (("--spline-order", spline), ("--time-spline-order", timed_spline)):
            try:
                with_profile(task, profile)     # the order's range, before any planning
            except TaskError as e:
                raise ConfigError(f"{option}: {e}") from None
        profiles = [fourier, spline]
        with Sweeper(backend(args)) as sweeper:
            result_dir = result_folder(args.result, task)
            folder = plan_folder(result_dir, task)
            plan_unless_present(task, result_dir, folder, sweeper)
            record = read_plan(result_dir, task)
            start = time.perf_counter()
            quickest = {p: time_optimal_plan(task, record.placement, p)
                        for p in (fourier, timed_spline)}
            fastest = {f"{p.kind.value} ({p.order})": result.lap_time
                       for p, result in quickest.items()}
            time_optimal_wall = time.perf_counter() - start
            start = time.perf_counter()
            fastest["toppra"] = toppra_lap(task, record.placement).lap_time
            toppra_wall = time.perf_counter() - start
            print("time-optimal lap  " + ", ".join(f"{k} {v:.4f} s" for k, v in fastest.items()))
            t_min = quickest[fourier].lap_time
            lap_times = (args.lap_times if args.lap_times is not None
                         else np.linspace(t_min, 2 * t_min, CURVE_POINTS))
            modes = ([PlacementMode(args.placement)] if args.placement else list(PlacementMode))
            timings = {"time_optimal": time_optimal_wall, "toppra": toppra_wall}
            points = []
            for mode in modes:
                start = time.perf_counter()
                points += curves(task, lap_times, [mode], profiles, record.placement, sweeper,
                                 quickest, ProgressLine(f"placement {mode.value}", "plans"))
                timings[f"curve_{mode.value}"] = time.perf_counter() - start
        # The baselines the arm can make (motions.choose_baselines) at their lap time.
        planned = motions(task, settings, record, 1, choose_baselines(task, settings, record))
        baselines = {m.name: (m.planned_lap_time, m.planned_energy)
                     for m in planned if isinstance(m, TimedMotion)}
        planned_energy = next(m.planned_energy for m in planned
                              if isinstance(m, ProfileMotion))
    for mode in modes:
        print(f"placement {mode.value} ({timings[f'curve_{mode.value}']:.1f} s)")
        gaps = profile_gap(points, mode, fourier, spline)
        for f, s, gap in zip(curve_of(points, mode, fourier), curve_of(points, mode, spline),
                             gaps):
            print(f"  T {f.lap_time:7.3f} s  fourier {f.energy:8.3f} J  spline {s.energy:8.3f} J"
                  f"  ({gap:+.2f} %)" + ("" if f.feasible and s.feasible else "  INFEASIBLE"))
    table = pareto_dict(task, record.placement, record.lap_time, planned_energy, fastest,
                        baselines, points, modes, profiles, timings)
    with writing(folder):
        folder.write_text("pareto.yaml", yaml.safe_dump(table, sort_keys=False))
        folder.write_with("pareto.png", lambda path: plot_pareto(task, fastest, baselines, points,
                                                                 modes, profiles, path))
    print(f"wrote {result_dir / 'pareto.yaml'} and pareto.png")
    return 0
