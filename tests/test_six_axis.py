"""The six-axis cell's kinematics (docs/method.md §6): FK of all six joints
against ROS-Industrial's abb_irb1600 description, the tool file, the
orientation rule around whole laps, and a joint path that holds the arm's
configuration."""

import dataclasses
import math
import re

import numpy as np
import pytest

from irb_drake.formats.task_file import load_task
from irb_drake.formats.tool_file import load_tool
from irb_drake.output.rapid import confdata
from irb_drake.planning.problem.orientation import ToolOrientation, tcp_poses
from irb_drake.planning.problem.placement import Placement
from irb_drake.robot import kinematics as kin
from irb_drake.robot.typed_yaml import ConfigError

# ROS-Industrial's abb_irb1600_support/urdf/irb1600_6_12_macro.xacro
# (github.com/ros-industrial/abb): each joint's origin in its parent link
# [m] and its axis; tool0 is link_6 turned by rpy (0, pi/2, 0). An
# independent description: URDF joint frames, not a DH table.
ROS_I_JOINTS = [((0.0, 0.0, 0.0), (0, 0, 1)), ((0.15, 0.0, 0.4865), (0, 1, 0)),
                ((0.0, 0.0, 0.475), (0, 1, 0)), ((0.300, 0.0, 0.0), (1, 0, 0)),
                ((0.300, 0.0, 0.0), (0, 1, 0)), ((0.065, 0.0, 0.0), (1, 0, 0))]

# A placement at which every shipped shape's lap keeps the 150 mm glue gun
# normal to the plane with the wrist well away from q5 = 0 (found by hand).
PLACEMENT = Placement(alpha=math.radians(-20), beta=0.5, gamma=0.2, x_c=0.7, y_c=0.1, z_c=0.3)
MARGIN = math.radians(5)


def _axis_angle(axis, angle) -> np.ndarray:
    """Rodrigues' rotation about a unit axis."""
    k = np.asarray(axis, float)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def _ros_i_chain(q):
    """Each joint's (point, axis) in the base frame and tool0's pose (4x4)."""
    R, p, axes = np.eye(3), np.zeros(3), []
    for (origin, axis), qi in zip(ROS_I_JOINTS, q):
        p = p + R @ np.array(origin)
        axes.append((p.copy(), R @ np.array(axis, float)))
        R = R @ _axis_angle(axis, qi)
    X = np.eye(4)
    X[:3, :3], X[:3, 3] = R @ _axis_angle((0, 1, 0), math.pi / 2), p
    return axes, X


def test_fk_of_all_six_joints_matches_ros_industrial(model):
    """At random joints in range: every joint's axis is the same line as the
    DH table's (z of frame i-1, same direction: the same sign convention),
    and the flange is ROS-I's tool0, to 1e-12."""
    rng = np.random.default_rng(7)
    for q in rng.uniform(model.q_lower, model.q_upper, size=(20, 6)):
        axes, tool0 = _ros_i_chain(q)
        frames = kin.dh_frames(model, q)
        for i, (point, axis) in enumerate(axes):
            z, origin = frames[i][:3, 2], frames[i][:3, 3]
            assert z == pytest.approx(axis, abs=1e-12), i
            offset = point - origin
            assert np.linalg.norm(offset - (offset @ z) * z) == pytest.approx(0.0, abs=1e-12), i
        assert frames[6] == pytest.approx(tool0, abs=1e-12)


