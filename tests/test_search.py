"""The search: screening against per-placement evaluation, the choice of
starts, a short optimisation of circle_r15 (feasible, better than its start,
reproducible), and its failures."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from irb_drake.planning.optimiser.evaluation import GridPlants, evaluate_plan, sample_plan
from irb_drake.planning.optimiser.program import FEASIBILITY_TOLERANCE, GridProgram
from irb_drake.planning.optimiser.search import (
    SEPARATION,
    PlanningError,
    plan,
    screen,
    select_starts,
)
from irb_drake.planning.problem.constraints import check_trajectory
from irb_drake.planning.problem.task import Objective, TaskError, with_overrides


def _short(task):
    return with_overrides(task, screen_samples=60, starts=2, grid_points=20,
                          refine_grid_points=30, report_grid_points=601, seed=3)


@pytest.fixture(scope="module")
def short_plan(task):
    return plan(_short(task))


@pytest.fixture(scope="module")
def screened(task):
    short = _short(task)
    plants = GridPlants.for_task(short)
    program = GridProgram(short, plants.search, short.solver.grid_points)
    return short, plants, program, screen(short, plants, program)


def test_screening_equals_each_placement_evaluated_alone(screened):
    """The batched screen (all placements in one joint path and plant pass)
    gives each placement's own constant-speed energy and feasibility."""
    task, plants, program, s = screened
    a = task.profile.constant(s.lap_time)
    reachable = np.flatnonzero(np.isfinite(s.violation))
    assert len(reachable) > 10
    for i in reachable[:8]:
        placement = program.placement(np.concatenate([a, s.placements[i]]))
        lap = sample_plan(task, placement, a, program.num_points, plants.refine,
                          collision=plants.collision)
        assert s.energy[i] == pytest.approx(lap.energy(task.power), rel=1e-12)
        # Every limit but the collisions, which are checked later, for the chosen only.
        worst = max(c.max_violation for n, c in check_trajectory(task, lap).items()
                    if n != "collision")
        assert s.violation[i] == pytest.approx(worst, rel=1e-9, abs=1e-12)


def test_starts_are_the_best_distinct_screened_placements(screened):
    task, _, program, s = screened
    starts = [s.placements[i] for i in select_starts(task, s, 4).chosen]
    feasible = s.violation <= FEASIBILITY_TOLERANCE
    best = np.nanargmin(np.where(feasible, s.energy, np.nan))
    assert starts[0] == pytest.approx(s.placements[best])
    span = np.ptp(s.placements, axis=0)
    for i, p in enumerate(starts):
        for v, x in zip(program.free, p):
            assert v.start_lower <= x <= v.start_upper
        for q in starts[:i]:
            assert np.any(np.abs(p - q) > SEPARATION * span)


def test_short_optimisation_is_feasible_and_better_than_its_start(task, short_plan):
    short = _short(task)
    assert short_plan.feasible
    assert all(c.max_violation <= 1e-6 for c in short_plan.checks.values())
    best = short_plan.starts[short_plan.best_start]
    program = GridProgram(short, GridPlants.for_task(short).search, short.solver.grid_points)
    start = evaluate_plan(short, program.placement(best.z0), program.split(best.z0)[0])
    assert short_plan.energy < start.energy
    assert short_plan.energy < short_plan.energy_constant_speed
    assert short.lap_window.min - 1e-6 <= short_plan.lap_time <= short.lap_window.max + 1e-6
    assert short_plan.search_time > 0


def test_same_seed_same_result(task, short_plan):
    again = plan(_short(task))
    assert again.coefficients == pytest.approx(short_plan.coefficients, rel=1e-12, abs=1e-12)
    assert dataclasses.astuple(again.placement) == pytest.approx(
        dataclasses.astuple(short_plan.placement), rel=1e-12, abs=1e-12)
    assert again.energy == pytest.approx(short_plan.energy, rel=1e-12)


