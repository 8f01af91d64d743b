"""The optimiser's program and the constraint registry: each constraint's
values and Jacobian against finite differences, the program's values against
the float lap, and every constraint catching a violation built on purpose."""

import dataclasses

import numpy as np
import pytest

from irb_drake.planning.optimiser.evaluation import sample_plan
from irb_drake.planning.optimiser.program import GridProgram
from irb_drake.planning.problem.constraints import (
    REGISTRY,
    active_constraints,
    check_trajectory,
)
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.task import LapWindow
from irb_drake.robot.collision import CollisionModel
from irb_drake.robot.friction import FrictionModel

from conftest import REFERENCE_LAP_TIME, REFERENCE_PLACEMENT

A_TEST = np.array([1.35, 0.05, -0.1, 0.02, 0.01])


def _with_jerk(task):
    return dataclasses.replace(task, jerk_bound=np.full(3, 1.0))


@pytest.fixture(scope="module")
def program(task, grid_dynamics):
    # With jerk bounds, so that every constraint of the registry is active.
    return GridProgram(_with_jerk(task), grid_dynamics, 24)


def _fd_jacobian(f, z, h=1e-6):
    columns = []
    for i in range(len(z)):
        e = np.zeros(len(z))
        e[i] = h
        columns.append((f(z + e) - f(z - e)) / (2 * h))
    return np.array(columns).T


def _test_points(program):
    rng = np.random.default_rng(2)
    base = program.join(A_TEST, Placement(**REFERENCE_PLACEMENT))
    return [base + np.concatenate([rng.uniform(-0.05, 0.05, program.n_a),
                                   rng.uniform(-0.02, 0.02, program.nz - program.n_a)])
            for _ in range(2)]


def test_every_registry_constraint_is_active_with_jerk_bounds(program):
    assert [c.name for c in program.constraints] == [c.name for c in REGISTRY]


def test_cost_gradient_equals_finite_differences(program):
    for z in _test_points(program):
        fd = _fd_jacobian(lambda x: np.array([program.evaluate(x).cost]), z)[0]
        assert program.evaluate(z).cost_gradient == pytest.approx(fd, rel=1e-5, abs=1e-5)


@pytest.mark.parametrize("name", [c.name for c in REGISTRY])
def test_each_constraint_jacobian_equals_finite_differences(program, name):
    part = program.rows[name]
    for z in _test_points(program):
        J = program.evaluate(z).jacobian[part]
        fd = _fd_jacobian(lambda x: program.evaluate(x).values[part], z)
        scale = max(1.0, np.abs(fd).max())
        assert np.abs(J - fd).max() <= 1e-5 * scale, name


def test_program_values_equal_float_lap_values(program, grid_dynamics):
    """The Dual evaluation on the grid and the float lap (smooth friction) agree."""
    task = program.task
    placement = Placement(**REFERENCE_PLACEMENT)
    e = program.evaluate(program.join(A_TEST, placement))
    lap = sample_plan(task, placement, A_TEST, program.num_points, grid_dynamics,
                      FrictionModel.SMOOTH,
                      program.collision)
    for c in program.constraints:
        expected = np.reshape(c.values(lap), -1)
        assert program.constraint_values(e, c.name) == pytest.approx(
            expected, rel=1e-12, abs=1e-12), c.name
    penalised = sample_plan(task, placement, A_TEST, program.num_points, grid_dynamics,
                            FrictionModel.PENALISED)
    assert e.cost == pytest.approx(penalised.energy(task.power, task.power_smoothing),
                                   rel=1e-12)


@pytest.fixture(scope="module")
def collision(task):
    return CollisionModel(task.robot, task.arm.tool_radius)


def _reference(task, grid_dynamics, collision, placement=None):
    placement = placement or Placement(**REFERENCE_PLACEMENT)
    return sample_plan(task, placement, task.profile.constant(REFERENCE_LAP_TIME),
                       300, grid_dynamics, collision=collision)


def test_reference_plan_is_feasible(task, grid_dynamics, collision):
    checks = check_trajectory(task, _reference(task, grid_dynamics, collision))
    assert set(checks) == {c.name for c in active_constraints(task)}
    assert all(c.max_violation == 0.0 for c in checks.values()), checks


def _robot(task, **changes):
    return dataclasses.replace(task, robot=dataclasses.replace(task.robot, **changes))


