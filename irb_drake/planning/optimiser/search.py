"""The global search for the energy-optimal plan (docs/method.md §4).

The problem is non-convex, so local solves start from many places; but a
local solve costs about as much as screening a thousand placements, so the
search spends them only where they can win:

1. **Screening.** ``screen_samples`` placements, drawn (seeded) from the
   start box of the free placement variables, are each evaluated at
   constant path speed with the slowest lap of the window, in float, all
   at once (one batched joint path, one plant call per block of points):
   their true energy and their worst violation of every per-point limit.
2. **Starts.** The ``starts`` best screened placements that are pairwise
   apart (:data:`SEPARATION`), feasible ones first by energy, then the
   least infeasible of those that break only what a profile can mend, then
   those that break a geometric limit (the whole range is screened too
   where the start box has too few clear ones); each starts a local solve
   (IPOPT or SNOPT) on the search grid, with a0 for that lap time and
   a_i = 0 (docs/method.md §4), a geometric breach first mended by a
   feasibility phase, each cut at ``solver.stall_iterations``, in parallel
   on the sweep's backend (sweep.py: local processes or Dask).
3. **Refinement** from the best start on the finer refinement grid; then
   the check of every limit on a grid ``check_factor`` times denser, with
   the exact friction. Where the check finds a violation, that limit is
   tightened by :data:`BACK_OFF_FACTOR` times it and the refinement repeated
   (at most ``back_off_rounds`` times), each such round cut at
   ``solver.back_off_iterations``.
4. **The true energy** on the task's report grid (evaluation.py).
"""

from __future__ import annotations

import dataclasses
import enum
import time
from typing import Callable

import numpy as np

from irb_drake.planning.optimiser.evaluation import (
    ConstantSpeed,
    Delivered,
    GridPlants,
    Plan,
    check_grid_points,
    constant_speed,
    dense_trajectory,
    finish_plan,
    violated,
)
from irb_drake.planning.optimiser.program import (
    FEASIBILITY_TOLERANCE,
    Cost,
    GridProgram,
    true_energy_cost,
)
from irb_drake.planning.optimiser.solver import (
    LocalResult,
    chained,
    crashed,
    curvature_scale,
    solve,
)
from irb_drake.planning.optimiser.sweep import Sweeper
from irb_drake.planning.problem.cell import crossed_box
from irb_drake.planning.problem.constraints import (
    UNITS,
    JointAcceleration,
    JointJerk,
    JointSpeed,
    bound_width,
    check_trajectory,
    per_point,
)
from irb_drake.planning.problem.energy import power, sample_trajectory
from irb_drake.planning.problem.paths import place
from irb_drake.planning.problem.profiles import Profile, ProfileKind, ProfileSample
from irb_drake.planning.problem.task import (
    Objective,
    OptimiserFriction,
    Task,
    TaskError,
    fixed_at,
    with_profile,
)
from irb_drake.robot.friction import FrictionModel
from irb_drake.robot.kinematics import UnreachableError

BACK_OFF_FACTOR = 1.5   # a violated bound is tightened by this x the violation
# A back-off round that fails to solve is solved again with half its
# tightening, at most this many times in a row (then on a doubled grid).
HALVINGS = 2

# A five-cosine start breaking an acceleration or jerk bound by more than this
# x the bound's narrowest range on the dense grid goes to the spline with no
# refinement round (_first_budget; measured: 3.2-6.9 rad/s² on 5-10 mm
# corners against ranges of 0.2 rad/s², at most 0.12 on the shapes the five
# cosines plan, and on a star with 15 mm corners).
CORNER_SKIP = 5.0

# A refinement round starts at an optimum (of the search grid, or of the round
# before a back-off): the rows of a two-sided limit farther than this fraction
# of its range from a bound there are left out of its program and checked
# where it ends (program.py, GridProgram.solve). Measured on the shipped tasks:
# every row active at the refined optimum was at its bound at the start
# already; on its 60-point grid circle_r15 keeps 85 of 781 two-sided rows.
WARM_START_ROWS = 0.1
# The constant-speed laps an energy plan competes with: this many lap times
# evenly across the window, its ends included (8 k + 1: every eighth of the
# window is among them).
CONSTANT_SPEED_LAPS = 41
TIME_START_SLACK = 1.05  # lap-time objective: start 5 % slower than the fastest constant lap
# Two screened placements closer than this fraction of the start box, in
# every free variable, lie in one basin: only the better one starts a solve.
SEPARATION = 0.1


class PlanningError(RuntimeError):
    """No start produced a feasible plan; the message gives every reason,
    ``checks`` the dense-grid checks where the first start stopped (if its
    lap could be evaluated), ``starts`` the local solves that ran."""

    def __init__(self, message: str, checks: dict | None = None,
                 starts: list[LocalResult] | None = None):
        super().__init__(message)
        self.checks = checks
        self.starts = starts or []


class Stage(enum.Enum):
    SCREENING = "screening"
    START = "start"
    REFINEMENT = "refinement"
    TRUE_ENERGY = "true energy"
    CHECK = "dense check"
    DELIVERED = "delivered"
    PROFILE = "profile"