@pytest.mark.parametrize("refine_grid", ["finer", "same"])
def test_loosely_solved_starts_plan_what_tightly_solved_ones_do(task, refine_grid):
    """The start solves stop at the looser start tolerance; the refinement
    solves to the task's tolerance, also when its grid is the search grid
    (then it solves, where tight starts would only be checked): the same
    plan either way, from fewer start evaluations."""
    short = _short(task)
    if refine_grid == "same":
        short = with_overrides(short, refine_grid_points=short.solver.grid_points)
    assert short.solver.tolerance_of_starts() > short.solver.tolerance
    loose = plan(short)
    tight = plan(with_overrides(short, start_tolerance=short.solver.tolerance))
    assert loose.energy == pytest.approx(tight.energy, rel=1e-7)
    assert loose.coefficients == pytest.approx(tight.coefficients, abs=1e-5)
    # The best start: the same basin (two starts may share one), its cost
    # within the start tolerance of the tight one's.
    best = {name: min(r.cost for r in p.starts if r.success)
            for name, p in (("loose", loose), ("tight", tight))}
    assert best["loose"] == pytest.approx(best["tight"], rel=short.solver.start_tolerance)
    assert sum(r.evaluations for r in loose.starts) < sum(r.evaluations for r in tight.starts)
    if refine_grid == "same":
        assert loose.refinements


def test_a_start_tolerance_of_null_solves_the_starts_to_the_tolerance(tmp_path):
    import yaml

    from irb_drake.formats.task_file import TASKS_DIR, load_task
    raw = yaml.safe_load((TASKS_DIR / "circle_r15.yaml").read_text())
    raw["solver"]["start_tolerance"] = None
    (tmp_path / "older.yaml").write_text(yaml.safe_dump(raw))
    older = load_task(str(tmp_path / "older.yaml"))
    assert older.solver.start_tolerance is None
    assert older.solver.tolerance_of_starts() == older.solver.tolerance == 1e-7
    assert load_task("circle_r15").solver.tolerance_of_starts() == 1e-3


def test_every_start_failing_is_an_error_with_reasons(task):
    # One iteration cannot converge: every start fails, and the error says so.
    hopeless = with_overrides(_short(task), max_iterations=1)
    with pytest.raises(PlanningError, match="every start failed: start 1: .*start 2: "):
        plan(hopeless)


def test_start_box_out_of_reach_is_a_task_error(task):
    far = task.placement.replaced(x_c=dataclasses.replace(task.placement["x_c"], start_lower=1.4,
                                                          start_upper=1.5))
    with pytest.raises(TaskError, match="no placement .* reaches the whole path"):
        plan(dataclasses.replace(_short(task), placement=far))


def test_a_small_rounded_polygon_plans_feasibly_on_its_own_shape(tmp_path):
    """A 160 x 120 mm rectangle, 25 mm corners, beta free: the whole search on
    a shape that is not a circle. The plan keeps every limit on the dense grid,
    beats its start, and its laps run along the rounded rectangle."""
    import yaml

    from irb_drake.formats.task_file import TASKS_DIR, load_task
    raw = yaml.safe_load((TASKS_DIR / "rectangle_glue.yaml").read_text())
    raw["path"] = {"kind": "rounded_polygon", "corner_radius_mm": 25.0,
                   "vertices_mm": [[-80.0, -60.0], [80.0, -60.0], [80.0, 60.0], [-80.0, 60.0]]}
    raw["lap_time_s"] = {"min_s": 8.0, "max_s": 10.0}
    (tmp_path / "small.yaml").write_text(yaml.safe_dump(raw))
    small = with_overrides(load_task(str(tmp_path / "small.yaml")), screen_samples=80, starts=2,
                           grid_points=24, refine_grid_points=40, report_grid_points=801)
    result = plan(small)
    assert result.feasible and "beta" in small.free_names
    # The bend grid puts the 40 points where the corners need them: never doubled.
    assert {r.grid_points for r in result.refinements} == {40}
    # 40 uniform points put about three on each 35 mm corner: the acceleration
    # peaks between them are too high to back off, so the grid doubled.
    uniform = plan(with_overrides(small, bend_weight=0.0))
    assert uniform.feasible and uniform.refinements[-1].grid_points == 80
    best = result.starts[result.best_start]
    program = GridProgram(small, GridPlants.for_task(small).search, small.solver.grid_points)
    start = evaluate_plan(small, program.placement(best.z0), program.split(best.z0)[0])
    assert result.energy < start.energy
    assert small.lap_window.min - 1e-6 <= result.lap_time <= small.lap_window.max + 1e-6
    # The TCP of the dense lap lies on the rounded rectangle: inside the
    # 160 x 120 mm box, on its straight edges away from the corners.
    P0 = result.placement.centre()
    local = (result.trajectory.tcp - P0) @ result.placement.rotation()
    assert np.abs(local[:, 2]).max() < 1e-12
    box = np.max(np.abs(local[:, :2]), axis=0)
    assert box == pytest.approx([0.08, 0.06], abs=1e-6)
    on_edge = np.isclose(np.abs(local[:, 0]), 0.08, atol=1e-9) | \
        np.isclose(np.abs(local[:, 1]), 0.06, atol=1e-9)
    assert 0.6 < np.mean(on_edge) < 0.9     # straight edges: 460 of 543 mm


