"""Writes the ABB baseline as a RAPID module and the optimised trajectory as
a joint table (theta, q, q_dot per controller sample).

    python scripts/export_rapid.py [--task NAME|FILE] [--result DIR] [--out DIR]

Reads DIR/result.yaml (default results/<task>); writes OUT/baseline.mod and
OUT/optimised_joint_table.csv (default OUT = the result directory).
"""

import argparse
import sys
from pathlib import Path

from irb_drake.execution.baseline import baseline_placements
from irb_drake.execution.motions import load_plan_record
from irb_drake.execution.settings import DEFAULT_EXECUTION_FILE, load_execution
from irb_drake.output.files import write_table
from irb_drake.output.plan_report import joint_table
from irb_drake.output.rapid import rapid_module
from irb_drake.planning.task import DEFAULT_TASK, load_task
from irb_drake.robot.kinematics import UnreachableError
from irb_drake.robot.typed_yaml import ConfigError


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default=DEFAULT_TASK)
    parser.add_argument("--result", type=Path)
    parser.add_argument("--out", type=Path)
    parser.add_argument("--execution", default=str(DEFAULT_EXECUTION_FILE))
    args = parser.parse_args()
    try:
        task = load_task(args.task)
        settings = load_execution(args.execution)
        result_dir = args.result or Path("results") / task.name
        plan = load_plan_record(result_dir)
        r = settings.rapid
        module = rapid_module(task.robot, task.path, baseline_placements(plan.placement),
                              r.speed, r.zone, r.tool, r.segment_time_s)
    except (ConfigError, UnreachableError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out = args.out or result_dir
    out.mkdir(parents=True, exist_ok=True)
    (out / "baseline.mod").write_text(module)
    write_table(out / "optimised_joint_table.csv",
                *joint_table(task, plan.placement, plan.coefficients, settings.controller.period_s))
    print(f"wrote {out / 'baseline.mod'} and {out / 'optimised_joint_table.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