@dataclasses.dataclass(frozen=True)
class Progress:
    """One step of the search, for a progress line (output/plan_report.py)."""
    stage: Stage
    index: int                        # 1-based, of ``total``
    total: int
    result: LocalResult | None = None   # a local solve's, for START and REFINEMENT
    detail: str = ""


ProgressCallback = Callable[[Progress], None]


@dataclasses.dataclass(frozen=True)
class Screened:
    """Screening of placements (M free-variable vectors) at constant speed."""
    placements: np.ndarray      # (M, k)
    energy: np.ndarray          # (M,) true energy [J]; nan where unreachable
    fastest: np.ndarray         # (M,) shortest constant-speed lap the speed, acceleration
                                # and jerk limits allow [s]; nan where unreachable
    violation: np.ndarray       # (M,) worst violation of any per-point limit; inf unreachable
    relative: np.ndarray        # (M,) the same, each limit's relative to its range
                                # (Bounds.scale): the ranking of the infeasible
    geometric: np.ndarray       # (M,) the same, of the geometric limits alone (those
                                # no profile mends); inf unreachable
    lap_time: float             # of the constant-speed lap screened [s]
    wall_time: float

    def __add__(self, other: "Screened") -> "Screened":
        """Both screenings as one (of the same lap time)."""
        return Screened(*(np.concatenate([getattr(self, f), getattr(other, f)])
                          for f in ("placements", "energy", "fastest", "violation", "relative",
                                    "geometric")),
                        lap_time=self.lap_time, wall_time=self.wall_time + other.wall_time)


# ---------------------------------------------------------------- screening


def screen(task: Task, plants: GridPlants, program: GridProgram,
           placements: np.ndarray | None = None) -> Screened:
    """``placements`` (M, k) of the free variables (default
    ``screen_samples`` drawn, seeded, from the start box) at constant speed,
    T = the window's longest, on the search grid.

    Raises:
        TaskError: no sampled placement reaches the whole path, or even the
            fastest one's joint speed limits cannot make the lap window.
    """
    start = time.perf_counter()
    P = (task.placement.draw_starts(task.solver.screen_samples, task.solver.seed)
         if placements is None else placements)
    speed_bound, energy, violation, relative, geometric, fastest = _screen_placements(
        task, plants, program, P)
    if not np.isfinite(violation).any():
        fixed = ", ".join(f"placement.{v.coordinate.key} = {v.coordinate.to_file(v.value):g}"
                          for v in task.placement
                          if not v.free) or "none"
        raise TaskError(f"{task.source}: placement: no placement of {len(P)} screened in the "
                        f"start box reaches the whole path (fixed: {fixed})")
    if task.objective is Objective.ENERGY:
        _check_lap_window(task, speed_bound)
    return Screened(P, energy, fastest, violation, relative, geometric, task.lap_window.max,
                    time.perf_counter() - start)


def _screen_placements(task: Task, plants: GridPlants, program: GridProgram,
                       P: np.ndarray) -> tuple[np.ndarray, ...]:
    """Placements P (M, k) of the free variables at constant speed, T = the
    window's longest, all at once (one batched joint path, one plant call
    per block of points). Per placement: the joint speed limits' bound
    on the lap time [s] (:func:`_check_lap_window`), the true energy [J],
    the worst violation of any per-point screened limit (in its unit),
    relative to that limit's range, and relative, of the geometric limits
    alone, and the fastest constant-speed lap [s]; nan (violations inf)
    where a point is out of reach."""
    M, N = len(P), program.num_points
    kept, path = task.arm.path(task, program.theta).many(P)
    speed_bound, energy, fastest = (np.full(M, np.nan) for _ in range(3))
    violation, relative, geometric = (np.full(M, np.inf) for _ in range(3))
    if not len(kept):
        return speed_bound, energy, violation, relative, geometric, fastest
    speed_bound[kept] = _speed_bound(task, path.dq.reshape(len(kept), N, -1))
    speed = 2 * np.pi / task.lap_window.max
    h = np.full(len(kept) * N, speed)
    lap = sample_trajectory(plants.refine, task.robot.friction, path,
                            ProfileSample(h, np.zeros_like(h), np.zeros_like(h)))
    worst, worst_relative, worst_geometric = (np.zeros(len(kept)) for _ in range(3))
    for c in program.constraints:
        if not (c.per_point and c.screened):
            continue
        bounds = c.bounds(N)
        over = -bounds.margin(np.reshape(c.values(lap), (len(kept), -1)))
        over_relative = np.max(over / bounds.scale(), axis=1)
        worst = np.maximum(worst, np.max(over, axis=1))
        worst_relative = np.maximum(worst_relative, over_relative)
        if c.geometric:
            worst_geometric = np.maximum(worst_geometric, over_relative)
    # The stacked lap is M laps end to end: each point's dt is of its own lap's grid.
    watts = np.reshape(power(lap.p_joint, task.power), (len(kept), N))
    energy[kept] = watts.sum(axis=1) * (2 * np.pi / N) / speed
    fastest[kept] = _fastest_constant_lap(task, path, len(kept))
    violation[kept] = np.maximum(worst, 0.0)
    relative[kept] = np.maximum(worst_relative, 0.0)
    geometric[kept] = np.maximum(worst_geometric, 0.0)
    return speed_bound, energy, violation, relative, geometric, fastest


