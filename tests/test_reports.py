"""What the plots and tables show: limits drawn where they apply, titles,
the recording framed on the arm and path, no jump at t = 0, the documented
column order."""

import numpy as np
import pytest

from irb_drake.output import animation
from irb_drake.output.plan_report import joints_figure, torque_figure, trajectory_table
from irb_drake.planning.optimiser.evaluation import evaluate_plan
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.profiles import periodic_grid

from conftest import REFERENCE_PLACEMENT

A_TEST = np.array([1.35, 0.05, -0.1, 0.02, 0.01])


@pytest.fixture(scope="module")
def plan(task):
    return evaluate_plan(task, Placement(**REFERENCE_PLACEMENT), A_TEST)


def _horizontal_lines(ax) -> set:
    return {round(float(line.get_ydata()[0]), 9) for line in ax.get_lines()
            if len(set(np.round(line.get_ydata(), 12))) == 1}


def test_joint_range_limits_are_drawn_in_the_q_row(task, plan):
    fig = joints_figure(plan)
    axes = np.array(fig.axes).reshape(4, 3)
    for j in range(3):
        lines = _horizontal_lines(axes[0, j])
        assert round(task.robot.q_lower[j], 9) in lines
        assert round(task.robot.q_upper[j], 9) in lines
        speed = min(task.robot.v_max[j], task.robot.speed_cap)
        assert round(speed, 9) in _horizontal_lines(axes[1, j])


def test_torque_figure_has_a_title_and_the_bounds(task, plan):
    fig = torque_figure(plan)
    assert "torque" in fig._suptitle.get_text()
    for j, ax in enumerate(fig.axes):
        assert {round(task.robot.torque_min[j], 9),
                round(task.robot.torque_max[j], 9)} <= _horizontal_lines(ax)


def test_no_torque_jump_at_t0_where_a_joint_starts_from_rest(task, plan):
    """Where q_dot = 0 exactly at t = 0 (theta = 0 on a symmetric circle: the
    joint reverses there), the exact friction takes sign() from the direction
    of motion: the torque at t = 0 continues the lap that follows, instead of
    sitting halfway across the friction's jump (sign(0) = 0)."""
    tr = plan.trajectory
    resting = np.flatnonzero(tr.q_dot[0] == 0.0)
    assert len(resting) >= 1
    for j in resting:
        jump = abs(tr.tau[1, j] - tr.tau[-1, j])    # across the reversal
        assert jump > task.robot.friction.Fc[j]
        assert abs(tr.tau[0, j] - tr.tau[1, j]) < 0.1 * jump


def test_trajectory_columns_in_the_documented_order(plan):
    header, rows = trajectory_table(plan)
    expected = ["t_s", "theta_rad"]
    for name, unit in (("q", "rad"), ("q_dot", "rad_s"), ("q_ddot", "rad_s2"),
                       ("q_dddot", "rad_s3"), ("tau", "Nm"), ("power", "W")):
        expected += [f"{name}{j}_{unit}" for j in (1, 2, 3)]
    assert header == expected
    assert rows.shape == (len(plan.trajectory.theta), len(expected))
    assert rows[:, header.index("tau2_Nm")] == pytest.approx(plan.trajectory.tau[:, 1])


class _Camera:
    def SetCameraPose(self, camera, target):
        self.camera, self.target = np.asarray(camera), np.asarray(target)


@pytest.mark.parametrize("placement", [Placement(**REFERENCE_PLACEMENT),
                                       Placement(x_c=0.9, y_c=0.4, z_c=-0.3)])
def test_recording_is_framed_on_the_arm_and_the_path(task, placement):
    points = task.path.tcp(periodic_grid(50), placement).p
    camera = _Camera()
    animation._frame_camera(camera, task, points)
    model = task.robot
    arm = np.array([[0.0, 0.0, -model.plinth_height], [0.0, 0.0, model.dh_d[0]],
                    [model.dh_a[0], 0.0, model.dh_d[0] + model.dh_a[1]]])
    view = camera.target - camera.camera
    for p in np.vstack([arm, points]):
        to_point = p - camera.camera
        angle = np.degrees(np.arccos(view @ to_point / np.linalg.norm(view)
                                     / np.linalg.norm(to_point)))
        assert angle < 30.0   # inside Meshcat's 75 deg field of view, with margin
    # ... and close enough that the arm is not a small figure in the middle.
    extent = np.linalg.norm(np.ptp(np.vstack([arm, points]), axis=0))
    assert np.linalg.norm(view) < 2.5 * extent
