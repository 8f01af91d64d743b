"""The six-axis cell at one placement (docs/method.md §6): per task, the lap
at constant speed (the window's longest) of the six-joint arm holding the
tool as its tool section says, against the planning model's three joints at
the same placement (TCP at the flange, on the path); both by the planner's
own evaluation (planning/optimiser/evaluation.py) of each arm's joint path.

    python scripts/bench_six_axis.py [--tasks NAME ...] [--lead-deg L]
        [--placement alpha_deg=..,beta_deg=..,...] [--screen]

Each task is read twice, as the file gives it with model planning3 and with
model arm6 (the tool by default the shipped glue gun, held normal, |q5| >=
5 deg); --lead-deg overrides the lead.

With --screen, per task instead: the planner's screening (planning/
search.screen: the task's screen_samples placements of its start box at
constant speed on the search grid) for both arms on the same draws: how
many keep every screened limit, the best one and its energy, and the time.

Otherwise prints, per task: the planning model's energy, the six-axis energy and the
wrist's share of it (joints 4-6), each joint's largest speed against its
limit, the lap's closest pair among the cell's obstacles (the workpiece plate
and the task's boxes), and the time of the evaluation.
"""

import argparse
import dataclasses
import math
import sys
import time

import numpy as np

from irb_drake.commands.arguments import exit_codes, placement_values
from irb_drake.formats.task_file import load_task, shipped_tasks
from irb_drake.planning.optimiser.evaluation import GridPlants, evaluate_plan
from irb_drake.planning.optimiser.program import FEASIBILITY_TOLERANCE, GridProgram
from irb_drake.planning.optimiser.search import screen
from irb_drake.planning.problem.arm import CellArm, PlanningArm
from irb_drake.planning.problem.cell import CellCollisionError, check_cell
from irb_drake.planning.problem.placement import COORDINATES, placement_record
from irb_drake.planning.problem.task import TaskError
from irb_drake.robot.kinematics import UnreachableError, WristError

# A placement at which every shipped shape's lap keeps the 150 mm glue gun
# normal with its wrist clear of q5 = 0 (tests/test_six_axis.py's, rounded).
DEFAULT_PLACEMENT = "alpha_deg=-20,beta_deg=28.65,gamma_deg=11.46,x_c_m=0.7,y_c_m=0.1,z_c_m=0.3"


def _screened(task) -> tuple[str, float]:
    """The planner's screening of ``task`` as one column, and its time [s]."""
    start = time.perf_counter()
    plants = GridPlants.for_task(task)
    screened = screen(task, plants, GridProgram(task, plants.search, task.solver.grid_points))
    wall = time.perf_counter() - start
    ok = screened.violation <= FEASIBILITY_TOLERANCE
    if not ok.any():
        return f"kept    0 of {len(ok):4d}", wall
    best = int(np.flatnonzero(ok)[np.argmin(screened.energy[ok])])
    record = placement_record(task.placement.with_free(screened.placements[best]))
    where = ", ".join(f"{COORDINATES[n].key} {record[COORDINATES[n].key]:.4g}"
                      for n in task.free_names)
    return (f"kept {int(ok.sum()):4d} of {len(ok):4d}, best {screened.energy[best]:8.3f} J at "
            f"{where}"), wall


def _screen(pairs: list) -> None:
    """The planner's screening of each task for both arms (module docstring)."""
    print("the planner's screening at constant speed, each window's longest lap; the same "
          "draws for both arms")
    for three, six in pairs:
        line3, wall3 = _screened(three)
        line6, wall6 = _screened(six)
        print(f"{three.name:22s} {PlanningArm.name}: {line3} ({wall3:.2f} s)\n"
              f"{'':22s} {CellArm.name}: {line6} ({wall6:.2f} s)", flush=True)


def _with_lead(task, lead_deg: float):
    setup = task.arm.tool
    held = dataclasses.replace(setup, orientation=dataclasses.replace(
        setup.orientation, lead=math.radians(lead_deg)))
    return dataclasses.replace(task, arm=dataclasses.replace(task.arm, tool=held))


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
    parser.add_argument("--screen", action="store_true",
                        help="screen each task's start box instead of evaluating one placement")
    args = parser.parse_args()
    with exit_codes(bad_input=(TaskError, ValueError)):
        names = args.tasks or shipped_tasks()
        pairs = [(load_task(n, model=PlanningArm.name), load_task(n, model=CellArm.name))
                 for n in names]
        if args.lead_deg is not None:
            pairs = [(three, _with_lead(six, args.lead_deg)) for three, six in pairs]
    if args.screen:
        _screen(pairs)
        return 0
    print("constant speed at each window's longest lap; each task's tool section")
    print(f"{'task':22s} {'tool':16s} {'lead':>5s} {'3 joints [J]':>12s} {'6 joints [J]':>12s} "
          f"{'wrist':>7s}  {'speed / limit per joint':30s} {'lap [s]':>7s}  closest pair")
    for three, task in pairs:
        a = task.profile.constant(task.lap_window.max)
        start = time.perf_counter()
        try:
            lap = evaluate_plan(task, args.placement, a)
        except (UnreachableError, WristError) as e:
            print(f"{task.name:22s} six axes: {e}")
            continue
        lap_time = time.perf_counter() - start
        try:
            energy3 = f"{evaluate_plan(three, args.placement, a).energy:12.3f}"
        except UnreachableError:
            energy3 = f"{'unreachable':>12s}"
        tr = lap.trajectory
        try:
            near = check_cell(task, args.placement, tr.q[::10])
            closest = f"{near.pair} {near.clearance * 1e3:.0f} mm"
        except CellCollisionError as e:
            closest = str(e)
        joints = lap.energy_per_joint
        wrist = joints[task.robot.num_positioning_joints:].sum() / joints.sum()
        ratio = np.max(np.abs(tr.q_dot), axis=0) / task.robot.v_max
        setup = task.arm.tool
        print(f"{task.name:22s} {setup.tool.name:16s} "
              f"{math.degrees(setup.orientation.lead):5.1f} {energy3} {lap.energy:12.3f} "
              f"{100 * wrist:6.2f}%  "
              f"{' '.join(f'{r:.2f}' for r in ratio):30s} {lap_time:7.2f}  {closest}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
