"""The six-axis cell at one placement (docs/method.md §6): per task, the lap
at constant speed (the window's longest) of the six-joint arm holding the
tool normal to the plane, against the planning model's three joints at the
same placement (TCP at the flange, on the path).

    python scripts/bench_six_axis.py [--tasks NAME ...] [--lead-deg L]
        [--placement alpha_deg=..,beta_deg=..,...] [--screen [N]]

The tool, its orientation and the wrist's margin are each task's tool
section (by default the shipped glue gun, held normal, |q5| >= 5 deg);
--lead-deg overrides the lead.

With --screen, per task instead: N placements (default the task's
screen_samples) screened for the six-axis cell at constant speed
(planning/six_axis.screen_six_axis), how many it keeps, the best one and its
energy, and the time; beside it the planner's own screening of the same draws
for the three joints (the best constant-speed energy of those that keep every
limit): like for like, neither optimised.

Otherwise prints, per task: the planning model's energy, the six-axis energy and the
wrist's share of it (joints 4-6), each joint's largest speed against its
limit, the lap's closest pair among the cell's obstacles (the workpiece plate
and the task's boxes), and the time of the joint path (IK and spline) and of
the lap.
"""

import argparse
import dataclasses
import math
import sys
import time

import numpy as np

from irb_drake.formats.task_file import load_task, shipped_tasks
from irb_drake.output.arguments import exit_codes, placement_values
from irb_drake.planning.cell import CellCollisionError, check_cell
from irb_drake.planning.evaluation import GridPlants, evaluate_plan
from irb_drake.planning.placement import COORDINATES, placement_record
from irb_drake.planning.program import FEASIBILITY_TOLERANCE, GridProgram
from irb_drake.planning.search import screen
from irb_drake.planning.six_axis import (
    screen_six_axis,
    six_axis_dynamics,
    six_axis_joint_path,
    six_axis_lap,
)
from irb_drake.planning.task import TaskError
from irb_drake.robot.kinematics import UnreachableError, WristError

# A placement at which every shipped shape's lap keeps the 150 mm glue gun
# normal with its wrist clear of q5 = 0 (tests/test_six_axis.py's, rounded).
DEFAULT_PLACEMENT = "alpha_deg=-20,beta_deg=28.65,gamma_deg=11.46,x_c_m=0.7,y_c_m=0.1,z_c_m=0.3"


def _screen(tasks: list, samples: int | None) -> None:
    """The six-axis screening of each task (module docstring)."""
    print("six-axis screening at constant speed, each window's longest lap; the same draws "
          "for both models")
    for task in tasks:
        start = time.perf_counter()
        candidates = screen_six_axis(task, six_axis_dynamics(task), samples)
        wall = time.perf_counter() - start
        kept = [c for c in candidates if not c.reason]
        plants = GridPlants.for_task(task)
        three = screen(task, plants, GridProgram(task, plants.search, task.solver.grid_points))
        ok = three.violation <= FEASIBILITY_TOLERANCE
        best_three = f"{np.min(three.energy[ok]):8.3f} J" if ok.any() else "    none  "
        line = (f"{task.name:22s} 3 joints {best_three}  6 joints kept {len(kept):4d} of "
                f"{len(candidates):4d}  {wall:6.2f} s")
        if kept:
            best = min(kept, key=lambda c: c.energy)
            record = placement_record(best.placement)
            where = ", ".join(f"{COORDINATES[n].key} {record[COORDINATES[n].key]:.4g}"
                              for n in task.free_names)
            line += f"  best {best.energy:8.3f} J at {where}"
        print(line, flush=True)


def main() -> int:
    parser = argparse.ArgumentParser(
        description="Evaluates the six-axis cell's lap at one placement beside the planning "
                    "model's.")
    parser.add_argument("--tasks", nargs="*", help="shipped task names or files (default: all)")
    parser.add_argument("--lead-deg", type=float,
                        help="the tool's lead angle toward the travel [deg] (default: each "
                             "task's tool.lead_deg)")
    parser.add_argument("--placement", type=placement_values,
                        default=placement_values(DEFAULT_PLACEMENT),
                        help=f"KEY=VALUE,... with each placement key once (default "
                             f"{DEFAULT_PLACEMENT})")
    parser.add_argument("--screen", type=int, nargs="?", const=0, metavar="N",
                        help="screen N placements (default the task's screen_samples) "
                             "instead of evaluating one")
    args = parser.parse_args()
    with exit_codes(bad_input=(TaskError, ValueError)):
        tasks = [load_task(name) for name in (args.tasks or shipped_tasks())]
        if args.lead_deg is not None:
            tasks = [dataclasses.replace(t, tool=dataclasses.replace(t.tool, orientation=(
                dataclasses.replace(t.tool.orientation, lead=math.radians(args.lead_deg)))))
                for t in tasks]
    if args.screen is not None:
        _screen(tasks, args.screen or None)
        return 0
    print("constant speed at each window's longest lap; each task's tool section")
    print(f"{'task':22s} {'tool':16s} {'lead':>5s} {'3 joints [J]':>12s} {'6 joints [J]':>12s} "
          f"{'wrist':>7s}  "
          f"{'speed / limit per joint':30s} {'path [s]':>8s} {'lap [s]':>7s}  closest pair")
    for task in tasks:
        a = task.profile.constant(task.lap_window.max)
        start = time.perf_counter()
        try:
            spline = six_axis_joint_path(task, args.placement)
        except (UnreachableError, WristError) as e:
            print(f"{task.name:22s} six axes: {e}")
            continue
        path_time = time.perf_counter() - start
        start = time.perf_counter()
        lap = six_axis_lap(task, six_axis_dynamics(task), spline, a)
        lap_time = time.perf_counter() - start
        try:
            three = f"{evaluate_plan(task, args.placement, a).energy:12.3f}"
        except UnreachableError:
            three = f"{'unreachable':>12s}"
        try:
            near = check_cell(task, args.placement, lap.q[::10])
            closest = f"{near.pair} {near.clearance * 1e3:.0f} mm"
        except CellCollisionError as e:
            closest = str(e)
        wrist = (lap.energy_per_joint[task.robot.num_positioning_joints:].sum()
                 / lap.energy_per_joint.sum())
        ratio = np.max(np.abs(lap.q_dot), axis=0) / task.robot.v_max
        setup = task.tool
        print(f"{task.name:22s} {setup.tool.name:16s} "
              f"{math.degrees(setup.orientation.lead):5.1f} {three} {lap.energy:12.3f} "
              f"{100 * wrist:6.2f}%  "
              f"{' '.join(f'{r:.2f}' for r in ratio):30s} {path_time:8.2f} {lap_time:7.2f}  "
              f"{closest}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
