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
from irb_drake.planning.optimiser.search import BACK_OFF_FACTOR, _apart, refinement_grid, screen
from irb_drake.planning.optimiser.solver import curvature_scale, solve_once
from irb_drake.planning.optimiser.sweep import ProgressCallback, Sweeper
from irb_drake.planning.problem.constraints import Bounds
from irb_drake.planning.problem.cycle import Cycle
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.task import Task, TaskError
from irb_drake.planning.studies.placement_map import optimised_cell
from irb_drake.robot.kinematics import UnreachableError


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
    screened_energy: float       # the beads at constant speed, the window's longest lap [J]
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


def bead_tasks(cycle: Cycle, direction: Direction) -> tuple[Task, ...]:
    """Every bead's task, run ``direction``."""
    if direction is Direction.FORWARD:
        return tuple(b.task for b in cycle.beads)
    return tuple(dataclasses.replace(b.task, path=b.task.path.reversed()) for b in cycle.beads)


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
        if _apart(P[i], [P[j] for j in chosen], span):
            chosen.append(int(i))
    return chosen


def candidate_job(forward: tuple[Task, ...], reverse: tuple[Task, ...], names: tuple[str, ...],
                  placement: Placement, screened_energy: float) -> PartCandidate:
    """A sweep job (step 3): every bead's profile at ``placement``, both
    ways round, the cheaper feasible one kept (forward where neither is)."""
    beads = []
    for name, ahead, back in zip(names, forward, reverse):
        runs = []
        for task, direction in ((ahead, Direction.FORWARD), (back, Direction.REVERSE)):
            cell = optimised_cell(task, GridPlants.for_task(task, search=False), placement, None)
            runs.append(BeadProfile(name, direction, cell.energy, cell.lap_time, cell.reasons,
                                    cell.coefficients))
        feasible = [r for r in runs if r.feasible]
        beads.append(min(feasible, key=lambda r: r.energy) if feasible else runs[0])
    return PartCandidate(placement, screened_energy, tuple(beads))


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
    tasks = tuple(f if b.direction is Direction.FORWARD else r
                  for f, r, b in zip(forward, reverse, candidate.beads))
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
        # grid's points is tightened by search.BACK_OFF_FACTOR times it, for all.
        broken: dict[str, float] = {}
        for task, a in zip(tasks, coefficients):
            try:
                checks = evaluate_plan(task, placement, a).checks
            except (UnreachableError, ValueError):
                return None
            for name, c in checks.items():
                if c.max_violation > FEASIBILITY_TOLERANCE:
                    broken[name] = max(broken.get(name, 0.0), c.max_violation)
        if not broken:
            break
        margins = {n: margins.get(n, 0.0) + BACK_OFF_FACTOR * v for n, v in broken.items()}
    else:
        return None
    again = candidate_job(forward, reverse, tuple(b.name for b in cycle.beads), placement,
                          candidate.screened_energy)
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
    jobs = [(forward, reverse, names, cycle.placement.with_free(P[i]), float(energy[i]))
            for i in chosen]
    tried = tuple((sweeper or Sweeper()).map(candidate_job, jobs, progress))
    feasible = [c for c in tried if c.feasible]
    best = min(feasible, key=lambda c: c.energy) if feasible else None
    if best is not None:
        best = polished(cycle, best) or best
    return PartPlan(best, tried, len(P), time.perf_counter() - start)
