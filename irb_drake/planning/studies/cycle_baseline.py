"""The cycle a robot programmer writes (docs/method.md §8), to compare a
planned cycle with: costed here in the robot model, executed in the Diagram
by execution/cycle_run.py.

The beads in the cycle file's order, each run forward at constant TCP speed
(``MoveL``/``MoveC``) in the planned cycle's lap time of that bead, from a
fine point at its start, from rest to rest over the cycle's ramps as the
plan's beads (bead_laps.py); between them ``MoveJ`` through the same
retract and approach points in zones, as z50 (air_moves.AirPath.through:
one move from a bead's start to the next one's, from rest to rest without
acceleration at its ends, passing near the points between without
stopping), as fast as the joint speed and torque bounds allow (among the
durations air_moves.py times a move at), not steered around a box; then the
robot waits at home to the planned cycle's time, at no energy. A baseline
that breaks a physical limit of the arm -- a bead's constant lap, or a
``MoveJ`` through a box or past a torque bound -- is no motion the arm can
make and gives no saving. Where the one at the plan's placement spends less
than the plan, it is delivered instead (:func:`delivered`).

Two placements: the planned cycle's, and the least-energy flat one (the
part's plane horizontal, turned and moved freely in it) where every bead's
constant lap and every approach point is one the arm can make.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from irb_drake.planning.optimiser.evaluation import GridPlants, constant_speed
from irb_drake.planning.problem.constraints import PHYSICAL
from irb_drake.planning.problem.cycle import Bead, Cycle
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.studies.air_moves import AirPath, least_duration, timings
from irb_drake.planning.studies.bead_laps import ramped_lap
from irb_drake.planning.studies.cycle import (
    DURATION_FACTORS,
    BeadProfile,
    CyclePlan,
    Direction,
    Segment,
    SegmentKind,
    bead_start,
    energy_of,
    lifted,
    range_excess,
    screen_part,
    time_of,
)
from irb_drake.robot.kinematics import UnreachableError, WristError

SAME_PLACEMENT = "programmer_same_placement"
FLAT_PLACEMENT = "programmer_flat_placement"
# Flat placements tried, least screened energy first, for one where the
# programmer's cycle is a motion the arm can make.
FLAT_TRIES = 20


@dataclasses.dataclass(frozen=True)
class CycleBaseline:
    """A programmer's cycle at one placement (SI units)."""
    name: str
    placement: Placement | None      # None: no flat placement the arm can make
    segments: tuple                  # Segment, in the order run
    breaks: tuple[str, ...]          # what of it the arm cannot make; () when it can

    @property
    def feasible(self) -> bool:
        return self.placement is not None and not self.breaks

    @property
    def energy(self) -> float:
        return energy_of(self.segments) if self.feasible else math.nan

    @property
    def cycle_time(self) -> float:
        return time_of(self.segments) if self.feasible else math.nan


def movej(cycle: Cycle, kind: SegmentKind, name: str, placement: Placement,
          points: list[np.ndarray]) -> tuple[Segment, str | None]:
    """The ``MoveJ`` from ``points[0]`` through the points between (zones)
    to ``points[-1]`` (AirPath.through; a segment of ``kind``) at the
    shortest of its timings that keeps the joint speed and torque bounds and
    the clearance; what it breaks at every timing otherwise (its segment then
    at the slowest)."""
    task = cycle.beads[0].task
    kept = [points[0]]
    for p in points[1:]:                        # a point where the last one is: no move
        if not np.allclose(p, kept[-1], rtol=0.0, atol=1e-9):
            kept.append(p)
    if len(kept) == 1:
        return Segment(kind, name, 0.0, 0.0), None
    path = AirPath.through(kept)
    shortest = least_duration(task, path)
    for t in timings(task, placement, path, [f * shortest for f in DURATION_FACTORS]):
        if t.feasible(task.clearance):
            return Segment(kind, name, t.duration, t.energy, path.points()), None
    why = ("collision" if t.clearance < task.clearance else
           "joint_torque" if t.torque_margin < 0 else "joint_speed")
    return Segment(kind, name, t.duration, t.energy, path.points()), f"{name}: {why}"


