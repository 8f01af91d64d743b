"""The six-axis cell's lap at a fixed placement (docs/method.md §6.4).

The six joints along the path under the orientation rule (planning/
orientation.py, robot/kinematics.arm_path_ik), interpolated by Drake's
periodic cubic spline through :data:`IK_POINTS` IK solutions a lap, so that
phi, phi' and phi'' come from the spline; at a velocity profile
q_dot = phi' h and q_ddot = phi'' h^2 + phi' h' h (§3.2); the torque by the
six-joint plant with the tool (robot/plant.make_robot(..., tool=)), its
friction on the joints the data file has friction for; the energy (4.20)
over all six joints. An evaluation at a given placement, independent of the
planner's own six-joint path (planning/arm_path.py, a task's ``model: arm6``),
which the tests hold to it.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from irb_drake.planning.constraints import JointAcceleration, JointSpeed, JointTorque
from irb_drake.planning.energy import power
from irb_drake.planning.orientation import tcp_poses
from irb_drake.planning.placement import Placement
from irb_drake.planning.profiles import periodic_grid, periodic_weights, sample
from irb_drake.planning.task import Task
from irb_drake.robot.dynamics import Dynamics
from irb_drake.robot.friction import FrictionModel
from irb_drake.robot.kinematics import UnreachableError, WristError, arm_path_ik
from irb_drake.robot.plant import make_robot
from irb_drake.robot.urdf import ArmModel

# IK solutions a lap through which the joint path is splined: with 2048 a
# lap's energy on circle_r15 is the planning model's closed form to 1e-9
# (tests/test_six_axis.py).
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
    return Dynamics(make_robot(task.robot, "arm6", tool=task.tool.tool))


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
    setup = task.tool
    theta = periodic_grid(points)
    flange = setup.tool.flange_pose(tcp_poses(task.path, placement, theta, setup.orientation))
    return joint_path_spline(arm_path_ik(task.robot, flange, task.elbow, setup.wrist_flip,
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


# IK points a lap of a screened placement's joint path: the screening only
# ranks placements, as the planner's does on its 40-point search grid.
SCREEN_POINTS = 64


@dataclasses.dataclass(frozen=True)
class SixAxisCandidate:
    """A screened placement: its energy at constant speed [J] (nan where it
    is refused) and the reason it is refused ('' where it is kept)."""
    placement: Placement
    energy: float
    reason: str


def screen_six_axis(task: Task, dynamics: Dynamics, samples: int | None = None
                    ) -> list[SixAxisCandidate]:
    """``samples`` placements (default the task's ``solver.screen_samples``)
    drawn from the start box as the planner's screening draws them (the
    task's seed), each at constant speed with the window's longest lap on
    SCREEN_POINTS points: kept when the six-axis joint path holds (§6.3),
    joints 1-3 within the planner's speed cap, acceleration bounds and
    torque bounds and the wrist within its datasheet speeds, and every link
    and the tool clear of the cell (§6.5); the energy over all six joints
    (docs/method.md §6.4). Not yet screened: the jerk bounds, reach, plinth
    and floor of the planning model's limits (§3.4)."""
    from irb_drake.planning.cell import CellCollisionError, TaskCell, check_cell
    cell = TaskCell(task)
    draws = task.placement.draw_starts(samples or task.solver.screen_samples, task.solver.seed)
    a = task.profile.constant(task.lap_window.max)
    candidates = []
    for row in draws:
        placement = task.placement.with_free(row)
        try:
            lap = six_axis_lap(task, dynamics, six_axis_joint_path(task, placement, SCREEN_POINTS),
                               a, SCREEN_POINTS)
            reason = _broken_limit(task, lap)
            if not reason:
                check_cell(task, placement, lap.q, cell)
        except (UnreachableError, WristError, CellCollisionError) as e:
            reason = str(e)
        candidates.append(SixAxisCandidate(placement, float("nan") if reason else lap.energy,
                                           reason))
    return candidates


def _broken_limit(task: Task, lap: SixAxisLap) -> str:
    """The first limit a screened lap breaks, or '': the joint speed,
    acceleration and torque limits of the registry (constraints.py) over
    the six joints (the planner's speed cap, acceleration and torque bounds
    on joints 1-3, the datasheet speed on the wrist's), naming the joint."""
    six = dataclasses.replace(task, arm=ArmModel.ARM6)
    for kind in (JointSpeed, JointAcceleration, JointTorque):
        limit = kind.of(six)
        margin = limit.bounds(len(lap.theta)).margin(limit.values(lap))
        if margin.min() < 0:
            return f"{limit.name}: joint {int(np.argmin(margin)) % len(limit.lower) + 1}"
    return ""
