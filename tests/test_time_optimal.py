"""The time-optimal lap against Drake's Toppra, the free-form profile, and
the energy-time curve."""

import dataclasses

import numpy as np
import pytest

from irb_drake.planning.optimiser.evaluation import GridPlants, dense_trajectory, evaluate_plan
from irb_drake.planning.problem.constraints import active_constraints
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.profiles import Profile, ProfileKind
from irb_drake.planning.problem.task import Objective
from irb_drake.planning.studies.pareto import PlacementMode, from_plan, plan_point
from irb_drake.planning.studies.time_optimal import time_optimal_plan, toppra_lap

from conftest import REFERENCE_PLACEMENT

PLACEMENT = Placement(**REFERENCE_PLACEMENT)
SPLINE = Profile(ProfileKind.SPLINE, 24)


@pytest.fixture(scope="module")
def toppra(task):
    return toppra_lap(task, PLACEMENT)


@pytest.fixture(scope="module")
def fastest(task):
    """The planner's time-optimal laps at the reference placement, both kinds."""
    return {p.kind: time_optimal_plan(task, PLACEMENT, p) for p in (task.profile, SPLINE)}


def test_toppra_grid_converges_from_above(task, toppra):
    coarse = toppra_lap(task, PLACEMENT, grid_points=1000)
    assert coarse.lap_time >= toppra.lap_time
    assert coarse.lap_time == pytest.approx(toppra.lap_time, rel=1e-3)
    assert toppra.boundary_speed > 0


def test_a_grid_toppra_fails_on_is_replaced_by_the_next(task, toppra, monkeypatch):
    """Toppra's per-knot problem can fail on one grid and not on the next:
    toppra_lap then takes the next grid, and reports which; it fails only
    when every grid of its attempts does."""
    from irb_drake.planning.studies import time_optimal
    solve = time_optimal._toppra_lap
    tried = []

    def first_fails(task, placement, points):
        tried.append(points)
        if points == time_optimal.GRID_POINTS:
            return None     # no lap on this grid
        return solve(task, placement, points)

    monkeypatch.setattr(time_optimal, "_toppra_lap", first_fails)
    lap = toppra_lap(task, PLACEMENT)
    assert tried == [time_optimal.GRID_POINTS, time_optimal.GRID_POINTS + 1]
    assert lap.grid_points == time_optimal.GRID_POINTS + 1
    assert lap.lap_time == pytest.approx(toppra.lap_time, rel=1e-5)

    def always_fails(task, placement, points):
        tried.append(points)
        return None

    tried.clear()
    monkeypatch.setattr(time_optimal, "_toppra_lap", always_fails)
    last = time_optimal.GRID_POINTS + time_optimal.GRID_ATTEMPTS - 1
    with pytest.raises(time_optimal.ToppraError, match=f"{time_optimal.GRID_POINTS}..{last} "):
        toppra_lap(task, PLACEMENT)
    assert len(tried) == time_optimal.GRID_ATTEMPTS


def test_time_optimal_laps_against_toppra(task, fastest, toppra):
    """Neither profile beats Toppra (beyond its grid's 1e-4); the free-form
    spline of 24 knots comes within 0.5 % of it, the five Fourier terms not."""
    fourier, spline = fastest[ProfileKind.FOURIER], fastest[ProfileKind.SPLINE]
    assert fourier.feasible and spline.feasible
    floor = toppra.lap_time * (1 - 2e-4)
    assert fourier.lap_time >= floor and spline.lap_time >= floor
    assert spline.lap_time <= fourier.lap_time
    assert spline.lap_time <= 1.005 * toppra.lap_time
    # Much faster than the task's window: time is what the plan minimised.
    assert fourier.lap_time < 0.8 * task.lap_window.min


def test_time_optimal_lap_keeps_every_limit_and_leans_on_one(task):
    """Every limit on the dense grid, and along most of the lap some per-point
    limit within 1e-4 (in its unit) of its bound: the lap is as fast as the
    limits let it be. (A fine spline, 48 knots: with 24 the profile touches
    the limits at points and stays within 1e-3 of one on 60 % of the lap.)"""
    spline = time_optimal_plan(task, PLACEMENT, Profile(ProfileKind.SPLINE, 48))
    timed = spline.task
    assert timed.objective is Objective.TIME
    assert all(c.max_violation <= 1e-6 for c in spline.checks.values())
    assert "lap_time" not in spline.checks        # no window when minimising the lap time
    plants = GridPlants.for_task(timed, search=False)
    lap = dense_trajectory(timed, PLACEMENT, spline.coefficients, plants)
    closest = np.full(len(lap.theta), np.inf)
    for c in active_constraints(timed):
        if not c.per_point:
            continue
        b = c.bounds(len(lap.theta))
        margin = np.reshape(b.margin(np.reshape(c.values(lap), -1)), (len(lap.theta), -1))
        closest = np.minimum(closest, np.min(margin, axis=1))
    assert np.mean(closest < 1e-4) > 0.5


