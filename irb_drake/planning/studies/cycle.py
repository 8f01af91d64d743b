"""Where to put a work cycle's part, and each bead's profile there
(docs/method.md §8).

One placement of the part serves every bead. It is found as the search of
one task finds its placement (optimiser/search.py), with the beads' sum in
place of one lap's energy:

1. **Screening.** ``screen_samples`` placements of the part drawn from the
   start box, each bead at constant speed (the window's longest lap) at
   each of them, on its search grid: the sum of the beads' true energies
   and each bead's worst violation of a screened limit.
2. **Candidates.** The ``starts`` best screened placements that are
   pairwise apart (search.SEPARATION): those where every bead keeps every
   screened limit first, by the sum, then the rest, least infeasible first.
3. **Profiles.** At each candidate, each bead's energy-optimal profile with
   the placement held, both ways round (placement_map.optimised_cell: the
   refinement with the dense check, minimising the true energy), in
   parallel on the sweep's backend. A bead is closed, so it starts and ends
   at the same point either way: its direction changes its own energy, not
   the moves to and from it.
4. **The part's placement**: the candidate whose beads, each the cheaper
   way round, spend the least true energy in all, every one feasible.
5. **Polish.** From that candidate, one solve of every bead's profile and
   the shared placement together (:class:`PartProgram`: the sum of the
   beads' true energies, each bead's limits on its refinement grid), its
   limits backed off where a bead breaks one on the dense grid, as the
   refinement does. Its placement is kept where every bead's held-placement
   profile there (step 3) is feasible and the sum lower.

Then the cycle (:func:`plan_cycle`): every move between home and the beads'
approach points, down to each bead's start and up again, by air_moves.py at
that placement, and the order and time split within the cycle's window by
cycle_order.py; the chosen cycle's moves are then re-planned at their
durations with the true energy as the cost (air_moves.refine).
"""

from __future__ import annotations

import dataclasses
import enum
import time

import numpy as np

from irb_drake.planning.optimiser.evaluation import GridPlants, evaluate_plan
from irb_drake.planning.optimiser.program import (
    FEASIBILITY_TOLERANCE,
    Evaluation,
    GridProgram,
    true_energy_cost,
)
from irb_drake.planning.optimiser.search import BACK_OFF_FACTOR, apart, refinement_grid, screen
from irb_drake.planning.optimiser.solver import curvature_scale, solve_once
from irb_drake.planning.optimiser.sweep import ProgressCallback, Sweeper
from irb_drake.planning.problem.constraints import Bounds
from irb_drake.planning.problem.cycle import Cycle
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.task import Task, TaskError
from irb_drake.planning.studies.air_moves import (
    AirMoveError,
    AirPath,
    least_duration,
    plan_path,
    refine,
    timings,
)
from irb_drake.planning.studies.bead_laps import ramped_lap
from irb_drake.planning.studies.cycle_order import (
    MoveTable,
    Split,
    best_order,
    split,
    tour_moves,
)
from irb_drake.planning.studies.placement_map import optimised_cell
from irb_drake.robot.kinematics import UnreachableError, WristError


class Direction(enum.Enum):
    """Which way round a bead runs."""
    FORWARD = "forward"     # as its path is given
    REVERSE = "reverse"     # the other way round, from the same start


@dataclasses.dataclass(frozen=True)
class BeadProfile:
    """A bead's energy-optimal lap at a held placement (SI units)."""
    name: str
    direction: Direction
    energy: float                # true energy of the lap [J]; nan when masked
    lap_time: float              # [s]; nan when masked
    reasons: tuple[str, ...]     # the limits it breaks (placement_map.REASON_ORDER); ()
    coefficients: np.ndarray | None = None

    @property
    def feasible(self) -> bool:
        return not self.reasons


