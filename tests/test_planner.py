"""A short optimisation of circle_r15: feasible, better than its start,
reproducible; a start that fails is never the answer."""

import dataclasses

import numpy as np
import pytest

from irb_drake.planning.search import (
    PlanningError,
    evaluate_plan,
    make_problem,
    plan,
    start_points,
)
from irb_drake.planning.task import with_overrides


def _short(task):
    return with_overrides(task, starts=2, grid_points=20, refine_grid_points=30,
                          report_grid_points=601, seed=3)


@pytest.fixture(scope="module")
def short_plan(task):
    return plan(_short(task), jobs=1)


def test_short_optimisation_is_feasible_and_better_than_its_start(task, short_plan):
    short = _short(task)
    assert short_plan.feasible
    assert all(c.max_violation <= 1e-6 for c in short_plan.checks.values())
    best = short_plan.starts[short_plan.best_start]
    problem = make_problem(short)
    start_plan = evaluate_plan(short, problem.placement(best.z0), problem.split(best.z0)[0])
    assert short_plan.energy < start_plan.energy
    assert short_plan.energy < short_plan.energy_constant_speed
    assert short.t_min - 1e-6 <= short_plan.lap_time <= short.t_max + 1e-6


def test_same_seed_same_result(task, short_plan):
    again = plan(_short(task), jobs=1)
    assert again.coefficients == pytest.approx(short_plan.coefficients, rel=1e-12, abs=1e-12)
    assert dataclasses.astuple(again.placement) == pytest.approx(
        dataclasses.astuple(short_plan.placement), rel=1e-12, abs=1e-12)
    assert again.energy == pytest.approx(short_plan.energy, rel=1e-12)


def test_starts_follow_spec_rules(task):
    short = _short(task)
    problem = make_problem(short)
    starts = start_points(problem, seed=11, count=20)
    assert np.array_equal(np.array(starts), np.array(start_points(problem, seed=11, count=20)))
    for z in starts:
        a, p = problem.split(z)
        assert short.t_min <= 4 * np.pi / a[0] <= short.t_max   # h constant: T = 4 pi / a0
        assert np.all(a[1:] == 0)
        for v, x in zip(problem.free, p):
            assert v.start_lower <= x <= v.start_upper


def test_every_start_failing_is_an_error_with_reasons(task):
    # One iteration cannot converge: every start fails, and the error says so.
    hopeless = with_overrides(_short(task), max_iterations=1)
    with pytest.raises(PlanningError, match="every start failed: start 1: .*start 2: "):
        plan(hopeless, jobs=1)
