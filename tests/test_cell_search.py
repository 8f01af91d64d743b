"""The search among a cell's limits (docs/method.md §4.2): starts that break a
geometric limit come last and go through a feasibility phase, a start that
stalls is cut at its iteration budget, and a six-axis cell whose box stands
where the free optimum would be gets the plan of many more starts."""

from pathlib import Path

import numpy as np
import pytest

from irb_drake.formats.task_file import load_task
from irb_drake.planning.optimiser.evaluation import GridPlants
from irb_drake.planning.optimiser.program import FEASIBILITY_TOLERANCE, GridProgram
from irb_drake.planning.optimiser.search import (
    Screened,
    made_feasible,
    plan,
    select_starts,
    solve_start,
)
from irb_drake.planning.problem.task import with_overrides

CELLS = Path(__file__).resolve().parent.parent / "docs" / "cells"


def test_starts_that_break_a_geometric_limit_come_after_those_a_profile_can_mend(task):
    """Three screened placements: one within every limit, one that breaks
    only an acceleration bound (a profile can slow down), one that breaks
    the joint range by less, relative to its range, than that. The last
    starts last, and only the first two are clear."""
    placements = np.array([[0.0, 0.5, 0.0], [1.0, 0.9, 0.5], [0.5, 0.1, 0.3]])
    screened = Screened(placements, energy=np.array([80.0, 50.0, 40.0]), fastest=np.full(3, 9.0),
                        violation=np.array([0.0, 0.06, 0.01]),
                        relative=np.array([0.0, 0.3, 0.01]),
                        geometric=np.array([0.0, 0.0, 0.01]), lap_time=10.0, wall_time=0.0)
    starts = select_starts(task, screened, 3)
    assert starts.chosen == [0, 1, 2]
    assert starts.clear == 2


def _contour_spline_arm6():
    task = load_task("contour_spline", model="arm6")
    return with_overrides(task, grid_points=20)


def test_the_feasibility_phase_moves_a_start_into_the_joint_range():
    """A screened start of contour_spline on six axes whose wrist breaks the
    joint range by 0.11 rad (measured): the phase ends within every
    geometric limit with the profile untouched, and the start then solves."""
    task = _contour_spline_arm6()
    plants = GridPlants.for_task(task)
    program = GridProgram(task, plants.search, task.solver.grid_points, plants.collision)
    z0 = np.concatenate([task.profile.constant(12.0), [0.977, 0.404, 1.0, 0.241]])
    assert program.geometric_violation(program.float_lap(z0)) > 0.05
    phase = made_feasible(program, z0, 0, 80)
    assert phase.success
    assert program.geometric_violation(program.float_lap(phase.z)) <= FEASIBILITY_TOLERANCE
    np.testing.assert_array_equal(phase.z[:program.n_a], z0[:program.n_a])
    result = solve_start(program, z0)
    assert result.success and result.feasibility is not None
    assert result.iterations >= phase.iterations and result.wall_time >= phase.wall_time


def test_a_start_is_cut_at_its_iteration_budget(task):
    """solver.stall_iterations bounds each start: with it one above the
    shorter of two starts' iterations (19 and 28, measured), the longer is
    cut there (the solver's iteration limit), the shorter solves as
    before, and a plan comes out of it."""
    short = with_overrides(task, screen_samples=60, starts=2, grid_points=20,
                           refine_grid_points=30, report_grid_points=601, seed=3)
    free = plan(short)
    longer = max(free.starts, key=lambda r: r.iterations)
    shorter = min(free.starts, key=lambda r: r.iterations)
    budget = shorter.iterations + 1
    assert short.solver.stall_iterations > longer.iterations > budget + 2
    cut = plan(with_overrides(short, stall_iterations=budget))
    assert cut.starts[longer.index].detail == "kIterationLimit"
    # SNOPT's log counts the iteration at which it stops over its limit too.
    assert budget <= cut.starts[longer.index].iterations <= budget + 1
    assert cut.starts[shorter.index].iterations == shorter.iterations
    assert cut.starts[shorter.index].cost == pytest.approx(shorter.cost, rel=1e-12)
    assert cut.feasible


