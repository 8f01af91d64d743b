"""Plans a work cycle: the part's placement, each bead's profile and
direction, the moves between the beads, their order and time split.

    python scripts/cycle.py [--cycle NAME|FILE] [--out DIR] [--html] [--jobs J]
                            [--scheduler tcp://HOST:PORT]

Writes DIR/cycle.yaml (with the programmer's cycle at the same and at the
flat placement, and the saving broken down), DIR/waterfall.png and, with
--html, DIR/animation.html (default DIR: results/<cycle>/) as one set,
replacing the earlier one whole. Exit 0: a cycle planned; 1: no
cycle keeps every limit (earlier results are left as they were); 2: bad
input; 130: interrupted (nothing written).
"""

import argparse
from pathlib import Path

from irb_drake.commands.arguments import RESULTS, add_backend_arguments, backend, exit_codes
from irb_drake.formats.cycle_file import DEFAULT_CYCLE, load_cycle
from irb_drake.output.cycle_report import write_cycle
from irb_drake.output.files import OutputError
from irb_drake.planning.optimiser.sweep import BackendError, Sweeper, SweepError
from irb_drake.planning.problem.task import TaskError
from irb_drake.planning.studies.cycle import CyclePlanningError, plan_cycle
from irb_drake.planning.studies.cycle_baseline import baselines, delivered, savings
from irb_drake.workflow.plans import cycle_folder


def main() -> int:
    parser = argparse.ArgumentParser(
        description="Plans a work cycle: the part's placement, the beads' profiles, the moves "
                    "between them, their order and time split.")
    parser.add_argument("--cycle", default=DEFAULT_CYCLE,
                        help=f"shipped cycle name or YAML file (default {DEFAULT_CYCLE})")
    parser.add_argument("--out", type=Path,
                        help="output folder (default results/<cycle name>); a folder that "
                             "irb_drake did not make must be empty")
    parser.add_argument("--html", action="store_true",
                        help="also write animation.html, a Meshcat recording of the planned cycle")
    add_backend_arguments(parser, "candidate placements' profiles")
    args = parser.parse_args()
    with exit_codes(bad_input=(TaskError, OutputError, BackendError),
                    failed=(CyclePlanningError, SweepError)):
        cycle = load_cycle(args.cycle)
        folder = cycle_folder(args.out or RESULTS / cycle.name, cycle)
        with Sweeper(backend(args)) as sweeper:
            plan = plan_cycle(cycle, sweeper)
        found = baselines(cycle, plan)
        plan = delivered(plan, found)
    if plan.delivered:
        print(f"the programmer's cycle at the plan's placement spends less than the planned one: "
              f"it is delivered ({plan.delivered})")
    print(f"order {', '.join(plan.order)}: {plan.energy:.3f} J in {plan.cycle_time:.2f} s "
          f"(window {cycle.window.min:g}-{cycle.window.max:g} s; the file's order "
          f"{plan.user_energy:.3f} J); planned in {plan.wall_time:.1f} s")
    for s in plan.segments:
        print(f"  {s.kind.value:9s} {s.name:28s} {s.duration:7.2f} s {s.energy:9.3f} J")
    for name, b in found.items():
        print(f"{name}: " + (f"{b.energy:.3f} J in {b.cycle_time:.2f} s, "
                             f"{100 * (1 - plan.energy / b.energy):.1f} % saved" if b.feasible
                             else f"not a cycle the arm can make ({'; '.join(b.breaks)})"))
    saved = savings(plan, found)
    if saved:
        print("saving by " + ", ".join(f"{k.removesuffix('_J').replace('_', ' ')} {v:.3f} J"
                                       for k, v in saved.items()))
    with exit_codes(bad_input=(OutputError,)):
        write_cycle(cycle, plan, found, folder, html=args.html)
    print(f"wrote {folder.path}/")
    return 0
