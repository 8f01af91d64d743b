"""Benchmarks a work cycle's plan (docs/method.md §8) and prints its figures.

    python scripts/bench_cycle.py [--cycle NAME|FILE] [--jobs J] [--repeats K] [--execute]

Prints the wall time of ``plan_cycle`` (median of ``--repeats``) with the
part study's share, the part's placement, the order against the user's, and
each segment's time and energy; with --execute, the programmer's cycles too,
and each cycle executed in the Diagram (execution/cycle_run.py): its
executed energy, largest TCP error and the simulation's wall time.
"""

import argparse
import math
import statistics
import time

from irb_drake.commands.arguments import exit_codes, positive_int
from irb_drake.execution.cycle_run import execute_cycle
from irb_drake.formats.cycle_file import DEFAULT_CYCLE, load_cycle
from irb_drake.formats.settings_files import load_execution
from irb_drake.planning.optimiser.sweep import Backend, Sweeper
from irb_drake.planning.problem.task import TaskError
from irb_drake.planning.studies.cycle import CyclePlanningError, plan_cycle
from irb_drake.planning.studies.cycle_baseline import baselines


def main() -> None:
    parser = argparse.ArgumentParser(description="Benchmarks a work cycle's plan.")
    parser.add_argument("--cycle", default=DEFAULT_CYCLE, help="shipped cycle name or YAML file")
    parser.add_argument("--jobs", type=positive_int, default=2, help="local processes (default 2)")
    parser.add_argument("--repeats", type=positive_int, default=1, help="runs (default 1)")
    parser.add_argument("--execute", action="store_true",
                        help="also execute the plan and the programmer's cycles")
    args = parser.parse_args()
    with exit_codes(bad_input=(TaskError,), failed=(CyclePlanningError,)):
        cycle = load_cycle(args.cycle)
        walls, plan = [], None
        for _ in range(args.repeats):
            start = time.perf_counter()
            with Sweeper(Backend(jobs=args.jobs)) as sweeper:
                plan = plan_cycle(cycle, sweeper)
            walls.append(time.perf_counter() - start)
    p = plan.chosen.placement
    print(f"{cycle.name}: planned in {statistics.median(walls):.2f} s (median of "
          f"{args.repeats}, {args.jobs} processes; the part's placement "
          f"{plan.part.wall_time:.2f} s of the last)")
    print(f"part at alpha {math.degrees(p.alpha):.1f} deg, beta {math.degrees(p.beta):.1f} deg, "
          f"x_c {p.x_c:.3f} m, y_c {p.y_c:.3f} m, z_c {p.z_c:.3f} m")
    print(f"order {', '.join(plan.order)}: {plan.energy:.3f} J in {plan.cycle_time:.2f} s "
          f"(window {cycle.window.min:g}-{cycle.window.max:g} s); the user's order "
          f"{plan.user_energy:.3f} J")
    for s in plan.segments:
        print(f"  {s.kind.value:9s} {s.name:28s} {s.duration:7.2f} s {s.energy:9.3f} J")
    if args.execute:
        settings = load_execution()
        runs = [("planned_cycle", p, plan.segments)]
        runs += [(n, b.placement, b.segments) for n, b in baselines(cycle, plan).items()
                 if b.feasible]
        for name, placement, segments in runs:
            e = execute_cycle(cycle, settings, name, placement, segments)
            print(f"{name:28s} planned {e.planned_energy:8.3f} J, executed {e.energy:8.3f} J, "
                  f"max TCP error {e.max_tcp_error * 1e3:.2f} mm, torque bounds "
                  f"{'EXCEEDED' if e.torque_bound_exceeded else 'kept'}; simulated "
                  f"{e.cycle_time:.2f} s in {e.wall_time:.2f} s")


if __name__ == "__main__":
    main()