def _fastest_constant_lap(task: Task, path, count: int) -> np.ndarray:
    """Per placement, the shortest lap at constant path speed h within the
    joint speed, acceleration and jerk limits: q' = phi' h, q'' = phi'' h^2,
    q''' = phi''' h^3 at constant h, so h <= min over the lap and joints of
    v / |phi'|, sqrt(a / |phi''|), (j / |phi'''|)^(1/3); T = 2 pi / h [s]."""
    # Each limit's bounds and bounded joints are the registry's (constraints.py).
    limits = [(c, d, power) for c, d, power in ((JointSpeed.of(task), path.dq, 1.0),
                                                (JointAcceleration.of(task), path.ddq, 2.0),
                                                (JointJerk.of(task), path.dddq, 3.0))
              if c is not None]
    with np.errstate(divide="ignore"):
        h = np.min([np.min(np.reshape((c.upper / np.abs(d[:, :len(c.upper)])) ** (1 / power),
                                      (count, -1)), axis=1)
                    for c, d, power in limits], axis=0)
    return 2 * np.pi / h


def _start_lap_time(task: Task, screened: Screened, index: int) -> float:
    """The constant-speed lap a local solve starts from [s]: the screened one
    (the window's longest); for the lap-time objective, TIME_START_SLACK times the fastest
    constant lap the placement's speed, acceleration and jerk limits allow,
    a start that keeps them and leaves the solver only the lap to shorten."""
    if task.objective is Objective.ENERGY:
        return screened.lap_time
    return TIME_START_SLACK * float(screened.fastest[index])


def _speed_bound(task: Task, dq: np.ndarray) -> np.ndarray:
    """Per placement, the joint speed limits' bound on the lap time [s]:
    theta_dot <= min_j v_j / |phi'_j(theta)|, so T >= integral max_j
    |phi'_j| / v_j d theta, whatever the profile. ``dq`` is phi' of each
    placement on the search grid, (M, N, n)."""
    return np.max(np.abs(dq) / JointSpeed.of(task).upper, axis=-1).mean(axis=-1) * 2 * np.pi


def _check_lap_window(task: Task, speed_bound: np.ndarray) -> None:
    """Fails fast when no screened placement can make the lap window: each
    one's joint speed limits (:func:`_speed_bound`, nan where out of reach)
    allow no lap as short as the window's longest.

    Raises:
        TaskError: even the fastest placement's bound exceeds the window's longest lap.
    """
    fastest = float(np.nanmin(speed_bound))
    if fastest > task.lap_window.max:
        raise TaskError(
            f"{task.source}: lap_time_s: the window [{task.lap_window.min:g}, "
            f"{task.lap_window.max:g}] s cannot "
            f"be met: the joint speed limits (joint_speed) allow no lap faster than "
            f"{fastest:.2f} s at any of the {np.sum(np.isfinite(speed_bound))} placements "
            f"screened")


@dataclasses.dataclass(frozen=True)
class Starts:
    """The screened placements chosen to start local solves (indices, in
    start order), and how many of the first of them are clear: within
    every geometric limit, the collisions included."""
    chosen: list[int]
    clear: int


def select_starts(task: Task, screened: Screened, count: int,
                  late_violation: Callable[[np.ndarray], float] | None = None) -> Starts:
    """The ``count`` best screened placements that lie in different basins:
    those within every screened limit by energy (by their fastest
    constant-speed lap when minimising the lap time), then those that break
    only limits a profile can mend (the speeds, accelerations, torques),
    least infeasible first, then those that break a geometric one (the
    joint range, the reach: their starts go through a feasibility phase,
    :func:`solve_start`), least infeasible first.

    ``late_violation`` gives a placement's violation of the limits the
    screening left out (collisions: too costly for every placement); it is
    asked only of the placements about to be chosen, and one that fails it
    is passed over while others remain.
    """
    feasible = screened.violation <= FEASIBILITY_TOLERANCE
    mendable = screened.geometric <= FEASIBILITY_TOLERANCE
    score = screened.fastest if task.objective is Objective.TIME else screened.energy
    order = np.lexsort((np.where(feasible, score, screened.relative), ~feasible, ~mendable))
    order = [i for i in order if np.isfinite(screened.violation[i])]
    span = np.ptp(np.vstack([screened.placements.min(axis=0),
                             screened.placements.max(axis=0)]), axis=0)

    def distinct(i, chosen):
        return apart(screened.placements[i], [screened.placements[j] for j in chosen], span)

    chosen: list[int] = []
    passed_over: list[int] = []
    for i in order:
        if not distinct(i, chosen):
            continue
        if not mendable[i] or late_violation is not None and late_violation(
                screened.placements[i]) > FEASIBILITY_TOLERANCE:
            passed_over.append(i)
            continue
        chosen.append(i)
        if len(chosen) == count:
            break
    clear = len(chosen)
    for i in passed_over:   # fewer than count clear ones: the best of the rest
        if len(chosen) == count:
            break
        if distinct(i, chosen):
            chosen.append(i)
    return Starts(chosen, clear)