def test_the_shipped_tool_and_a_turned_one(tmp_path):
    """The shipped gun: its TCP 150 mm out along the flange axis (in metres). A file with
    its TCP turned by roll 90 deg puts the TCP's y axis on the flange's z (by
    hand: R_x(90) y = z); millimetres and a missing or unphysical field are
    one line naming the field."""
    gun = load_tool()
    assert gun.X_flange_tcp.translation() == pytest.approx([0.0, 0.0, 0.150], abs=1e-15)
    assert gun.com == pytest.approx([0.0, 0.0, 0.060])
    text = ("name: bent\ntcp_mm: [10, 20, 30]\nrpy_deg: [90, 0, 0]\nmass_kg: 2.0\n"
            "com_mm: [0, 0, 50]\n")
    (tmp_path / "bent.yaml").write_text(text)
    bent = load_tool(tmp_path / "bent.yaml")
    R = bent.X_flange_tcp.rotation().matrix()
    assert R[:, 1] == pytest.approx([0.0, 0.0, 1.0], abs=1e-15)
    assert bent.X_flange_tcp.translation() == pytest.approx([0.010, 0.020, 0.030])
    for wrong, field in ((text.replace("mass_kg: 2.0", "mass_kg: 0"), "mass_kg: must be > 0"),
                         (text.replace("[10, 20, 30]", "[0, 0, 1500]"), "tcp_mm: is 1500 mm"),
                         (text.replace("com_mm: [0, 0, 50]\n", ""), "com_mm")):
        (tmp_path / "wrong.yaml").write_text(wrong)
        with pytest.raises(ConfigError, match=field):
            load_tool(tmp_path / "wrong.yaml")


@pytest.mark.parametrize("name", ["circle_r15", "rectangle_glue", "figure_eight"])
@pytest.mark.parametrize("lead_deg", [0.0, 15.0, -10.0])
def test_the_tool_stays_normal_at_its_lead_and_the_configuration_holds(name, lead_deg):
    """Around a whole lap, by the plant-free FK of the six joints the path IK
    returns, with the tool: the TCP is on the path, its axis on the plane's
    inward normal tilted by the lead toward the travel (to 1e-9), its x axis
    fixed in the work object where there is no lead; the ABB configuration
    (confdata's cfx), q5's side and its margin hold, and no joint jumps,
    the step back to the first point included."""
    task = load_task(name)
    theta = np.linspace(0.0, 2 * np.pi, 240, endpoint=False)
    lead = math.radians(lead_deg)
    orientation = ToolOrientation(lead=lead)
    spun = dataclasses.replace(PLACEMENT, spin=0.3)
    tool = load_tool()
    q = kin.arm_path_ik(task.robot, tool.flange_pose(tcp_poses(task.path, spun, theta,
                                                               orientation)),
                        q5_margin=MARGIN)
    jet = task.path.tcp(theta, PLACEMENT)
    R = PLACEMENT.rotation()
    normal = R[:, 2]
    tangent = jet.dp / np.linalg.norm(jet.dp, axis=1, keepdims=True)
    X_flange_tcp = tool.X_flange_tcp.GetAsMatrix4()
    for k in range(len(theta)):
        X = kin.dh_frames(task.robot, q[k])[6] @ X_flange_tcp
        axis = X[:3, 2]
        assert X[:3, 3] == pytest.approx(jet.p[k], abs=1e-9)
        assert axis @ -normal == pytest.approx(math.cos(lead), abs=1e-9)
        assert axis @ tangent[k] == pytest.approx(math.sin(lead), abs=1e-9)
        assert axis @ np.cross(normal, tangent[k]) == pytest.approx(0.0, abs=1e-9)
        if lead == 0.0:
            spin = R @ np.array([math.cos(0.3), math.sin(0.3), 0.0])
            assert X[:3, 0] == pytest.approx(spin, abs=1e-9)
    assert len({confdata(task.robot, qk)[3] for qk in q}) == 1
    assert np.all(q[:, 4] >= MARGIN)
    steps = np.abs(np.diff(np.vstack([q, q[:1]]), axis=0))
    assert steps.max() < math.radians(10)


def test_a_wrist_near_its_singularity_or_winding_up_is_refused(task):
    """Tilted 30 deg toward the robot, the tool's axis lines up with the
    forearm: q5 passes within 5 deg of 0, named with the point; with a lead,
    the lean's direction turns once around the normal a lap and axis 4
    follows it a whole turn: refused, as repeated laps would wind it up."""
    theta = np.linspace(0.0, 2 * np.pi, 200, endpoint=False)
    facing = Placement(alpha=math.radians(30), x_c=0.75, z_c=0.35)
    tool = load_tool()
    straight = tool.flange_pose(tcp_poses(task.path, facing, theta, ToolOrientation()))
    with pytest.raises(kin.WristError, match=r"point \d+ of 200: q5 = .* within the margin"):
        kin.arm_path_ik(task.robot, straight, q5_margin=MARGIN)
    leaning = tool.flange_pose(tcp_poses(task.path, facing, theta,
                                         ToolOrientation(lead=math.radians(15))))
    with pytest.raises(kin.WristError, match="axis 4 turns .* wind it up"):
        kin.arm_path_ik(task.robot, leaning, q5_margin=MARGIN)
    with pytest.raises(ValueError, match="lead"):
        ToolOrientation(lead=math.radians(90))


