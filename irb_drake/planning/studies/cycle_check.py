"""Whether a cycle read back from a file is a motion the arm can make
(docs/method.md §8): the check a planned cycle passed, made again on what a
cycle's folder holds -- a file edited by hand, or planned with other limits,
must not be executed, exported or compared unnoticed.

Every segment starts where the one before it ends (home first and last);
each move starts and ends at rest and, at its duration, keeps the joint
range on its path, the joint speed and torque bounds and the clearance
(air_moves.timings); each bead's profile keeps every physical limit on the
dense grid (evaluate_plan), its lap time its window, its ramp from rest the
torque bounds; the cycle its window.
"""

from __future__ import annotations

import numpy as np

from irb_drake.planning.optimiser.evaluation import evaluate_plan, violated
from irb_drake.planning.optimiser.program import FEASIBILITY_TOLERANCE
from irb_drake.planning.problem.constraints import PHYSICAL
from irb_drake.planning.problem.cycle import Cycle
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.studies.air_moves import AirPath, timings
from irb_drake.planning.studies.bead_laps import ramped_lap
from irb_drake.planning.studies.cycle import (
    SegmentKind,
    bead_start,
    range_excess,
    run_task,
    time_of,
)
from irb_drake.robot.kinematics import UnreachableError, WristError

# Two segments join where their joint angles differ by less than this [rad]
# (the file holds control points to 1e-6 deg).
JOIN_TOLERANCE = 1e-6
# A lap's and the cycle's time inside their windows give or take this [s]
# (the file's lap times are those the plan's time law gave).
TIME_TOLERANCE = 1e-6


def cycle_breaks(cycle: Cycle, placement: Placement, segments: tuple) -> tuple[str, ...]:
    """What of the cycle of ``segments`` at the part's ``placement`` is no
    motion the arm can make, one item per segment that breaks something
    (module docstring); () when it is one."""
    task = cycle.beads[0].task
    out, here = [], np.asarray(cycle.home, float)
    for s in segments:
        try:
            if s.kind is SegmentKind.BEAD:
                start, why = _bead(cycle, placement, s)
                end = start
            elif s.points is not None:
                move = AirPath.of(s.points)
                start, end, why = move.start, move.end, _move(task, placement, move, s.duration)
            else:                                   # a wait, or a move of no length
                start = end = here
                why = []
        except (UnreachableError, WristError) as e:
            return (*out, f"{s.name}: unreachable ({e})")
        if np.max(np.abs(start - here)) > JOIN_TOLERANCE:
            why.insert(0, f"starts {np.degrees(np.max(np.abs(start - here))):.3g} deg from "
                          f"where the segment before it ends")
        out += [f"{s.name}: {w}" for w in why]
        here = end
    if np.max(np.abs(here - cycle.home)) > JOIN_TOLERANCE:
        out.append("the cycle does not end at home")
    total = time_of(segments)
    if not cycle.window.contains(total, TIME_TOLERANCE):
        out.append(f"cycle_time_s: {total:.3f} s, outside the window "
                   f"{cycle.window.min:g}..{cycle.window.max:g} s")
    return tuple(out)


def _move(task, placement: Placement, move: AirPath, duration: float) -> list[str]:
    """What the move breaks at ``duration`` [s]."""
    _, r, _, _ = move.samples()
    why = []
    points = move.points()
    # At rest without acceleration at both ends: three equal control points each.
    if max(np.max(np.abs(points[:, :3] - points[:, :1])),
           np.max(np.abs(points[:, -3:] - points[:, -1:]))) > JOIN_TOLERANCE:
        why.append("does not start or end at rest")
    if max(range_excess(task, q) for q in r) > FEASIBILITY_TOLERANCE:
        why.append("joint_range")
    timed, = timings(task, placement, move, [duration])
    # (A move the plan runs at its shortest duration rides the speed bound:
    # the file's rounding leaves it 1e-7 rad/s over.)
    if timed.speed_margin < -FEASIBILITY_TOLERANCE:
        why.append(f"joint_speed (by {-timed.speed_margin:.3g} rad/s)")
    if timed.torque_margin < -FEASIBILITY_TOLERANCE:
        why.append(f"joint_torque (by {-timed.torque_margin:.3g} N m)")
    if timed.clearance < task.clearance - FEASIBILITY_TOLERANCE:
        why.append(f"collision ({timed.clearance * 1e3:.1f} mm clear, "
                   f"{task.clearance * 1e3:g} mm asked)")
    return why


def _bead(cycle: Cycle, placement: Placement, segment) -> tuple[np.ndarray, list[str]]:
    """The bead's start joint angles and what its lap breaks."""
    p = segment.profile
    task = run_task(cycle.bead(p.name).task, p.direction)
    why = []
    try:
        plan = evaluate_plan(task, placement, p.coefficients)
        lap = ramped_lap(task, placement, p.coefficients, cycle.ramp)
    except ValueError as e:                         # the profile stops or reverses
        return bead_start(task, placement), [str(e)]
    broken = {n: c for n, c in plan.checks.items()
              if n in PHYSICAL and c.max_violation > FEASIBILITY_TOLERANCE}
    if broken:
        why.append(violated(broken))
    if not task.lap_window.contains(plan.lap_time, TIME_TOLERANCE):
        why.append(f"lap_time_s: {plan.lap_time:.3f} s, outside its window "
                   f"{task.lap_window.min:g}..{task.lap_window.max:g} s")
    if lap.torque_margin < 0:
        why.append(f"joint_torque on its ramp from rest (by {-lap.torque_margin:.3g} N m)")
    if abs(lap.duration - segment.duration) > 1e-3:
        why.append(f"duration_s {segment.duration:.3f} s, but its lap from rest takes "
                   f"{lap.duration:.3f} s")
    return bead_start(task, placement), why