@dataclasses.dataclass(frozen=True)
class PartCandidate:
    """One placement of the part and its beads' profiles there."""
    placement: Placement
    beads: tuple                 # BeadProfile per bead, in the cycle's order, the cheaper way

    @property
    def feasible(self) -> bool:
        return all(b.feasible for b in self.beads)

    @property
    def energy(self) -> float:
        """The beads' true energy in all [J] (nan unless every one is feasible)."""
        return float(sum(b.energy for b in self.beads)) if self.feasible else float("nan")


@dataclasses.dataclass(frozen=True)
class PartPlan:
    """The part's placement: the best candidate (None: none keeps every
    limit for every bead) and every candidate tried, in screening order."""
    best: PartCandidate | None
    candidates: tuple
    screened: int                # placements screened
    wall_time: float             # [s]


def run_task(task: Task, direction: Direction) -> Task:
    """A bead's ``task`` run ``direction``."""
    if direction is Direction.FORWARD:
        return task
    return dataclasses.replace(task, path=task.path.reversed())


def bead_tasks(cycle: Cycle, direction: Direction) -> tuple[Task, ...]:
    """Every bead's task, run ``direction``."""
    return tuple(run_task(b.task, direction) for b in cycle.beads)


def chosen_tasks(cycle: Cycle, candidate: PartCandidate) -> tuple[Task, ...]:
    """Every bead's task, run the way ``candidate`` chose for it."""
    return tuple(run_task(b.task, p.direction) for b, p in zip(cycle.beads, candidate.beads))


def screen_part(cycle: Cycle) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Step 1: the screened placements P (M, k) of the part's free
    variables, the beads' summed constant-speed energy (M,) [J] (nan where
    a bead is out of reach) and the worst relative violation of any bead
    (M,) (inf out of reach).

    Raises:
        TaskError: a bead that no screened placement reaches (naming it).
    """
    first = cycle.beads[0].task
    P = cycle.placement.draw_starts(first.solver.screen_samples, first.solver.seed)
    energy, worst = np.zeros(len(P)), np.zeros(len(P))
    for bead in cycle.beads:
        task = bead.task
        plants = GridPlants.for_task(task)
        program = GridProgram(task, plants.search, task.solver.grid_points, plants.collision)
        try:
            screened = screen(task, plants, program, P)
        except TaskError as e:
            raise TaskError(f"{cycle.source}: beads: {bead.name}: "
                            f"{str(e).split(': ', 1)[-1]}") from None
        energy += screened.energy
        worst = np.maximum(worst, np.where(screened.violation <= FEASIBILITY_TOLERANCE, 0.0,
                                           screened.relative))
    return P, energy, worst


def candidates(cycle: Cycle, P: np.ndarray, energy: np.ndarray, worst: np.ndarray
               ) -> list[int]:
    """Step 2: the indices into P of at most ``starts`` candidates."""
    first = cycle.beads[0].task
    span = np.array([v.start_upper - v.start_lower for v in cycle.placement.free])
    reachable = np.flatnonzero(np.isfinite(energy))
    order = sorted(reachable, key=lambda i: (worst[i] > 0, worst[i], energy[i]))
    chosen: list[int] = []
    for i in order:
        if len(chosen) == first.solver.starts:
            break
        if apart(P[i], [P[j] for j in chosen], span):
            chosen.append(int(i))
    return chosen


def candidate_job(forward: tuple[Task, ...], reverse: tuple[Task, ...], names: tuple[str, ...],
                  placement: Placement, lifts: tuple[float, ...]
                  ) -> PartCandidate:
    """A sweep job (step 3): every bead's profile at ``placement``, both
    ways round, the cheaper feasible one kept (forward where neither is); a
    bead whose start raised by each of ``lifts`` [m] (its approach and
    retract points) leaves the joint range or the reach is infeasible
    (:data:`LIFTED`)."""
    beads = []
    for name, ahead, back in zip(names, forward, reverse):
        runs = []
        for task, direction in ((ahead, Direction.FORWARD), (back, Direction.REVERSE)):
            cell = optimised_cell(task, GridPlants.for_task(task, search=False), placement, None)
            reasons = cell.reasons or (() if all(_lifted_start(task, placement, d) is not None
                                                 for d in lifts) else (LIFTED,))
            runs.append(BeadProfile(name, direction, cell.energy, cell.lap_time, reasons,
                                    cell.coefficients))
        feasible = [r for r in runs if r.feasible]
        beads.append(min(feasible, key=lambda r: r.energy) if feasible else runs[0])
    return PartCandidate(placement, tuple(beads))


#: the reason a bead is infeasible whose approach or retract point the arm cannot reach
LIFTED = "approach or retract point out of reach"


def range_excess(task: Task, q: np.ndarray) -> float:
    """How far [rad] joint angles ``q`` leave the arm's joint range (0 inside)."""
    lower, upper = task.arm.joint_range(task.robot)
    n = len(q)
    return float(max(0.0, np.max(q - upper[:n]), np.max(lower[:n] - q)))