@pytest.mark.slow
def test_a_guard_over_the_free_optimum_s_wrist_gets_the_plan_of_24_starts():
    """docs/cells/guard_over_wrist.yaml: a box where the circle's free
    optimum holds the wrist. Most of the start box collides; the default
    six starts (which delivered 264.6 J before the search screened beyond
    the start box) come within 2 % of 24 starts, above the guard, outside
    the start box, with every limit kept on the dense grid."""
    task = load_task(str(CELLS / "guard_over_wrist.yaml"))
    default = plan(task)
    many = plan(with_overrides(task, starts=24))
    assert default.feasible and many.feasible
    assert default.energy <= 1.02 * many.energy
    assert default.placement.z_c > task.placement["z_c"].start_upper
    guard = task.arm.cell.boxes[0]
    assert default.placement.z_c > guard.X_world.translation()[2]


def test_the_clearance_between_check_points_keeps_the_stated_bound():
    """The Collision check's least clearance from each check point to the
    next (constraints.Collision.checked: the lesser end less A dt^2 / 8)
    holds on a grid 16 times denser, for every pair and interval; and the
    coarse grid does miss dips there (the bound is not idle)."""
    from irb_drake.planning.optimiser.evaluation import dense_trajectory
    from irb_drake.planning.problem.constraints import Collision
    from irb_drake.planning.problem.placement import Placement
    task = with_overrides(load_task(str(CELLS / "guard_over_wrist.yaml")),
                          refine_grid_points=40, check_factor=2)
    # Near the guard's plan: link 4 passes the guard within centimetres.
    placement = Placement(alpha=1.305, beta=0.0, gamma=0.0, x_c=0.828, y_c=0.0, z_c=0.958)
    plants = GridPlants.for_task(task, search=False)
    a = task.profile.constant(10.0)
    coarse = dense_trajectory(task, placement, a, plants)
    fine = dense_trajectory(with_overrides(task, check_factor=32), placement, a, plants)
    N, P = coarse.clearance.shape
    least = Collision.of(task).checked(coarse).reshape(N, P)
    # Interval k of the coarse grid: fine points 16 k .. 16 (k + 1).
    fine_d = np.vstack([fine.clearance, fine.clearance[:1]])
    between = np.array([fine_d[16 * k:16 * (k + 1) + 1].min(axis=0) for k in range(N)])
    near = between < 0.1          # pairs the query reads (farther ones saturate)
    assert near.sum() > 10
    assert np.all(between[near] >= least[near] - 1e-9)
    ends = np.minimum(coarse.clearance, np.roll(coarse.clearance, -1, axis=0))
    assert np.any(between[near] < ends[near] - 1e-6)


def test_a_box_the_path_runs_through_at_every_placement_is_refused_before_any_solve(tmp_path):
    """A post on the tilt axis through the circle's side (x_c and z_c held,
    the tilt free): every tilt runs the path through it, so the task is
    refused after the screening, in one line naming the post, with no local
    solve (they all failed after 3.7 s before); a post beside the path is not."""
    import yaml

    from irb_drake.planning.problem.task import TaskError
    text = {"name": "through", "path": {"kind": "circle", "radius_mm": 120.0},
            "lap_time_s": {"min_s": 10.0, "max_s": 12.0}, "model": "arm6",
            "placement": {"x_c_m": {"free": False, "value": 0.7},
                          "z_c_m": {"free": False, "value": 0.4}},
            "cell": {"boxes": [{"name": "post", "size_mm": [60, 60, 600],
                                "centre_mm": [700, 120, 400]}]}}
    (tmp_path / "through.yaml").write_text(yaml.safe_dump(text))
    task = with_overrides(load_task(str(tmp_path / "through.yaml")), screen_samples=60)
    solved = []
    with pytest.raises(TaskError, match=r"cell\.boxes: the path runs through a fixed box at "
                                        r"every one of the \d+ reachable placements screened, "
                                        r"through 'post'"):
        plan(task, progress=lambda p: solved.append(p) if p.result else None)
    assert solved == []
    from irb_drake.planning.problem.cell import crossed_box
    post = task.arm.fixtures()[0]
    beside = np.array([[[0.7, 0.2, 0.4], [0.7, 0.0, 0.4]], [[0.7, 0.12, 0.4], [0.7, 0.0, 0.4]]])
    assert crossed_box((post,), beside) == [None, "post"]