def test_the_tool_replaces_the_payload_in_the_six_joint_plant(model):
    """The arm6 plant with the glue gun: its TCP frame is the DH flange times
    the tool's tframe; against the same plant without a payload, gravity's
    generalized force changes by exactly the gun's point mass at its centre
    of mass, sum over joints of (z_j x (p - o_j)) . m g by the DH frames --
    not by a 3 kg payload the call also names, which the tool replaces."""
    from irb_drake.robot.plant import make_robot
    gun = load_tool()
    with_tool = make_robot(model, "arm6", payload_kg=3.0, tool=gun)
    bare = make_robot(model, "arm6", payload_kg=0.0)
    contexts = [r.plant.CreateDefaultContext() for r in (with_tool, bare)]
    gravity = np.array([0.0, 0.0, -model.gravity])
    rng = np.random.default_rng(3)
    for q in rng.uniform(model.q_lower, model.q_upper, size=(10, 6)):
        for robot, context in zip((with_tool, bare), contexts):
            robot.plant.SetPositions(context, q)
        X = with_tool.tcp.CalcPoseInWorld(contexts[0]).GetAsMatrix4()
        frames = kin.dh_frames(model, q)
        assert X == pytest.approx(frames[6] @ gun.X_flange_tcp.GetAsMatrix4(), abs=1e-12)
        p = frames[6][:3, :3] @ gun.com + frames[6][:3, 3]
        expected = [np.cross(frames[j][:3, 2], p - frames[j][:3, 3]) @ (gun.mass * gravity)
                    for j in range(6)]
        change = (with_tool.plant.CalcGravityGeneralizedForces(contexts[0])
                  - bare.plant.CalcGravityGeneralizedForces(contexts[1]))
        assert change == pytest.approx(expected, abs=1e-9)


def test_the_six_joint_lap_with_the_wrist_locked_is_the_planning_model_s(task):
    """With the wrist locked at 0, its placeholder links massless and nothing
    on the flange, the six-joint plant along the splined IK of the path
    spends what the planning model's closed-form joint path and grid plant
    spend (report grid, exact friction), at constant speed and at a profile
    that varies: two independent computations of (4.20)."""
    import dataclasses

    from pydrake.math import RigidTransform

    from irb_drake.planning.optimiser.evaluation import evaluate_plan
    from irb_drake.planning.problem.profiles import periodic_grid
    from irb_drake.robot.dynamics import Dynamics
    from irb_drake.robot.plant import make_robot
    from irb_drake.robot.tool import Tool

    from conftest import REFERENCE_LAP_TIME, REFERENCE_PLACEMENT
    from six_axis_reference import IK_POINTS, joint_path_spline, six_axis_lap
    model = task.robot
    light = dataclasses.replace(model, wrist_links=tuple(
        dataclasses.replace(w, mass=0.0, inertia=np.zeros((3, 3))) for w in model.wrist_links))
    nothing = Tool("flange", RigidTransform(), 0.0, np.zeros(3))
    dynamics = Dynamics(make_robot(light, "arm6", tool=nothing))
    placement = Placement(**REFERENCE_PLACEMENT)
    p = task.path.tcp(periodic_grid(IK_POINTS), placement).p
    spline = joint_path_spline(np.hstack([kin.tcp_ik(model, p), np.zeros((IK_POINTS, 3))]))
    for a in (task.profile.constant(REFERENCE_LAP_TIME),
              np.array([4 * np.pi / REFERENCE_LAP_TIME, 0.05, -0.03, 0.02, 0.0])):
        lap = six_axis_lap(task, dynamics, spline, a)
        reference = evaluate_plan(task, placement, a)
        assert lap.energy == pytest.approx(reference.energy, rel=1e-9)
        assert lap.energy_per_joint[:3] == pytest.approx(reference.energy_per_joint, rel=1e-9)
        assert np.all(lap.energy_per_joint[3:] == 0.0)


