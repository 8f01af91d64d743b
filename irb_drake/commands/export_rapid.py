"""Writes the ABB baseline as a RAPID module and the optimised trajectory as
a joint table (theta and the six axes' angles and speeds, in degrees and radians, per
controller sample).

    python scripts/export_rapid.py [--task NAME|FILE] [--result DIR] [--out DIR]
                                   [--execution FILE] [--name PREFIX] [--no-main]

Reads DIR/result.yaml (default results/<task>); writes OUT/baseline.mod and
OUT/optimised_joint_table.csv, each atomically (default OUT = the result
folder). The module has a work object, targets and two procedures per
baseline the arm can make (docs/method.md §5.2; one it cannot make is named
in one line and gets none): ``<prefix>_<baseline>_lap``, the moves of one lap
for the task's shape, each with its share of the baseline's lap time (the
plan's, unless the settings fix it), and ``<prefix>_<baseline>``, which goes
to the start once and runs laps without stopping; ``main`` runs the first.
Every name the module declares starts with the prefix (default: the task's
name), so that modules of two tasks load into one controller task; leave
out ``main`` (--no-main) of all but one of them. A DIR holding a cycle's
plan (cycle.yaml, from scripts/cycle.py; six axes) gives OUT/cycle.mod, one
module for the whole cycle (output/rapid.py, cycle_module), and
OUT/cycle_joint_table.csv, the planned cycle's joints per controller sample.
Exit 0 done; 2 bad input.
"""

import argparse
from pathlib import Path

from irb_drake.commands.arguments import (
    add_allow_infeasible_argument,
    add_execution_argument,
    add_result_argument,
    add_task_argument,
    exit_codes,
    result_folder,
    writing,
)
from irb_drake.execution.settings import baseline_lap_time
from irb_drake.formats.settings_files import load_execution
from irb_drake.formats.task_file import load_task
from irb_drake.output.cycle_report import CYCLE_JOINT_TABLE, CYCLE_MODULE, cycle_joint_table
from irb_drake.output.files import OutputError, ResultFolder, table_text
from irb_drake.output.plan_report import joint_table
from irb_drake.output.rapid import RapidStyle, cycle_module, rapid_module, rapid_prefix
from irb_drake.planning.studies.cycle import cycle_motion
from irb_drake.robot.kinematics import UnreachableError
from irb_drake.robot.typed_yaml import ConfigError
from irb_drake.workflow.baselines import chosen_baselines
from irb_drake.workflow.cycles import cycle_given, read_checked
from irb_drake.workflow.plans import read_back


def main() -> int:
    parser = argparse.ArgumentParser(
        description="Writes the ABB baseline as a RAPID module and the optimised trajectory "
                    "as a joint table.")
    add_task_argument(parser)
    add_result_argument(parser)
    parser.add_argument("--out", type=Path, help="output folder (default: the result folder)")
    add_execution_argument(parser)
    add_allow_infeasible_argument(parser, "export")
    parser.add_argument("--name", help="the prefix of every name the module declares "
                        "(default: the task's name, made a RAPID identifier)")
    parser.add_argument("--no-main", action="store_true",
                        help="no main procedure (a controller task has one main: keep the "
                             "one of one module)")
    args = parser.parse_args()
    if cycle_given(args.result):
        return _export_cycle(args)
    with exit_codes(bad_input=(ConfigError, OutputError, UnreachableError, ValueError)):
        task = load_task(args.task)
        settings = load_execution(args.execution)
        result_dir = result_folder(args.result, task)
        plan, _ = read_back(task, result_dir, allow_infeasible=args.allow_infeasible)
        folder = ResultFolder(args.out or result_dir).claim()
        style = RapidStyle.of(settings.rapid)
        prefix = args.name if args.name is not None else rapid_prefix(task.name)
        baselines = chosen_baselines(task, settings, plan)
        placements = {b.name: b.placement for b in baselines if b.feasible}
        # The tool the arm holds to the path, if any, held as its plan holds it (output/rapid.py).
        held = task.arm.held
        module = rapid_module(task.robot, task.path, placements, style,
                              baseline_lap_time(settings, plan.lap_time), prefix,
                              with_main=not args.no_main, held=held)
        table = joint_table(task, plan.placement, plan.coefficients, settings.controller.period_s)
    with writing(folder):
        folder.write_text("baseline.mod", module)
        folder.write_text("optimised_joint_table.csv", table_text(*table))
    print(f"wrote {folder.path / 'baseline.mod'} and {folder.path / 'optimised_joint_table.csv'}")
    return 0


def _export_cycle(args: argparse.Namespace) -> int:
    """The cycle's folder --result names: OUT/cycle.mod, one module for the
    whole planned cycle, and OUT/cycle_joint_table.csv."""
    with exit_codes(bad_input=(ConfigError, OutputError, UnreachableError, ValueError)):
        settings = load_execution(args.execution)
        record, _ = read_checked(args.result, args.allow_infeasible)
        folder = ResultFolder(args.out or args.result).claim()
        cycle, plan = record.cycle, record.plan
        prefix = args.name if args.name is not None else rapid_prefix(cycle.name)
        module = cycle_module(cycle, plan.placement, plan.segments, RapidStyle.of(settings.rapid),
                              prefix, with_main=not args.no_main)
        table = cycle_joint_table(cycle_motion(cycle, plan.placement, plan.segments,
                                               settings.controller.period_s))
    with writing(folder):
        folder.write_text(CYCLE_MODULE, module)
        folder.write_text(CYCLE_JOINT_TABLE, table_text(*table))
    print(f"wrote {folder.path / CYCLE_MODULE} and {folder.path / CYCLE_JOINT_TABLE}")
    return 0