VIOLATIONS = {
    "joint_range": lambda t: _robot(t, q_upper=np.array([3.0, 2.0, 0.3, 3.0, 2.0, 7.0])),
    "joint_speed": lambda t: _robot(t, speed_cap=0.05),
    "joint_acceleration": lambda t: _robot(t, accel_bound=np.full(3, 0.01)),
    "joint_jerk": lambda t: dataclasses.replace(t, jerk_bound=np.full(3, 0.001)),
    "joint_torque": lambda t: _robot(t, torque_max=np.full(3, 10.0)),
    "lap_time": lambda t: dataclasses.replace(t, lap_window=LapWindow(t.lap_window.min, 5.0)),
    "path_speed": lambda t: dataclasses.replace(t, min_path_speed=1.0),
    "reach": lambda t: dataclasses.replace(t, arm=dataclasses.replace(t.arm, reach_max=0.55)),
}


@pytest.mark.parametrize("name", sorted(VIOLATIONS))
def test_each_constraint_detects_its_violation(task, grid_dynamics, collision, name):
    broken = VIOLATIONS[name](task)
    checks = check_trajectory(broken, _reference(broken, grid_dynamics, collision))
    assert checks[name].max_violation > 0
    assert [n for n, c in checks.items() if c.max_violation > 0 and n != name] == []
    # The optimiser's stacked constraint sees it too.
    program = GridProgram(broken, grid_dynamics, 300, collision)
    a = task.profile.constant(REFERENCE_LAP_TIME)
    value = program.constraint_values(
        program.evaluate(program.join(a, Placement(**REFERENCE_PLACEMENT))), name)
    b = program.bounds[name]
    assert np.any((value < b.lower) | (value > b.upper))


@pytest.mark.parametrize("name, placement", [
    # A horizontal circle at z = -0.1 m reaching back to x = 0.05 m: over the plinth.
    ("plinth", Placement(x_c=0.2, z_c=-0.1)),
    # A vertical circle reaching 0.55 m below the mounting surface: below the floor.
    ("floor", Placement(alpha=np.pi / 2, x_c=0.55, z_c=-0.4)),
])
def test_plinth_and_floor_detect_violations(task, grid_dynamics, collision, name, placement):
    checks = check_trajectory(task, _reference(task, grid_dynamics, collision, placement))
    assert checks[name].max_violation > 0


def test_unreachable_placement_evaluates_to_nan(task, grid_dynamics):
    program = GridProgram(task, grid_dynamics, 24)
    a = program.task.profile.constant(REFERENCE_LAP_TIME)
    e = program.evaluate(program.join(a, Placement(alpha=0.5, x_c=1.5, z_c=0.4)))
    assert not e.reachable
    assert np.isnan(e.cost) and np.all(np.isnan(e.jacobian))


def test_fixed_placement_program_equals_the_free_one(program, grid_dynamics):
    """With every placement variable held (the joint path, torque coefficients
    and clearances computed once), cost, values and their derivatives in the
    profile coefficients equal those of the program with the placement free;
    the geometric limits, constants then, are left out of the program."""
    from irb_drake.planning.problem.task import fixed_at
    placement = Placement(**REFERENCE_PLACEMENT)
    fixed = GridProgram(fixed_at(program.task, placement), grid_dynamics, program.num_points)
    assert fixed.nz == program.n_a
    assert [c.name for c in fixed.constraints] == [c.name for c in program.constraints
                                                   if not c.geometric]
    for a in (A_TEST, A_TEST + 0.03):
        free = program.evaluate(program.join(a, placement))
        held = fixed.evaluate(a)
        assert held.cost == pytest.approx(free.cost, rel=1e-12)
        assert held.cost_gradient == pytest.approx(free.cost_gradient[:program.n_a],
                                                   rel=1e-9, abs=1e-12)
        for name, rows in fixed.rows.items():
            free_rows = program.rows[name]
            assert held.values[rows] == pytest.approx(free.values[free_rows], rel=1e-10,
                                                      abs=1e-12)
            assert held.jacobian[rows] == pytest.approx(
                free.jacobian[free_rows, :program.n_a], rel=1e-8, abs=1e-10)



def test_collision_idle_only_while_every_pair_reads_the_query_distance():
    from irb_drake.planning.problem.constraints import Collision
    from irb_drake.robot.collision import QUERY_DISTANCE
    far = np.full(12, QUERY_DISTANCE)
    assert Collision(clearance=0.0, pairs=()).idle(far)
    far[5] = QUERY_DISTANCE - 1e-6
    assert not Collision(clearance=0.0, pairs=()).idle(far)