def test_the_rigid_arm_with_its_tool_does_no_net_work_over_a_lap(task6):
    """Friction off, the six joints' mechanical work over a closed lap is 0
    (kinetic and potential energy come back): it holds only if q_dot and
    q_ddot are the same motion (q_ddot's phi' h' h term included), here with
    the glue gun pushed at a 15 deg lead around a profile that varies."""
    import dataclasses

    from six_axis_reference import six_axis_dynamics, six_axis_joint_path, six_axis_lap
    pushed = dataclasses.replace(task6, arm=dataclasses.replace(task6.arm, tool=dataclasses.replace(
        task6.arm.tool, orientation=ToolOrientation(lead=math.radians(15)))))
    spline = six_axis_joint_path(pushed, PLACEMENT)
    a = np.array([4 * np.pi / 9.5, 0.1, -0.05, 0.03, 0.02])
    lap = six_axis_lap(pushed, six_axis_dynamics(pushed), spline, a, with_friction=False)
    # h = a0 / 2 + sum_k a_k cos(k theta): the five-cosine profile (docs/method.md §3.2).
    dt = (2 * np.pi / len(lap.theta)) / np.array([
        a[0] / 2 + sum(a[k] * np.cos(k * t) for k in range(1, len(a))) for t in lap.theta])
    work = np.sum(lap.tau * lap.q_dot, axis=1) @ dt
    assert abs(work) <= 1e-8 * (np.abs(lap.tau * lap.q_dot).sum(axis=1) @ dt)
    assert lap.energy_per_joint[3:].sum() > 0      # the wrist moves, and costs


def _lap(task, placement=PLACEMENT, points=120):
    theta = np.linspace(0.0, 2 * np.pi, points, endpoint=False)
    X_tcp = tcp_poses(task.path, placement, theta, ToolOrientation())
    return X_tcp, kin.arm_path_ik(task.robot, load_tool().flange_pose(X_tcp), q5_margin=MARGIN)


@pytest.mark.parametrize("name", ["circle_r15", "rectangle_glue", "figure_eight"])
def test_the_workpiece_plate_lies_under_the_path_on_the_side_away_from_the_tool(name):
    """Every path point is on the plate's top face, at least the margin in
    from its edges, and the plate lies behind the plane (-n), the tool in
    front of it."""
    from irb_drake.planning.problem.cell import workpiece_plate
    task = load_task(name, model="arm6")
    plate = workpiece_plate(task, PLACEMENT)
    X_tcp, _ = _lap(task)
    inverse = plate.X_world.inverse()
    local = np.array([inverse.multiply(p) for p in X_tcp[:, :3, 3]])
    half = plate.size / 2
    assert local[:, 2] == pytest.approx(np.full(len(local), half[2]), abs=1e-12)
    assert np.all(np.abs(local[:, :2]) <= half[:2] - task.arm.cell.workpiece_margin + 1e-12)
    normal = PLACEMENT.rotation()[:, 2]
    assert (plate.X_world.translation() - PLACEMENT.centre()) @ normal == pytest.approx(
        -task.arm.cell.workpiece_thickness / 2)
    assert np.all(X_tcp[:, :3, 2] @ normal < 0)   # the tool points into the plate


