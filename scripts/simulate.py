"""Executes a plan and both ABB baselines in the Drake Diagram and measures them.

    python scripts/simulate.py [--task NAME|FILE] [--result DIR] [--laps K] [--html]
                               [--execution FILE] [--mass-scale S] [--friction-scale S]

Reads DIR/result.yaml (from scripts/optimize.py; default DIR results/<task>)
and writes DIR/execution/: execution.yaml, log_<motion>.csv, execution.png
(and animation.html with --html). Exit 0 done; 2 bad input.
"""

import argparse
import sys
from pathlib import Path

from irb_drake.execution.diagram import execute
from irb_drake.execution.motions import load_plan_record, motions
from irb_drake.execution.settings import (
    DEFAULT_EXECUTION_FILE,
    load_execution,
    with_plant_error,
)
from irb_drake.output.execution_report import write_execution
from irb_drake.planning.task import DEFAULT_TASK, load_task
from irb_drake.robot.typed_yaml import ConfigError


def positive(kind):
    def parse(text):
        value = kind(text)
        if not value > 0:
            raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
        return value
    return parse


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default=DEFAULT_TASK)
    parser.add_argument("--result", type=Path, help="directory of result.yaml")
    parser.add_argument("--laps", type=positive(int), default=1)
    parser.add_argument("--html", action="store_true", help="also write animation.html")
    parser.add_argument("--execution", default=str(DEFAULT_EXECUTION_FILE))
    parser.add_argument("--mass-scale", type=positive(float), help="plant mass factor")
    parser.add_argument("--friction-scale", type=positive(float), help="plant friction factor")
    args = parser.parse_args()
    try:
        task = load_task(args.task)
        settings = with_plant_error(load_execution(args.execution), args.mass_scale,
                                    args.friction_scale)
        result_dir = args.result or Path("results") / task.name
        plan = load_plan_record(result_dir)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    executions = []
    print(f"{'motion':16s} {'planned J':>10s} {'executed J/lap':>15s} {'RMS mm':>8s} "
          f"{'max mm':>8s} {'RTF':>6s}  torque bounds")
    all_motions = motions(task, settings, plan, args.laps)
    for motion in all_motions:
        e = execute(task, settings, motion, args.laps)
        executions.append(e)
        per_lap = ", ".join(f"{x:.3f}" for x in e.energy_per_lap) or "lap not completed"
        bounds = ("EXCEEDED by " + ", ".join(f"{x:.1f}" for x in e.torque_excess) + " N m"
                  if e.torque_bound_exceeded else "kept")
        print(f"{e.name:16s} {e.planned_energy:10.3f} {per_lap:>15s} "
              f"{e.rms_tcp_error * 1e3:8.3f} {e.max_tcp_error * 1e3:8.3f} "
              f"{e.real_time_factor:6.1f}  {bounds}", flush=True)
    html = None
    if args.html:
        from irb_drake.output.animation import animation_html
        html = animation_html(task, executions, {m.name: m.placement for m in all_motions})
    write_execution(settings, executions, result_dir, html)
    print(f"wrote {result_dir / 'execution'}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
