"""The joint path and the profiles: derivatives against finite differences,
placement gradients, the circle's geometry, lap time (the path kinds
themselves: test_paths.py)."""

import numpy as np
import pytest

from irb_drake.planning.problem.joint_path import joint_path
from irb_drake.planning.problem.paths import Circle
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.profiles import (
    Profile,
    ProfileKind,
    lap_time,
    periodic_grid,
    sample,
)
from irb_drake.robot.dual import Dual
from irb_drake.robot.kinematics import tcp_position

PLACEMENTS = [Placement(alpha=0.4, x_c=0.8, z_c=0.3),
              Placement(alpha=1.1, beta=0.5, gamma=0.3, x_c=0.7, y_c=-0.1, z_c=0.1)]


@pytest.mark.parametrize("placement", PLACEMENTS)
def test_joint_path_derivatives_equal_finite_differences(model, placement):
    circle = Circle(0.15)
    theta = np.linspace(0.0, 2 * np.pi, 13)
    h = 1e-5

    def path(t):
        return joint_path(model, circle.tcp(t, placement))

    centre, ahead, behind = path(theta), path(theta + h), path(theta - h)
    for lower, higher in (("q", "dq"), ("dq", "ddq"), ("ddq", "dddq")):
        fd = (getattr(ahead, lower) - getattr(behind, lower)) / (2 * h)
        assert getattr(centre, higher) == pytest.approx(fd, abs=1e-7)


def test_joint_path_placement_gradient_equals_finite_differences(model):
    """Duals through the path and the IK: d(phi, phi', phi'', phi''')/d(placement)."""
    circle = Circle(0.15)
    theta = periodic_grid(17)
    x = np.array([1.1, 0.5, 0.3, 0.7, -0.1, 0.1])   # alpha, beta, gamma, x_c, y_c, z_c

    def path(values):
        return joint_path(model, circle.tcp(theta, Placement.from_array(values)))

    seeded = path(Dual.seed(x))
    h = 1e-6
    for name in ("q", "dq", "ddq", "dddq"):
        assert getattr(seeded, name).value == pytest.approx(getattr(path(x), name), abs=1e-14)
        for i in range(len(x)):
            e = np.zeros(len(x))
            e[i] = h
            fd = (getattr(path(x + e), name) - getattr(path(x - e), name)) / (2 * h)
            assert getattr(seeded, name).grad[..., i] == pytest.approx(fd, rel=1e-6, abs=1e-6)


@pytest.mark.parametrize("placement", PLACEMENTS)
def test_circle_geometry(model, placement):
    circle = Circle(0.15)
    theta = periodic_grid(24)
    tcp = circle.tcp(theta, placement)
    centre = np.array([placement.x_c, placement.y_c, placement.z_c])
    assert np.linalg.norm(tcp.p - centre, axis=1) == pytest.approx(np.full(24, 0.15))
    # (4.1)-(4.4) written out for gamma = 0.
    if placement.gamma == 0:
        a = placement.alpha
        expected = np.stack([placement.x_c + 0.15 * np.cos(theta) * np.cos(a),
                             placement.y_c + 0.15 * np.sin(theta),
                             placement.z_c + 0.15 * np.cos(theta) * np.sin(a)], axis=1)
        assert tcp.p == pytest.approx(expected)
    # The joint path puts the TCP on the path.
    jp = joint_path(model, tcp)
    assert tcp_position(model, jp.q) == pytest.approx(tcp.p, abs=1e-12)


FOURIER = Profile(ProfileKind.FOURIER, 5)
SPLINE = Profile(ProfileKind.SPLINE, 12)


def _coefficients(profile: Profile) -> np.ndarray:
    rng = np.random.default_rng(0)
    if profile.kind is ProfileKind.FOURIER:
        return np.concatenate([[1.4], rng.uniform(-0.1, 0.1, profile.order - 1)])
    return 0.7 + rng.uniform(-0.1, 0.1, profile.order)


