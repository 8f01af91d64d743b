"""The optimiser's problem: gradients, consistency with the exact check, and
that every constraint catches a violation built on purpose."""

import dataclasses

import numpy as np
import pytest
from conftest import REFERENCE_LAP_TIME, REFERENCE_PLACEMENT

from irb_drake.planning.constraints import (
    check_trajectory,
    constraint_bounds,
    trajectory_values,
)
from irb_drake.planning.paths import Placement
from irb_drake.planning.profiles import constant_speed
from irb_drake.planning.search import make_problem, sample_plan, start_points


@pytest.fixture(scope="module")
def problem(task, dynamics):
    return make_problem(task, 24, dynamics)


def _fd_gradient(f, z, h=1e-6):
    out = []
    for i in range(len(z)):
        e = np.zeros(len(z))
        e[i] = h
        out.append((f(z + e) - f(z - e)) / (2 * h))
    return np.array(out).T


def test_cost_and_constraint_gradients_equal_finite_differences(problem):
    rng = np.random.default_rng(2)
    for z in start_points(problem, seed=5, count=3):
        z = z + np.concatenate([rng.uniform(-0.05, 0.05, problem.n_a),
                                np.zeros(len(z) - problem.n_a)])
        e = problem.evaluate(z)
        fd = _fd_gradient(lambda x: problem.evaluate(x).cost, z)
        assert e.cost_gradient == pytest.approx(fd, rel=1e-5, abs=1e-5)
        for name, (_, J) in e.constraints.items():
            fd = _fd_gradient(lambda x: problem.evaluate(x).constraints[name][0], z)
            assert J == pytest.approx(fd, rel=1e-5, abs=1e-4), name


def test_jerk_constraint_gradient_equals_finite_differences(task, dynamics):
    """With jerk bounds the problem adds the jerk (4.15); its Jacobian too."""
    problem = make_problem(dataclasses.replace(task, jerk_bound=np.full(3, 1.0)), 24, dynamics)
    z = problem.join(np.array([1.35, 0.05, -0.1, 0.02, 0.01]), Placement(**REFERENCE_PLACEMENT))
    value, J = problem.evaluate(z).constraints["joint_jerk"]
    fd = _fd_gradient(lambda x: problem.evaluate(x).constraints["joint_jerk"][0], z)
    assert J == pytest.approx(fd, rel=1e-5, abs=1e-5)
    traj = sample_plan(problem.task, Placement(**REFERENCE_PLACEMENT), problem.split(z)[0], 24,
                       dynamics)
    assert value == pytest.approx(traj.q_dddot.reshape(-1), rel=1e-9, abs=1e-12)
    assert np.abs(value).max() > 0


def test_optimiser_values_equal_trajectory_values(task, problem, dynamics):
    placement = Placement(**REFERENCE_PLACEMENT)
    a = np.array([1.35, 0.05, -0.1, 0.02, 0.01])
    values = problem.evaluate(problem.join(a, placement)).constraints
    traj = sample_plan(task, placement, a, problem.num_points, dynamics, friction="smooth")
    for name, expected in trajectory_values(task, traj).items():
        assert values[name][0] == pytest.approx(expected, rel=1e-9, abs=1e-9), name


def _reference(task, dynamics, placement=None):
    placement = placement or Placement(**REFERENCE_PLACEMENT)
    return sample_plan(task, placement, constant_speed(REFERENCE_LAP_TIME, task.order),
                       300, dynamics)


def test_reference_plan_is_feasible(task, dynamics):
    checks = check_trajectory(task, _reference(task, dynamics))
    assert all(c.max_violation == 0.0 for c in checks.values()), checks


def _robot(task, **changes):
    return dataclasses.replace(task, robot=dataclasses.replace(task.robot, **changes))


VIOLATIONS = {
    "joint_range": lambda t: _robot(t, q_upper=np.array([3.0, 2.0, 0.3, 3.0, 2.0, 7.0])),
    "joint_speed": lambda t: _robot(t, speed_cap=0.05),
    "joint_acceleration": lambda t: _robot(t, accel_bound=np.full(3, 0.01)),
    "joint_jerk": lambda t: dataclasses.replace(t, jerk_bound=np.full(3, 0.001)),
    "joint_torque": lambda t: _robot(t, torque_max=np.full(3, 10.0)),
    "lap_time": lambda t: dataclasses.replace(t, t_max=5.0),
    "path_speed": lambda t: dataclasses.replace(t, min_path_speed=1.0),
    "reach": lambda t: dataclasses.replace(t, reach_max=0.55),
}


@pytest.mark.parametrize("name", sorted(VIOLATIONS))
def test_each_constraint_detects_its_violation(task, dynamics, name):
    broken = VIOLATIONS[name](task)
    traj = _reference(broken, dynamics)
    checks = check_trajectory(broken, traj)
    assert checks[name].max_violation > 0
    others = [n for n, c in checks.items() if c.max_violation > 0 and n != name]
    assert others == []
    # The optimiser's constraint sees it too.
    problem = make_problem(broken, 300, dynamics)
    a = constant_speed(REFERENCE_LAP_TIME, task.order)
    value, _ = problem.evaluate(problem.join(a, Placement(**REFERENCE_PLACEMENT))).constraints[name]
    b = constraint_bounds(broken, 300)[name]
    assert np.any((value < b.lower) | (value > b.upper))


@pytest.mark.parametrize("name, placement", [
    # A horizontal circle at z = -0.1 m reaching back to x = 0.05 m: over the plinth.
    ("plinth", Placement(x_c=0.2, z_c=-0.1)),
    # A vertical circle reaching 0.55 m below the mounting surface: below the floor.
    ("floor", Placement(alpha=np.pi / 2, x_c=0.55, z_c=-0.4)),
])
def test_plinth_and_floor_detect_violations(task, dynamics, name, placement):
    checks = check_trajectory(task, _reference(task, dynamics, placement))
    assert checks[name].max_violation > 0


def test_unreachable_placement_evaluates_to_nan(problem):
    a = constant_speed(REFERENCE_LAP_TIME, problem.n_a)
    e = problem.evaluate(problem.join(a, Placement(alpha=0.5, x_c=1.5, z_c=0.4)))
    assert not e.reachable
    assert np.isnan(e.cost)