def start_points(task: Task, screened: Screened, chosen: list[int]) -> list[np.ndarray]:
    """z0 of each chosen screened placement: its free values and the constant
    profile of its start lap time (:func:`_start_lap_time`)."""
    return [np.concatenate([task.profile.constant(_start_lap_time(task, screened, i)),
                            screened.placements[i]]) for i in chosen]


def _late_violation(task: Task, program: GridProgram, lap_time: float
                    ) -> Callable[[np.ndarray], float]:
    """A placement's worst violation, at constant speed on the search grid, of
    the limits the screening leaves out (``Constraint.screened`` False);
    each placement evaluated once (a second choice of starts, after the
    whole range is screened, asks again of the first one's)."""
    a = task.profile.constant(lap_time)
    late = [c for c in program.constraints if not c.screened]
    known: dict[bytes, float] = {}

    def violation(p: np.ndarray) -> float:
        key = np.asarray(p, float).tobytes()
        if key not in known:
            lap = program.laps(np.concatenate([a, p]),
                               (FrictionModel.EXACT,))[FrictionModel.EXACT]
            known[key] = program.worst_violation(lap, late)
        return known[key]
    return violation


# ----------------------------------------------------------- local solves


def solve_start(program: GridProgram, z0: np.ndarray, index: int = 0) -> LocalResult:
    """A start's local solve from z0, its variables scaled by the cost's
    curvature at z0, to the task's ``solver.start_tolerance`` (it only ranks
    the starts: the refinement solves to ``solver.tolerance``), cut after
    ``solver.stall_iterations`` in all: a start that has not converged
    by then is a stalled start, and fails.

    A start whose placement breaks a geometric limit (the joint range, the
    reach, a collision: what no profile mends) first goes through a
    feasibility phase (:func:`made_feasible`), and is dropped, failed, where
    that finds no placement within them.
    """
    s = program.task.solver
    budget = s.stall_budget()
    try:
        phase = None
        if program.geometric_violation(program.float_lap(z0)) > FEASIBILITY_TOLERANCE:
            phase = made_feasible(program, z0, index, budget)
            if not phase.success:
                return phase
            budget = max(1, budget - (phase.iterations or 0))
        start = z0 if phase is None else phase.z
        result = solve(program, start, index, scale=curvature_scale(program, start),
                       tolerance=s.tolerance_of_starts(), max_iterations=budget)
    # A crashed start is a failed start, with its reason: Drake's solvers raise
    # RuntimeError (an evaluation that throws in C++, a solver that cannot
    # start); an evaluation outside the cached one raises ValueError (a point
    # out of reach, a singular spline system) or ArithmeticError (an overflow).
    except (RuntimeError, ValueError, ArithmeticError) as e:
        return crashed(program, z0, index, e)
    return result if phase is None else chained(phase, result, feasibility=phase)


def made_feasible(program: GridProgram, z0: np.ndarray, index: int,
                  max_iterations: int) -> LocalResult:
    """The feasibility phase of a start z0 whose placement breaks a geometric
    limit: a solve with no cost and only the geometric limits
    (GridProgram.feasibility), in at most ``max_iterations``, which moves
    the placement to a point within them, near z0, and leaves the profile
    as it is; failed (its detail says so) where it finds none."""
    result = solve(program.feasibility(), z0, index, max_iterations=max_iterations)
    if result.success:
        return result
    return dataclasses.replace(result, detail=f"feasibility phase: {result.detail}")


def _solve_job(task: Task, index: int, z0: np.ndarray) -> LocalResult:
    """A sweep job: the local solve from z0 on the task's search grid (the
    plants built once per worker, or inherited from the parent)."""
    plants = GridPlants.for_task(task)
    program = GridProgram(task, plants.search, task.solver.grid_points, plants.collision)
    return solve_start(program, z0, index)


def local_solves(task: Task, starts: list[np.ndarray], sweeper: Sweeper,
                 progress: ProgressCallback | None = None) -> list[LocalResult]:
    """A local solve from each start on ``sweeper``, in start order. On
    Ctrl-C the workers are stopped and KeyboardInterrupt goes on."""
    def done(count: int, total: int, result: LocalResult) -> None:
        if progress:
            progress(Progress(Stage.START, result.index + 1, total, result))
    return sweeper.map(_solve_job, [(task, index, z0) for index, z0 in enumerate(starts)],
                       done)


# -------------------------------------------------------------- refinement


