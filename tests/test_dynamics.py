"""Dynamics through the Drake plant, checked independently of Drake's ID."""

import numpy as np
import pytest
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

from irb_drake.robot.dual import Dual
from irb_drake.robot.friction import FrictionModel
from irb_drake.robot.kinematics import dh_frames


def _random_q(model, rng):
    return rng.uniform(model.q_lower[:3], model.q_upper[:3])


def test_mass_matrix_symmetric_positive_definite(model, dynamics):
    rng = np.random.default_rng(1)
    for _ in range(50):
        M = dynamics.mass_matrix(_random_q(model, rng))
        assert np.abs(M - M.T).max() < 1e-12
        assert np.linalg.eigvalsh(M).min() > 0


def _christoffel_c(dynamics, q, v):
    """C(q, v) by Christoffel symbols of dM/dq (autodiff of Drake's M)."""
    n = len(q)
    M_ad = dynamics.mass_matrix(InitializeAutoDiff(q).ravel())
    dM = np.array([[ExtractGradient(np.array([M_ad[i, j]]))[0] for j in range(n)]
                   for i in range(n)])  # dM[i, j, k] = dM_ij / dq_k
    C = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            C[i, j] = 0.5 * sum((dM[i, j, k] + dM[i, k, j] - dM[j, k, i]) * v[k]
                                for k in range(n))
    return C, np.einsum("ijk,k->ij", dM, v)


def test_coriolis_matrix_and_skew_symmetry(model, dynamics):
    rng = np.random.default_rng(2)
    for _ in range(20):
        q, v = _random_q(model, rng), rng.uniform(-1, 1, 3)
        C, M_dot = _christoffel_c(dynamics, q, v)
        # The Christoffel C reproduces Drake's bias term C(q, v) v ...
        assert C @ v == pytest.approx(dynamics.coriolis(q, v), rel=1e-9, abs=1e-9)
        # ... and M_dot - 2 C is skew-symmetric.
        N = M_dot - 2 * C
        assert np.abs(N + N.T).max() < 1e-9


def _rotation_and_com(model, q):
    """Independent of Drake: each link's rotation and c.o.m. from DH + docs/method.md §2.3."""
    frames = dh_frames(model, q)
    out = []
    for i, link in enumerate(model.links, start=1):
        R_i = frames[i][:3, :3]                     # axes of DH frame i
        p_joint = frames[i - 1][:3, 3]              # joint i = origin of frame i-1
        out.append((R_i, p_joint + R_i @ link.com))
    return out


def _mechanical_energy(model, q, v, h=1e-6):
    """Kinetic + potential energy; velocities by central differences."""
    now = _rotation_and_com(model, q)
    ahead = _rotation_and_com(model, q + h * v)
    behind = _rotation_and_com(model, q - h * v)
    energy = 0.0
    for link, (R, c), (Ra, ca), (Rb, cb) in zip(model.links, now, ahead, behind):
        v_c = (ca - cb) / (2 * h)
        W = ((Ra - Rb) / (2 * h)) @ R.T               # skew(omega), world frame
        omega = np.array([W[2, 1], W[0, 2], W[1, 0]])
        I_world = R @ link.inertia @ R.T
        energy += 0.5 * link.mass * v_c @ v_c + 0.5 * omega @ I_world @ omega
        energy += link.mass * model.gravity * c[2]
    return energy


def test_power_balance_along_smooth_trajectories(model, dynamics):
    """Integral of tau . q_dot (no friction) = change of kinetic + potential energy."""
    rng = np.random.default_rng(4)
    T = 2.0
    nodes, weights = np.polynomial.legendre.leggauss(60)
    t = 0.5 * T * (nodes + 1)
    w = 0.5 * T * weights
    for _ in range(3):
        q0 = rng.uniform(-0.5, 0.5, 3) * 0.5 * (model.q_upper[:3] - model.q_lower[:3]) * 0.5
        A, omega, phase = rng.uniform(0.2, 0.6, 3), rng.uniform(0.5, 2.0, 3), rng.uniform(0, 6, 3)
        B = rng.uniform(-0.2, 0.2, 3)

        def traj(s):
            q = q0 + A * np.sin(omega * s + phase) + B * s ** 2
            v = A * omega * np.cos(omega * s + phase) + 2 * B * s
            a = -A * omega ** 2 * np.sin(omega * s + phase) + 2 * B
            return q, v, a

        work = 0.0
        for tk, wk in zip(t, w):
            q, v, a = traj(tk)
            work += wk * dynamics.inverse_dynamics(q, v, a, friction=None) @ v
        delta = _mechanical_energy(model, *traj(T)[:2]) - _mechanical_energy(model, *traj(0.0)[:2])
        assert abs(delta) > 1.0
        assert work == pytest.approx(delta, rel=1e-6)