def test_fastest_constant_lap_is_where_speed_or_acceleration_binds(task):
    """The screening's fastest constant-speed lap of a placement: at that lap
    time the joint speed and acceleration limits hold on the grid and one of
    them is reached; 1 % faster, one is broken. (The lap-time objective
    starts its solves 5 % slower than it.)"""
    timed = dataclasses.replace(_short(task), objective=Objective.TIME)
    plants = GridPlants.for_task(timed)
    program = GridProgram(timed, plants.search, timed.solver.grid_points)
    s = screen(timed, plants, program)
    for i in np.flatnonzero(np.isfinite(s.fastest))[:5]:
        placement = program.placement(np.concatenate([timed.profile.constant(9.0),
                                                      s.placements[i]]))
        margins = {}
        for factor in (1.0, 0.99):
            lap = sample_plan(timed, placement, timed.profile.constant(factor * s.fastest[i]),
                              program.num_points, plants.refine, collision=plants.collision)
            checks = check_trajectory(timed, lap)
            margins[factor] = min(checks[n].worst_margin
                                  for n in ("joint_speed", "joint_acceleration"))
        assert abs(margins[1.0]) < 1e-9
        assert margins[0.99] < -1e-6


TRIANGLE = """name: triangle
path:
  kind: rounded_polygon
  corner_radius_mm: 25.0
  vertices_mm: [[-156, -90], [156, -90], [0, 180.2]]
lap_time_s: {min_s: 12.0, max_s: 14.0}
"""


def test_the_refinement_grid_sees_the_corner_peaks_a_uniform_grid_misses(tmp_path):
    """A tight triangle (25 mm corners) at constant speed, turned three ways
    in its plane: the joint accelerations peak in its corners. The 40-point
    bend grid (bend_weight 1) sees every joint's peak on the dense grid to
    3 %; the uniform grid of as many points misses one by more than 5 %."""
    from irb_drake.formats.task_file import load_task
    (tmp_path / "triangle.yaml").write_text(TRIANGLE)
    task = load_task(str(tmp_path / "triangle.yaml"))
    plants = GridPlants.for_task(task)
    for beta in (0.0, 0.3, 1.0):
        z = np.concatenate([task.profile.constant(13.0), [np.radians(30.0), beta, 0.8, 0.3]])

        def peaks(grid):
            lap = GridProgram(task, plants.refine, grid).float_lap(z)
            return np.max(np.abs(lap.q_ddot), axis=0)
        dense = peaks(800)
        assert np.all(peaks(task.path.bend_grid(40, 1.0)) >= 0.97 * dense), beta
        assert np.any(peaks(40) < 0.95 * dense), beta