def _lifted_start(task: Task, placement: Placement, distance: float) -> np.ndarray | None:
    """The joint angles at the bead's start raised ``distance`` [m] along
    the part's normal, None where that leaves the reach or the joint range."""
    try:
        q = bead_start(task, lifted(placement, distance))
    except (UnreachableError, WristError):
        return None
    return q if range_excess(task, q) == 0 else None


class PartProgram:
    """The beads' programs with one placement: z = (a_1, ..., a_n, p), the
    cost the sum of theirs, the constraints all of theirs stacked (each
    bead's GridProgram on its refinement grid, minimising its true energy).
    What solver.solve_once asks of a program, no more."""

    def __init__(self, tasks: tuple[Task, ...]):
        self.task = tasks[0]
        self.parts = []
        for task in tasks:
            plants = GridPlants.for_task(task, search=False)
            self.parts.append(GridProgram(
                task, plants.refine, refinement_grid(task, task.solver.refine_grid_points),
                plants.collision, cost=true_energy_cost(task)))
        self.cost = self.parts[0].cost
        self.free = self.parts[0].free
        sizes = [p.n_a for p in self.parts]
        self.starts = np.concatenate([[0], np.cumsum(sizes)])   # each bead's a in z
        self.n_a = int(self.starts[-1])
        self.nz = self.n_a + len(self.free)
        self.num_constraints = sum(p.num_constraints for p in self.parts)
        self.num_points = sum(p.num_points for p in self.parts)

    @property
    def evaluations(self) -> int:
        return sum(p.evaluations for p in self.parts)

    def split(self, z: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
        """(each bead's coefficients, the free placement values) of z."""
        return ([z[a:b] for a, b in zip(self.starts[:-1], self.starts[1:])], z[self.n_a:])

    def join(self, coefficients: list[np.ndarray], placement: Placement) -> np.ndarray:
        return np.concatenate([*coefficients, self.parts[0].join([], placement)])

    def evaluate(self, z: np.ndarray) -> Evaluation:
        coefficients, p = self.split(np.asarray(z, float))
        cost, gradient = 0.0, np.zeros(self.nz)
        values, rows = [], []
        for part, a, start in zip(self.parts, coefficients, self.starts):
            e = part.evaluate(np.concatenate([a, p]))
            cost += e.cost
            gradient[start:start + part.n_a] += e.cost_gradient[:part.n_a]
            gradient[self.n_a:] += e.cost_gradient[part.n_a:]
            jacobian = np.zeros((part.num_constraints, self.nz))
            jacobian[:, start:start + part.n_a] = e.jacobian[:, :part.n_a]
            jacobian[:, self.n_a:] = e.jacobian[:, part.n_a:]
            values.append(e.values)
            rows.append(jacobian)
        return Evaluation(float(cost), gradient, np.concatenate(values), np.vstack(rows))

    def stacked_bounds(self, margins: dict | None = None) -> Bounds:
        parts = [p.stacked_bounds(margins) for p in self.parts]
        return Bounds(np.concatenate([b.lower for b in parts]),
                      np.concatenate([b.upper for b in parts]))

    def scale(self, z: np.ndarray) -> np.ndarray:
        """The variable scale (solver.curvature_scale) of each bead's program,
        the placement's from the beads' curvatures summed."""
        coefficients, p = self.split(z)
        out, curvature = [], np.zeros(len(p))
        for part, a in zip(self.parts, coefficients):
            s = curvature_scale(part, np.concatenate([a, p]))
            out.append(s[:part.n_a])
            curvature += 1.0 / s[part.n_a:] ** 2
        return np.concatenate([*out, 1.0 / np.sqrt(curvature)])


def polished(cycle: Cycle, candidate: PartCandidate) -> PartCandidate | None:
    """Step 5 from ``candidate``: the candidate at the polished placement,
    or None where the solve fails or its beads' profiles there are not all
    feasible and cheaper in all."""
    forward, reverse = bead_tasks(cycle, Direction.FORWARD), bead_tasks(cycle, Direction.REVERSE)
    tasks = chosen_tasks(cycle, candidate)
    program = PartProgram(tasks)
    z0 = program.join([b.coefficients for b in candidate.beads], candidate.placement)
    scale, margins = program.scale(z0), {}
    for _ in range(cycle.beads[0].task.solver.back_off_rounds + 1):
        result = solve_once(program, z0, margins=margins, scale=scale)
        if not result.success:
            return None
        coefficients, p = program.split(result.z)
        placement = cycle.placement.with_free(p)
        # Each bead on the dense grid: a limit broken between the refinement
        # grid's points is tightened by search.BACK_OFF_FACTOR times it, for
        # all; an approach or retract point out of the joint range tightens
        # the laps' joint range by as much (the point lies a few degrees on).
        broken: dict[str, float] = {}
        for task, a in zip(tasks, coefficients):
            try:
                checks = evaluate_plan(task, placement, a).checks
                lifts = [range_excess(task, bead_start(task, lifted(placement, d)))
                         for d in (cycle.approach, cycle.retract)]
            except (UnreachableError, WristError, ValueError):
                return None
            for name, c in checks.items():
                if c.max_violation > FEASIBILITY_TOLERANCE:
                    broken[name] = max(broken.get(name, 0.0), c.max_violation)
            if max(lifts) > 0:
                broken["joint_range"] = max(broken.get("joint_range", 0.0), *lifts)
        if not broken:
            break
        margins = {n: margins.get(n, 0.0) + BACK_OFF_FACTOR * v for n, v in broken.items()}
    else:
        return None
    again = candidate_job(forward, reverse, tuple(b.name for b in cycle.beads), placement,
                          (cycle.approach, cycle.retract))
    return again if again.feasible and again.energy < candidate.energy else None


def place_part(cycle: Cycle, sweeper: Sweeper | None = None,
               progress: ProgressCallback | None = None) -> PartPlan:
    """Steps 1-4 for ``cycle``, the candidates' profiles on ``sweeper``
    (default in this process); ``progress(done, candidates, candidate)``
    after each.

    Raises:
        TaskError: a bead no screened placement reaches.
    """
    start = time.perf_counter()
    P, energy, worst = screen_part(cycle)
    chosen = candidates(cycle, P, energy, worst)
    forward, reverse = bead_tasks(cycle, Direction.FORWARD), bead_tasks(cycle, Direction.REVERSE)
    names = tuple(b.name for b in cycle.beads)
    jobs = [(forward, reverse, names, cycle.placement.with_free(P[i]),
             (cycle.approach, cycle.retract)) for i in chosen]
    tried = tuple((sweeper or Sweeper()).map(candidate_job, jobs, progress))
    feasible = [c for c in tried if c.feasible]
    best = min(feasible, key=lambda c: c.energy) if feasible else None
    if best is not None:
        best = polished(cycle, best) or best
    return PartPlan(best, tried, len(P), time.perf_counter() - start)


# ------------------------------------------------------------------ the cycle

# The durations each move is timed at: the joint speed bounds' shortest
# times these (air_moves.least_duration).
DURATION_FACTORS = (1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0)


class SegmentKind(enum.Enum):
    AIR = "air"                # between home and the approach points
    APPROACH = "approach"      # from a bead's approach point down to its start
    BEAD = "bead"              # one lap of the bead
    RETRACT = "retract"        # from the bead's start (its end) up to its retract point
    WAIT = "wait"              # at home, at rest, where the cycle is shorter than its window


@dataclasses.dataclass(frozen=True)
class Segment:
    """One segment of the cycle (SI units)."""
    kind: SegmentKind
    name: str                    # e.g. "home -> outer", "outer"
    duration: float              # [s]
    energy: float                # true energy [J]
    # A move's path r(s): its cubic B-spline's control points (n, m) [rad]
    # (air_moves.AirPath.of); None for a bead, a wait, a move of no length.
    points: np.ndarray | None = None
    # A bead's profile and direction, run from rest to rest (bead_laps.py).
    profile: BeadProfile | None = None


def energy_of(segments) -> float:
    """The true energy [J] of ``segments`` in all."""
    return float(sum(s.energy for s in segments))


def time_of(segments) -> float:
    """The time [s] ``segments`` take in all."""
    return float(sum(s.duration for s in segments))


@dataclasses.dataclass(frozen=True)
class CyclePlan:
    """A planned cycle: the part study, the placement the cycle runs at and
    its beads' profiles there, the order, every segment, and the same at
    the user's order."""
    part: PartPlan
    chosen: PartCandidate
    order: tuple[str, ...]
    segments: tuple              # Segment, in the order run
    user_segments: tuple         # the same at the beads' order in the cycle file
    wall_time: float             # [s]
    # None: the planned cycle; else the baseline delivered in its place, which
    # spends less (cycle_baseline.delivered).
    delivered: str | None = None

    @property
    def energy(self) -> float:
        return energy_of(self.segments)

    @property
    def cycle_time(self) -> float:
        return time_of(self.segments)

    @property
    def user_energy(self) -> float:
        return energy_of(self.user_segments)


class CyclePlanningError(RuntimeError):
    """No cycle keeps every limit (one line: which part of it fails)."""


def lifted(placement: Placement, distance: float) -> Placement:
    """The placement moved ``distance`` [m] along the part's normal, toward
    the tool (its approach and retract points lie there)."""
    n = np.asarray(placement.rotation(), float)[:, 2]
    return dataclasses.replace(placement, x_c=placement.x_c + distance * n[0],
                               y_c=placement.y_c + distance * n[1],
                               z_c=placement.z_c + distance * n[2])


def bead_start(task: Task, placement: Placement) -> np.ndarray:
    """The joint angles at the bead's start (theta = 0) at ``placement``, on
    the branch its lap takes."""
    theta = refinement_grid(task, task.solver.refine_grid_points)
    return task.arm.path(task, theta).at(placement).q[0]


def _table(task: Task, placement: Placement, move: AirPath) -> MoveTable:
    """The move timed at each of DURATION_FACTORS."""
    shortest = least_duration(task, move)
    durations = np.array([f * shortest for f in DURATION_FACTORS])
    energies = [t.energy if t.feasible(task.clearance) else np.nan
                for t in timings(task, placement, move, durations)]
    return MoveTable(durations, np.array(energies), move.points())


# The part's placements the whole cycle is planned at: the feasible ones of
# the part study (its candidates and the polished one) of least estimated
# energy in all (:func:`estimated_energy`). The moves between the beads depend
# on the placement too: measured on the demo, the least-energy beads'
# placement costs 15 J more in all than the next one.
CYCLE_CANDIDATES = 3


def estimated_energy(cycle: Cycle, candidate: PartCandidate) -> float:
    """The cycle's energy [J] at ``candidate``'s placement, estimated: its
    beads' laps, and each move of the file's order as the straight joint
    line between its ends (AirPath.line) at the least true energy among
    DURATION_FACTORS -- collisions and the window aside. Measured on the
    demo's three feasible candidates: within 1.4 % of the planned cycle's
    energy at each, in the same order, in 0.2 s each."""
    placement = candidate.placement
    tasks = chosen_tasks(cycle, candidate)
    task = tasks[0]
    points = [cycle.home]
    for t in tasks:
        start = bead_start(t, placement)
        points += [bead_start(t, lifted(placement, cycle.approach)), start, None, start,
                   bead_start(t, lifted(placement, cycle.retract))]
    points.append(cycle.home)
    energy = candidate.energy
    for a, b in zip(points[:-1], points[1:]):
        if a is None or b is None or np.allclose(a, b, rtol=0.0, atol=1e-9):
            continue                                    # a bead, or a move of no length
        move = AirPath.line(a, b)
        shortest = least_duration(task, move)
        energy += min(t.energy for t in timings(task, placement, move,
                                                [f * shortest for f in DURATION_FACTORS]))
    return float(energy)


def plan_cycle(cycle: Cycle, sweeper: Sweeper | None = None,
               progress: ProgressCallback | None = None) -> CyclePlan:
    """The cycle's plan: the part's placement and bead profiles
    (:func:`place_part`), then at each of the :data:`CYCLE_CANDIDATES`
    feasible placements of least estimated energy in all
    (:func:`estimated_energy`) every move's path and timings (air_moves.py),
    the order and the time split (cycle_order.py) within the cycle's window,
    in parallel on ``sweeper``; the least energy in all is the plan.

    Raises:
        CyclePlanningError: no placement serves every bead, or at none does
            every move have a collision-free path and a split that fits the
            window (the first placement's reason).
        TaskError: a bead no screened placement reaches.
    """
    start = time.perf_counter()
    part = place_part(cycle, sweeper, progress)
    if not part.candidates:
        raise CyclePlanningError(f"{cycle.source}: beads: no placement of the {part.screened} "
                                 f"screened reaches every bead at once")
    if part.best is None:
        raise CyclePlanningError(f"{cycle.source}: no placement of the part tried lets every "
                                 f"bead keep every limit ({_why(part)})")
    feasible = [part.best] + [c for c in part.candidates
                              if c.feasible and c.placement != part.best.placement]
    options = sorted(feasible, key=lambda c: estimated_energy(cycle, c))[:CYCLE_CANDIDATES]
    runs = (sweeper or Sweeper()).map(cycle_job, [(cycle, c) for c in options])
    plans = [r for r in runs if not isinstance(r, str)]
    if not plans:
        raise CyclePlanningError(runs[0])
    chosen, order, segments, user = min(plans, key=lambda r: energy_of(r[2]))
    segments, user = refined(cycle, chosen.placement, (segments, user), sweeper)
    if energy_of(user) < energy_of(segments):
        # The re-planning saved more in the file's order: it is the plan (the
        # optimised order is never worse than the user's).
        order, segments = tuple(b.name for b in cycle.beads), user
    return CyclePlan(part, chosen, order, segments, user, time.perf_counter() - start)


def refine_job(task: Task, placement: Placement, points: np.ndarray, duration: float
               ) -> tuple[np.ndarray, float]:
    """A sweep job: the move of control ``points`` re-planned at ``duration``
    [s] for the least true energy (air_moves.refine): its control points and
    its true energy [J] on the dense check."""
    move = refine(task, placement, AirPath.of(points), duration)
    return move.points(), timings(task, placement, move, [duration])[0].energy


def refined(cycle: Cycle, placement: Placement, runs: tuple, sweeper: Sweeper | None = None
            ) -> tuple:
    """Each of ``runs`` (tuples of Segment) with every move re-planned at its
    duration for the least true energy (:func:`refine_job`, each move once
    however many runs share it, in parallel on ``sweeper``)."""
    task = cycle.beads[0].task
    keys = list(dict.fromkeys((s.name, s.duration) for run in runs for s in run
                              if s.points is not None))
    first = {(s.name, s.duration): s for run in runs for s in reversed(run)}
    jobs = [(task, placement, first[k].points, k[1]) for k in keys]
    done = dict(zip(keys, (sweeper or Sweeper()).map(refine_job, jobs)))

    def again(s: Segment) -> Segment:
        if s.points is None:
            return s
        points, energy = done[(s.name, s.duration)]
        return dataclasses.replace(s, points=points, energy=energy)
    return tuple(tuple(again(s) for s in run) for run in runs)


def cycle_job(cycle: Cycle, candidate: PartCandidate):
    """A sweep job: the cycle at ``candidate``'s placement -- (candidate, the
    order's names, its segments, the segments at the file's order) -- or
    the one line why there is none."""
    placement = candidate.placement
    tasks = chosen_tasks(cycle, candidate)
    names = [b.name for b in cycle.beads]
    task = tasks[0]
    starts = [bead_start(t, placement) for t in tasks]
    above = [bead_start(t, lifted(placement, cycle.approach)) for t in tasks]
    after = [bead_start(t, lifted(placement, cycle.retract)) for t in tasks]

    def table(name: str, q_from: np.ndarray, q_to: np.ndarray) -> MoveTable:
        if np.allclose(q_from, q_to, rtol=0.0, atol=1e-9):   # no move (approach_mm 0)
            return MoveTable(np.zeros(1), np.zeros(1))
        try:
            return _table(task, placement, plan_path(task, placement, q_from, q_to))
        except AirMoveError as e:
            raise AirMoveError(f"{name}: {e}") from None
    count = len(names)
    try:
        tables = dict(
            home_to=[table(f"home -> {n}", cycle.home, q) for n, q in zip(names, above)],
            to_home=[table(f"{n} -> home", q, cycle.home) for n, q in zip(names, after)],
            approach=[table(f"{n} approach", a, s) for n, a, s in zip(names, above, starts)],
            retract=[table(f"{n} retract", s, r) for n, s, r in zip(names, starts, after)],
            between={(i, j): table(f"{names[i]} -> {names[j]}", after[i], above[j])
                     for i in range(count) for j in range(count) if i != j})
    except AirMoveError as e:
        return f"{cycle.source}: {e}"
    laps = {}
    for t, p in zip(tasks, candidate.beads):
        lap = ramped_lap(t, placement, p.coefficients, cycle.ramp)
        if lap.torque_margin < 0:
            return (f"{cycle.source}: ramp_s: {p.name} started from rest over "
                    f"{cycle.ramp:g} s breaks a torque bound by {-lap.torque_margin:.1f} N m; "
                    f"give a longer ramp")
        laps[p.name] = lap
    budget = cycle.window.max - sum(lap.duration for lap in laps.values())
    found = best_order(count, tables, budget)
    user = split(tour_moves(tuple(range(count)), **tables), budget)
    if found is None or user is None:
        return (f"{cycle.source}: cycle_time_s: the beads take "
                f"{cycle.window.max - budget:.2f} s of the window's "
                f"{cycle.window.max:g} s, and the moves between them cannot keep their limits "
                f"in the {max(budget, 0):.2f} s left")
    order, chosen = found
    return (candidate, tuple(names[i] for i in order),
            _segments(order, chosen, names, candidate, laps, tables, cycle.window.min),
            _segments(tuple(range(count)), user, names, candidate, laps, tables,
                      cycle.window.min))


def _segments(order: tuple[int, ...], chosen: Split, names: list[str], best: PartCandidate,
              laps: dict, tables: dict, shortest: float) -> tuple[Segment, ...]:
    """The segments of the cycle run in ``order`` with ``chosen`` durations,
    each bead its lap from rest to rest (``laps``: name -> RampedLap), a
    wait at home at the end where they take less than ``shortest`` [s]."""
    moves = tour_moves(order, **tables)
    kinds, labels = [SegmentKind.AIR], [f"home -> {names[order[0]]}"]
    for k, i in enumerate(order):
        after = f"{names[i]} -> {names[order[k + 1]]}" if k + 1 < len(order) \
            else f"{names[i]} -> home"
        kinds += [SegmentKind.APPROACH, SegmentKind.RETRACT, SegmentKind.AIR]
        labels += [f"{names[i]} approach", f"{names[i]} retract", after]
    out = []
    for move, d, kind, label in zip(moves, chosen.choice, kinds, labels):
        out.append(Segment(kind, label, float(move.durations[d]), float(move.energies[d]),
                           move.points))
        if kind is SegmentKind.APPROACH:
            bead = best.beads[names.index(label.removesuffix(" approach"))]
            lap = laps[bead.name]
            out.append(Segment(SegmentKind.BEAD, bead.name, lap.duration, lap.energy,
                               profile=bead))
    total = time_of(out)
    if total < shortest:
        out.append(Segment(SegmentKind.WAIT, "wait at home", shortest - total, 0.0))
    return tuple(out)


def _why(part: PartPlan) -> str:
    """What the candidates' beads broke, for the message."""
    broken = sorted({f"{b.name}: {b.reasons[0]}" for c in part.candidates for b in c.beads
                     if not b.feasible})
    return "; ".join(broken)


@dataclasses.dataclass(frozen=True)
class CycleMotion:
    """A cycle's joint motion sampled, home to home (SI units): times t
    (N,) [s], q, q_dot, q_ddot (N, n), and the index into the segments of
    the one each sample is in (N,)."""
    t: np.ndarray
    q: np.ndarray
    q_dot: np.ndarray
    q_ddot: np.ndarray
    segment: np.ndarray


def cycle_motion(cycle: Cycle, placement: Placement, segments: tuple, step: float
                 ) -> CycleMotion:
    """The cycle of ``segments`` at the part's ``placement``, every ``step``
    [s] of each segment and at its end -- a move along its path r(t / T), a
    bead along its lap from rest to rest (bead_laps.py), a wait at rest."""
    times, rows, index, clock = [], [], [], 0.0
    last = np.asarray(cycle.home, float)
    n = len(last)
    timed = [k for k, s in enumerate(segments) if s.duration > 0]  # (a move of no length: none)
    for k in timed:
        s = segments[k]
        at = np.linspace(0.0, s.duration, max(int(np.ceil(s.duration / step)), 1) + 1)
        if s.kind is SegmentKind.BEAD:
            p = s.profile
            task = run_task(cycle.bead(p.name).task, p.direction)
            lap = ramped_lap(task, placement, p.coefficients, cycle.ramp, step)
            at, q, q_dot, q_ddot = lap.t, lap.q, lap.q_dot, lap.q_ddot
        elif s.points is not None:
            move = AirPath.of(s.points)
            _, r, dr, ddr = move.samples(len(at))
            q, q_dot, q_ddot = r, dr / s.duration, ddr / s.duration ** 2
        else:                                           # a wait, or a move of no length
            q = np.repeat(last[None], len(at), axis=0)
            q_dot = q_ddot = np.zeros((len(at), n))
        # A segment's last sample is the next one's first: kept once, as that one's.
        keep = slice(None) if k == timed[-1] else slice(0, -1)
        times.append(clock + at[keep])
        rows.append((q[keep], q_dot[keep], q_ddot[keep]))
        index.append(np.full(len(at[keep]), k))
        # (A bead's own lap time, which is its duration in a plan: a file edited
        # by hand that says otherwise still gives a motion in time order.)
        clock, last = clock + at[-1], q[-1]
    q, q_dot, q_ddot = (np.vstack([r[i] for r in rows]) for i in range(3))
    return CycleMotion(np.concatenate(times), q, q_dot, q_ddot, np.concatenate(index))