def test_a_link_through_the_plate_is_refused_naming_the_pair_and_a_fixture_is_kept(task6):
    """A plate grown by a metre reaches under the robot: link 1 passes
    through it, named with how deep. A box on the tool's axis 50 mm beyond
    its tip, squared to it, is 50 mm from the tool (by hand: the tip's disk
    to the box's near face) and kept; the same box at the tip is refused."""
    import dataclasses

    from pydrake.math import RigidTransform, RotationMatrix

    from irb_drake.planning.problem.cell import CellCollisionError, check_cell
    from irb_drake.robot.cell_collision import CellCollision, Obstacle
    task = task6
    X_tcp, q = _lap(task)
    tool = load_tool()
    assert check_cell(task, PLACEMENT, q).clearance >= task.clearance
    grown = dataclasses.replace(task, arm=dataclasses.replace(
        task.arm, cell=dataclasses.replace(task.arm.cell, workpiece_margin=1.0)))
    with pytest.raises(CellCollisionError, match=r"collision: link_1 vs workpiece, -\d+ mm"):
        check_cell(grown, PLACEMENT, q)
    side = 0.04
    R = RotationMatrix(X_tcp[0, :3, :3])

    def box_at(depth):
        return Obstacle("fixture", np.full(3, side), RigidTransform(
            R, X_tcp[0, :3, 3] + (depth + side / 2) * X_tcp[0, :3, 2]))
    beyond = CellCollision(task.robot, tool, task.arm.tool_radius, (box_at(0.05),))
    assert beyond.at(q[0])[("tool", "fixture")] == pytest.approx(0.05, abs=1e-9)
    boxed = dataclasses.replace(task, arm=dataclasses.replace(
        task.arm, cell=dataclasses.replace(task.arm.cell, boxes=(box_at(-0.01),))))
    with pytest.raises(CellCollisionError, match="tool vs fixture"):
        check_cell(boxed, PLACEMENT, q)


def test_the_task_s_cell_section_reads_in_si_and_refuses_a_bad_box(tmp_path):
    """A three-line task with a cell section: its box in metres and radians,
    the plate's defaults kept, task_as_loaded giving it back in the file's
    units; a box without size, a second 'workpiece' and a repeated name are
    one line naming the field."""
    from irb_drake.formats.result_file import task_record
    from irb_drake.planning.problem.task import TaskError
    head = ("name: celled\nmodel: arm6\npath: {kind: circle, radius_mm: 150.0}\n"
            "lap_time_s: {min_s: 9.0, max_s: 10.0}\n")
    table = "{name: table, size_mm: [800, 600, 40], centre_mm: [700, 0, -20], rpy_deg: [0, 0, 90]}"
    (tmp_path / "celled.yaml").write_text(head + f"cell: {{boxes: [{table}]}}\n")
    task = load_task(str(tmp_path / "celled.yaml"))
    (box,) = task.arm.cell.boxes
    assert box.size == pytest.approx([0.8, 0.6, 0.04])
    assert box.X_world.translation() == pytest.approx([0.7, 0.0, -0.02])
    assert box.X_world.rotation().matrix()[:, 0] == pytest.approx([0.0, 1.0, 0.0], abs=1e-15)
    assert task.arm.cell.workpiece_thickness == pytest.approx(0.010)
    record = task_record(task)["cell"]
    assert record["boxes"][0]["rpy_deg"] == pytest.approx([0.0, 0.0, 90.0])
    assert record["boxes"][0]["centre_mm"] == pytest.approx([700.0, 0.0, -20.0])
    for boxes, field in (("[{name: t, size_mm: [0, 1, 1], centre_mm: [0, 0, 0]}]",
                          r"cell\.boxes\[0\]\.size_mm\[0\]: must be > 0"),
                         ("[{name: workpiece, size_mm: [1, 1, 1], centre_mm: [0, 0, 0]}]",
                          r"cell\.boxes\[0\]\.name"),
                         (f"[{table}, {table}]", r"cell\.boxes\[1\]\.name")):
        (tmp_path / "bad.yaml").write_text(head + f"cell: {{boxes: {boxes}}}\n")
        with pytest.raises(TaskError, match=field):
            load_task(str(tmp_path / "bad.yaml"))


