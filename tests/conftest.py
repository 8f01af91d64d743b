"""Shared fixtures: the robot data, plants and dynamics are built once."""

import pytest

from irb_drake.formats.robot_file import load_robot
from irb_drake.robot.dynamics import Dynamics, GridDynamics
from irb_drake.robot.plant import make_robot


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


@pytest.fixture(scope="session")
def grid_dynamics(model):
    """The batched plant, 40 arms: grids of any size are evaluated in blocks."""
    return GridDynamics(model, 40)


@pytest.fixture(scope="session")
def task():
    from irb_drake.formats.task_file import load_task
    return load_task("circle_r15")


@pytest.fixture(scope="session")
def circle_r15_plan(task):
    """circle_r15 planned with the shipped settings, once for the session."""
    from irb_drake.planning.search import plan
    return plan(task)


# A placement and constant-speed lap that satisfy every circle_r15 constraint
# (checked in test_program.py); the constraint tests violate it on purpose.
REFERENCE_PLACEMENT = dict(alpha=0.65, x_c=0.65, z_c=0.42)
REFERENCE_LAP_TIME = 9.5


def set_field(path, value):
    """A mutation of raw YAML data: the field at ``path`` (keys/indices) := value
    (a section a short task file leaves out is added with that field alone)."""
    def mutate(raw):
        node = raw
        for key in path[:-1]:
            node = node.setdefault(key, {}) if isinstance(key, str) else node[key]
        node[path[-1]] = value
    return mutate


def delete_field(path):
    """A mutation of raw YAML data: the field at ``path`` removed."""
    def mutate(raw):
        node = raw
        for key in path[:-1]:
            node = node[key]
        del node[path[-1]]
    return mutate