def refinement_grid(task: Task, points: int) -> np.ndarray:
    """The refinement's theta grid of ``points`` [rad]: denser where the path
    bends, by the task's ``solver.bend_weight`` (Path.bend_grid)."""
    return task.path.bend_grid(points, task.solver.bend_weight)


def refine(task: Task, plants: GridPlants, z0: np.ndarray, scale: np.ndarray | None = None,
           progress: ProgressCallback | None = None, solve_first: bool = False,
           cost: Cost | None = None, stage: Stage | None = None,
           first_budget: int | None = None
           ) -> tuple[list[LocalResult], np.ndarray, dict | None, object]:
    """Refinement from z0 on the refinement grid (:func:`refinement_grid`),
    checked on the dense grid, with back-off of violated limits; the
    variables scaled by ``scale`` (default: the cost's curvature at z0 on the
    refinement grid). Returns the rounds, the final z, and its dense checks
    and trajectory (None, None if the first round failed).

    When the refinement grid is the search grid and the starts were solved
    to the task's tolerance, z0 is already that grid's optimum: the first
    round only checks it (unless ``solve_first``: z0 is only a start). A
    violation that a back-off could only fix by tightening a limit past half
    its range is a peak the grid does not see (a tight corner between two
    grid points): the grid is doubled instead (up to half the check grid),
    and the margins reset.

    A round that fails to solve does not end the refinement while a checked
    solution stands: it is solved again from the last checked solution with
    half the tightening that round added (at most :data:`HALVINGS` times in
    a row), then on the doubled grid with the margins reset (while the grid
    may double); else the last checked solution is the refinement's, its
    checks saying what it keeps.

    ``cost`` is what each round minimises (default the search's); ``stage``
    names its rounds in the progress (default :attr:`Stage.REFINEMENT`);
    ``first_budget`` caps the first round's iterations (default: the task's
    ``solver.max_iterations``).
    """
    s = task.solver
    stage = stage or Stage.REFINEMENT

    def program_on(points: int) -> GridProgram:
        return GridProgram(task, plants.refine, refinement_grid(task, points), plants.collision,
                           cost=cost)
    points = s.refine_grid_points
    fine = program_on(points)
    if scale is None:
        scale = curvature_scale(fine, z0)
    rounds, margins, added, z = [], {}, {}, z0
    kept = None          # (checks, trajectory) of z, the last checked solution
    halvings = 0
    solve_now = solve_first or points != s.grid_points or s.tolerance_of_starts() > s.tolerance
    total = s.back_off_rounds + 1
    checked = 0

    def say(detail: str) -> None:
        if progress:
            progress(Progress(stage, len(rounds), total, detail=detail))

    while checked < total:
        if solve_now:
            # A round after the first starts at a checked solution: a back-off
            # (its bounds moved a little) that stalls is cut at
            # solver.back_off_iterations and solved again with half its
            # tightening; the first round on a doubled grid at the stall budget.
            budget = (first_budget if not rounds
                      else s.back_off_budget() if margins else s.stall_budget())
            result = solve(fine, z, index=len(rounds), margins=margins, scale=scale,
                           near=WARM_START_ROWS, max_iterations=budget)
            rounds.append(result)
            if progress:
                progress(Progress(stage, len(rounds), total, result))
            if not result.success:
                if kept is None:
                    return rounds, z, None, None
                if added and halvings < HALVINGS:
                    halvings += 1
                    added = {n: 0.5 * m for n, m in added.items()}
                    margins = {n: m - added.get(n, 0.0) for n, m in margins.items()}
                    say("solving again from the last checked solution with half the "
                        "tightening")
                    continue
                if 2 * points <= check_grid_points(task) // 2:
                    points *= 2
                    fine = program_on(points)
                    margins, added, halvings = {}, {}, 0
                    say(f"solving again from the last checked solution on {points} points")
                    continue
                say("the last checked solution stands")
                break
            z = result.z
            halvings = 0
        solve_now = True
        a, _ = fine.split(z)
        trajectory = dense_trajectory(task, fine.placement(z), a, plants)
        checks = check_trajectory(task, trajectory)
        kept = (checks, trajectory)
        checked += 1
        violated = {n: c.max_violation for n, c in checks.items()
                    if c.max_violation > FEASIBILITY_TOLERANCE}
        unseen = [n for n, v in violated.items() if per_point(n) and margins.get(n, 0.0)
                  + BACK_OFF_FACTOR * v > 0.5 * bound_width(task, n, points)]
        finer = unseen and 2 * points <= check_grid_points(task) // 2
        if progress:
            if not violated:
                detail = "every limit kept"
            elif finer:
                detail = (f"violated between grid points: {', '.join(unseen)}; refinement grid "
                          f"{points} -> {2 * points} points")
            else:
                detail = "violated, tightening: " + ", ".join(
                    f"{n} by {v:.2e} {UNITS[n]}" for n, v in violated.items())
            progress(Progress(Stage.CHECK, checked, total, detail=detail))
        if not violated or (unseen and not finer):
            break      # kept; or a peak no grid up to half the check grid can see
        if finer:
            points *= 2
            fine = program_on(points)
            margins, added = {}, {}
            continue
        added = {n: BACK_OFF_FACTOR * v for n, v in violated.items()}
        for n, step in added.items():
            margins[n] = margins.get(n, 0.0) + step
    return rounds, z, *kept