def test_the_task_s_tool_section_names_a_tool_file_beside_it_or_shipped(tmp_path):
    """By default the shipped glue gun, held normal with a 5 deg q5 margin; a
    tool file beside the task is found by its name, and its lead read in
    radians; a missing file or a lead off the workpiece is one line naming
    the field."""
    from irb_drake.planning.problem.task import TaskError
    head = ("name: tooled\nmodel: arm6\npath: {kind: circle, radius_mm: 150.0}\n"
            "lap_time_s: {min_s: 9.0, max_s: 10.0}\n")
    (tmp_path / "plain.yaml").write_text(head)
    plain = load_task(str(tmp_path / "plain.yaml"))
    assert plain.arm.tool.q5_margin == pytest.approx(math.radians(5))   # degrees read as radians
    (tmp_path / "spindle.yaml").write_text(
        "name: spindle\ntcp_mm: [0, 0, 220]\nrpy_deg: [0, 0, 0]\nmass_kg: 3.2\n"
        "com_mm: [0, 0, 90]\n")
    (tmp_path / "own.yaml").write_text(head + "tool: {file: spindle.yaml, lead_deg: -12}\n")
    own = load_task(str(tmp_path / "own.yaml"))
    assert own.arm.tool.tool.mass == 3.2 and own.arm.tool.orientation.lead == pytest.approx(
        math.radians(-12))
    assert own.arm.tool.tool.X_flange_tcp.translation()[2] == pytest.approx(0.220)
    for section, field in (("{file: absent.yaml}", r"tool\.file: .*absent\.yaml: file not found"),
                           ("{lead_deg: 75}", r"tool\.lead_deg: must be in \[-60.0, 60.0\]")):
        (tmp_path / "bad.yaml").write_text(head + f"tool: {section}\n")
        with pytest.raises(TaskError, match=field):
            load_task(str(tmp_path / "bad.yaml"))


def test_the_batched_six_joint_ik_inverts_the_fk_on_both_wrist_branches(model):
    """arm_ik_many over 300 poses in front of the robot, both wrist branches,
    one of them at the q5 = 0 singularity: the FK of every row puts the
    flange back at its pose to 1e-9, q5 on the branch's side; arm_ik (the
    same rows, one pose at a time) flags the singular one."""
    rng = np.random.default_rng(5)
    low = np.radians([-150, -30, -80, -180, 5, -180])
    high = np.radians([150, 60, 30, 180, 110, 180])
    joints = rng.uniform(low, high, size=(300, 6))
    joints[0, 4] = 0.0
    poses = np.array([kin.dh_frames(model, q)[6] for q in joints])
    for flip in (False, True):
        many = kin.arm_ik_many(model, poses, wrist_flip=flip)
        for q, X in zip(many, poses):
            assert kin.dh_frames(model, q)[6] == pytest.approx(X, abs=1e-9)
        assert np.all(many[1:, 4] < 0) if flip else np.all(many[1:, 4] > 0)
        assert [kin.arm_ik(model, X, wrist_flip=flip).singular for X in poses[:3]] == [
            True, False, False]


def test_the_planner_s_six_axis_screening_ranks_as_an_independent_lap(task6):
    """Twenty placements of circle_r15's start box screened by the planner
    with model arm6 (its own batched six-joint path on the search grid): a
    kept one's energy is the independent 2048-point lap's to 1 % (the
    screening ranks as the dense lap does), its six joints within their
    datasheet speeds; a refused one has no energy or breaks a limit."""
    from irb_drake.planning.optimiser.evaluation import GridPlants
    from irb_drake.planning.optimiser.program import FEASIBILITY_TOLERANCE, GridProgram
    from irb_drake.planning.optimiser.search import screen
    from irb_drake.planning.problem.task import with_overrides

    from six_axis_reference import six_axis_dynamics, six_axis_joint_path, six_axis_lap
    few = with_overrides(task6, screen_samples=20)
    plants = GridPlants.for_task(few)
    screened = screen(few, plants, GridProgram(few, plants.search, few.solver.grid_points))
    kept = np.flatnonzero(screened.violation <= FEASIBILITY_TOLERANCE)
    assert 0 < len(kept) < len(screened.violation)
    a = few.profile.constant(screened.lap_time)
    dynamics = six_axis_dynamics(few)
    for i in kept[:3]:
        placement = few.placement.with_free(screened.placements[i])
        lap = six_axis_lap(few, dynamics, six_axis_joint_path(few, placement), a)
        assert screened.energy[i] == pytest.approx(lap.energy, rel=0.01)
        assert np.all(np.max(np.abs(lap.q_dot), axis=0) <= few.robot.v_max)

