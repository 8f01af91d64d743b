"""Collision geometry and clearances: the boxes where the data file puts
them, clearances against independent geometry, derivatives against finite
differences, the shipped optima clear, and a plan through the base rejected
naming the pair."""

import numpy as np
import pytest
from pydrake.geometry import Role
from pydrake.math import RigidTransform

from irb_drake.formats.task_file import load_task
from irb_drake.planning.optimiser.evaluation import evaluate_plan
from irb_drake.planning.problem.placement import Placement
from irb_drake.robot.collision import PAIRS, CollisionModel
from irb_drake.robot.kinematics import tcp_ik, tcp_position

from conftest import run_in_process


@pytest.fixture(scope="module")
def collision(task):
    return CollisionModel(task.robot, task.arm.tool_radius)


def _world_box(collision, name):
    """World pose and size of the collision box ``name`` at the current q."""
    inspector = collision._inspector
    (g,) = [g for g in inspector.GetAllGeometryIds(Role.kProximity)
            if inspector.GetName(g).endswith(name)]
    query = collision._scene_graph.get_query_output_port().Eval(collision._sg_context)
    # A copy: the query hands out a view of its cache, which the next q overwrites.
    return RigidTransform(query.GetPoseInWorld(g).GetAsMatrix4()), inspector.GetShape(g)


def test_boxes_sit_where_the_data_file_puts_them_at_q0(model, collision):
    collision._plant.SetPositions(collision._plant_context, np.zeros(3))
    for k, box in enumerate(model.collision_boxes):
        X, shape = _world_box(collision, f"box_{k}_of_link_{box.link}")
        assert X.rotation().matrix() == pytest.approx(np.eye(3), abs=1e-12)
        assert X.translation() == pytest.approx(box.origin + 0.5 * (box.lower + box.upper),
                                                abs=1e-12)
        assert [shape.width(), shape.depth(), shape.height()] == pytest.approx(
            box.upper - box.lower, abs=1e-12)


def test_boxes_move_with_their_links(model, collision):
    """Link 2's box turns about the shoulder axis with q2: its centre keeps
    its distance from the shoulder and moves forward for q2 > 0."""
    box = model.collision_boxes[2]
    shoulder = np.array([model.dh_a[0], 0.0, model.dh_d[0]])
    collision._plant.SetPositions(collision._plant_context, np.zeros(3))
    X0, _ = _world_box(collision, "box_2_of_link_2")
    collision._plant.SetPositions(collision._plant_context, np.array([0.0, 0.5, 0.0]))
    X1, _ = _world_box(collision, "box_2_of_link_2")
    r0, r1 = X0.translation() - shoulder, X1.translation() - shoulder
    assert np.linalg.norm(r1) == pytest.approx(np.linalg.norm(r0), rel=1e-12)
    assert r1[1] == pytest.approx(r0[1], abs=1e-12)          # about the y axis
    assert r1[0] > r0[0] + 0.1
    assert box.link == 2


def test_tool_to_plinth_clearance_equals_independent_geometry(task, collision):
    """A TCP below the plinth's top in front of it: the sphere-to-box distance
    is the horizontal gap to the plinth's front face less the tool radius."""
    model = task.robot
    q = tcp_ik(model, np.array([0.40, 0.0, -0.10]))
    p = tcp_position(model, q)
    assert p[2] < 0 and abs(p[1]) < model.plinth_width / 2
    values, _ = collision.at(q)
    k = PAIRS.index(next(pair for pair in PAIRS if pair.label == "tool vs plinth"))
    expected = p[0] - model.plinth_width / 2 - task.arm.tool_radius
    assert 0 < expected < collision.max_distance
    assert values[k] == pytest.approx(expected, abs=1e-9)


# Generic poses (y != 0): at q1 = 0 some box faces are parallel, where a box's
# distance has a kink (any witness point on the face is closest) and no derivative.
@pytest.mark.parametrize("point", [(0.40, 0.03, -0.10), (0.38, 0.05, -0.20), (0.33, 0.2, 0.1)])
def test_clearance_derivatives_equal_finite_differences(model, collision, point):
    q = tcp_ik(model, np.array(point))
    values, J = collision.at(q)
    h = 1e-6
    fd = np.array([(collision.at(q + e)[0] - collision.at(q - e)[0]) / (2 * h)
                   for e in np.eye(3) * h]).T
    near = values < collision.max_distance
    assert near.any()
    assert J == pytest.approx(fd, abs=1e-6)


# The shipped reference cases' optima (placement in deg and m, coefficients),
# from an independent earlier run that had no collision model.
SHIPPED_OPTIMA = {
    "circle_r15": (37.776, 0.6286, 0.4343, [1.39953, -0.00479, -0.28792, 0.06127, 0.03179]),
    "circle_r10": (32.503, 0.7101, 0.3542, [2.18212, 0.03012, -0.29211, -0.01040, -0.04355]),
    "circle_r15_horizontal": (0.0, 0.6222, -0.1689,
                              [1.33849, 0.06101, -0.16959, 0.09932, -0.00474]),
}


@pytest.mark.parametrize("name", sorted(SHIPPED_OPTIMA))
def test_shipped_optima_keep_their_clearance(name):
    task = load_task(name)
    alpha, x_c, z_c, a = SHIPPED_OPTIMA[name]
    plan = evaluate_plan(task, Placement(alpha=np.radians(alpha), x_c=x_c, z_c=z_c),
                         np.array(a))
    check = plan.checks["collision"]
    assert check.max_violation == 0.0
    assert check.worst_margin > 0.05        # every watched pair 60 mm or more apart
    assert " vs " in check.detail or "every pair" in check.detail


def test_a_plan_through_the_base_is_rejected_naming_the_pair(task):
    done = run_in_process("evaluate.py", "--task", "circle_r15", "--alpha-deg", "0", "--x-c", "0",
                          "--z-c", "0", "--coefficients", "1.3,0,0,0,0")
    assert done.returncode == 1
    verdict = done.stdout.strip().splitlines()[-1]
    assert verdict.startswith("verdict: INFEASIBLE") and "collision: " in verdict
    assert any(pair.label in verdict for pair in PAIRS) and " mm" in verdict


def test_optimize_with_the_placement_fixed_through_the_base_names_the_pair(tmp_path):
    import yaml

    from irb_drake.formats.task_file import TASKS_DIR
    raw = yaml.safe_load((TASKS_DIR / "circle_r15.yaml").read_text())
    for field in ("alpha_deg", "x_c_m", "z_c_m"):
        raw.setdefault("placement", {})[field] = {"free": False, "value": 0.0}
    task_file = tmp_path / "through_base.yaml"
    task_file.write_text(yaml.safe_dump(raw))
    done = run_in_process("optimize.py", "--task", task_file, "--out", tmp_path / "out")
    assert done.returncode == 1
    (line,) = done.stderr.strip().splitlines()
    assert line.startswith("error: ") and "collision: " in line and " mm" in line
    assert any(pair.label in line for pair in PAIRS)
    assert not (tmp_path / "out").exists()
