"""Plant construction: payload, discrete variant, SceneGraph variant."""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from irb_drake.robot.dynamics import Dynamics
from irb_drake.robot.plant import add_robot_with_scene_graph, make_robot


def test_payload_at_tcp_changes_gravity_by_hand(model, dynamics):
    payload = 6.0
    loaded = Dynamics(make_robot(model, "planning3", payload_kg=payload))
    dG = loaded.gravity(np.zeros(3)) - dynamics.gravity(np.zeros(3))
    # At q = 0 the TCP is d4 + d6 = 0.665 m in front of both joints 2 and 3.
    lever = model.dh_d[3] + model.dh_d[5]
    assert dG == pytest.approx([0.0, -model.gravity * payload * lever,
                                -model.gravity * payload * lever], abs=1e-9)


def test_discrete_plant_on_request(model):
    robot = make_robot(model, "planning3", time_step=0.004)
    assert robot.plant.time_step() == 0.004
    assert make_robot(model).plant.time_step() == 0.0


def test_scene_graph_variant_has_visuals_and_same_dynamics(model, dynamics):
    builder = DiagramBuilder()
    robot, scene_graph = add_robot_with_scene_graph(builder, model, "arm6")
    assert robot.plant.geometry_source_is_registered()
    inspector = scene_graph.model_inspector()
    assert inspector.num_geometries() >= 6 + 2  # a housing per link, base, plinth
    same = add_robot_with_scene_graph(DiagramBuilder(), model, "planning3")[0]
    q = np.array([0.3, -0.2, 0.4])
    assert Dynamics(same).mass_matrix(q) == pytest.approx(dynamics.mass_matrix(q), rel=1e-12)


def test_plant_follows_a_changed_data_file(model, planning_robot):
    heavier = dataclasses.replace(model, links=tuple(
        dataclasses.replace(link, mass=2 * link.mass) for link in model.links))
    robot = make_robot(heavier)
    context = robot.plant.CreateDefaultContext()
    default_context = planning_robot.plant.CreateDefaultContext()
    assert robot.plant.CalcTotalMass(context) == pytest.approx(
        2 * planning_robot.plant.CalcTotalMass(default_context))
