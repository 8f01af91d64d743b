"""Kinematics: Drake's FK of the URDFs against the DH closed forms; IK."""

import numpy as np
import pytest

from irb_drake.robot import kinematics as kin
from irb_drake.robot.plant import tcp_position as drake_tcp_position

ZERO_POSE_FLANGE = np.array([0.815, 0.0, 0.9615])  # docs/method.md §2.1, by hand


def _random_q(model, n, rng, count):
    return rng.uniform(model.q_lower[:n], model.q_upper[:n], size=(count, n))


def test_zero_pose_flange(model, planning_robot, arm_robot):
    assert kin.flange_pose(model, np.zeros(6))[:3, 3] == pytest.approx(ZERO_POSE_FLANGE, abs=1e-12)
    assert kin.tcp_position(model, np.zeros(3)) == pytest.approx(ZERO_POSE_FLANGE, abs=1e-12)
    for robot in (planning_robot, arm_robot):
        context = robot.plant.CreateDefaultContext()
        p = drake_tcp_position(robot, context, np.zeros(robot.num_joints))
        assert p == pytest.approx(ZERO_POSE_FLANGE, abs=1e-12)


@pytest.mark.parametrize("variant", ["planning3", "arm6"])
def test_drake_fk_equals_dh_fk(model, variant, planning_robot, arm_robot):
    robot = planning_robot if variant == "planning3" else arm_robot
    context = robot.plant.CreateDefaultContext()
    rng = np.random.default_rng(7)
    for q in _random_q(model, robot.num_joints, rng, 60):
        robot.plant.SetPositions(context, q)
        X_drake = robot.tcp.CalcPoseInWorld(context).GetAsMatrix4()
        X_dh = kin.flange_pose(model, q)
        assert np.abs(X_drake - X_dh).max() < 1e-9
        if variant == "planning3":
            assert np.abs(kin.tcp_position(model, q) - X_dh[:3, 3]).max() < 1e-9
            assert np.abs(np.array(kin.tcp_point(model, q)) - X_dh[:3, 3]).max() < 1e-9


def _branch_of(q):
    # Elbow up: q3 = 90deg - theta_m with theta_m in [0, pi]  =>  q3 >= -90 deg.
    return kin.ELBOW_UP if q[2] >= -np.pi / 2 else kin.ELBOW_DOWN


def _reaches_forward(model, q):
    """The TCP lies on the side of joint 1 that the arm faces (q1 = atan2)."""
    p = kin.tcp_position(model, q)
    return p[0] * np.cos(q[0]) + p[1] * np.sin(q[0]) > 1e-3


def test_tcp_ik_inverts_fk_on_both_branches(model):
    rng = np.random.default_rng(3)
    seen = set()
    for q in _random_q(model, 3, rng, 400):
        if not _reaches_forward(model, q):
            continue
        branch = _branch_of(q)
        seen.add(branch)
        p = kin.tcp_position(model, q)
        assert kin.tcp_ik(model, p, branch) == pytest.approx(q, abs=1e-9)
        other = kin.ELBOW_DOWN if branch == kin.ELBOW_UP else kin.ELBOW_UP
        q_other = kin.tcp_ik(model, p, other)
        assert kin.tcp_position(model, q_other) == pytest.approx(p, abs=1e-9)
    assert seen == set(kin.BRANCHES)


def test_arm_ik_reproduces_pose(model):
    rng = np.random.default_rng(5)
    for q in _random_q(model, 6, rng, 60):
        X = kin.flange_pose(model, q)
        for branch in kin.BRANCHES:
            for flip in (False, True):
                solution = kin.arm_ik(model, X, branch, flip)
                assert not solution.singular
                assert np.abs(kin.flange_pose(model, solution.q) - X).max() < 1e-9
        if _reaches_forward(model, q[:3]) and q[4] > 0:
            # With s5 > 0 and the arm facing the target, the joints come back.
            solution = kin.arm_ik(model, X, _branch_of(q), wrist_flip=False)
            wrapped = np.angle(np.exp(1j * (solution.q - q)))
            assert np.abs(wrapped).max() < 1e-8


def test_wrist_singularity_reported(model):
    q = np.array([0.2, 0.3, -0.4, 0.5, 0.0, -0.7])
    X = kin.flange_pose(model, q)
    solution = kin.arm_ik(model, X)
    assert solution.singular
    assert np.abs(kin.flange_pose(model, solution.q) - X).max() < 1e-9
    # Only q4 + q6 is defined at q5 = 0.
    assert solution.q[3] + solution.q[5] == pytest.approx(q[3] + q[5])


@pytest.mark.parametrize("target, miss_mm", [
    # Shoulder at (0.15, 0, 0.4865); reach a2 + d = 1.140 m, inner 0.190 m.
    ((0.15 + 1.5, 0.0, 0.4865), 1500.0 - 1140.0),
    ((0.15 + 0.1, 0.0, 0.4865), 190.0 - 100.0),
])
def test_unreachable_point_raises_with_point_and_miss(model, target, miss_mm):
    with pytest.raises(kin.UnreachableError) as info:
        kin.tcp_ik(model, np.array(target))
    message = str(info.value)
    assert f"{target[0]:.4f}" in message
    assert f"out of reach by {miss_mm:.1f} mm" in message
