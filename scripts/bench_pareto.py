"""Benchmarks the time-optimal lap and the energy-time curve, and prints the figures.

    python scripts/bench_pareto.py [--tasks NAME ...] [--points N] [--spline-order K]
                                   [--time-spline-order K] [--jobs J]
                                   [--scheduler tcp://HOST:PORT]

Prints, per task (default the three reference circles), at its energy
optimum's placement: the planner's time-optimal lap with the Fourier profile
and with the free-form spline (--time-spline-order, default 24 knots), Drake's Toppra lap on
the same joint path, and the gaps; the time-optimal plan of the first task
with its placement free (its search time). Then, for the first task, the
N-point curve (default 12) from the Fourier time-optimum to twice it: wall
time with the placement fixed and free, Fourier points alone and with the
spline of --spline-order knots (default 12), over J processes (default all
cores) or on a Dask cluster.
"""

import argparse
import dataclasses
import time

import numpy as np

from irb_drake.commands.arguments import add_backend_arguments, backend
from irb_drake.formats.task_file import load_task
from irb_drake.planning.optimiser.search import plan
from irb_drake.planning.optimiser.sweep import Sweeper
from irb_drake.planning.problem.profiles import Profile, ProfileKind
from irb_drake.planning.problem.task import Objective
from irb_drake.planning.studies.pareto import PlacementMode, curves
from irb_drake.planning.studies.time_optimal import time_optimal_plan, toppra_lap


def main() -> None:
    parser = argparse.ArgumentParser(
        description="Benchmarks the time-optimal lap and the energy-time curve.")
    parser.add_argument("--tasks", nargs="+",
                        default=["circle_r15", "circle_r10", "circle_r15_horizontal"],
                        help="shipped task names or YAML files (default the three circles)")
    parser.add_argument("--points", type=int, default=12,
                        help="lap times of the curve (default 12)")
    parser.add_argument("--spline-order", type=int, default=12,
                        help="knots of the curve's free-form spline profile (default 12)")
    parser.add_argument("--time-spline-order", type=int, default=24,
                        help="knots of the time-optimal free-form spline (default 24)")
    add_backend_arguments(parser, "local solves and curve points")
    args = parser.parse_args()
    with Sweeper(backend(args)) as sweeper:
        run(args, sweeper)


def run(args: argparse.Namespace, sweeper: Sweeper) -> None:
    spline = Profile(ProfileKind.SPLINE, args.spline_order)
    timed_spline = Profile(ProfileKind.SPLINE, args.time_spline_order)
    first = None
    for name in args.tasks:
        task = load_task(name)
        optimum = plan(task, sweeper)
        p = optimum.placement
        start = time.perf_counter()
        fourier = time_optimal_plan(task, p, task.profile)
        fourier_wall = time.perf_counter() - start
        start = time.perf_counter()
        free_form = time_optimal_plan(task, p, timed_spline)
        spline_wall = time.perf_counter() - start
        start = time.perf_counter()
        toppra = toppra_lap(task, p)
        toppra_wall = time.perf_counter() - start
        T = toppra.lap_time
        print(f"{name}: at the energy optimum's placement (energy {optimum.energy:.3f} J, lap "
              f"{optimum.lap_time:.3f} s)")
        print(f"  time-optimal  fourier {fourier.lap_time:.4f} s "
              f"({100 * (fourier.lap_time / T - 1):+.2f} %, {fourier_wall:.2f} s)  "
              f"spline({args.time_spline_order}) {free_form.lap_time:.4f} s "
              f"({100 * (free_form.lap_time / T - 1):+.2f} %, {spline_wall:.2f} s)  toppra "
              f"{T:.4f} s ({toppra.grid_points} points, {toppra_wall:.2f} s)")
        if first is None:
            first = (task, optimum, fourier, free_form)
    task, optimum, fourier, free_form = first
    start = time.perf_counter()
    timed = plan(dataclasses.replace(task, objective=Objective.TIME), sweeper)
    print(f"{task.name}: time-optimal plan, placement free: {timed.lap_time:.4f} s, search "
          f"{timed.search_time:.2f} s, wall {time.perf_counter() - start:.2f} s")
    lap_times = np.linspace(fourier.lap_time, 2 * fourier.lap_time, args.points)
    quickest = {task.profile: fourier, timed_spline: free_form}
    for mode in PlacementMode:
        for profiles in ([task.profile], [task.profile, spline]):
            start = time.perf_counter()
            points = curves(task, lap_times, [mode], profiles, optimum.placement, sweeper,
                            quickest)
            wall = time.perf_counter() - start
            kinds = " + ".join(p.kind.value for p in profiles)
            feasible = sum(p.feasible for p in points)
            print(f"{task.name}: {args.points}-point curve, placement {mode.value}, {kinds}: "
                  f"{wall:.1f} s ({feasible}/{len(points)} feasible)")


if __name__ == "__main__":
    main()
