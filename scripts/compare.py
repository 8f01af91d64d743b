"""The report the thesis ends with, for one task: optimised vs ABB same plane vs
ABB horizontal, planned and executed energy per lap and per second, savings,
yearly cost and CO2.

    python scripts/compare.py [--task NAME|FILE] [--result DIR] [--execution FILE]

Plans the task first if DIR/result.yaml does not exist (default DIR
results/<task>), executes the three motions (the baselines at the plan's lap
time unless the settings fix it), prints the table and writes
DIR/comparison.yaml and DIR/comparison.png, each atomically. Exit 0 done;
1 planning failed; 2 bad input; 130 interrupted (nothing written).
"""

import argparse
import sys

import yaml

from irb_drake.execution.diagram import execute
from irb_drake.execution.motions import comparison, load_plan_record, motions
from irb_drake.execution.settings import DEFAULT_EXECUTION_FILE, load_execution
from irb_drake.output.arguments import (
    add_result_argument,
    add_task_argument,
    exit_codes,
    result_folder,
)
from irb_drake.output.comparison_report import comparison_table, plot_comparison
from irb_drake.output.files import OutputError
from irb_drake.output.plan_report import plan_folder, plan_unless_present
from irb_drake.planning.search import PlanningError
from irb_drake.planning.task import load_task
from irb_drake.robot.typed_yaml import ConfigError


def main() -> int:
    parser = argparse.ArgumentParser(
        description="The report the thesis ends with: optimised vs ABB same plane vs ABB "
                    "horizontal, energy, savings, yearly cost and CO2.")
    add_task_argument(parser)
    add_result_argument(parser, planned_first=True)
    parser.add_argument("--execution", default=str(DEFAULT_EXECUTION_FILE),
                        help="execution settings file (default: the package's execution.yaml)")
    args = parser.parse_args()
    with exit_codes(bad_input=(ConfigError, OutputError), failed=(PlanningError,),
                    interrupted="no comparison written"):
        task = load_task(args.task)
        settings = load_execution(args.execution)
        result_dir = result_folder(args.result, task)
        folder = plan_folder(result_dir, task)
        plan_unless_present(task, result_dir, folder)
        record = load_plan_record(result_dir)
        executions = [execute(task, settings, m, 1) for m in motions(task, settings, record, 1)]
    table = comparison(settings, executions)
    table["task"] = task.name
    print(comparison_table(table))
    folder.claim()
    folder.write_text("comparison.yaml", yaml.safe_dump(table, sort_keys=False))
    folder.write_with("comparison.png", lambda path: plot_comparison(table, path))
    print(f"wrote {result_dir / 'comparison.yaml'} and comparison.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
