"""Monte Carlo robustness: the optimised motion and the ABB baselines the arm
can make, executed on robots drawn around the data file the plan was made with.

    python scripts/robustness.py [--task NAME|FILE] [--samples N] [--seed S]
                                 [--settings FILE] [--execution FILE] [--result DIR]
                                 [--out DIR] [--jobs J] [--scheduler tcp://HOST:PORT]

Uses the plan of DIR/result.yaml (default results/<task>; planned first if
there is none). Per sample (default 200), the simulated robot's masses,
centres of mass, friction and payload are drawn from the distributions of
the settings (default: the package's robustness.yaml), from the seed; the
three motions run on it, the samples in parallel on J local processes or on
a Dask cluster. Prints each motion's executed energy per lap and per
second, lap time, TCP error and torque-bound excess, and how often and by
how much the optimised motion beats each baseline; writes
OUT/robustness.yaml, OUT/samples.csv and OUT/robustness.png, each
atomically (default OUT: DIR/robustness). Exit 0 done; 1 planning failed;
2 bad input; 130 interrupted (nothing written).
"""

import argparse
import time
from pathlib import Path

import yaml

from irb_drake.commands.arguments import (
    add_backend_arguments,
    add_execution_argument,
    add_result_argument,
    add_task_argument,
    backend,
    exit_codes,
    non_negative_int,
    positive_int,
    result_folder,
    writing,
)
from irb_drake.execution.robustness import draw_samples, monte_carlo
from irb_drake.formats.settings_files import (
    DEFAULT_ROBUSTNESS_FILE,
    load_execution,
    load_robustness,
)
from irb_drake.formats.task_file import load_task
from irb_drake.output.files import OutputError, ResultFolder
from irb_drake.output.progress import ProgressLine
from irb_drake.output.robustness_report import (
    plot_robustness,
    robustness_dict,
    samples_table,
)
from irb_drake.planning.optimiser.search import PlanningError
from irb_drake.planning.optimiser.sweep import BackendError, Sweeper, SweepError
from irb_drake.robot.typed_yaml import ConfigError
from irb_drake.workflow.baselines import compared_motions
from irb_drake.workflow.plans import plan_folder, read_back

SAMPLES = 200


def main() -> int:
    parser = argparse.ArgumentParser(
        description="Monte Carlo robustness: the optimised motion and the baselines the "
                    "arm can make on robots drawn around the data file.")
    add_task_argument(parser)
    parser.add_argument("--samples", type=positive_int, default=SAMPLES,
                        help=f"robots drawn (default {SAMPLES})")
    parser.add_argument("--seed", type=non_negative_int,
                        help="seed of the draw (default: the settings')")
    parser.add_argument("--settings", default=str(DEFAULT_ROBUSTNESS_FILE),
                        help="the distributions (default: the package's robustness.yaml)")
    add_execution_argument(parser)
    add_result_argument(parser, planned_first=True)
    parser.add_argument("--out", type=Path, help="output folder (default <result>/robustness)")
    add_backend_arguments(parser, "samples")
    args = parser.parse_args()
    with exit_codes(bad_input=(ConfigError, OutputError, BackendError),
                    failed=(PlanningError, SweepError)):
        task = load_task(args.task)
        settings = load_robustness(args.settings)
        execution = load_execution(args.execution)
        result_dir = result_folder(args.result, task)
        out = ResultFolder(args.out or result_dir / "robustness").claim()
        seed = settings.seed if args.seed is None else args.seed
        with Sweeper(backend(args)) as sweeper:
            record, _ = read_back(task, result_dir, plan_folder(result_dir, task), sweeper)
            _, planned = compared_motions(task, execution, record, settings.laps)
            samples = draw_samples(settings, args.samples, seed)
            start = time.perf_counter()
            results = monte_carlo(task, execution, planned, samples, settings.laps, sweeper,
                                  ProgressLine("Monte Carlo", "samples"))
            wall = time.perf_counter() - start
    table = robustness_dict(task.name, settings, seed, len(samples), results, wall,
                            sweeper.backend.describe())
    print(f"{len(samples)} samples x {len(planned)} motions in {wall:.1f} s on "
          f"{sweeper.backend.describe()}")
    for name, row in table["motions"].items():
        e, p, lap = row["energy_per_lap_J"], row["energy_per_second_W"], row["lap_time_s"]
        err, excess = row["rms_tcp_error_m"], row["torque_excess_Nm"]
        print(f"  {name:15s} energy/lap {e['mean']:8.3f} J (p5-p95 {e['p5']:.2f}-{e['p95']:.2f})"
              f"  {p['mean']:7.3f} W  lap {lap['mean']:.3f} s  RMS TCP error "
              f"{1e3 * err['mean']:.3f} mm  torque excess max {excess['max']:.2f} N m"
              + (f"  ({row['stalled']} stalled, left out)" if row["stalled"] else ""))
    for key, row in table["savings_percent"].items():
        print(f"  saving {key}: mean {row['mean']:+.2f} % (p5 {row['p5']:+.2f}, p95 "
              f"{row['p95']:+.2f}); optimised better in {100 * row['beats_fraction']:.0f} %")
    with writing(out):
        out.write_text("robustness.yaml", yaml.safe_dump(table, sort_keys=False))
        out.write_text("samples.csv", samples_table(samples, results))
        out.write_with("robustness.png", lambda path: plot_robustness(samples, results, path))
    print(f"wrote {out.path}/robustness.yaml, samples.csv and robustness.png")
    return 0