@pytest.mark.slow
def test_a_back_off_round_that_fails_to_solve_is_solved_again(monkeypatch):
    """rectangle_glue's refinement needs a back-off round; made to fail, the
    refinement solves again from the last checked solution with half the
    tightening, and the plan is still feasible (and no dearer than constant
    speed at its placement)."""
    from irb_drake.formats.task_file import load_task
    from irb_drake.planning.optimiser import search
    from irb_drake.planning.optimiser.solver import SolveStatus
    real, failed = search.solve, []

    def solve(program, z0, index=0, margins=None, **options):
        result = real(program, z0, index, margins=margins, **options)
        if margins and not failed:   # the refinement's first back-off round
            failed.append(result)
            return dataclasses.replace(result, status=SolveStatus.SOLVER_FAILED,
                                       detail="made to fail")
        return result
    monkeypatch.setattr(search, "solve", solve)
    result = plan(load_task("rectangle_glue"))
    rounds = result.refinements
    statuses = [r.success for r in rounds]
    assert failed and False in statuses and statuses[-1]
    after = statuses.index(False) + 1
    # Solved again from where the round before it ended (the last checked solution).
    np.testing.assert_array_equal(rounds[after].z0, rounds[after - 2].z)
    assert result.feasible
    assert result.energy <= result.best_constant_speed.energy + 1e-9


def test_the_least_infeasible_start_is_least_relative_to_each_limits_range(task):
    """Bounds.scale: a two-sided range's width, a one-sided bound's size, or 1
    where that is 0. With no placement feasible, the one whose violation is
    the smaller part of its limit's range starts first, whatever the units."""
    from irb_drake.planning.optimiser.search import Screened
    from irb_drake.planning.problem.constraints import Bounds
    scale = Bounds(np.array([-1.0, 0.1, -np.inf]), np.array([3.0, np.inf, 0.0])).scale()
    np.testing.assert_array_equal(scale, [4.0, 0.1, 1.0])
    placements = np.array([[0.0, 0.5, 0.0], [1.0, 0.9, 0.5]])
    # The first: 2 N m over a 400 N m torque range; the second: 0.05 rad/s^2
    # over a 0.2 rad/s^2 acceleration range.
    screened = Screened(placements, energy=np.array([50.0, 60.0]), fastest=np.full(2, 9.0),
                        violation=np.array([2.0, 0.05]), relative=np.array([0.005, 0.25]),
                        geometric=np.zeros(2), lap_time=10.0, wall_time=0.0)
    assert select_starts(task, screened, 2).chosen == [0, 1]


def test_a_second_profile_starts_once_per_basin_where_the_first_s_starts_ended(task):
    """search._basins: the solved starts' end placements, the least cost
    first, one per basin (two within SEPARATION of the start box in every
    free variable are one); failed starts give none."""
    from irb_drake.planning.optimiser.search import _basins
    from irb_drake.planning.optimiser.solver import LocalResult, SolveStatus
    n_a = task.profile.order
    span = np.array([v.start_upper - v.start_lower for v in task.placement.free])

    def result(cost, p, status=SolveStatus.SOLVED):
        z = np.concatenate([np.zeros(n_a), p])
        return LocalResult(0, "snopt", status, "", 1, 1, 0.0, cost, z, z)
    p = np.array([v.start_lower for v in task.placement.free]) + 0.5 * span
    near = p + 0.5 * SEPARATION * span            # the same basin as p
    far = p + 2.0 * SEPARATION * span * np.eye(len(span))[0]
    basins = _basins(task, [result(60.0, near), result(50.0, p), result(55.0, far),
                            result(10.0, p - span / 4, SolveStatus.SOLVER_FAILED)])
    assert len(basins) == 2
    np.testing.assert_array_equal(basins[0], p)
    np.testing.assert_array_equal(basins[1], far)


