"""The robot data file: SI conversion, the docs/method.md §2.3 reading, loader errors."""

import numpy as np
import pytest
import yaml

from irb_drake.formats.robot_file import DEFAULT_ROBOT_FILE, load_robot
from irb_drake.robot.kinematics import dh_frames
from irb_drake.robot.typed_yaml import ConfigError

from conftest import delete_field, set_field


def test_si_conversion_by_hand(model):
    # Hand conversions of docs/method.md §2.2-2.3 numbers.
    assert model.links[0].mass == pytest.approx(104.39343)
    assert model.links[1].com == pytest.approx([0.20193, -0.00015, -0.1828])
    assert model.links[0].inertia[0, 0] == pytest.approx(1.0778159)   # kg mm^2
    assert model.links[1].inertia[0, 0] == pytest.approx(0.68877570003)  # g mm^2
    assert model.q_lower[1] == pytest.approx(-63 * np.pi / 180)
    assert model.v_max[5] == pytest.approx(480 * np.pi / 180)
    assert model.torque_min[2] == pytest.approx(-297.8804)


def _com_in_world(planning_robot, i):
    plant = planning_robot.plant
    context = plant.CreateDefaultContext()
    body = plant.GetBodyByName(f"link_{i}")
    X_WB = plant.EvalBodyPoseInWorld(context, body)
    return X_WB @ body.CalcCenterOfMassInBodyFrame(context)


def test_com_reading(model, planning_robot):
    """docs/method.md §2.3: where each c.o.m. sits at q = 0, through the Drake plant."""
    frames = dh_frames(model, np.zeros(3))
    shoulder, elbow = frames[1][:3, 3], frames[2][:3, 3]
    c1, c2, c3 = (_com_in_world(planning_robot, i) for i in (1, 2, 3))
    # Link 1: above the base, below the shoulder.
    assert 0.0 < c1[2] < shoulder[2]
    # Link 2: projects inside the shoulder-elbow segment.
    u = elbow - shoulder
    assert 0.0 < np.dot(c2 - shoulder, u) / np.dot(u, u) < 1.0
    # Link 3: within 0.2 m of the elbow, on the forearm side (forward at q = 0).
    assert np.linalg.norm(c3 - elbow) < 0.2
    assert c3[0] > elbow[0]


@pytest.mark.parametrize("variant", ["planning3", "arm6"])
def test_every_inertia_physically_valid(model, variant, planning_robot, arm_robot):
    robot = planning_robot if variant == "planning3" else arm_robot
    plant = robot.plant
    context = plant.CreateDefaultContext()
    masses = []
    for i in range(1, robot.num_joints + 1):
        body = plant.GetBodyByName(f"link_{i}")
        M = body.CalcSpatialInertiaInBodyFrame(context)
        assert M.IsPhysicallyValid()
        masses.append(M.get_mass())
    expected = [link.mass for link in (model.links + model.wrist_links)[:robot.num_joints]]
    assert masses == pytest.approx(expected)


def _mutated(tmp_path, mutate):
    raw = yaml.safe_load(DEFAULT_ROBOT_FILE.read_text())
    mutate(raw)
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


MALFORMED = {
    "missing field": (delete_field(["gravity_m_s2"]), "gravity_m_s2"),
    "missing nested field": (delete_field(["links", 1, "mass_g"]), "links[1].mass_g"),
    "mistyped field": (set_field(["links", 0, "mass_g"], "heavy"), "links[0].mass_g"),
    "negative mass": (set_field(["links", 2, "mass_g"], -5.0), "links[2].mass_g"),
    "invalid inertia": (set_field(["links", 0, "inertia"],
                                  [[1.0, 0, 0], [0, 1.0, 0], [0, 0, 5.0]]), "links[0].inertia"),
    "asymmetric inertia": (set_field(["links", 2, "inertia"],
                                     [[1.0, 0.1, 0], [0, 1.0, 0], [0, 0, 1.0]]),
                           "links[2].inertia"),
    "lower above upper": (set_field(["joints", 1, "lower_deg"], 200.0), "joints[1].lower_deg"),
    "unknown field": (set_field(["friction", "viscous"], 1.0), "friction.viscous"),
    "not a number": (set_field(["joints", 0, "d_mm"], float("nan")), "joints[0].d_mm"),
    "bad inertia unit": (set_field(["links", 1, "inertia_unit"], "lb_in2"),
                         "links[1].inertia_unit"),
    "too few joints": (lambda raw: raw["joints"].pop(), "joints"),
    "zero Stribeck velocity": (set_field(["friction", "joints", 0, "ws_rad_s"], 0.0),
                               "friction.joints[0].ws_rad_s"),
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_loader_rejects_malformed_file(tmp_path, case):
    mutate, field = MALFORMED[case]
    path = _mutated(tmp_path, mutate)
    with pytest.raises(ConfigError) as info:
        load_robot(path)
    message = str(info.value)
    assert str(path) in message
    assert f"{field}:" in message
    assert "\n" not in message


def test_loader_rejects_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        load_robot(tmp_path / "absent.yaml")


def test_numbers_in_exponent_form_load_as_numbers(tmp_path):
    """YAML 1.1 reads 1.5e2 as a string; Drake's loader reads the number, and
    so does the check before it: a radius of 1.5e2 mm is 0.15 m. An integer
    field still takes only integers, and a word is still no number."""
    from irb_drake.formats.task_file import load_task, task_file
    from irb_drake.planning.problem.task import TaskError
    text = task_file("circle_r15").read_text()
    exponent = tmp_path / "exponent.yaml"
    exponent.write_text(text.replace("radius_mm: 150.0", "radius_mm: 1.5e2"))
    assert load_task(str(exponent)).path_record == {"kind": "circle", "radius_mm": 150.0}
    for old, new, field in ((" grid_points: 30", " grid_points: 3e1",
                             "solver.grid_points"),
                            ("radius_mm: 150.0", "radius_mm: big", "path.radius_mm")):
        wrong = tmp_path / "wrong.yaml"
        wrong.write_text(text.replace(old, new))
        with pytest.raises(TaskError, match=field):
            load_task(str(wrong))
