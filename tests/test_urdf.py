"""The committed URDFs: up to date, actuated, and carrying the right bodies."""

import numpy as np
import pytest
from pydrake.multibody.tree import BodyIndex

from irb_drake.robot.urdf import VARIANTS, make_urdf, urdf_path


@pytest.mark.parametrize("variant", tuple(VARIANTS))
def test_committed_urdf_equals_fresh_generation(model, variant):
    assert urdf_path(variant).read_text() == make_urdf(model, variant), (
        "models/ is stale: run python scripts/make_urdf.py")


@pytest.mark.parametrize("variant", tuple(VARIANTS))
def test_every_joint_actuated_with_its_effort_limit(model, variant,
                                                    planning_robot, arm_robot):
    robot = planning_robot if variant == "planning3" else arm_robot
    plant = robot.plant
    n = robot.num_joints
    assert plant.num_actuators() == n
    expected = np.concatenate([np.maximum(model.torque_max, -model.torque_min),
                               model.wrist_effort])[:n]
    assert plant.GetEffortUpperLimits() == pytest.approx(expected)
    assert plant.GetPositionLowerLimits() == pytest.approx(model.q_lower[:n])
    assert plant.GetVelocityUpperLimits() == pytest.approx(model.v_max[:n])


def test_planning_model_carries_exactly_the_three_bodies(model, planning_robot):
    plant = planning_robot.plant
    context = plant.CreateDefaultContext()
    massive = []
    for index in range(plant.num_bodies()):
        body = plant.get_body(BodyIndex(index))
        if body.CalcSpatialInertiaInBodyFrame(context).get_mass() > 0:
            massive.append(body.name())
    assert massive == ["link_1", "link_2", "link_3"]
    assert plant.CalcTotalMass(context) == pytest.approx(
        sum(link.mass for link in model.links))
