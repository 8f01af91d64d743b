"""Evaluates a given plan without optimising it.

    python scripts/evaluate.py --task NAME|FILE --alpha-deg A --x-c X --z-c Z
                               --coefficients a0,a1,... [--gamma-deg G] [--y-c Y]

Prints the lap time, the energy (true and with the penalised friction), the
energy per joint and every constraint's worst margin on the dense check grid.
Exit 0: feasible; 1: some constraint violated; 2: bad input.
"""

import argparse
import math
import sys

from irb_drake.planning.constraints import UNITS
from irb_drake.planning.paths import Placement
from irb_drake.planning.evaluation import evaluate_plan
from irb_drake.planning.program import FEASIBILITY_TOLERANCE
from irb_drake.planning.task import DEFAULT_TASK, TaskError, load_task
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
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default=DEFAULT_TASK)
    parser.add_argument("--alpha-deg", type=finite, required=True)
    parser.add_argument("--x-c", type=finite, required=True, help="[m]")
    parser.add_argument("--z-c", type=finite, required=True, help="[m]")
    parser.add_argument("--gamma-deg", type=finite, help="default: the task's value")
    parser.add_argument("--y-c", type=finite, help="[m], default: the task's value")
    parser.add_argument("--coefficients", type=coefficient_list, required=True,
                        help="a0,a1,... of the velocity profile (4.16) [rad/s]")
    args = parser.parse_args()
    try:
        task = load_task(args.task)
        fixed = {v.name: v.value for v in task.placement}
        gamma = math.radians(args.gamma_deg) if args.gamma_deg is not None else fixed["gamma"]
        placement = Placement(alpha=math.radians(args.alpha_deg), gamma=gamma, x_c=args.x_c,
                              y_c=args.y_c if args.y_c is not None else fixed["y_c"],
                              z_c=args.z_c)
        result = evaluate_plan(task, placement, args.coefficients)
    except (TaskError, UnreachableError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"lap time            {result.lap_time:.4f} s")
    print(f"energy (true)       {result.energy:.3f} J  ({task.power.name})")
    print(f"energy (penalised)  {result.energy_penalised:.3f} J")
    print("energy per joint    " + ", ".join(f"{e:.3f}" for e in result.energy_per_joint) + " J")
    print("constraint           worst margin (< 0: violated)")
    for name, check in result.checks.items():
        flag = "" if check.max_violation <= FEASIBILITY_TOLERANCE else "  VIOLATED"
        print(f"  {name:20s} {check.worst_margin:12.6g} {UNITS[name]}{flag}")
    return 0 if result.feasible else 1


if __name__ == "__main__":
    sys.exit(main())