def test_a_dense_check_at_a_held_placement_reuses_its_path_and_gives_the_same_lap(task):
    """GridPlants.dense_path: consecutive dense laps at one placement share
    the joint path and clearances, and equal the lap sampled afresh (with
    the collision model) to the last bit; another placement is its own."""
    from irb_drake.planning.optimiser.evaluation import (
        check_grid_points,
        dense_trajectory,
        sample_plan,
    )
    from irb_drake.planning.problem.placement import Placement
    plants = GridPlants.for_task(task, search=False)
    placement = Placement(alpha=0.66, beta=0.0, gamma=0.0, x_c=0.63, y_c=0.0, z_c=0.43)
    a = task.profile.constant(9.5)
    b = a + np.array([0.0, 0.05, 0.0, 0.0, 0.0])
    first, second = (dense_trajectory(task, placement, x, plants) for x in (a, b))
    assert plants.dense_path(task, placement)[0].q is first.q is second.q
    fresh = sample_plan(task, placement, b, check_grid_points(task), plants.refine,
                        collision=plants.collision)
    for field in ("q", "q_dot", "q_ddot", "tau", "clearance"):
        np.testing.assert_array_equal(getattr(second, field), getattr(fresh, field))
    moved = dense_trajectory(task, dataclasses.replace(placement, z_c=0.40), a, plants)
    assert not np.array_equal(moved.q, first.q)


SHAPES = Path(__file__).resolve().parents[1] / "docs" / "shapes"


def test_a_fourier_plan_that_cannot_slow_at_tight_corners_skips_or_cuts_its_refinement(
        task, short_plan):
    """Where the five-cosine plan's best start already breaks the
    acceleration bound on the dense grid, its first refinement round -- one
    that fails before the spline takes over -- is left out (the hexagon with
    10 mm corners: broken by more than CORNER_SKIP times the bound's range;
    216 iterations uncut, measured) or cut at solver.stall_iterations (the
    star with 15 mm corners, broken a little). Either way the plan handed to
    the spline breaks the acceleration bound. From a circle's plan that
    keeps every limit the first round is the solver's own."""
    from irb_drake.formats.task_file import load_task
    from irb_drake.planning.optimiser.evaluation import check_grid_points
    from irb_drake.planning.optimiser.search import (
        CORNER_SKIP,
        _corners_too_tight,
        _first_budget,
        plan_once,
    )
    from irb_drake.planning.problem.constraints import bound_width
    hexagon = with_overrides(load_task(str(SHAPES / "hexagon_10mm_corners.yaml")), starts=2)
    skipped = plan_once(hexagon)
    assert skipped.refinements == [] and not skipped.feasible
    assert _corners_too_tight(hexagon, skipped.checks)
    assert skipped.checks["joint_acceleration"].max_violation > CORNER_SKIP * bound_width(
        hexagon, "joint_acceleration", check_grid_points(hexagon))

    star = with_overrides(load_task(str(SHAPES / "star_15mm_corners.yaml")), starts=2)
    cut = plan_once(star)
    assert cut.refinements[0].iterations <= star.solver.stall_budget() + 1
    assert not cut.refinements[0].success and not cut.feasible
    assert _corners_too_tight(star, cut.checks)

    short = _short(task)
    plants = GridPlants.for_task(short)
    program = GridProgram(short, plants.search, short.solver.grid_points)
    assert short_plan.feasible
    z = program.join(short_plan.coefficients, short_plan.placement)
    assert _first_budget(short, program, plants, z) is None


def test_a_back_off_round_is_cut_at_its_own_budget_the_first_round_is_not():
    """solver.back_off_iterations caps each back-off round of the
    refinement (a round on the grid of the round before; figure_eight: one of
    52 iterations by default), not the first (27)."""
    from irb_drake.formats.task_file import load_task
    budget = 20

    def back_offs(p):
        return [r for before, r in zip(p.refinements, p.refinements[1:])
                if r.grid_points == before.grid_points]
    default = plan(load_task("figure_eight"))
    assert max(r.iterations for r in back_offs(default)) > budget
    cut = plan(with_overrides(load_task("figure_eight"), back_off_iterations=budget))
    assert cut.refinements[0].iterations > budget
    assert back_offs(cut) and all(r.iterations <= budget + 1 for r in back_offs(cut))