# ------------------------------------------------------------------- plan


def _corners_too_tight(task: Task, checks: dict) -> bool:
    """Whether a Fourier profile's plan breaks an acceleration or jerk bound
    (it cannot slow down at each of many tight corners)."""
    broken = {n for n, c in checks.items() if c.max_violation > FEASIBILITY_TOLERANCE}
    return (task.profile.kind is ProfileKind.FOURIER
            and bool(broken & {"joint_acceleration", "joint_jerk"}))


def _replans(task: Task) -> bool:
    """Whether a too-smooth plan of ``task`` is planned again (:func:`plan`):
    an energy plan, its task's ``solver.free_form_knots`` not 0."""
    return task.objective is Objective.ENERGY and task.solver.free_form_knots > 0


def profile_hint(task: Task, checks: dict) -> str:
    """' (...)': what to try when a Fourier profile's plan breaks an
    acceleration or jerk bound (:func:`_corners_too_tight`); '' otherwise."""
    if not _corners_too_tight(task, checks):
        return ""
    knots = task.solver.free_form_knots or "N"
    return (f" (a {task.profile.order}-term Fourier profile cannot slow down at each of this "
            f"path's corners; a free-form one can: --profile spline:{knots}, or a longer lap "
            f"window or larger corners)")


def _stopped_at(task: Task, program: GridProgram, plants: GridPlants, z: np.ndarray
                ) -> tuple[str, dict | None]:
    """'; where the solver stopped: <violated limits>' for an error
    message, and the dense-grid checks there (None: not evaluable)."""
    a, _ = program.split(z)
    try:
        checks = check_trajectory(task, dense_trajectory(task, program.placement(z), a, plants))
    except (UnreachableError, ValueError) as e:
        return f"; where the solver stopped: {e}", None
    found = violated(checks)
    text = f"; where the solver stopped: {found}{profile_hint(task, checks)}" if found else ""
    return text, checks


def plan(task: Task, sweeper: Sweeper | None = None,
         progress: ProgressCallback | None = None) -> Plan:
    """The full search for ``task`` (:func:`plan_once`). An energy plan of
    a Fourier profile that breaks an acceleration or jerk bound -- its
    smooth terms cannot slow down at each of many tight corners
    (docs/method.md §4) -- is planned again with the spline profile of the
    task's ``solver.free_form_knots`` (unless 0), whose plan (its task's
    profile the spline's) is returned; its search time includes the first
    try's.

    Raises:
        TaskError, PlanningError: as :func:`plan_once` (the second try's).
    """
    start = time.perf_counter()
    try:
        first = plan_once(task, sweeper, progress)
    except PlanningError as e:
        if not (_replans(task) and e.checks and _corners_too_tight(task, e.checks)):
            raise
        broken, starts = violated(e.checks), e.starts
    else:
        if first.feasible or not (_replans(task) and _corners_too_tight(task, first.checks)):
            return first
        broken, starts = violated(first.checks), first.starts
    spline = with_profile(task, Profile(ProfileKind.SPLINE, task.solver.free_form_knots))
    basins = _basins(task, starts)
    if progress:
        progress(Progress(Stage.PROFILE, 1, 1, detail=(
            f"the {task.profile.order}-term Fourier profile breaks {broken}: it cannot slow "
            f"down at each of this path's corners; planning again with a "
            f"{task.solver.free_form_knots}-knot spline profile"
            + (f" from the {len(basins)} distinct placements its starts ended at"
               if basins else ""))))
    try:
        second = plan_once(spline, sweeper, progress, basins or None)
    except PlanningError:
        if not basins:
            raise
        # Every start from those placements failed: the spline's own screening.
        second = plan_once(spline, sweeper, progress)
    return dataclasses.replace(second, search_time=time.perf_counter() - start)


def _basins(task: Task, starts: list[LocalResult]) -> list[np.ndarray]:
    """The free placement values (k,) where the solved ``starts`` ended, one
    per basin (two within SEPARATION of the start box in every variable are
    one), the least cost first: where a search with another profile starts."""
    n_a = task.profile.order
    span = np.array([v.start_upper - v.start_lower for v in task.placement.free])
    basins: list[np.ndarray] = []
    for r in sorted((r for r in starts if r.success), key=lambda r: r.cost):
        p = np.asarray(r.z[n_a:], float)
        if apart(p, basins, span):
            basins.append(p)
    return basins


def apart(p: np.ndarray, others: list[np.ndarray], span: np.ndarray) -> bool:
    """Whether free placement values ``p`` lie in another basin than each of
    ``others``: farther than SEPARATION of ``span`` (a zero span: 1) in some
    variable."""
    span = np.where(span > 0, span, 1.0)
    return all(np.any(np.abs(p - q) > SEPARATION * span) for q in others)