def test_gravity_torques_by_hand_at_zero_pose(model, dynamics):
    """q = 0: lower arm vertical, forearm horizontal forward (docs/method.md §2.1).

    There the axes of DH frame 2 are (up, forward, +y) and of DH frame 3
    (up, -y, forward), so the horizontal lever about joints 2 and 3 (both
    about +y) is com2[1] for link 2 (from the shoulder) and com3[2] for
    link 3 (from the elbow, which is straight above the shoulder). A weight
    at lever x forward pushes the arm forward (positive about +y), so the
    holding torque is G = -g * sum(m x).
    """
    m2, m3 = model.links[1].mass, model.links[2].mass
    x2, x3 = model.links[1].com[1], model.links[2].com[2]
    g = model.gravity
    G = dynamics.gravity(np.zeros(3))
    assert G[1] == pytest.approx(-g * (m2 * x2 + m3 * x3), rel=1e-12)
    assert G[2] == pytest.approx(-g * m3 * x3, rel=1e-12)
    assert G[0] == pytest.approx(0.0, abs=1e-12)
    # Same by numbers typed from docs/method.md §2.3: 20.45212 kg at -0.15 mm, 50.5887 kg at 96.81 mm.
    assert G[1] == pytest.approx(-9.81 * (20.45212 * -0.00015 + 50.5887 * 0.09681), rel=1e-12)


def test_inverse_dynamics_includes_gravity(model, dynamics):
    rng = np.random.default_rng(6)
    q = _random_q(model, rng)
    tau_static = dynamics.inverse_dynamics(q, np.zeros(3), np.zeros(3), friction=None)
    assert tau_static == pytest.approx(dynamics.gravity(q), rel=1e-12)
    assert np.abs(tau_static).max() > 1.0


def _random_states(model, rng, count):
    q = np.array([_random_q(model, rng) for _ in range(count)])
    return q, rng.uniform(-1, 1, (count, 3)), rng.uniform(-2, 2, (count, 3))


def test_batched_inverse_dynamics_equals_point_by_point(model, dynamics, grid_dynamics):
    """One call on the plant of many arms = the one-arm plant, point by point;
    95 points on 40 arms also exercises the blocks and the padded last one."""
    q, v, a = _random_states(model, np.random.default_rng(8), 95)
    batched = grid_dynamics.inverse_dynamics(q, v, a)
    for k in range(len(q)):
        direct = dynamics.inverse_dynamics(q[k], v[k], a[k], friction=None)
        assert batched[k] == pytest.approx(direct, rel=1e-12, abs=1e-12)


def test_batched_autodiff_equals_point_by_point_autodiff(model, dynamics, grid_dynamics):
    """Dual inputs: value and gradient of the batched AutoDiffXd call equal the
    one-arm plant's AutoDiffXd call with the same derivatives seeded."""
    rng = np.random.default_rng(10)
    N, k = 45, 4
    q, v, a = _random_states(model, rng, N)
    seeds = [rng.normal(size=(N, 3, k)) for _ in range(3)]
    tau = grid_dynamics.inverse_dynamics(*(Dual(x, s) for x, s in zip((q, v, a), seeds)))
    for i in range(N):
        inputs = [InitializeAutoDiff(x[i], s[i]).ravel() for x, s in zip((q, v, a), seeds)]
        direct = dynamics.inverse_dynamics(*inputs, friction=None)
        assert tau.value[i] == pytest.approx(ExtractValue(direct).ravel(), rel=1e-12, abs=1e-12)
        assert tau.grad[i] == pytest.approx(ExtractGradient(direct), rel=1e-12, abs=1e-10)


def test_autodiff_inverse_dynamics_gradient(model, dynamics):
    """d tau / d (q, v, vdot) by AutoDiffXd equals central differences."""
    rng = np.random.default_rng(9)
    q, v, a = _random_q(model, rng), rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
    x = np.concatenate([q, v, a])
    x_ad = InitializeAutoDiff(x).ravel()
    tau_ad = dynamics.inverse_dynamics(x_ad[:3], x_ad[3:6], x_ad[6:], friction=FrictionModel.SMOOTH)
    J = ExtractGradient(tau_ad)
    h = 1e-6
    for j in range(9):
        e = np.zeros(9)
        e[j] = h
        fp = dynamics.inverse_dynamics((x + e)[:3], (x + e)[3:6], (x + e)[6:], FrictionModel.SMOOTH)
        fm = dynamics.inverse_dynamics((x - e)[:3], (x - e)[3:6], (x - e)[6:], FrictionModel.SMOOTH)
        assert J[:, j] == pytest.approx((fp - fm) / (2 * h), rel=1e-5, abs=1e-5)
    assert ExtractValue(tau_ad).ravel() == pytest.approx(
        dynamics.inverse_dynamics(q, v, a, FrictionModel.SMOOTH), rel=1e-12)


def test_path_torque_equals_the_plant_at_any_path_motion(model, grid_dynamics):
    """tau = m theta_ddot + b theta_dot^2 + c from three plant calls equals the
    plant's inverse dynamics of q_dot = phi' theta_dot, q_ddot = phi''
    theta_dot^2 + phi' theta_ddot, at path motions the coefficients never saw."""
    rng = np.random.default_rng(11)
    q, dq, ddq = _random_states(model, rng, 50)
    torque = grid_dynamics.along_path(q, dq, ddq)
    for _ in range(3):
        h, hdd = rng.uniform(0.2, 2.0, (50, 1)), rng.uniform(-3, 3, (50, 1))
        direct = grid_dynamics.inverse_dynamics(q, dq * h, ddq * h ** 2 + dq * hdd)
        assert torque.at(h, hdd) == pytest.approx(direct, rel=1e-10, abs=1e-10)
