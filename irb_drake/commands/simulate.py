"""Executes a plan and the ABB baselines the arm can make in the Drake Diagram
and measures them.

    python scripts/simulate.py [--task NAME|FILE] [--result DIR] [--laps K] [--html]
                               [--execution FILE] [--mass-scale S] [--friction-scale S]
                               [--time-keeping K]

Reads DIR/result.yaml (from scripts/optimize.py; default DIR results/<task>)
and writes DIR/execution/: execution.yaml, log_<motion>.csv, execution.png
(and animation.html with --html), each file atomically and nothing else. A
baseline the arm cannot make (docs/method.md §5.2) is named in one line with
the limits it breaks and not executed.

A DIR holding a cycle's plan (cycle.yaml, from scripts/cycle.py) executes
the planned cycle and the programmer's cycles the arm can make, once each
by the clock (--task is not read; --laps and --time-keeping are refused;
a planned cycle that is no motion the arm can make is refused unless
--allow-infeasible, a programmer's is named and not executed), and writes
DIR/execution/: execution.yaml (each segment's planned and executed energy
and tracking error), log_<cycle>.csv, tracking.png (and animation.html).

Exit 0 done; 1 a simulation stalled (its step below simulation.min_step_s);
2 bad input; 130 interrupted (nothing written).
"""

import argparse
import dataclasses

from irb_drake.commands.arguments import (
    add_allow_infeasible_argument,
    add_execution_argument,
    add_result_argument,
    add_task_argument,
    count_up_to,
    exit_codes,
    positive_float,
    result_folder,
)
from irb_drake.execution.diagram import SimulationStalled, execute
from irb_drake.execution.settings import with_plant_error
from irb_drake.formats.settings_files import load_execution
from irb_drake.formats.task_file import load_task
from irb_drake.output.cycle_execution_report import write_cycle_execution
from irb_drake.output.execution_report import write_execution
from irb_drake.output.files import OutputError, ResultFolder
from irb_drake.robot.kinematics import UnreachableError
from irb_drake.robot.typed_yaml import ConfigError
from irb_drake.workflow.baselines import compared_motions
from irb_drake.workflow.cycles import (
    cycle_given,
    executed,
    read_checked,
    refuse_task_options,
)
from irb_drake.workflow.plans import read_back

# The most laps a run simulates: about a minute of wall time per motion
# (a lap of circle_r15 runs about 20 times faster than real time).
MAX_LAPS = 100


def fraction(text):
    value = float(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"must be in [0, 1], got {text}")
    return value


def main() -> int:
    parser = argparse.ArgumentParser(
        description="Executes a plan and the ABB baselines the arm can make in the Drake "
                    "Diagram and measures them.")
    add_task_argument(parser)
    add_result_argument(parser)
    parser.add_argument("--laps", type=count_up_to(MAX_LAPS), default=1,
                        help=f"laps of each motion, at most {MAX_LAPS} (default 1)")
    parser.add_argument("--html", action="store_true",
                        help="also write animation.html, a Meshcat recording")
    add_execution_argument(parser)
    add_allow_infeasible_argument(parser, "execute, recording in execution.yaml what it breaks,")
    parser.add_argument("--mass-scale", type=positive_float,
                        help="the simulated robot's masses times this (model error)")
    parser.add_argument("--friction-scale", type=positive_float,
                        help="the simulated robot's friction times this (model error)")
    parser.add_argument("--time-keeping", type=fraction,
                        help="time-keeping gain of the optimised motion, 0..1 (default: "
                             "the settings' controller.time_keeping_gain)")
    args = parser.parse_args()
    if cycle_given(args.result):
        return _simulate_cycle(args)
    with exit_codes(bad_input=(ConfigError, OutputError, UnreachableError)):
        task = load_task(args.task)
        settings = with_plant_error(load_execution(args.execution), args.mass_scale,
                                    args.friction_scale)
        if args.time_keeping is not None:
            settings = dataclasses.replace(settings, controller=dataclasses.replace(
                settings.controller, time_keeping_gain=args.time_keeping))
        result_dir = result_folder(args.result, task)
        plan, breaks = read_back(task, result_dir, allow_infeasible=args.allow_infeasible)
        folder = ResultFolder(result_dir).claim()
        ResultFolder(result_dir / "execution").check()
    with exit_codes(bad_input=(), failed=(SimulationStalled,)):
        _, all_motions = compared_motions(task, settings, plan, args.laps)
        executions = []
        print(f"{'motion':28s} {'planned J':>10s} {'executed J/lap':>15s} {'W':>7s} "
              f"{'lap s':>7s} {'window':>7s} {'RMS mm':>8s} {'max mm':>8s} {'RTF':>6s}  "
              f"torque bounds")
        tolerance = settings.simulation.lap_window_tolerance_s
        for motion in all_motions:
            e = execute(task, settings, motion, args.laps)
            executions.append(e)
            per_lap = ", ".join(f"{x:.3f}" for x in e.energy_per_lap) or "lap not completed"
            bounds = ("EXCEEDED by " + ", ".join(f"{x:.1f}" for x in e.torque_excess) + " N m"
                      if e.torque_bound_exceeded else "kept")
            print(f"{e.name:28s} {e.planned_energy:10.3f} {per_lap:>15s} "
                  f"{e.energy_per_second:7.3f} {e.mean_lap_time:7.3f} "
                  f"{'inside' if e.within(task.lap_window, tolerance) else 'OUTSIDE':>7s} "
                  f"{e.rms_tcp_error * 1e3:8.3f} {e.max_tcp_error * 1e3:8.3f} "
                  f"{e.real_time_factor:6.1f}  {bounds}", flush=True)
        html = None
        if args.html:
            from irb_drake.output.animation import animation_html
            html = animation_html(task, executions, {m.name: m.placement for m in all_motions})
    print(f"lap window of the task: {task.lap_window.min:g}..{task.lap_window.max:g} s")
    with exit_codes(bad_input=(OutputError,)):
        out = write_execution(task, settings, executions, folder, html, breaks)
    print(f"wrote {out}/")
    return 0


def _simulate_cycle(args: argparse.Namespace) -> int:
    """The cycle's folder --result names: the planned cycle and the
    programmer's executed, into DIR/execution/ (output/cycle_execution_report.py)."""
    with exit_codes(bad_input=(ConfigError, OutputError)):
        refuse_task_options(laps=args.laps != 1, time_keeping=args.time_keeping is not None)
        settings = with_plant_error(load_execution(args.execution), args.mass_scale,
                                    args.friction_scale)
        record, breaks = read_checked(args.result, args.allow_infeasible)
        folder = ResultFolder(args.result).claim()
        ResultFolder(args.result / "execution").check()
    # (A cycle run with --allow-infeasible whose bead's profile stops, or whose
    # point is out of reach, has no motion: bad input, one line.)
    with exit_codes(bad_input=(ValueError, UnreachableError), failed=(SimulationStalled,)):
        executions = executed(record, settings)
        html = None
        if args.html:
            from irb_drake.output.animation import cycle_animation_html
            plan = executions[0]
            html = cycle_animation_html(record.cycle, plan.t, plan.q, record.plan.placement)
    with exit_codes(bad_input=(OutputError,)):
        out = write_cycle_execution(record.cycle, settings, executions, folder, html, breaks)
    print(f"wrote {out}/")
    return 0
