"""The report a plan ends with: the optimised motion against the ABB baselines
the arm can make -- energy per lap and per second, savings, where they come
from, yearly energy, cost and CO2.

    python scripts/compare.py [--task NAME|FILE] [--result DIR] [--execution FILE]
                              [--current KEY=VALUE,...] [--robustness N]
                              [--jobs J] [--scheduler tcp://HOST:PORT]

Plans the task first if DIR/result.yaml does not exist (default DIR
results/<task>). The baselines (docs/method.md §5.2) -- the optimised
placement at constant speed, the horizontal plane around the plan's centre
(or, where the arm cannot make that, the least-energy flat placement it can),
and the cell's current placement if given (--current, else the task's
current_placement) -- are checked on the dense grid against the arm's
physical limits; one that breaks them is named in one line and listed, never
the base of a saving. Executes the rest (the baselines at the plan's lap time
unless the settings fix it), prints the table and the waterfall, and with
--robustness N the Monte Carlo of N drawn robots; writes DIR/comparison.yaml
and DIR/comparison.png, each atomically (a Monte Carlo sample whose
simulation stalls is left out of the statistics and counted). Exit 0 done;
1 planning failed or a simulation stalled; 2 bad input; 130 interrupted
(nothing written). A DIR holding a cycle's plan (cycle.yaml, from
scripts/cycle.py) executes the planned cycle and the programmer's cycles the
arm can make and writes DIR/comparison.yaml and comparison.png: each
cycle's planned and executed energy (beads and moves), the saving against
each programmer's cycle (--current and --robustness are refused).
"""

import argparse
import time

import yaml

from irb_drake.commands.arguments import (
    add_backend_arguments,
    add_execution_argument,
    add_result_argument,
    add_task_argument,
    backend,
    exit_codes,
    placement_values,
    positive_int,
    result_folder,
    writing,
)
from irb_drake.execution.comparison import comparison
from irb_drake.execution.diagram import SimulationStalled, execute
from irb_drake.execution.motions import OPTIMISED, PROFILE_AT_BASELINE, motions
from irb_drake.execution.robustness import draw_samples, monte_carlo, summary
from irb_drake.formats.settings_files import (
    DEFAULT_ROBUSTNESS_FILE,
    load_execution,
    load_robustness,
)
from irb_drake.formats.task_file import load_task
from irb_drake.output.comparison_report import comparison_table, plot_comparison
from irb_drake.output.cycle_execution_report import (
    cycle_comparison,
    cycle_comparison_table,
    plot_cycle_comparison,
)
from irb_drake.output.files import OutputError, ResultFolder
from irb_drake.output.progress import ProgressLine
from irb_drake.planning.optimiser.search import PlanningError
from irb_drake.planning.optimiser.sweep import BackendError, Sweeper, SweepError
from irb_drake.robot.kinematics import UnreachableError
from irb_drake.robot.typed_yaml import ConfigError
from irb_drake.workflow.baselines import compared_motions, profile_at_baseline
from irb_drake.workflow.cycles import (
    cycle_given,
    executed,
    read_checked,
    refuse_task_options,
)
from irb_drake.workflow.plans import plan_folder, read_back


def main() -> int:
    parser = argparse.ArgumentParser(
        description="The optimised motion against the ABB baselines the arm can make: "
                    "energy, savings and where they come from, yearly energy, cost and CO2.")
    add_task_argument(parser)
    add_result_argument(parser, planned_first=True)
    add_execution_argument(parser)
    parser.add_argument("--current", type=placement_values, metavar="KEY=VALUE,...",
                        help="the cell's current placement, a third baseline: alpha_deg, "
                             "beta_deg, gamma_deg, x_c_m, y_c_m, z_c_m (default: the task's "
                             "current_placement, if any)")
    parser.add_argument("--robustness", type=positive_int, metavar="N",
                        help="also run the Monte Carlo of N robots drawn around the data "
                             "file (the package's robustness.yaml) on the compared motions")
    add_backend_arguments(parser, "Monte Carlo samples")
    args = parser.parse_args()
    if cycle_given(args.result):
        return _compare_cycle(args)
    with exit_codes(bad_input=(ConfigError, OutputError, BackendError, UnreachableError),
                    failed=(PlanningError, SweepError, SimulationStalled)):
        task = load_task(args.task)
        settings = load_execution(args.execution)
        spread = load_robustness(DEFAULT_ROBUSTNESS_FILE) if args.robustness else None
        result_dir = result_folder(args.result, task)
        folder = plan_folder(result_dir, task)
        with Sweeper(backend(args)) as sweeper:
            record, _ = read_back(task, result_dir, folder, sweeper)
            baselines, compared = compared_motions(task, settings, record, 1, args.current)
            step = profile_at_baseline(task, settings, record, 1)
            executions = [execute(task, settings, m, 1)
                          for m in compared + ([step] if step else [])]
            roles = {OPTIMISED: "the plan" + (f" ({record.delivered.value.replace('_', ' ')})"
                                              if record.delivered else ""),
                     PROFILE_AT_BASELINE: "the optimised profile at the plan's placement at "
                                          "the baseline's lap time (a step of the waterfall)"}
            table = comparison(settings, compared + ([step] if step else []), executions,
                               baselines, roles)
            table["task"] = task.name
            if spread is not None:
                drawn = draw_samples(spread, args.robustness)
                start = time.perf_counter()
                results = monte_carlo(task, settings,
                                      motions(task, settings, record, spread.laps, baselines),
                                      drawn, spread.laps, sweeper,
                                      ProgressLine("Monte Carlo", "samples"))
                stats = summary(results)
                table["robustness"] = {
                    "samples": len(drawn), "seed": spread.seed, "laps": spread.laps,
                    "savings_percent": stats["savings_percent"],
                    "stalled": {n: m["stalled"] for n, m in stats["motions"].items()},
                    "wall_time_s": round(time.perf_counter() - start, 1)}
    print(comparison_table(table))
    with writing(folder):
        folder.write_text("comparison.yaml", yaml.safe_dump(table, sort_keys=False))
        folder.write_with("comparison.png", lambda path: plot_comparison(table, path))
    print(f"wrote {result_dir / 'comparison.yaml'} and comparison.png")
    return 0


def _compare_cycle(args: argparse.Namespace) -> int:
    """The cycle's folder --result names: the planned cycle against the
    programmer's, executed (output/cycle_execution_report.py)."""
    with exit_codes(bad_input=(ConfigError, OutputError)):
        refuse_task_options(current=args.current is not None,
                            robustness=args.robustness is not None)
        settings = load_execution(args.execution)
        record, _ = read_checked(args.result)
        folder = ResultFolder(args.result).claim()
    with exit_codes(bad_input=(), failed=(SimulationStalled,)):
        table = cycle_comparison(record.cycle, executed(record, settings), record.infeasible)
    print(cycle_comparison_table(table))
    with writing(folder):
        folder.write_text("comparison.yaml", yaml.safe_dump(table, sort_keys=False))
        folder.write_with("comparison.png", lambda path: plot_cycle_comparison(table, path))
    print(f"wrote {args.result / 'comparison.yaml'} and comparison.png")
    return 0
