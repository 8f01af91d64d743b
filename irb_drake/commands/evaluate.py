"""Evaluates a given plan without optimising it.

    python scripts/evaluate.py --task NAME|FILE --alpha-deg A --x-c X --z-c Z
                               --coefficients a0,a1,... [--beta-deg B] [--gamma-deg G]
                               [--y-c Y]

Prints the lap time, the energy (true and with the penalised friction), the
energy per joint, every constraint's worst margin on the dense check grid
and a verdict. Exit 0: feasible; 1: some constraint violated; 2: bad input.
"""

import argparse
import math

from irb_drake.commands.arguments import (
    add_task_argument,
    exit_codes,
)
from irb_drake.formats.task_file import load_task
from irb_drake.planning.optimiser.evaluation import check_grid_points, evaluate_plan
from irb_drake.planning.optimiser.program import FEASIBILITY_TOLERANCE
from irb_drake.planning.problem.constraints import UNITS
from irb_drake.planning.problem.placement import (
    COORDINATES,
    Placement,
    placement_from_record,
    placement_record,
)
from irb_drake.planning.problem.task import TaskError
from irb_drake.robot.kinematics import UnreachableError


def coefficient_list(text: str) -> list[float]:
    try:
        values = [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a comma-separated list of numbers: {text!r}")
    if not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"coefficients must be finite: {text!r}")
    return values


def finite(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text}")
    return value


def main() -> int:
    parser = argparse.ArgumentParser(description="Evaluates a given plan without optimising it.")
    add_task_argument(parser)
    parser.add_argument("--alpha-deg", type=finite, required=True,
                        help="tilt alpha of the path plane [deg]")
    parser.add_argument("--x-c", type=finite, required=True, help="centre x [m]")
    parser.add_argument("--z-c", type=finite, required=True, help="centre z [m]")
    parser.add_argument("--beta-deg", type=finite,
                        help="in-plane turn beta of the shape [deg] (default: the task's value)")
    parser.add_argument("--gamma-deg", type=finite,
                        help="second tilt gamma [deg] (default: the task's value)")
    parser.add_argument("--y-c", type=finite, help="centre y [m] (default: the task's value)")
    parser.add_argument("--spin-deg", type=finite,
                        help="the tool's spin about its axis [deg] (model arm6; default: the "
                             "task's value)")
    parser.add_argument("--coefficients", type=coefficient_list, required=True,
                        help="a0,a1,... of the velocity profile (4.16) [rad/s], as many as "
                             "the task's profile.order")
    args = parser.parse_args()
    with exit_codes(bad_input=(TaskError, UnreachableError, ValueError)):
        task = load_task(args.task)
        if len(args.coefficients) != task.profile.order:
            raise TaskError(f"--coefficients: {len(args.coefficients)} given, but the task's "
                            f"{task.profile.kind.value} profile has {task.profile.order}")
        # The options in the placement's file units (degrees, metres), the task's
        # values where one is not given, converted by the placement's one door.
        given = {"alpha": args.alpha_deg, "beta": args.beta_deg, "gamma": args.gamma_deg,
                 "x_c": args.x_c, "y_c": args.y_c, "z_c": args.z_c, "spin": args.spin_deg}
        record = placement_record(Placement(**{v.name: v.value for v in task.placement}))
        placement = placement_from_record(record | {
            COORDINATES[name].key: value for name, value in given.items() if value is not None})
        result = evaluate_plan(task, placement, args.coefficients)
    print(f"lap time            {result.lap_time:.4f} s")
    print(f"energy (true)       {result.energy:.3f} J  ({task.power.name})")
    print(f"energy (penalised)  {result.energy_penalised:.3f} J")
    print("energy per joint    " + ", ".join(f"{e:.3f}" for e in result.energy_per_joint) + " J")
    print("constraint           worst margin (< 0: violated)")
    violated = []
    for name, check in result.checks.items():
        flag = f"  ({check.detail})" if check.detail else ""
        if check.max_violation > FEASIBILITY_TOLERANCE:
            flag = "  VIOLATED" + flag
            violated.append(f"{name}: {check.detail}" if check.detail else
                            f"{name} by {check.max_violation:.3g} {UNITS[name]}")
        print(f"  {name:20s} {check.worst_margin:12.6g} {UNITS[name]}{flag}")
    grid = f"on the dense grid of {check_grid_points(task)} points, tolerance " \
           f"{FEASIBILITY_TOLERANCE:g} in each constraint's unit"
    if violated:
        print(f"verdict: INFEASIBLE {grid}: " + "; ".join(violated))
        return 1
    print(f"verdict: feasible {grid}")
    return 0
