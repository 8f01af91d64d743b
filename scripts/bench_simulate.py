"""Benchmarks execution: wall time and real-time factor of one lap of each
motion of a task (nominal plant), and the same with the model-error plant.

    python scripts/bench_simulate.py [--task NAME|FILE] [--result DIR] [--repeats N]
                                     [--samples N] [--jobs J] [--scheduler tcp://HOST:PORT]

Needs DIR/result.yaml (scripts/optimize.py; default results/<task>). With
--samples, also the wall time of a Monte Carlo of N robots drawn from the
package's robustness.yaml (the plan and its baselines each) on the sweep backend.
"""

import argparse
import statistics
import sys
import time

from irb_drake.commands.arguments import (
    add_backend_arguments,
    add_result_argument,
    add_task_argument,
    backend,
    exit_codes,
    non_negative_int,
    positive_int,
    result_folder,
)
from irb_drake.execution.diagram import execute
from irb_drake.execution.motions import motions
from irb_drake.execution.robustness import draw_samples, monte_carlo
from irb_drake.execution.settings import with_plant_error
from irb_drake.formats.result_file import read_plan
from irb_drake.formats.settings_files import load_execution, load_robustness
from irb_drake.formats.task_file import load_task
from irb_drake.planning.optimiser.sweep import BackendError, Sweeper, SweepError
from irb_drake.robot.typed_yaml import ConfigError
from irb_drake.workflow.baselines import choose_baselines


def main() -> int:
    parser = argparse.ArgumentParser(
        description="Benchmarks execution: wall time, real-time factor, TCP error and energy "
                    "of one lap of each motion, nominal and with the model-error plant.")
    add_task_argument(parser)
    add_result_argument(parser)
    parser.add_argument("--repeats", type=positive_int, default=3,
                        help="runs of each simulation: the median and the best are printed "
                             "(default 3)")
    parser.add_argument("--samples", type=non_negative_int, default=0,
                        help="robots of a Monte Carlo to time (default 0: none)")
    add_backend_arguments(parser, "Monte Carlo samples")
    args = parser.parse_args()
    with exit_codes(bad_input=(ConfigError,)):
        task = load_task(args.task)
        record = read_plan(result_folder(args.result, task), task)
    nominal = load_execution()
    baselines = choose_baselines(task, nominal, record)
    for label, settings in (("nominal", nominal),
                            ("mass +10 %, friction +20 %", with_plant_error(nominal, 1.1, 1.2))):
        print(f"{label}:")
        for motion in motions(task, settings, record, 1, baselines):
            runs = [execute(task, settings, motion, 1) for _ in range(args.repeats)]
            e = runs[0]
            wall = statistics.median(r.wall_time for r in runs)
            best = min(r.wall_time for r in runs)
            per_lap = e.energy_per_lap[0] if len(e.energy_per_lap) else float("nan")
            print(f"  {motion.name:16s} simulated {e.simulated_time:6.2f} s in {wall:5.2f} s: "
                  f"real-time factor {e.simulated_time / wall:5.1f} (best run "
                  f"{e.simulated_time / best:5.1f}); RMS TCP error "
                  f"{e.rms_tcp_error * 1e3:.3f} mm, energy {per_lap:.3f} J vs planned "
                  f"{e.planned_energy:.3f} J ({100 * (per_lap / e.planned_energy - 1):+.2f} %)")
    if not args.samples:
        return 0
    with exit_codes(bad_input=(BackendError,), failed=(SweepError,)):
        spread = load_robustness()
        planned = motions(task, nominal, record, spread.laps, baselines)
        samples = draw_samples(spread, args.samples)
        start = time.perf_counter()
        with Sweeper(backend(args)) as sweeper:
            monte_carlo(task, nominal, planned, samples, spread.laps, sweeper)
    print(f"Monte Carlo: {args.samples} samples x {len(planned)} motions in "
          f"{time.perf_counter() - start:.1f} s on {sweeper.backend.describe()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
