"""The wrist's data where a robot or tool file gives them (issue: the
six-axis cell first-class): torque and acceleration bounds of joints 4-6, a
tool's own inertia; each used by the six-axis model and refused when it
cannot be physical."""

import dataclasses

import numpy as np
import pytest
import yaml

from irb_drake.formats.robot_file import DEFAULT_ROBOT_FILE, load_robot
from irb_drake.formats.task_file import load_task
from irb_drake.formats.tool_file import DEFAULT_TOOL_FILE, load_tool
from irb_drake.planning.problem.constraints import JointAcceleration, JointTorque
from irb_drake.robot.dynamics import GridDynamics
from irb_drake.robot.typed_yaml import ConfigError

WRIST_TORQUE = [(30.0, -30.0), (20.0, -20.0), (0.5, -0.5)]
WRIST_ACCELERATION = [0.25, 0.10, 0.25, 4.0, 4.0, 6.0]


def _robot_file(tmp_path, torques=WRIST_TORQUE, accelerations=WRIST_ACCELERATION):
    raw = yaml.safe_load(DEFAULT_ROBOT_FILE.read_text())
    for joint, bounds in zip(raw["joints"][3:], torques):
        joint["torque_max_Nm"], joint["torque_min_Nm"] = bounds
    raw["planning_limits"]["accel_bound_rad_s2"] = accelerations
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def _task(tmp_path, model):
    path = tmp_path / f"task_{model}.yaml"
    path.write_text(yaml.safe_dump({
        "name": f"wrist_{model}", "model": model, "robot_file": str(_robot_file(tmp_path)),
        "path": {"kind": "circle", "radius_mm": 15.0},
        "lap_time_s": {"min_s": 9.0, "max_s": 10.0}}))
    return load_task(str(path))


def test_the_wrist_s_bounds_bind_the_six_axis_arm_and_not_the_three_joint_one(tmp_path):
    six, three = _task(tmp_path, "arm6"), _task(tmp_path, "planning3")
    torque6, torque3 = JointTorque.of(six), JointTorque.of(three)
    assert np.allclose(torque6.upper[3:], [b[0] for b in WRIST_TORQUE])
    assert len(torque3.upper) == 3 and np.allclose(torque3.upper, torque6.upper[:3])
    assert np.allclose(JointAcceleration.of(six).upper, WRIST_ACCELERATION)
    assert len(JointAcceleration.of(three).upper) == 3
    # The URDF effort of a wrist joint with bounds is the larger bound.
    assert np.allclose(six.robot.wrist_effort, [30.0, 20.0, 0.5])


def test_a_file_with_the_bounds_of_only_some_wrist_joints_is_refused(tmp_path):
    path = _robot_file(tmp_path, torques=WRIST_TORQUE[:2])
    with pytest.raises(ConfigError, match=r"joints\[5\].torque_max_Nm: give the torque bounds "
                                          r"of all three wrist joints"):
        load_robot(path)


def test_a_tool_s_own_inertia_is_felt_by_joint_6(tmp_path):
    """Turning joint 6 alone at the zero pose, the tool's own inertia about
    the flange axis (joint 6's axis, the flange's z) adds exactly I_zz q_ddot6
    to its torque: the parallel-axis part is the point mass's either way."""
    raw = yaml.safe_load(DEFAULT_TOOL_FILE.read_text())
    raw["inertia_kg_mm2"] = [[9000.0, 0.0, 0.0], [0.0, 8000.0, 0.0], [0.0, 0.0, 2500.0]]
    path = tmp_path / "tool.yaml"
    path.write_text(yaml.safe_dump(raw))
    point, solid = load_tool(), load_tool(path)
    model = load_robot()
    q, v = np.zeros((1, 6)), np.zeros((1, 6))
    a = np.zeros((1, 6))
    a[0, 5] = 3.0
    tau = [GridDynamics(model, 1, "arm6", tool).inverse_dynamics(q, v, a)[0] for tool in
           (point, solid)]
    assert tau[1][5] - tau[0][5] == pytest.approx(2500e-6 * 3.0, rel=1e-9)


@pytest.mark.parametrize("inertia, message", [
    ([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 3.0]], "not physically valid"),
    ([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]], "not physically valid"),
    ([[1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], "must be symmetric"),
    ([[1.0, 0.0], [0.0, 1.0]], "inertia_kg_mm2: must have 3 entries"),
])
def test_a_tool_inertia_no_body_can_have_is_refused_in_one_line(tmp_path, inertia, message):
    raw = yaml.safe_load(DEFAULT_TOOL_FILE.read_text())
    raw["inertia_kg_mm2"] = inertia
    path = tmp_path / "tool.yaml"
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError, match=message):
        load_tool(path)


def test_the_tool_file_writer_round_trips_an_inertia(tmp_path):
    from irb_drake.formats.tool_file import tool_file_text
    tool = dataclasses.replace(load_tool(), inertia=np.diag([4e-3, 3e-3, 2e-3]))
    path = tmp_path / "tool.yaml"
    path.write_text(tool_file_text(tool, "a test"))
    back = load_tool(path)
    assert np.allclose(back.inertia, tool.inertia) and back.mass == tool.mass


def _jerk_task(tmp_path, model, bounds):
    path = tmp_path / f"jerk_{model}_{len(bounds)}.yaml"
    path.write_text(yaml.safe_dump({
        "name": "jerk", "model": model, "path": {"kind": "circle", "radius_mm": 15.0},
        "lap_time_s": {"min_s": 9.0, "max_s": 10.0},
        "limits": {"jerk_bound_rad_s3": bounds}}))
    return load_task(str(path))


def test_a_six_axis_task_may_bound_the_wrist_s_jerk_and_its_lap_is_checked_on_it(tmp_path):
    """Six jerk bounds on an arm6 task bound every joint; with joint 6's far
    below what the lap needs, the lap breaks that limit and only it, by what
    its own q_dddot (exact with the lead, docs/method.md §6.7) says."""
    from irb_drake.planning.optimiser.evaluation import evaluate_plan
    from irb_drake.planning.problem.constraints import JointJerk
    from irb_drake.planning.problem.placement import Placement
    bounds = [50.0, 50.0, 50.0, 50.0, 50.0, 1e-4]
    task = _jerk_task(tmp_path, "arm6", bounds)
    assert np.allclose(JointJerk.of(task).upper, bounds)
    placement = Placement(alpha=np.radians(-20), beta=0.5, gamma=0.2, x_c=0.7, y_c=0.1, z_c=0.3)
    a = np.array(task.profile.constant(task.lap_window.max), float)
    a[1] = 0.1 * a[0]
    plan = evaluate_plan(task, placement, a)
    jerk = np.abs(plan.trajectory.q_dddot)
    assert plan.checks["joint_jerk"].max_violation == pytest.approx(
        max(0.0, float((jerk - np.array(bounds)).max())), rel=1e-9)
    assert float(jerk[:, 5].max()) > 1e-4


@pytest.mark.parametrize("model, count", [("planning3", 6), ("arm6", 4)])
def test_jerk_bounds_of_another_count_are_refused_in_one_line(tmp_path, model, count):
    from irb_drake.planning.problem.task import TaskError
    with pytest.raises(TaskError, match="limits.jerk_bound_rad_s3: must have 3 entries"):
        _jerk_task(tmp_path, model, [50.0] * count)
