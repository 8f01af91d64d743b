"""An independent six-axis lap at a fixed placement, for the tests to hold
the planner's own six-joint path (planning/problem/arm_path.py) to (docs/method.md §6.4).

The six joints along the path under the orientation rule (planning/
orientation.py, robot/kinematics.arm_path_ik), interpolated by Drake's
periodic cubic spline through :data:`IK_POINTS` IK solutions a lap, so that
phi, phi' and phi'' come from the spline; at a velocity profile
q_dot = phi' h and q_ddot = phi'' h^2 + phi' h' h (§3.2); the torque by the
six-joint plant with the tool (robot/plant.make_robot(..., tool=)), its
friction on the joints the data file has friction for; the energy (4.20)
over all six joints.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from irb_drake.planning.problem.energy import power
from irb_drake.planning.problem.orientation import tcp_poses
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.profiles import periodic_grid, periodic_weights, sample
from irb_drake.planning.problem.task import Task
from irb_drake.robot.dynamics import Dynamics
from irb_drake.robot.friction import FrictionModel
from irb_drake.robot.kinematics import arm_path_ik
from irb_drake.robot.plant import make_robot

# IK solutions a lap through which the joint path is splined: with 2048 a
# lap's energy on circle_r15 is the planning model's closed form to 1e-9
# (test_six_axis.py).
IK_POINTS = 2048


@dataclasses.dataclass(frozen=True)
class SixAxisLap:
    """A lap of the six-joint arm on a periodic grid (SI): per point (N, 6)
    arrays; energies [J] under the task's power model and per joint."""
    theta: np.ndarray
    q: np.ndarray
    q_dot: np.ndarray
    q_ddot: np.ndarray
    tau: np.ndarray
    lap_time: float
    energy: float
    energy_per_joint: np.ndarray


def six_axis_dynamics(task: Task) -> Dynamics:
    """Inverse dynamics of the six-joint plant of the task's robot with the
    task's tool on its flange (built once; each lap reuses it)."""
    return Dynamics(make_robot(task.robot, "arm6", tool=task.arm.tool.tool))


def joint_path_spline(q: np.ndarray) -> PiecewisePolynomial:
    """The periodic cubic spline (6 x 1) through joints ``q`` (K, 6) at
    theta_k = 2 pi k / K, closed at theta = 2 pi by the first row (the lap
    that arm_path_ik made continuous comes back to where it started)."""
    knots = np.append(periodic_grid(len(q)), 2 * np.pi)
    values = np.vstack([q, q[:1]]).T
    return PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        knots, values, periodic_end_condition=True)


def six_axis_joint_path(task: Task, placement: Placement, points: int = IK_POINTS
                        ) -> PiecewisePolynomial:
    """The six joints along the task's path at ``placement``, the tool held
    as the task's tool section says, at ``points`` IK solutions a lap,
    splined (:func:`joint_path_spline`).

    Raises:
        UnreachableError, WristError: as arm_path_ik.
    """
    setup = task.arm.tool
    theta = periodic_grid(points)
    flange = setup.tool.flange_pose(tcp_poses(task.path, placement, theta, setup.orientation))
    return joint_path_spline(arm_path_ik(task.robot, flange, task.arm.elbow, setup.wrist_flip,
                                         setup.q5_margin))


def six_axis_lap(task: Task, dynamics: Dynamics, spline: PiecewisePolynomial, a: np.ndarray,
                 num_points: int | None = None, with_friction: bool = True) -> SixAxisLap:
    """The lap of joint path ``spline`` at profile coefficients ``a`` on
    ``num_points`` uniform points (default the task's report grid), by
    ``dynamics`` (:func:`six_axis_dynamics`). ``with_friction`` False leaves the
    friction out (the rigid body alone, whose work over a closed lap is 0).

    Raises:
        ValueError: the profile stops or reverses.
    """
    num_points = num_points or task.solver.report_grid_points
    theta = periodic_grid(num_points)
    profile = sample(task.profile.basis(theta), np.asarray(a, float))
    h, dh = np.asarray(profile.h, float), np.asarray(profile.dh, float)
    if np.any(h <= 0):
        raise ValueError("the profile stops or reverses")
    phi, dphi, ddphi = (s.vector_values(theta).T
                        for s in (spline, spline.derivative(1), spline.derivative(2)))
    q_dot = dphi * h[:, None]
    q_ddot = ddphi * (h ** 2)[:, None] + dphi * (dh * h)[:, None]
    friction = FrictionModel.EXACT if with_friction else None
    tau = np.array([dynamics.inverse_dynamics(q, v, vdot, friction)
                    for q, v, vdot in zip(phi, q_dot, q_ddot)])
    p_joint = tau * q_dot
    dt = periodic_weights(theta) / h
    return SixAxisLap(theta=theta, q=phi, q_dot=q_dot, q_ddot=q_ddot, tau=tau,
                      lap_time=float(dt.sum()), energy=float(power(p_joint, task.power) @ dt),
                      energy_per_joint=np.abs(p_joint).T @ dt)