def test_spline_and_fourier_constant_laps_are_the_same_lap(task):
    fourier = evaluate_plan(task, PLACEMENT, task.profile.constant(9.5))
    spline_task = dataclasses.replace(task, profile=SPLINE)
    spline = evaluate_plan(spline_task, PLACEMENT, SPLINE.constant(9.5))
    assert spline.lap_time == pytest.approx(9.5, rel=1e-12)
    assert spline.energy == pytest.approx(fourier.energy, rel=1e-12)


def test_energy_falls_as_the_lap_slows_from_the_time_optimum(task, fastest):
    """At the placement held, the energy-optimal lap costs less the slower it
    is over [T_min, 2 T_min]: inertia and viscous friction fall with speed,
    while the Coulomb part per lap stays and the Stribeck rise is slower."""
    quickest = fastest[ProfileKind.FOURIER]
    points = [from_plan(quickest, PlacementMode.FIXED, task.profile)] + [
        plan_point(task, T, PlacementMode.FIXED, task.profile, PLACEMENT)
        for T in np.linspace(quickest.lap_time, 2 * quickest.lap_time, 4)[1:]]
    assert all(p.feasible for p in points), [p.reason for p in points]
    energy = np.array([p.energy for p in points])
    assert np.all(np.diff(energy) < 0)
    power = np.array([p.mean_power for p in points])
    assert np.all(np.diff(power) < 0)


@pytest.mark.parametrize("lap_time", [8.2, 11.5])
def test_the_spline_profile_bounds_the_fourier_one(task, lap_time):
    """At one lap time and placement the free-form spline needs no more than
    the five Fourier terms in what the delivered plans minimise, the true
    energy (the true-energy stage at a held placement), to within what the
    stage's |.| smoothing can move it: 1e-3 W a joint over the lap."""
    fourier = plan_point(task, lap_time, PlacementMode.FIXED, task.profile, PLACEMENT)
    spline = plan_point(task, lap_time, PlacementMode.FIXED, Profile(ProfileKind.SPLINE, 12),
                        PLACEMENT)
    assert fourier.feasible and spline.feasible
    assert spline.energy <= fourier.energy + 3 * task.true_energy_smoothing * lap_time


def test_toppra_runs_on_the_six_joint_arm_within_the_bounds_of_its_speed_limits(task6):
    """Toppra on the arm6 task (the six-joint plant with the tool, the
    wrist's datasheet speeds): its lap is no shorter than the joint speed
    limits allow any profile, integral of max_j |phi'_j| / v_j d theta, and
    no longer than the fastest constant-speed lap within the speed and
    acceleration bounds (min over the lap of v / |phi'|, sqrt(a / |phi''|)),
    both on the planner's own six-joint path at 2000 points."""
    from irb_drake.planning.problem.constraints import JointAcceleration, JointSpeed
    from irb_drake.planning.problem.profiles import periodic_grid
    lap = toppra_lap(task6, SIX_AXIS_PLACEMENT)
    path = task6.arm.path(task6, periodic_grid(2000)).at(SIX_AXIS_PLACEMENT)
    speed, accel = JointSpeed.of(task6).upper, JointAcceleration.of(task6).upper
    assert len(speed) == 6 and len(accel) == 3
    shortest = 2 * np.pi * np.mean(np.max(np.abs(path.dq) / speed, axis=1))
    h = min(np.min(speed / np.abs(path.dq)), np.min(np.sqrt(accel / np.abs(path.ddq[:, :3]))))
    assert shortest <= lap.lap_time <= 2 * np.pi / h * (1 + 1e-3)


# tests/test_six_axis.py's: the glue gun held normal, the wrist clear of q5 = 0.
SIX_AXIS_PLACEMENT = Placement(alpha=np.radians(-20), beta=0.5, gamma=0.2, x_c=0.7, y_c=0.1,
                               z_c=0.3)
