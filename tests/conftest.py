"""Shared fixtures: the robot data, plants and dynamics are built once."""

import pytest

from irb_drake.dynamics import Dynamics
from irb_drake.plant import make_robot
from irb_drake.robot_data import load_robot


@pytest.fixture(scope="session")
def model():
    return load_robot()


@pytest.fixture(scope="session")
def planning_robot(model):
    return make_robot(model, "planning3")


@pytest.fixture(scope="session")
def arm_robot(model):
    return make_robot(model, "arm6")


@pytest.fixture(scope="session")
def dynamics(planning_robot):
    return Dynamics(planning_robot)