@pytest.mark.parametrize("profile", [FOURIER, SPLINE], ids=["fourier", "spline"])
def test_profile_derivatives_equal_finite_differences(profile):
    a = _coefficients(profile)
    theta = np.linspace(0, 2 * np.pi, 17) + 0.013     # off the spline's knots
    h = 1e-6

    def at(t):
        return sample(profile.basis(t), a)

    s, ahead, behind = at(theta), at(theta + h), at(theta - h)
    assert s.dh == pytest.approx((ahead.h - behind.h) / (2 * h), abs=1e-7)
    assert s.ddh == pytest.approx((ahead.dh - behind.dh) / (2 * h), abs=1e-6)
    # theta_ddot = d theta_dot / dt = h' h; theta_dddot = d theta_ddot / dt.
    assert s.theta_ddot == pytest.approx(s.dh * s.h)
    fd = (ahead.theta_ddot - behind.theta_ddot) / (2 * h) * s.h
    assert s.theta_dddot == pytest.approx(fd, abs=1e-6)
    # One theta at a time, as the controller asks, equals the grid sample.
    for k, t in enumerate(theta):
        assert profile.at(a, t) == pytest.approx((s.h[k], s.dh[k], s.ddh[k]), rel=1e-12)


def test_spline_profile_is_periodic_c2_and_local():
    a = _coefficients(SPLINE)
    # Periodic and C2: h, h', h'' the same from both sides of every knot and of 2 pi.
    knots = 2 * np.pi * np.arange(SPLINE.order + 1) / SPLINE.order
    eps = 1e-9
    before, after = sample(SPLINE.basis(knots - eps), a), sample(SPLINE.basis(knots + eps), a)
    for name in ("h", "dh", "ddh"):
        assert getattr(after, name) == pytest.approx(getattr(before, name), abs=1e-6)
    # At a knot h = (a_{k-1} + 4 a_k + a_{k+1}) / 6, the cubic B-spline's weights.
    h = sample(SPLINE.basis(knots[:-1]), a).h
    assert h == pytest.approx((np.roll(a, 1) + 4 * a + np.roll(a, -1)) / 6, rel=1e-12)
    # Local: a coefficient moves h only within two knot spacings of its knot.
    bump = np.zeros(SPLINE.order)
    bump[3] = 1.0
    theta = np.linspace(0, 2 * np.pi, 1001)
    far = np.abs(np.mod(theta - knots[3] + np.pi, 2 * np.pi) - np.pi) >= 2 * knots[1]
    assert np.all(sample(SPLINE.basis(theta[far]), bump).h == 0.0)


@pytest.mark.parametrize("profile", [FOURIER, SPLINE], ids=["fourier", "spline"])
def test_constant_profile_is_exactly_constant(profile):
    a = profile.constant(9.5)
    s = sample(profile.basis(np.linspace(0, 2 * np.pi, 777)), a)
    assert s.h == pytest.approx(np.full(777, 2 * np.pi / 9.5), rel=1e-14)
    assert np.abs(s.dh).max() < 1e-13 and np.abs(s.ddh).max() < 1e-12
    assert lap_time(profile, a) == pytest.approx(9.5, rel=1e-13)


def test_lap_time_against_independent_quadrature():
    # Closed form: integral_0^{2pi} d theta / (A + B cos theta) = 2 pi / sqrt(A^2 - B^2).
    A, B = 0.6, 0.2
    assert lap_time(FOURIER, np.array([2 * A, B, 0.0, 0.0, 0.0])) == pytest.approx(
        2 * np.pi / np.sqrt(A * A - B * B), rel=1e-12)
    # A general profile against Gauss-Legendre quadrature on [0, 2 pi].
    a = np.array([1.3, -0.1, 0.15, 0.05, -0.02])
    x, w = np.polynomial.legendre.leggauss(400)
    theta = np.pi * (x + 1)
    h = a[0] / 2 + sum(a[i] * np.cos(i * theta) for i in range(1, 5))
    assert lap_time(FOURIER, a) == pytest.approx(np.pi * np.sum(w / h), rel=1e-12)
    # ... and not the crude 2 pi / (a0 / 2).
    assert abs(lap_time(FOURIER, a) - 4 * np.pi / a[0]) > 1e-3


def test_lap_time_rejects_stopping_profile():
    with pytest.raises(ValueError, match="stops or reverses"):
        lap_time(Profile(ProfileKind.FOURIER, 2), np.array([0.2, 0.3]))


