"""Energy (4.20) and power models, against independent computations."""

import numpy as np
import pytest

from irb_drake.planning.optimiser.evaluation import sample_plan
from irb_drake.planning.problem.energy import PowerModel, power
from irb_drake.planning.problem.joint_path import joint_path
from irb_drake.planning.problem.placement import Placement
from irb_drake.robot.dual import Dual


def test_power_models_by_hand():
    p = np.array([[3.0, -2.0, 1.0], [-3.0, 1.0, 0.0]])
    assert power(p, PowerModel("abs_per_joint")) == pytest.approx([6.0, 4.0])
    assert power(p, PowerModel("abs_total")) == pytest.approx([2.0, 2.0])
    # Regenerative, eta = 0.5: S = 2 -> 2; S = -2 -> -1.
    assert power(p, PowerModel("regenerative", 0.5)) == pytest.approx([2.0, -1.0])


@pytest.mark.parametrize("name", ["abs_per_joint", "abs_total", "regenerative"])
def test_smoothed_power_derivative(name):
    """The smoothed power's derivative (carried by a Dual) equals central differences."""
    rng = np.random.default_rng(1)
    p = rng.uniform(-2, 2, (20, 3))
    model = PowerModel(name, 0.6)
    seeded = Dual(p, np.broadcast_to(np.eye(3), (20, 3, 3)))
    P = power(seeded, model, smoothing=0.1)
    h = 1e-6
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        fd = (power(p + e, model, 0.1) - power(p - e, model, 0.1)) / (2 * h)
        assert P.grad[:, j] == pytest.approx(fd, rel=1e-6, abs=1e-8)
    # Within delta of the exact power (per |.| taken).
    assert np.abs(P.value - power(p, model)).max() <= 3 * 0.1


def test_constant_speed_energy_equals_independent_trapezoid(task, dynamics, grid_dynamics):
    """E of a constant-speed lap by the package (batched plant) equals
    sum |tau . q_dot| dt over a uniform time grid, tau from the one-arm plant's
    inverse dynamics point by point."""
    model = task.robot
    placement = Placement(alpha=0.6, x_c=0.7, z_c=0.35)
    T = 9.5
    omega = 2 * np.pi / T
    package = sample_plan(task, placement, task.profile.constant(T), 3001,
                          grid_dynamics).energy(PowerModel())
    M = 2000
    t = np.linspace(0.0, T, M + 1)
    path = joint_path(model, task.path.tcp(omega * t, placement))
    P = np.array([np.abs(dynamics.inverse_dynamics(q, dq * omega, ddq * omega ** 2)
                         * dq * omega).sum()
                  for q, dq, ddq in zip(path.q, path.dq, path.ddq)])
    trapezoid = np.sum(0.5 * (P[1:] + P[:-1]) * np.diff(t))
    assert package == pytest.approx(trapezoid, rel=2e-4)
    assert package > 10.0


def test_trajectory_lap_time_and_time_grid(task, grid_dynamics):
    placement = Placement(alpha=0.6, x_c=0.7, z_c=0.35)
    a = np.array([1.3, -0.1, 0.1, 0.0, 0.02])
    tr = sample_plan(task, placement, a, 400, grid_dynamics)
    # The integrated time of the last point plus the last step closes the lap.
    assert tr.t[-1] + tr.weights[-1] / tr.h[-1] == pytest.approx(tr.lap_time, rel=1e-3)
    assert np.all(np.diff(tr.t) > 0)