@pytest.mark.parametrize("centre_mm, part", [([0, 0, 90], "base_link"), ([0, 0, -200], "plinth")])
def test_a_box_inside_the_robot_s_base_or_plinth_is_refused_when_the_task_loads(
        tmp_path, centre_mm, part):
    """A fixed box reaching into the robot's base or its plinth, which no
    placement or motion moves out of it, is refused as the task loads, in
    one line naming the box and how deep (a 100 mm cube centred in them:
    50 mm at least); the user guide's table beside the plinth loads."""
    from irb_drake.planning.problem.task import TaskError
    head = ("name: boxed\nmodel: arm6\npath: {kind: circle, radius_mm: 150.0}\n"
            "lap_time_s: {min_s: 9.0, max_s: 10.0}\n")
    table = "{name: table, size_mm: [800, 600, 40], centre_mm: [700, 0, -320]}"
    inside = f"{{name: stand, size_mm: [100, 100, 100], centre_mm: {centre_mm}}}"
    (tmp_path / "ok.yaml").write_text(head + f"cell: {{boxes: [{table}]}}\n")
    assert [b.name for b in load_task(str(tmp_path / "ok.yaml")).arm.cell.boxes] == ["table"]
    (tmp_path / "bad.yaml").write_text(head + f"cell: {{boxes: [{table}, {inside}]}}\n")
    with pytest.raises(TaskError) as refused:
        load_task(str(tmp_path / "bad.yaml"))
    message = str(refused.value)
    assert "\n" not in message
    match = re.search(rf"cell\.boxes\[1\] \(stand\): reaches (\d+) mm into the robot's {part}",
                      message)
    assert match and int(match.group(1)) >= 50, message


def test_a_box_link_1_turns_through_at_every_angle_is_refused_when_the_task_loads(tmp_path):
    """A 60 mm sheet across the robot's column at z 300 mm, clear of the
    base and the plinth: link 1 meets it at every angle of joint 1, so no
    motion of the arm is clear of it; refused as the task loads, in one line
    naming the box (205 mm deep at the least, measured). The cells of
    docs/cells load."""
    from pathlib import Path

    from irb_drake.planning.problem.task import TaskError
    head = ("name: sheet\nmodel: arm6\npath: {kind: circle, radius_mm: 150.0}\n"
            "lap_time_s: {min_s: 9.0, max_s: 10.0}\n")
    sheet = "{name: sheet, size_mm: [3000, 3000, 60], centre_mm: [0, 0, 300]}"
    (tmp_path / "sheet.yaml").write_text(head + f"cell: {{boxes: [{sheet}]}}\n")
    with pytest.raises(TaskError, match=r"cell\.boxes\[0\] \(sheet\): link 1 reaches at "
                                        r"least 205 mm into it at every angle of joint 1"):
        load_task(str(tmp_path / "sheet.yaml"))
    for cell in sorted((Path(__file__).resolve().parent.parent / "docs" / "cells").glob("*.yaml")):
        assert load_task(str(cell)).arm.cell.boxes


def test_the_part_may_rest_on_a_table_but_not_sink_into_it(task6):
    """The workpiece plate against a fixed table: resting on it (its bottom
    face on the table's top, distance 0 to rounding) keeps the collision
    limit; 5 mm into it breaks it, named with how deep (by hand)."""
    import dataclasses

    from pydrake.math import RigidTransform

    from irb_drake.planning.problem.constraints import Collision
    from irb_drake.robot.cell_collision import CellCollision, Obstacle
    plate = np.array([0.3, 0.2, 0.01])
    table = Obstacle("table", np.array([0.8, 0.6, 0.04]), RigidTransform([0.7, 0.0, -0.02]))
    cell = CellCollision(task6.robot, load_tool(), task6.arm.tool_radius, (table,), plate)
    folded = np.radians([0.0, -40.0, 60.0, 0.0, 30.0, 0.0])     # the arm well away
    task = dataclasses.replace(task6, arm=dataclasses.replace(
        task6.arm, cell=dataclasses.replace(task6.arm.cell, boxes=(table,))))
    labels = task.arm.collision_pairs(task.robot)
    k = labels.index("workpiece vs table")
    least = Collision.of(task).clearance[k]
    assert least <= 0 and task.arm.pair_clearances(task)[labels.index("tool vs table")] == \
        task.clearance
    for sink, keeps in ((0.0, True), (0.005, False)):
        at = cell.at(folded, RigidTransform([0.7, 0.0, 0.005 - sink]))
        distance = at[("workpiece", "table")]
        assert distance == pytest.approx(-sink, abs=1e-9)
        assert bool(distance >= least) is keeps
