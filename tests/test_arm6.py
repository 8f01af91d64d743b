"""The six-axis plan, model arm6 (docs/method.md §6.7): the joint path's
derivatives against Drake's own kinematics, the program's derivatives
against finite differences, the cell's clearances and their derivatives,
and a whole plan against an independent evaluation of its lap."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable

from irb_drake.formats.task_file import load_task
from irb_drake.planning.optimiser.evaluation import evaluate_plan
from irb_drake.planning.problem.arm import CellArm, PlanningArm
from irb_drake.planning.problem.arm_path import SixJointPath
from irb_drake.planning.problem.orientation import ToolOrientation
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.profiles import periodic_grid
from irb_drake.robot import dual
from irb_drake.robot import kinematics as kin
from irb_drake.robot.plant import make_robot

# tests/test_six_axis.py's: every shipped shape's lap keeps the glue gun
# normal with the wrist well away from q5 = 0.
PLACEMENT = Placement(alpha=math.radians(-20), beta=0.5, gamma=0.2, x_c=0.7, y_c=0.1, z_c=0.3)


def _arm6(name: str, lead_deg: float = 0.0):
    task = load_task(name, model=CellArm.name)
    tool = dataclasses.replace(task.arm.tool,
                               orientation=ToolOrientation(lead=math.radians(lead_deg)))
    return dataclasses.replace(task, arm=dataclasses.replace(task.arm, tool=tool))


def _without_tool_body(task):
    """``task`` with the whole tool a tip: no tool body against the plate,
    whose cylinder-box distance is Drake's iterative one (its slope to
    1e-4: test_the_tool_body_keeps_its_height_over_the_plate)."""
    tool = dataclasses.replace(task.arm.tool, tip=1.0)
    return dataclasses.replace(task, arm=dataclasses.replace(task.arm, tool=tool))


@pytest.mark.parametrize("lead_deg", [0.0, 15.0, -30.0])
def test_the_tool_body_keeps_its_height_over_the_plate(lead_deg):
    """Held at a lead, the tool's body (the tool less its tip) is over the
    plate's top face by tip cos(lead) - r |sin(lead)| (by hand: its rim's
    lowest point), at every point of the lap, to 10 um (Drake's
    cylinder-box query is iterative, so is its noise); at 15 deg its slopes
    follow the joints to 5e-4 m a unit (held normal, the end face is
    parallel to the plate: a kink)."""
    task = _arm6("circle_r15", lead_deg=lead_deg)
    tip, radius = task.arm.tool.tip, task.arm.tool_radius
    cell = task.arm.collision(task)
    k = cell.pairs.index(("tool body", "workpiece"))
    q = np.asarray(SixJointPath(task, periodic_grid(8)).at(PLACEMENT).q)
    lead = math.radians(lead_deg)
    expected = tip * math.cos(lead) - radius * abs(math.sin(lead))
    values = cell.clearances(dual.Dual(q, np.broadcast_to(np.eye(6), (len(q), 6, 6))), PLACEMENT)
    assert values.value[:, k] == pytest.approx(np.full(len(q), expected), abs=1e-5)
    step = 1e-5
    for i in range(6 if lead_deg == 15.0 else 0):
        e = np.zeros(6)
        e[i] = step
        slope = (cell.clearances(q + e, PLACEMENT) - cell.clearances(q - e, PLACEMENT))[:, k] / (
            2 * step)
        assert values.grad[:, k, i] == pytest.approx(slope, abs=5e-4)


def test_the_dual_six_joint_ik_has_the_derivatives_of_finite_differences(model):
    """arm_ik_rows on Dual flange frames -- the FK of joints that move with
    two parameters s, q0 + 0.1 s0 + ramp s1, their derivatives by central
    differences of the float FK -- gives joints whose gradient is that
    motion's, to 1e-7: the batched matrix products and the wrist's
    arctangents are differentiated right."""
    rng = np.random.default_rng(3)
    # IK solutions of random poses (elbow up, q5 > 0): the branch the IK keeps.
    q_random = rng.uniform(model.q_lower * 0.5, model.q_upper * 0.5, size=(8, 6))
    q0 = kin.arm_ik_many(model, np.array([kin.flange_pose(model, row) for row in q_random]))
    q0 = q0[np.abs(q0[:, 4]) > 0.2]

    def frames(s):
        q = q0 + s[0] * 0.1 + s[1] * np.linspace(-0.2, 0.2, 6)
        X = np.array([kin.flange_pose(model, row) for row in q])
        return X[:, :3, :3], X[:, :3, 3]

    # d frame / ds by central differences of the float FK.
    step = 1e-6
    R0, p0 = frames(np.zeros(2))
    dR = np.stack([(frames(e * step)[0] - frames(-e * step)[0]) / (2 * step)
                   for e in np.eye(2)], axis=-1)
    dp = np.stack([(frames(e * step)[1] - frames(-e * step)[1]) / (2 * step)
                   for e in np.eye(2)], axis=-1)
    q, _ = kin.arm_ik_rows(model, dual.Dual(R0, dR), dual.Dual(p0, dp))
    assert q.value == pytest.approx(q0, abs=1e-9)
    # The joints moved with s as q0 + s0 0.1 + s1 ramp: their exact derivative.
    n = len(q0)
    exact = np.stack([np.full((n, 6), 0.1), np.tile(np.linspace(-0.2, 0.2, 6), (n, 1))], axis=-1)
    assert q.grad == pytest.approx(exact, abs=1e-7)


@pytest.mark.parametrize("lead_deg", [0.0, 15.0])
def test_the_six_joint_path_moves_the_tool_as_drake_s_kinematics_says(model, lead_deg):
    """Along circle_r15 at PLACEMENT, with the six-joint plant and the glue
    gun: q_dot = phi' gives the TCP the path's velocity P' (Drake's
    Jacobian), and q_ddot = phi'' its acceleration P'' (Jacobian plus
    Drake's bias acceleration), to 1e-6 of their size; with no lead the
    tool keeps its orientation (angular velocity and acceleration 0)."""
    task = _arm6("circle_r15", lead_deg)
    theta = periodic_grid(24)
    path = SixJointPath(task, theta).at(PLACEMENT)
    jet = task.path.tcp(theta, PLACEMENT)
    robot = make_robot(model, "arm6", tool=task.arm.tool.tool)
    plant, frame, world = robot.plant, robot.tcp, robot.plant.world_frame()
    context = plant.CreateDefaultContext()
    for k in range(len(theta)):
        plant.SetPositions(context, path.q[k])
        plant.SetVelocities(context, path.dq[k])
        J = plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kV, frame,
                                              np.zeros(3), world, world)
        bias = plant.CalcBiasSpatialAcceleration(context, JacobianWrtVariable.kV, frame,
                                                 np.zeros(3), world, world)
        velocity = J @ path.dq[k]
        acceleration = J @ path.ddq[k] + np.concatenate([bias.rotational(),
                                                         bias.translational()])
        assert velocity[3:] == pytest.approx(jet.dp[k], abs=1e-6 * np.linalg.norm(jet.dp[k]))
        assert acceleration[3:] == pytest.approx(jet.ddp[k],
                                                 abs=1e-6 * np.linalg.norm(jet.ddp[k]))
        if lead_deg == 0.0:
            assert np.abs(velocity[:3]).max() < 1e-7
            assert np.abs(acceleration[:3]).max() < 1e-6


@pytest.mark.parametrize("name, lead_deg", [("rectangle_glue", 0.0), ("rectangle_glue", 15.0),
                                            ("contour_spline", 15.0), ("circle_r15", -10.0)])
def test_phi_triple_prime_is_the_derivative_of_phi_double_prime(name, lead_deg):
    """phi''' of the stencil against the central difference of phi'' at
    theta -+ 1e-4 (two other stencils), to 1e-4 of its size, on arcs and
    lines away from the blends' junctions; with a lead the tool axis follows
    the tangent, and phi''' holds the path's fourth derivative through it."""
    task = _arm6(name, lead_deg)
    theta = periodic_grid(16) + 0.05
    step = 1e-4
    path = SixJointPath(task, theta).at(PLACEMENT)
    ahead = SixJointPath(task, theta + step).at(PLACEMENT)
    behind = SixJointPath(task, theta - step).at(PLACEMENT)
    difference = (ahead.ddq - behind.ddq) / (2 * step)
    scale = np.abs(path.dddq).max()
    assert np.abs(difference - path.dddq).max() < 1e-4 * scale


@pytest.mark.parametrize("name, placement, spin", [
    ("circle_r15", [math.radians(35), 0.74, 0.45], None),        # the tilt free
    ("circle_r15_horizontal", [0.59, 0.085], None),             # the orientation held: floats
    ("circle_r15", [math.radians(35), 0.74, 0.45, 0.4], -10.0)])  # the tool's spin free, a lead
def test_the_six_axis_program_s_derivatives_are_finite_differences(name, placement, spin):
    """The arm6 GridProgram near the task's optimum (a non-constant
    profile; the tilt free, or only the centre, or the tool's spin too,
    under a -10 deg lead, a drag): the cost gradient and
    every constraint row's Jacobian against central differences of the
    program's own float evaluation (step 1e-4, truncation ~1e-8), to 1e-4
    of each row's scale, wherever the row is smooth there (all but a
    clearance's kink or two)."""
    from irb_drake.planning.optimiser.evaluation import task_dynamics
    from irb_drake.planning.optimiser.program import GridProgram
    task = _without_tool_body(_arm6(name, lead_deg=spin or 0.0))
    if spin is not None:
        free = tuple(dataclasses.replace(v, free=True) if v.name == "spin" else v
                     for v in task.placement)
        task = dataclasses.replace(task, placement=dataclasses.replace(task.placement,
                                                                      variables=free))
    program = GridProgram(task, task_dynamics(task, 24), 24)
    z = np.concatenate([[1.25, 0.05, -0.03, 0.02, 0.01], placement])
    evaluation = program.evaluate(z)
    assert np.isfinite(evaluation.cost)
    step = 1e-4
    gradient, jacobian = np.zeros(program.nz), np.zeros_like(evaluation.jacobian)
    ahead, behind = np.zeros_like(jacobian), np.zeros_like(jacobian)
    values = evaluation.values
    for i in range(program.nz):
        e = np.zeros(program.nz)
        e[i] = step
        forward, backward = program.evaluate(z + e), program.evaluate(z - e)
        gradient[i] = (forward.cost - backward.cost) / (2 * step)
        jacobian[:, i] = (forward.values - backward.values) / (2 * step)
        ahead[:, i] = (forward.values - values) / step
        behind[:, i] = (values - backward.values) / step
    evaluation = program.evaluate(z)
    assert evaluation.cost_gradient == pytest.approx(gradient, rel=1e-4, abs=1e-4)
    scale = np.broadcast_to(np.maximum(np.abs(jacobian).max(axis=1, keepdims=True), 1e-3),
                            jacobian.shape)
    error = np.abs(evaluation.jacobian - jacobian)
    # A clearance between boxes has kinks where its closest features change
    # (tests below): where the slopes ahead and behind differ by more than
    # 1e-3 of the row's scale (a kink, or a steeply curved row), the
    # derivative lies between them; everywhere else it is the central one.
    kinked = np.abs(ahead - behind) > 1e-3 * scale
    assert kinked.mean() < 0.02
    assert np.all(error[~kinked] <= 1e-4 * scale[~kinked])
    low, high = np.minimum(ahead, behind), np.maximum(ahead, behind)
    g = evaluation.jacobian
    assert np.all((g >= low - 1e-4 * scale) & (g <= high + 1e-4 * scale))


def test_the_cell_s_clearances_have_the_derivatives_of_finite_differences(model):
    """The six-joint arm near the workpiece plate (grown under the robot,
    link 1 through it) and a fixture box: every pair's clearance moves with
    the joints and with the placement (the plate moves with it, the box
    does not) as differences of the float clearances say, to 1e-6 m a
    unit, wherever the clearance is smooth (its slopes ahead and behind
    agree to 1e-6): a box-to-box distance has kinks where its closest
    features change (held normal to the plate, the wrist's box edges lie
    parallel to it: the tool leans 15 deg here), and most of them are
    smooth."""
    from pydrake.math import RigidTransform

    from irb_drake.planning.problem.cell import TaskCell
    from irb_drake.robot.cell_collision import Obstacle
    task = _without_tool_body(_arm6("circle_r15", lead_deg=15.0))
    box = Obstacle("fixture", np.array([0.2, 0.2, 0.2]), RigidTransform([0.5, -0.45, 0.5]))
    task = dataclasses.replace(task, arm=dataclasses.replace(task.arm, cell=dataclasses.replace(
        task.arm.cell, workpiece_margin=0.25, boxes=(box,))))
    cell = TaskCell(task)
    q = np.asarray(SixJointPath(task, periodic_grid(6)).at(PLACEMENT).q)
    names = ("alpha", "x_c", "z_c")

    def at(q_rows, values):
        return cell.clearances(q_rows, dataclasses.replace(PLACEMENT, **dict(zip(names, values))))

    p0 = np.array([getattr(PLACEMENT, n) for n in names])
    k = 6 + len(names)
    seeded = dual.Dual.seed(np.concatenate([np.zeros(6), p0]))
    values = at(dual.Dual(q, np.broadcast_to(np.eye(k)[:6], (len(q), 6, k))),
                [seeded[6 + i] for i in range(len(names))])
    near = values.value < 0.15
    pairs = {cell.pairs[j][1] for j in np.flatnonzero(near.any(axis=0))}
    assert pairs == {"workpiece", "fixture"}     # both obstacles within the query distance
    assert values.value.min() < 0                 # and a penetration among them
    step = 1e-6
    base = at(q, p0)
    checked = 0
    for i in range(k):
        e = np.zeros(k)
        e[i] = step
        ahead = (at(q + e[:6], p0 + e[6:]) - base) / step
        behind = (base - at(q - e[:6], p0 - e[6:])) / step
        smooth = near & (np.abs(ahead - behind) < 1e-6)
        assert values.grad[..., i][smooth] == pytest.approx(ahead[smooth], abs=1e-6)
        checked += smooth.sum()
    assert checked >= 0.9 * k * near.sum()


ARM6_TASK = "name: circle_r15_arm6\npath: {kind: circle, radius_mm: 150.0}\n" \
    "lap_time_s: {min_s: 9.0, max_s: 10.0}\nmodel: arm6\n" \
    "solver: {starts: 1, grid_points: 30, refine_grid_points: 60}\n"


@pytest.fixture(scope="module")
def arm6_folder(tmp_path_factory):
    """circle_r15 in a task file of model arm6 (the shipped reference's
    own solver settings), planned by optimize.py into a result folder."""
    from conftest import run_in_process
    folder = tmp_path_factory.mktemp("arm6")
    (folder / "circle_r15_arm6.yaml").write_text(ARM6_TASK)
    done = run_in_process("optimize.py", "--task", folder / "circle_r15_arm6.yaml",
                          "--out", folder / "out")
    assert done.returncode == 0, done.stderr
    return folder


@pytest.mark.slow
def test_an_arm6_plan_of_circle_r15_is_what_an_independent_lap_says(model, arm6_folder):
    """circle_r15 planned with model arm6: feasible on the dense grid; its
    true energy is that of the lap six_axis_reference.py evaluates on its own (2048
    IK points a lap through Drake's periodic spline, the single-arm plant)
    to 0.1 %; it spends no more than the best constant-speed lap at its
    placement; and by the DH product of its dense-grid joints the tool
    points along the plane's inward normal to 1e-6 rad, q5 beyond its
    margin."""
    from irb_drake.formats.result_file import read_plan
    from irb_drake.planning.optimiser.evaluation import evaluate_plan
    from irb_drake.planning.optimiser.program import FEASIBILITY_TOLERANCE

    from six_axis_reference import six_axis_dynamics, six_axis_joint_path, six_axis_lap
    task = load_task(str(arm6_folder / "circle_r15_arm6.yaml"))
    record = read_plan(arm6_folder / "out", task)
    result = evaluate_plan(task, record.placement, record.coefficients)
    assert result.feasible
    assert result.energy == pytest.approx(record.energy, rel=1e-12)
    # The optimum holds q5 at its margin, to the feasibility tolerance.
    loose = dataclasses.replace(task, arm=dataclasses.replace(task.arm, tool=dataclasses.replace(
        task.arm.tool, q5_margin=task.arm.tool.q5_margin - FEASIBILITY_TOLERANCE)))
    lap = six_axis_lap(task, six_axis_dynamics(task), six_axis_joint_path(loose, result.placement),
                       result.coefficients)
    assert result.energy == pytest.approx(lap.energy, rel=1e-3)
    constant = evaluate_plan(task, record.placement, task.profile.constant(result.lap_time))
    assert result.energy <= constant.energy + 1e-9
    normal = np.asarray(result.placement.rotation())[:, 2]
    R_tool = task.arm.tool.tool.X_flange_tcp.rotation().matrix()
    for q in result.trajectory.q[::25]:
        axis = (kin.flange_pose(model, q)[:3, :3] @ R_tool)[:, 2]
        assert math.acos(min(1.0, -axis @ normal)) < 1e-6
    assert result.trajectory.q[:, 4].min() >= task.arm.tool.q5_margin - FEASIBILITY_TOLERANCE


def test_an_arm6_plan_exports_its_tool_and_six_axes_and_a_plan_of_the_other_model_is_refused(
        model, arm6_folder, tmp_path):
    """export_rapid on the arm6 plan: the joint table's six axes (degrees
    converted back) put the TCP on the circle by the DH product with the
    tool (1e-6 m), the wrist moving; the module, parsed by the tests' RAPID
    grammar, declares the tool file's tooldata (TCP 150 mm out, 1.5 kg,
    centre of mass 60 mm out), every move names it, and every target --
    its work object's frame times its own quaternion -- points the tool
    into the plane along the normal (1e-8). A result read with the task of
    the other model is refused in one line; result.yaml records the six
    axes."""
    from pydrake.common.eigen_geometry import Quaternion

    from irb_drake.formats.result_file import read_plan
    from irb_drake.robot.typed_yaml import ConfigError

    from conftest import run_in_process
    from rapid_grammar import Move, parse
    task_file = arm6_folder / "circle_r15_arm6.yaml"
    out = tmp_path / "export"
    done = run_in_process("export_rapid.py", "--task", task_file, "--result",
                          arm6_folder / "out", "--out", out)
    assert done.returncode == 0, done.stderr
    header = (out / "optimised_joint_table.csv").read_text().split("\n")[0].split(",")
    rows = np.loadtxt(out / "optimised_joint_table.csv", delimiter=",", skiprows=1)
    q = np.radians(rows[:, [header.index(f"q{j}_deg") for j in range(1, 7)]])
    assert np.ptp(q[:, 3:], axis=0).max() > 0.01         # the wrist moves
    task = load_task(str(task_file))
    X_tool = task.arm.tool.tool.X_flange_tcp.GetAsMatrix4()
    placement = read_plan(arm6_folder / "out", task).placement
    R, centre = np.asarray(placement.rotation()), np.asarray(placement.centre())
    for row in q[::50]:
        tip = (kin.flange_pose(model, row) @ X_tool)[:3, 3]
        local = R.T @ (tip - centre)
        assert abs(local[2]) < 1e-6 and abs(np.hypot(local[0], local[1]) - 0.15) < 1e-6
    module = parse((out / "baseline.mod").read_text())
    tools = {n: v for n, (_, kind, v) in module.declarations.items() if kind == "tooldata"}
    ((name, tooldata),) = tools.items()
    assert tooldata[0] is True                            # robhold
    assert tooldata[1][0] == pytest.approx([0.0, 0.0, 150.0])
    assert tooldata[2][0] == pytest.approx(1.5) and tooldata[2][1] == pytest.approx([0, 0, 60])
    moves = [m for body in module.procedures.values() for m in body if isinstance(m, Move)]
    assert moves and all(m.tool == name for m in moves)
    frames = {n: v for n, (_, kind, v) in module.declarations.items() if kind == "wobjdata"}
    for target, (_, kind, value) in module.declarations.items():
        if kind != "robtarget":
            continue
        wobj = next(v for n, v in frames.items() if target.startswith(n[len("wobj_"):]))
        R_wobj = Quaternion(np.array(wobj[3][1], float)).rotation()
        R_target = R_wobj @ Quaternion(np.array(value[1], float)).rotation()
        assert R_target[:, 2] == pytest.approx(-R_wobj[:, 2], abs=1e-8)
    with pytest.raises(ConfigError, match="a plan of model arm6, but the task is model planning3"):
        read_plan(arm6_folder / "out", load_task(str(task_file), model=PlanningArm.name))
    # result.yaml records the model and the six axes' limits (the datasheet's
    # wrist speeds, 320, 400 and 480 deg/s).
    import yaml
    loaded = yaml.safe_load((arm6_folder / "out" / "result.yaml").read_text())["task_as_loaded"]
    assert loaded["model"] == "arm6" and len(loaded["robot"]["joint_range_deg"]) == 6
    assert loaded["robot"]["speed_limit_rad_s"][3:] == pytest.approx(
        np.radians([320.0, 400.0, 480.0]))


@pytest.mark.slow
def test_the_six_joint_execution_tracks_the_arm6_plan(arm6_folder, tmp_path):
    """simulate.py runs the arm6 plan on the six-joint plant with the glue
    gun under the six-joint controller (Drake's integrator, the continuous
    plant: not the planner's grid): one lap inside the window, its energy
    within 0.5 % of the plan's, the TCP within 0.5 mm of the path, the
    torque bounds kept, every wrist axis moving; --html draws the plate."""
    import shutil

    import yaml

    from irb_drake.output import animation

    from conftest import run_in_process
    shutil.copytree(arm6_folder / "out", tmp_path / "out")
    done = run_in_process("simulate.py", "--task", arm6_folder / "circle_r15_arm6.yaml",
                          "--result", tmp_path / "out", "--html")
    assert done.returncode == 0, done.stderr
    report = yaml.safe_load((tmp_path / "out" / "execution" / "execution.yaml").read_text())
    run = report["motions"]["optimised"]
    assert run["laps_completed"] == 1 and run["within_lap_window"]
    (executed,) = run["executed_energy_per_lap_J"]
    assert executed == pytest.approx(run["planned_energy_J"], rel=5e-3)
    assert run["max_tcp_error_mm"] < 0.5
    assert not run["torque_bound_exceeded"]
    assert min(run["executed_energy_per_joint_J"][0][3:5]) > 0   # the wrist works
    assert animation._shared_meshcat().HasPath("/drake/cell/workpiece")


def test_the_visualised_tool_is_a_cylinder_from_the_flange_to_the_tcp(model):
    """The visual plant with the glue gun: one illustration geometry named
    tool on link 6, a cylinder of the tool radius as long as the nozzle,
    centred (by the plant's kinematics) half way between the flange (the
    DH product) and the TCP at random joints."""
    from pydrake.geometry import Cylinder, Role
    from pydrake.systems.framework import DiagramBuilder

    from irb_drake.formats.tool_file import load_tool
    from irb_drake.robot.plant import add_robot_with_scene_graph
    tool = load_tool()
    builder = DiagramBuilder()
    robot, scene_graph = add_robot_with_scene_graph(builder, model, "arm6", tool=tool,
                                                    tool_radius=0.03)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    inspector = scene_graph.model_inspector()
    (g,) = [g for g in inspector.GetAllGeometryIds(Role.kIllustration)
            if inspector.GetName(g).endswith("tool")]
    shape = inspector.GetShape(g)
    assert isinstance(shape, Cylinder) and shape.radius() == 0.03
    assert shape.length() == pytest.approx(np.linalg.norm(tool.X_flange_tcp.translation()))
    plant_context = robot.plant.GetMyMutableContextFromRoot(context)
    q = np.random.default_rng(5).uniform(model.q_lower, model.q_upper)
    robot.plant.SetPositions(plant_context, q)
    query = scene_graph.get_query_output_port().Eval(
        scene_graph.GetMyContextFromRoot(context))
    X_flange = kin.flange_pose(model, q)
    tip = (X_flange @ tool.X_flange_tcp.GetAsMatrix4())[:3, 3]
    assert query.GetPoseInWorld(g).translation() == pytest.approx(
        (X_flange[:3, 3] + tip) / 2, abs=1e-12)


def test_an_arm6_run_needs_six_gains_and_a_settings_file_three_or_six(tmp_path):
    """Gains for joints 1-3 only load (a three-joint file) but an arm6 run
    asks for all six in one line; four, or kp and kd of unequal lengths,
    are refused naming the field."""
    import yaml

    from irb_drake.formats.settings_files import DEFAULT_EXECUTION_FILE, load_execution
    from irb_drake.robot.typed_yaml import ConfigError
    raw = yaml.safe_load(DEFAULT_EXECUTION_FILE.read_text())
    file = tmp_path / "execution.yaml"
    raw["controller"].update(kp_1_s2=[1600.0] * 3, kd_1_s=[40.0] * 3)
    file.write_text(yaml.safe_dump(raw))
    settings = load_execution(file)
    kp, kd = settings.gains(3)
    assert list(kp) == [1600.0] * 3 and list(kd) == [40.0] * 3
    with pytest.raises(ConfigError, match="3 gains, but the arm has 6 joints"):
        settings.gains(6)
    for kp, kd, message in (([1600.0] * 4, [40.0] * 4, "must have 3 or 6 entries"),
                            ([1600.0] * 6, [40.0] * 3, "must have as many entries")):
        raw["controller"].update(kp_1_s2=kp, kd_1_s=kd)
        file.write_text(yaml.safe_dump(raw))
        with pytest.raises(ConfigError, match=message):
            load_execution(file)


def test_the_tool_s_spin_is_a_placement_variable_of_the_six_axis_cell(tmp_path):
    """placement.spin_deg reads in radians and turns the TCP's x axis about
    the tool axis by it (the orientation rule, by the plant-free FK of the
    joint path); left free it is refused for a planning3 task in one line;
    a result record from before the spin (no spin_deg) reads with spin 0."""
    from irb_drake.planning.problem.placement import placement_from_record, placement_record
    from irb_drake.planning.problem.task import TaskError
    head = ("name: spun\npath: {kind: circle, radius_mm: 150.0}\n"
            "lap_time_s: {min_s: 9.0, max_s: 10.0}\n")
    (tmp_path / "spun.yaml").write_text(
        head + "model: arm6\nplacement: {spin_deg: {value: 30.0}}\n")
    task = load_task(str(tmp_path / "spun.yaml"))
    assert task.placement["spin"].value == pytest.approx(math.radians(30.0))
    placement = dataclasses.replace(PLACEMENT, spin=task.placement["spin"].value)
    path = SixJointPath(task, periodic_grid(8)).at(placement)
    straight = SixJointPath(task, periodic_grid(8)).at(dataclasses.replace(placement, spin=0.0))
    X_tool = task.arm.tool.tool.X_flange_tcp.GetAsMatrix4()
    for q, q0 in zip(path.q, straight.q):
        X, X0 = (kin.flange_pose(task.robot, row) @ X_tool for row in (q, q0))
        assert X[:3, 2] == pytest.approx(X0[:3, 2], abs=1e-9)          # the same axis
        assert X[:3, 0] @ X0[:3, 0] == pytest.approx(math.cos(math.radians(30.0)), abs=1e-9)
    (tmp_path / "flat.yaml").write_text(head + "placement: {spin_deg: {free: true}}\n")
    with pytest.raises(TaskError, match="placement.spin_deg: free only with an arm that holds a tool"):
        load_task(str(tmp_path / "flat.yaml"))
    record = placement_record(placement)
    assert record["spin_deg"] == pytest.approx(30.0)
    del record["spin_deg"]
    assert placement_from_record(record).spin == 0.0


@pytest.mark.parametrize("name", ["circle_r15", "rectangle_glue"])
def test_the_batched_screening_path_is_the_joint_path_of_each_placement(name):
    """SixJointPath.many (one IK for every placement's stencil) against
    SixJointPath.at of each placement alone, on 60 draws of the task's start
    box: the same placements kept, the others refused by at() (out of reach
    or winding up), and the same phi .. phi''' (to 1e-9: rounding of
    the difference quotients) and TCP jet."""
    from irb_drake.robot.kinematics import UnreachableError, WristError
    task = _arm6(name)
    theta = periodic_grid(20)
    draws = task.placement.draw_starts(60, 3)
    kept, stacked = SixJointPath(task, theta).many(draws)
    assert 0 < len(kept) < len(draws)            # some kept, some refused
    for i, row in enumerate(draws):
        placement = task.placement.with_free(row)
        if i not in kept:
            with pytest.raises((UnreachableError, WristError)):
                SixJointPath(task, theta).at(placement)
            continue
        alone = SixJointPath(task, theta).at(placement)
        rows = slice(20 * list(kept).index(i), 20 * (list(kept).index(i) + 1))
        for field in ("q", "dq", "ddq", "dddq"):
            assert getattr(stacked, field)[rows] == pytest.approx(getattr(alone, field),
                                                                  abs=1e-9)
        assert stacked.tcp.ddp[rows] == pytest.approx(alone.tcp.ddp, abs=1e-12)


@pytest.mark.parametrize("name", ["circle_r15", "contour_spline"])
def test_the_lap_s_jerk_is_the_time_derivative_of_its_acceleration_under_a_lead(name):
    """trajectory.csv's q_dddot (the dense lap of a plan) against the finite
    difference of its own q_ddot in time, under a 15 deg lead and a profile
    that varies: within 1 % of its largest value, away from the spline's
    knots (where phi''' is one-sided). (The rounded polygons' 5 mm
    fillets need a finer grid than the lap's for a finite difference of 1 %:
    their phi''' is held to phi'''s difference above.)"""
    task = _arm6(name, 15.0)
    a = np.array(task.profile.constant(task.lap_window.max), float)
    a[1] = 0.1 * a[0]
    lap = evaluate_plan(task, PLACEMENT, a).trajectory
    theta, h = lap.theta, np.asarray(lap.h)
    fd = np.gradient(lap.q_ddot, theta, axis=0) * h[:, None]
    inner = slice(2, -2)
    scale = np.abs(lap.q_dddot).max(axis=0)
    error = np.abs(fd[inner] - lap.q_dddot[inner]) / scale
    if hasattr(task.path, "curve"):
        joints = task.path.curve.piece_starts[:-1] / task.path.length() * 2 * np.pi
        away = np.min(np.abs(theta[inner, None] - joints[None, :]), axis=1) > 0.02
        error = error[away]
    assert error.max() < 0.01