def _rectangle(corner_radius: float):
    """A 400 x 300 mm rounded rectangle (rectangle_glue's) [m]."""
    from irb_drake.planning.problem.paths import RoundedPolygon
    return RoundedPolygon(np.array([[-0.2, -0.15, 0.0], [0.2, -0.15, 0.0], [0.2, 0.15, 0.0],
                                    [-0.2, 0.15, 0.0]]), corner_radius)


def test_the_bend_grid_is_uniform_on_a_circle_and_spaced_by_the_turning_elsewhere():
    """Density 1 + w kappa / mean(kappa) (Path.bend_grid). A circle's kappa is
    constant: the uniform grid. A convex closed curve turns 2 pi over its
    length L, so mean(kappa) = 2 pi / L in arc-length theta: on a rounded
    rectangle's straights (kappa 0) the spacing is 2 pi (1 + w) / N, and at
    a corner at most that / (1 + w L / (2 pi r)) (a curvature-continuous
    blend peaks above the fillet's 1 / r)."""
    np.testing.assert_allclose(Circle(0.15).bend_grid(50, 1.0), periodic_grid(50), atol=1e-9)
    r, w, n = 0.04, 1.0, 80
    rectangle = _rectangle(r)
    grid = rectangle.bend_grid(n, w)
    assert grid[0] == 0.0 and np.all(np.diff(grid) > 0) and grid[-1] < 2 * np.pi
    spacing = np.diff(np.append(grid, 2 * np.pi))
    straight = 2 * np.pi * (1 + w) / n
    assert np.max(spacing) == pytest.approx(straight, rel=1e-3)
    # The longest edge's middle: its spacing is the straights'.
    middle = rectangle.project_local(np.array([0.0, -0.15, 0.0]))
    k = np.searchsorted(grid, middle) % n
    assert spacing[k] == pytest.approx(straight, rel=1e-3)
    assert np.min(spacing) < straight / (1 + w * rectangle.length() / (2 * np.pi * r))


def test_the_periodic_trapezoid_weights_integrate_on_an_uneven_grid():
    """On the rounded rectangle's bend grid, sum w_k f(theta_k) is integral
    exp(cos theta) d theta = 2 pi I0(1) (I0(1) = 1.2660658777520082) to the
    trapezoid rule's second order; and a constant-speed lap on it takes
    2 pi / h, its clock t_k = theta_k / h."""
    from irb_drake.planning.problem.energy import Trajectory
    from irb_drake.planning.problem.profiles import periodic_weights
    rectangle = _rectangle(0.04)
    exact = 2 * np.pi * 1.2660658777520082
    errors = []
    for n in (100, 200):
        grid = rectangle.bend_grid(n, 1.0)
        errors.append(abs(periodic_weights(grid) @ np.exp(np.cos(grid)) - exact))
    assert errors[1] < 1e-3 and errors[1] < errors[0] / 3
    grid = rectangle.bend_grid(60, 1.0)
    h = np.full(60, 0.7)
    lap = Trajectory(theta=grid, h=h, q=None, q_dot=None, q_ddot=None, q_dddot=None,
                     tau=None, p_joint=None, tcp=None, lap_time=None)
    np.testing.assert_allclose(lap.t, grid / 0.7, atol=1e-12)
    assert lap.dt().sum() == pytest.approx(2 * np.pi / 0.7, rel=1e-12)


@pytest.mark.parametrize("kind, order", [(ProfileKind.FOURIER, 5), (ProfileKind.SPLINE, 12)])
def test_a_profiles_lap_time_does_not_depend_on_where_its_grid_points_lie(kind, order):
    """The lap time is a quadrature of the profile itself (uniform nodes for
    the Fourier profile, Gauss nodes for the spline): the same on a bend grid
    as on the uniform grid of as many points."""
    rectangle = _rectangle(0.04)
    profile = Profile(kind, order)
    a = profile.constant(10.0) + 0.05 * np.cos(np.arange(order))
    uneven = sample(profile.basis(rectangle.bend_grid(64, 1.0)), a).lap_time
    even = sample(profile.basis(periodic_grid(64)), a).lap_time
    assert uneven == pytest.approx(even, rel=1e-12)
    assert even == pytest.approx(lap_time(profile, a), rel=1e-6)
