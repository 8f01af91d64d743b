"""Friction (docs/method.md §2.4): hand values, smooth -> exact, derivatives by FD."""

import dataclasses

import numpy as np
import pytest

from irb_drake.robot.friction import FrictionModel, friction_derivative, friction_torque


def test_exact_by_hand(model):
    fr = model.friction
    # At 0.5 rad/s the Stribeck term has died out: Fc + Fv v (joint 1: 24.2, 11.85).
    assert friction_torque(fr, np.full(3, 0.5))[0] == pytest.approx(24.2 + 11.85 * 0.5)
    # At v = ws the Stribeck part is (Fs - Fc) / e (joint 2: 39.2, 31.2, 8.32, 0.0031).
    v = np.array([0.0, -0.0031, 0.0])
    expected = -(31.2 + 8.0 * np.exp(-1.0)) - 8.32 * 0.0031
    assert friction_torque(fr, v)[1] == pytest.approx(expected)
    assert friction_torque(fr, np.zeros(3)) == pytest.approx(np.zeros(3))


def test_smooth_converges_to_exact_away_from_zero(model):
    fr = model.friction
    v = np.array([0.002, -0.005, 0.01])
    errors = []
    for eps in (1e-2, 3e-3, 1e-3, 3e-4):
        smooth = friction_torque(dataclasses.replace(fr, smoothing=eps), v, FrictionModel.SMOOTH)
        errors.append(np.abs(smooth - friction_torque(fr, v)).max())
    assert all(a > b for a, b in zip(errors, errors[1:]))
    # With the file's smoothing, |v| >= 0.02 rad/s is already exact to 1e-12.
    v = np.array([0.02, -0.05, 0.3])
    assert friction_torque(fr, v, FrictionModel.SMOOTH) == pytest.approx(
        friction_torque(fr, v), abs=1e-12)


@pytest.mark.parametrize("variant", list(FrictionModel))
def test_derivative_equals_finite_differences(model, variant):
    fr = model.friction
    rng = np.random.default_rng(11)
    for _ in range(50):
        v = rng.uniform(-0.3, 0.3, size=3)
        if variant is FrictionModel.EXACT:
            v = np.where(np.abs(v) < 1e-3, 0.01, v)
        h = 1e-7
        fd = (friction_torque(fr, v + h, variant) - friction_torque(fr, v - h, variant)) / (2 * h)
        assert friction_derivative(fr, v, variant) == pytest.approx(fd, rel=1e-5, abs=1e-4)


def test_penalty_only_below_its_speed(model):
    fr = model.friction
    fast = np.array([0.1, -0.2, 0.5])
    assert friction_torque(fr, fast, FrictionModel.PENALISED) == pytest.approx(
        friction_torque(fr, fast, FrictionModel.SMOOTH))
    slow = np.array([0.05, -0.02, 0.01])
    u = slow / fr.penalty_speed
    extra = fr.penalty_torque * (1 - u ** 2) ** 2 * np.tanh(slow / fr.smoothing)
    assert friction_torque(fr, slow, FrictionModel.PENALISED) \
        - friction_torque(fr, slow, FrictionModel.SMOOTH) == \
        pytest.approx(extra, rel=1e-9)