def _screened_starts(task: Task, plants: GridPlants, program: GridProgram,
                     progress: ProgressCallback | None) -> list[np.ndarray]:
    """z0 of each start the screening picks (:func:`screen`,
    :func:`select_starts`), over every free variable's whole range where the
    start box holds too few clear basins."""
    screened = screen(task, plants, program)
    if progress:
        feasible = int(np.sum(screened.violation <= FEASIBILITY_TOLERANCE))
        progress(Progress(Stage.SCREENING, 1, 1, detail=(
            f"{len(screened.energy)} placements at constant speed, {feasible} within every "
            f"limit, {screened.wall_time:.2f} s")))
    late = _late_violation(task, program, screened.lap_time)
    chosen = select_starts(task, screened, task.solver.starts, late)
    if chosen.clear < task.solver.starts and not task.placement.start_box_is_range():
        # Too few basins in the start box keep the geometric limits (a fixture
        # stands where its optimum would be): the screening goes on over every
        # free variable's whole range.
        screened = screened + screen(task, plants, program, task.placement.draw_in_range(
            task.solver.screen_samples, task.solver.seed + 1))
        chosen = select_starts(task, screened, task.solver.starts, late)
        if progress:
            progress(Progress(Stage.SCREENING, 1, 1, detail=(
                f"too few placements in the start box clear of the geometric limits: "
                f"{task.solver.screen_samples} more over the whole range, {chosen.clear} "
                f"distinct clear starts")))
    if chosen.clear == 0:
        _refuse_crossed_boxes(task, program, screened)
    return start_points(task, screened, chosen.chosen)


def _refuse_crossed_boxes(task: Task, program: GridProgram, screened: Screened) -> None:
    """Fails fast when the path runs through one of the cell's fixed boxes at
    every reachable screened placement (a fixture standing where the part
    would go, at any placement the screening tried).

    Raises:
        TaskError: naming the box most of them cross.
    """
    boxes = task.arm.fixtures()
    reachable = screened.placements[np.isfinite(screened.violation)]
    if not boxes or not len(reachable):
        return
    points = place(task.path.local(program.theta), task.placement.with_free(reachable.T)).p
    crossed = crossed_box(boxes, np.broadcast_to(points, (len(reachable),) + points.shape[-2:]))
    if None in crossed:
        return
    name = max(set(crossed), key=crossed.count)
    raise TaskError(f"{task.source}: cell.boxes: the path runs through a fixed box at every one "
                    f"of the {len(reachable)} reachable placements screened, through {name!r} "
                    f"at {crossed.count(name)} of them")


def plan_once(task: Task, sweeper: Sweeper | None = None,
              progress: ProgressCallback | None = None,
              placements: list[np.ndarray] | None = None) -> Plan:
    """The full search for ``task``: screening, local solves (on
    ``sweeper``; default in this process), refinement, dense check, true
    energy; with ``placements`` (free values, at most ``solver.starts`` of
    them used), the local solves start there instead of at screened ones,
    at constant speed with the window's longest lap (an energy plan).

    Raises:
        TaskError: bad input found while setting up (e.g. unreachable placement).
        PlanningError: every start failed (the message lists their statuses).
    """
    start = time.perf_counter()
    plants = GridPlants.for_task(task)
    program = GridProgram(task, plants.search, task.solver.grid_points, plants.collision)
    if placements is not None:
        a0 = task.profile.constant(task.lap_window.max)
        starts = [np.concatenate([a0, p]) for p in placements[:task.solver.starts]]
    else:
        starts = _screened_starts(task, plants, program, progress)
    results = local_solves(task, starts, sweeper or Sweeper(), progress)
    good = [r for r in results if r.success]
    if not good:
        reasons = "; ".join(f"start {r.index + 1}: {r.reason()}" for r in results)
        stopped, checks = _stopped_at(task, program, plants, results[0].z)
        raise PlanningError(f"every start failed: {reasons}{stopped}", checks, results)
    best = min(good, key=lambda r: r.cost)
    # The refinement keeps the best start's variable scale (measured: as few
    # iterations as a scale measured anew on the refinement grid).
    budget = _first_budget(task, program, plants, best.z)
    if budget == 0:
        rounds, z, checks, trajectory = [], best.z, None, None
    else:
        rounds, z, checks, trajectory = refine(task, plants, best.z, best.scale, progress,
                                               first_budget=budget)
    if checks is None:
        # The refinement failed: keep the best start's plan, checked the same way.
        z = best.z
        a, _ = program.split(z)
        trajectory = dense_trajectory(task, program.placement(z), a, plants)
        checks = check_trajectory(task, trajectory)
    a, _ = program.split(z)
    placement = program.placement(z)
    steady = constant_speed(task, placement, plants, trajectory.clearance)
    result = finish_plan(task, placement, a, checks, results, best.index, rounds, trajectory,
                         plants, steady)
    if task.objective is Objective.ENERGY:
        result = deliver(task, plants, result, progress, steady)
    return dataclasses.replace(result, search_time=time.perf_counter() - start)


