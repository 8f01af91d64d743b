"""A bead's lap from rest to rest (planning/studies/bead_laps.py): the warped
clock, and the torque and energy of the warped motion checked against the
plant and a conservation law."""

import dataclasses

import numpy as np
import pytest

from irb_drake.formats.cycle_file import load_cycle
from irb_drake.planning.optimiser.evaluation import evaluate_plan
from irb_drake.planning.problem.energy import PowerModel
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.studies.bead_laps import phase, ramped_lap
from irb_drake.robot.dynamics import Dynamics
from irb_drake.robot.friction import FrictionModel

PLACEMENT = Placement(alpha=0.6216, beta=-1.5724, x_c=0.7006, z_c=0.3872)


def test_the_phase_rises_from_rest_runs_at_one_and_stops_after_the_lap_and_one_ramp():
    """tau covers exactly the lap time in lap_time + ramp, sigma = d tau / dt
    and sigma_dot = d sigma / dt (central differences), sigma 0 at both ends
    and 1 between the ramps."""
    lap, ramp = 3.0, 0.4
    t = np.linspace(0.0, lap + ramp, 34001)
    tau, sigma, sigma_dot = phase(t, lap, ramp)
    assert tau[0] == 0.0 and tau[-1] == pytest.approx(lap, abs=1e-12)
    assert sigma[0] == 0.0 and sigma[-1] == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(sigma[(t > ramp) & (t < lap)], 1.0)
    dt = t[2] - t[0]
    np.testing.assert_allclose((tau[2:] - tau[:-2]) / dt, sigma[1:-1], atol=1e-7)
    # (sigma_dot's slope jumps where a ramp meets the steady lap: 8e-4 there.)
    np.testing.assert_allclose((sigma[2:] - sigma[:-2]) / dt, sigma_dot[1:-1], atol=1e-3)
    assert np.max(np.abs(sigma_dot)) == pytest.approx(np.pi / (2 * ramp), rel=1e-6)


@pytest.fixture(scope="module")
def hole():
    """The demo's left hole at a placement the arm reaches, on a profile that
    is not constant (its speed varies along the lap)."""
    task = load_cycle().beads[1].task
    a = task.profile.constant(4.0)
    a[1] = 0.2 * a[0]
    return task, a


def test_a_ramped_lap_starts_and_ends_at_rest_at_the_bead_s_start(hole):
    task, a = hole
    lap = ramped_lap(task, PLACEMENT, a, 0.5)
    plain = evaluate_plan(task, PLACEMENT, a)
    assert lap.duration == pytest.approx(plain.lap_time + 0.5, abs=1e-3)
    np.testing.assert_allclose(lap.q_dot[[0, -1]], 0.0, atol=1e-12)
    np.testing.assert_allclose(lap.q[0], lap.q[-1], atol=1e-6)
    np.testing.assert_allclose(lap.q[0], plain.trajectory.q[0], atol=1e-9)
    # Between the ramps it is the periodic lap, whose energy it nearly spends.
    assert lap.energy == pytest.approx(plain.energy, rel=5e-3)


def test_a_ramped_lap_s_torque_is_the_plant_s_inverse_dynamics(hole):
    """At sampled points -- the ramps included -- the torque is the plant's
    own inverse dynamics at (q, q_dot, q_ddot) with gravity and friction (the
    full six-axis plant, not the path coefficients the lap uses)."""
    task, a = hole
    lap = ramped_lap(task, PLACEMENT, a, 0.5)
    dynamics = Dynamics(task.arm.robot(task.robot))
    for k in (1, 10, 30, len(lap.t) // 2, len(lap.t) - 7):
        expected = dynamics.inverse_dynamics(lap.q[k], lap.q_dot[k], lap.q_ddot[k],
                                             FrictionModel.EXACT)
        np.testing.assert_allclose(lap.tau[k], expected, rtol=1e-6, atol=1e-6)


def test_a_frictionless_lossless_ramped_lap_spends_nothing(hole):
    """No friction, the regenerative power model at efficiency 1 (P = sum
    tau q_dot): from rest back to rest at the same point, the energy is the
    change of kinetic plus potential energy, 0."""
    task, a = hole
    f = task.robot.friction
    still = dataclasses.replace(f, Fs=0 * f.Fs, Fc=0 * f.Fc, Fv=0 * f.Fv,
                                penalty_torque=0 * f.penalty_torque)
    ideal = dataclasses.replace(task, robot=dataclasses.replace(task.robot, friction=still),
                                power=PowerModel("regenerative", 1.0))
    lossless = ramped_lap(ideal, PLACEMENT, a, 0.5)
    lossy = ramped_lap(task, PLACEMENT, a, 0.5)
    assert abs(lossless.energy) < 2e-3 * lossy.energy