def programmer_cycle(cycle: Cycle, name: str, placement: Placement, laps: dict,
                     cycle_time: float) -> CycleBaseline:
    """The programmer's cycle at ``placement``: each bead at constant speed
    in ``laps[bead]`` [s], from a fine point at its start; the ``MoveJ``
    between, through the retract and approach points in zones (one move
    from a bead's start to the next one's, from home, back home); waiting at
    home to ``cycle_time`` [s] where it is shorter."""
    segments, breaks = [], []
    here, previous = [cycle.home], "home"
    for bead in cycle.beads:
        task = bead.task
        try:
            start = bead_start(task, placement)
            above = bead_start(task, lifted(placement, cycle.approach))
            after = bead_start(task, lifted(placement, cycle.retract))
            steady = constant_speed(task, placement, GridPlants.for_task(task, search=False))
        except (UnreachableError, WristError):
            return CycleBaseline(name, placement, (), (f"{bead.name}: unreachable",))
        if max(range_excess(task, above), range_excess(task, after)) > 0:
            breaks.append(f"{bead.name}: approach or retract point: joint_range")
        segment, why = movej(cycle, SegmentKind.AIR, f"{previous} -> {bead.name}", placement,
                             [*here, above, start])
        segments.append(segment)
        breaks += [why] if why else []
        lap, = steady.laps([laps[bead.name]])
        broken = [n for n in lap.violates if n in PHYSICAL]
        breaks += [f"{bead.name}: {n}" for n in broken]
        coefficients = task.profile.constant(laps[bead.name])
        run = ramped_lap(task, placement, coefficients, cycle.ramp)
        if run.torque_margin < 0 and "joint_torque" not in broken:
            breaks.append(f"{bead.name}: joint_torque (its ramp from rest)")
        profile = BeadProfile(bead.name, Direction.FORWARD, lap.energy, lap.lap_time, (),
                              coefficients)
        segments.append(Segment(SegmentKind.BEAD, bead.name, run.duration, run.energy,
                                profile=profile))
        here, previous = [start, after], bead.name
    segment, why = movej(cycle, SegmentKind.AIR, f"{previous} -> home", placement,
                         [*here, cycle.home])
    segments.append(segment)
    breaks += [why] if why else []
    total = time_of(segments)
    if total > cycle.window.max + 1e-9:
        breaks.append(f"cycle_time_s: {total:.2f} s, over the window's {cycle.window.max:g} s")
    if total < cycle_time:
        segments.append(Segment(SegmentKind.WAIT, "wait at home", cycle_time - total, 0.0))
    return CycleBaseline(name, placement, tuple(segments), tuple(breaks))


def flat_cycle(cycle: Cycle) -> Cycle:
    """The cycle with the part's plane horizontal (PlacementSpace.flat: as the
    flat baseline of one task)."""
    space = cycle.placement.flat()
    return dataclasses.replace(cycle, beads=tuple(
        Bead(b.name, dataclasses.replace(b.task, placement=space)) for b in cycle.beads))


def baselines(cycle: Cycle, plan: CyclePlan) -> dict[str, CycleBaseline]:
    """The programmer's cycle at the plan's placement and at the least-energy
    flat one (by the beads' constant-speed screening, the first of its
    placements, least energy first, where the programmer's cycle is one the
    arm can make), each to the plan's cycle time."""
    laps = {b.name: b.lap_time for b in plan.chosen.beads}
    same = programmer_cycle(cycle, SAME_PLACEMENT, plan.chosen.placement, laps,
                            plan.cycle_time)
    flat = flat_cycle(cycle)
    P, energy, worst = screen_part(flat)
    found = CycleBaseline(FLAT_PLACEMENT, None, (), (
        f"none of the {FLAT_TRIES} flat placements of least screened energy is one the arm "
        f"can make",))
    for i in sorted(np.flatnonzero(np.isfinite(energy) & (worst == 0)),
                    key=lambda i: energy[i])[:FLAT_TRIES]:
        trial = programmer_cycle(flat, FLAT_PLACEMENT, flat.placement.with_free(P[i]), laps,
                                 plan.cycle_time)
        if trial.feasible:
            found = trial
            break
    return {SAME_PLACEMENT: same, FLAT_PLACEMENT: found}


def savings(plan: CyclePlan, found: dict[str, CycleBaseline]) -> dict[str, float]:
    """The plan's saving [J] against the programmer's cycle, broken down:
    against the same placement, by the beads' profiles (constant speed ->
    optimised), the moves (``MoveJ`` -> planned, in the file's order) and the
    order; against the flat placement, by the placement too. A baseline the
    arm cannot make gives none (absent)."""
    same, flat = found[SAME_PLACEMENT], found[FLAT_PLACEMENT]
    out: dict[str, float] = {}
    if same.feasible:
        def part(segments, beads: bool) -> float:
            return sum(s.energy for s in segments if (s.kind is SegmentKind.BEAD) == beads)
        out["bead_profiles_J"] = part(same.segments, True) - part(plan.user_segments, True)
        out["moves_J"] = part(same.segments, False) - part(plan.user_segments, False)
        out["order_J"] = plan.user_energy - plan.energy
        out[f"against_{SAME_PLACEMENT}_J"] = same.energy - plan.energy
        if flat.feasible:
            out["placement_J"] = flat.energy - same.energy
    if flat.feasible:
        out[f"against_{FLAT_PLACEMENT}_J"] = flat.energy - plan.energy
    return out


def delivered(plan: CyclePlan, found: dict[str, CycleBaseline]) -> CyclePlan:
    """The cycle delivered: ``plan``, or the programmer's cycle at its
    placement where that is one the arm can make and spends less -- a
    delivered cycle is never worse than what a programmer would write there
    (its segments then, in the file's order, marked ``delivered``)."""
    same = found[SAME_PLACEMENT]
    if not same.feasible or same.energy >= plan.energy:
        return plan
    names = tuple(s.name for s in same.segments if s.kind is SegmentKind.BEAD)
    return dataclasses.replace(plan, order=names, segments=same.segments,
                               user_segments=same.segments, delivered=SAME_PLACEMENT)