def _first_budget(task: Task, program: GridProgram, plants: GridPlants, z: np.ndarray
                  ) -> int | None:
    """The first refinement round's iteration cap from the best start z,
    where a Fourier plan that breaks an acceleration or jerk bound is
    planned again with a spline (:func:`plan`) and z breaks one already on
    the dense grid: 0 (no round) where it breaks one by more than
    :data:`CORNER_SKIP` times that bound's narrowest range, else the stall
    budget. Such a round fails in hundreds of iterations (measured: 189-216
    on 5-10 mm corners, whose starts break the bound by 3.2-6.9 rad/s²)
    before the spline takes over, and the spline takes over just as well
    without it. None (the solver's own cap) otherwise."""
    if not (_replans(task) and task.profile.kind is ProfileKind.FOURIER):
        return None
    a, _ = program.split(z)
    try:
        checks = check_trajectory(task, dense_trajectory(task, program.placement(z), a, plants))
    except (UnreachableError, ValueError):
        return None
    if not _corners_too_tight(task, checks):
        return None
    points = check_grid_points(task)
    far = any(checks[n].max_violation > CORNER_SKIP * bound_width(task, n, points)
              for n in ("joint_acceleration", "joint_jerk") if n in checks)
    return 0 if far else task.solver.stall_budget()


def deliver(task: Task, plants: GridPlants, optimum: Plan,
            progress: ProgressCallback | None = None,
            steady: ConstantSpeed | None = None) -> Plan:
    """The energy plan delivered from the search's (penalised) ``optimum``
    (docs/method.md §4.3): the least true energy among the candidates that
    keep every limit on the dense grid, all at the optimum's placement --

    * the penalised optimum itself;
    * with ``optimiser_friction: true_energy`` (the default), the
      true-energy stage: the profile re-optimised from it for the true
      energy (true friction, |.| barely smoothed) with the placement held,
      refined and checked like the refinement; and constant path speed at
      the best of :data:`CONSTANT_SPEED_LAPS` lap times across the window.

    So a delivered plan never spends more true energy than any of those
    constant-speed laps that keeps every limit. With ``penalised`` the
    penalised optimum is delivered as it is (the thesis's plan), the best
    constant-speed lap reported beside it. An infeasible optimum is
    returned as it is. ``steady`` is the optimum placement's
    :class:`ConstantSpeed` where the caller has it: every candidate shares it.
    """
    steady = steady or constant_speed(task, optimum.placement, plants,
                                      optimum.trajectory.clearance)
    # One lap time where the window is one (a curve point, a baseline search).
    window = steady.laps(np.unique(np.linspace(task.lap_window.min, task.lap_window.max,
                                               CONSTANT_SPEED_LAPS)))
    best_constant = min((c for c in window if c.feasible), key=lambda c: c.energy,
                        default=None)
    constant = ({Delivered.CONSTANT_SPEED: best_constant.energy}
                if best_constant is not None else {})
    optimum = dataclasses.replace(optimum, delivered=Delivered.PENALISED_OPTIMUM,
                                  best_constant_speed=best_constant,
                                  candidates={Delivered.PENALISED_OPTIMUM: optimum.energy}
                                  | constant)
    if not optimum.feasible or task.optimiser_friction is OptimiserFriction.PENALISED:
        return optimum
    candidates = [optimum]
    held = fixed_at(task, optimum.placement)
    rounds, a, checks, trajectory = refine(held, plants, optimum.coefficients, progress=progress,
                                           solve_first=True, cost=true_energy_cost(task),
                                           stage=Stage.TRUE_ENERGY)
    if checks is not None:
        stage = finish_plan(task, optimum.placement, a, checks, optimum.starts,
                            optimum.best_start, optimum.refinements, trajectory, plants, steady)
        if stage.feasible:
            candidates.append(dataclasses.replace(stage, delivered=Delivered.TRUE_ENERGY_STAGE))
    best = min(candidates, key=lambda p: p.energy)
    if best_constant is not None and best_constant.energy < best.energy:
        a = task.profile.constant(best_constant.lap_time)
        dense = dense_trajectory(task, optimum.placement, a, plants)
        best = dataclasses.replace(
            finish_plan(task, optimum.placement, a, check_trajectory(task, dense),
                        optimum.starts, optimum.best_start, optimum.refinements, dense, plants,
                        steady),
            delivered=Delivered.CONSTANT_SPEED)
    chosen = dataclasses.replace(
        best, best_constant_speed=best_constant, true_energy_rounds=rounds,
        candidates={p.delivered: p.energy for p in candidates} | constant)
    if progress:
        others = ", ".join(f"{k.value.replace('_', ' ')} {e:.3f} J"
                           for k, e in chosen.candidates.items() if k is not chosen.delivered)
        progress(Progress(Stage.DELIVERED, 1, 1, detail=(
            f"{chosen.delivered.value.replace('_', ' ')}: {chosen.energy:.3f} J true energy at "
            f"{chosen.lap_time:.3f} s ({others})")))
    return chosen
