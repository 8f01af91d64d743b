"""Execution: controller, delay, baseline, energy meter, torque reporting,
RAPID export, animation."""

import dataclasses
import re
import subprocess
import sys

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from irb_drake.execution.baseline import BaselineSource, TimeLaw
from irb_drake.execution.controller import PathController, PathPoint, ProfileReference
from irb_drake.execution.diagram import ProfileMotion, TimedMotion, _scale_masses, execute
from irb_drake.execution.motions import HORIZONTAL, SAME_PLANE, horizontal
from irb_drake.execution.settings import (
    execution_friction,
    loop_spectral_radius,
    with_plant_error,
)
from irb_drake.formats.settings_files import load_execution
from irb_drake.output.execution_report import execution_dict
from irb_drake.output.rapid import rapid_module, tool_rotation
from irb_drake.planning.optimiser.evaluation import sample_plan
from irb_drake.planning.problem.energy import PowerModel
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.profiles import Profile, ProfileKind, sample
from irb_drake.planning.problem.task import LapWindow
from irb_drake.robot.dynamics import Dynamics
from irb_drake.robot.friction import FrictionModel
from irb_drake.robot.kinematics import flange_pose
from irb_drake.robot.plant import make_robot

from conftest import REFERENCE_PLACEMENT


@pytest.fixture(scope="module")
def settings():
    return load_execution()


def _profile_motion(task, grid_dynamics, a, name="optimised"):
    placement = Placement(**REFERENCE_PLACEMENT)
    planned = sample_plan(task, placement, a, 2001, grid_dynamics)
    return ProfileMotion(name, placement, planned.energy(PowerModel()), planned.lap_time,
                         coefficients=np.asarray(a, float))


A_PROFILE = np.array([1.35, 0.05, -0.1, 0.02, 0.01])


@pytest.fixture(scope="module")
def tracked(task, grid_dynamics, settings):
    motion = _profile_motion(task, grid_dynamics, A_PROFILE)
    return motion, execute(task, settings, motion, laps=1, log_period=0.001)


def test_controller_tracks_a_plan_on_the_nominal_model(tracked):
    motion, e = tracked
    assert e.rms_tcp_error <= 1e-3
    assert len(e.energy_per_lap) == 1
    assert e.energy_per_lap[0] == pytest.approx(motion.planned_energy, rel=0.05)
    # Path-parameterised: the executed lap takes the planned time.
    assert e.lap_ends[0] == pytest.approx(motion.planned_lap_time, rel=0.01)
    assert not e.torque_bound_exceeded


def test_energy_meter_equals_trapezoid_over_logs(tracked):
    _, e = tracked
    P = np.abs(e.torque * e.q_dot).sum(axis=1)
    trapezoid = np.sum(0.5 * (P[1:] + P[:-1]) * np.diff(e.t))
    assert e.energy[-1].sum() == pytest.approx(trapezoid, rel=2e-3)
    assert e.energy[-1].sum() > 10.0


def test_theta_estimate_is_exact_on_the_path_and_counts_laps(task):
    placement = Placement(**REFERENCE_PLACEMENT)
    point = PathPoint(task, placement)
    reference = ProfileReference(point, task.profile, A_PROFILE, lead=0.0)
    for theta in np.linspace(0.0, 2 * np.pi, 37, endpoint=False):
        q, _, _ = point.at(theta)
        assert reference.estimate(q) == pytest.approx(theta, abs=1e-10)
        assert reference.predict(theta)[0] == pytest.approx(theta, abs=1e-15)
        # Near the last sample's estimate in lap 3 (within half a lap), the
        # estimate continues it: the same point, 2 pi further per lap.
        for near in (theta + 4 * np.pi - 0.3, theta + 4 * np.pi + 3.0):
            assert reference.estimate(q, near) == pytest.approx(theta + 4 * np.pi, abs=1e-10)


@pytest.mark.parametrize("kind, order, tolerance", [("fourier", 5, (1e-12, 1e-11, 1e-8)),
                                                    ("spline", 24, (1e-10, 1e-6, 1e-3))])
def test_profile_table_equals_the_profile(task, kind, order, tolerance):
    """The reference's spline table of h, h', h'' at thetas off its knots
    equals the profile's own evaluation (a spline profile is C2 only)."""
    profile = Profile(ProfileKind(kind), order)
    a = A_PROFILE if kind == "fourier" else 0.6 + 0.05 * np.sin(np.arange(order))
    point = PathPoint(task, Placement(**REFERENCE_PLACEMENT))
    reference = ProfileReference(point, profile, a, lead=0.012)
    thetas = np.random.default_rng(2).uniform(0, 2 * np.pi, 300)
    table = np.array([reference.profile_at(t) for t in thetas])
    exact = np.array([profile.at(a, t) for t in thetas])
    assert np.all(np.abs(table - exact).max(axis=0) < tolerance)


def test_prediction_equals_integrated_profile(task):
    """theta after the delay equals a fine integration of theta_dot = h(theta)."""
    placement = Placement(**REFERENCE_PLACEMENT)
    lead = 0.012096
    point = PathPoint(task, placement)
    reference = ProfileReference(point, task.profile, A_PROFILE, lead)
    for theta0 in (0.0, 1.0, 2.5, 4.0):
        theta, steps = theta0, 10000
        for _ in range(steps):   # explicit Euler with a tiny step, independent of the Taylor form
            theta += reference.profile_at(theta)[0] * lead / steps
        assert reference.predict(theta0)[0] == pytest.approx(theta, abs=1e-6)


def _controller(task, settings):
    return PathController(make_robot(task.robot),
                          execution_friction(task.robot.friction, settings), settings)


def _command(controller, x, reference):
    """The torque the controller computes now (its ``command`` port) for state x."""
    context = controller.CreateDefaultContext()
    controller.GetInputPort("state").FixValue(context, x)
    controller.GetInputPort("joint_reference").FixValue(context, reference)
    return controller.GetOutputPort("command").Eval(context)


def test_output_delay_is_exactly_three_samples(task, settings):
    placement = Placement(**REFERENCE_PLACEMENT)
    point = PathPoint(task, placement)
    controller = _controller(task, settings)
    context = controller.CreateDefaultContext()
    q, dq, _ = point.at(0.0)
    x = np.concatenate([q, dq * 0.6])
    controller.GetInputPort("state").FixValue(context, x)
    controller.GetInputPort("joint_reference").FixValue(
        context, point.joint_reference([0.0, 0.6, 0.0]))
    simulator = Simulator(controller, context)
    Ts = controller.period
    outputs = []
    for k in range(12):
        if k == 4:   # the reference steps between samples 3 and 4
            controller.GetInputPort("joint_reference").FixValue(
                context, point.joint_reference([0.3, 0.6, 0.0]))
        simulator.AdvanceTo(k * Ts + 1e-9)
        outputs.append(controller.GetOutputPort("torque").Eval(context).copy())
    # The FIFO starts empty: the first torque (computed at sample 0) appears at
    # sample 3, the step (seen at sample 4) at sample 7, and nothing else changes.
    changed = [k for k in range(1, 12) if np.abs(outputs[k] - outputs[k - 1]).max() > 1e-9]
    assert settings.controller.delay_samples == 3
    assert changed == [0 + 3, 4 + 3]
    assert np.abs(outputs[2]).max() == 0.0


def test_controller_command_is_the_law_at_the_predicted_state(task, settings):
    """The controller's command (Drake systems: the feedback matrix, the
    inverse dynamics, the friction feed-forward) equals the docs/method.md §5.1 law
    computed here by the plant's CalcInverseDynamics, term by term."""
    model = dataclasses.replace(task.robot,
                                friction=execution_friction(task.robot.friction, settings))
    dynamics = Dynamics(make_robot(model))
    point = PathPoint(task, Placement(**REFERENCE_PLACEMENT))
    controller = _controller(task, settings)
    rng = np.random.default_rng(7)
    d, (kp, kd) = settings.delay, settings.gains(3)
    for theta in (0.3, 2.0, 5.1):
        reference = point.joint_reference([theta, 0.7, -0.2])
        q_ref, v_ref, a_ref = reference[:3], reference[3:6], reference[6:]
        x = np.concatenate([q_ref + rng.normal(0, 2e-3, 3), v_ref + rng.normal(0, 2e-2, 3)])
        q_p = x[:3] + x[3:] * d + 0.5 * a_ref * d ** 2
        v_p = x[3:] + a_ref * d
        vdot = a_ref - kp * (q_p - q_ref) - kd * (v_p - v_ref)
        expected = dynamics.inverse_dynamics(q_p, v_p, vdot, friction=FrictionModel.SMOOTH)
        assert _command(controller, x, reference) == pytest.approx(expected, rel=1e-10, abs=1e-9)


def _held_pose_error_growth(task, settings, kd: float) -> float:
    """The controller holding a pose on the friction-free nominal plant, from
    a 0.1 mrad offset: the growth rate [1/s] of the largest joint error, from
    its peak over 0.5-1.5 s to its peak over 2.5-3.5 s (the loop's faster
    modes have died out by then)."""
    gains = dataclasses.replace(settings.controller, kd_1_s=[kd] * 3)
    held = dataclasses.replace(settings, controller=gains)
    no_friction = dataclasses.replace(task.robot.friction, Fs=np.zeros(3), Fc=np.zeros(3),
                                      Fv=np.zeros(3))
    model = dataclasses.replace(task.robot, friction=no_friction)
    builder = DiagramBuilder()
    plant = builder.AddSystem(make_robot(model).plant)
    controller = builder.AddSystem(PathController(make_robot(model),
                                                  execution_friction(no_friction, held), held))
    q0 = np.array([0.3, 0.4, 0.2])
    reference = builder.AddSystem(ConstantVectorSource(np.concatenate([q0, np.zeros(6)])))
    builder.Connect(plant.get_state_output_port(), controller.GetInputPort("state"))
    builder.Connect(reference.get_output_port(), controller.GetInputPort("joint_reference"))
    builder.Connect(controller.GetOutputPort("torque"),
                    plant.get_applied_generalized_force_input_port())
    log = LogVectorOutput(plant.get_state_output_port(), builder, 0.001)
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), q0 + 1e-4)
    controller.fill(context, controller.GetOutputPort("command").Eval(
        controller.GetMyContextFromRoot(context)))
    simulator.get_mutable_integrator().set_maximum_step_size(1e-3)
    simulator.AdvanceTo(3.5)
    t = log.FindLog(context).sample_times()
    error = np.abs(log.FindLog(context).data()[:3] - q0[:, None]).max(axis=0)
    early, late = (error[(t > a) & (t < a + 1.0)].max() for a in (0.5, 2.5))
    return float(np.log(late / early) / 2.0)


@pytest.mark.parametrize("kd", [80.0, 60.0])
def test_the_loop_radius_predicts_how_a_held_error_grows_or_dies(task, settings, kd):
    """loop_spectral_radius (a linear map per sample) against Drake's
    simulation of the plant and the controller: the error's growth rate is
    ln(radius) / period. Kd 80 grows (radius 1.0022, the gains that used to
    ship), Kd 60 dies out (0.968)."""
    c = settings.controller
    radius = loop_spectral_radius(c.kp_1_s2[0], kd, c.period_s, c.delay_samples)
    predicted = np.log(radius) / c.period_s
    measured = _held_pose_error_growth(task, settings, kd)
    assert np.sign(measured) == np.sign(predicted) == (1 if kd == 80.0 else -1)
    assert measured == pytest.approx(predicted, rel=0.2)


def test_baseline_lap_time_and_constant_speed(task):
    law = TimeLaw(lap_time=10.0, laps=2)
    t = np.linspace(0.0, 20.0, 401)
    theta = np.array([law(tk) for tk in t])
    assert theta[-1, 0] - theta[0, 0] == pytest.approx(4 * np.pi, abs=1e-6)
    assert np.abs(theta[:, 1] - 2 * np.pi / 10).max() < 1e-6
    # TCP path speed |dP/dtheta| theta_dot = 2 pi r / T.
    circle = task.path
    tcp = circle.tcp(theta[:, 0], Placement(**REFERENCE_PLACEMENT))
    speed = np.linalg.norm(tcp.dp, axis=1) * theta[:, 1]
    assert np.abs(speed - 2 * np.pi * task.path.radius / 10).max() < 1e-6
    # With ramps: rest at both ends, constant speed between, theta_dot continuous.
    ramped = TimeLaw(lap_time=10.0, laps=1, ramps=True, ramp_time=1.0)
    assert ramped(0.0)[1] == 0.0 and ramped(ramped.duration)[1] == pytest.approx(0.0, abs=1e-12)
    for tk in (1.0, 5.0, 10.0, 11.0):
        assert ramped(tk)[1] == pytest.approx(2 * np.pi / 10, abs=1e-6)
    lap = ramped(ramped.lap_start + 10.0)[0] - ramped(ramped.lap_start)[0]
    assert lap == pytest.approx(2 * np.pi, abs=1e-6)
    eps = 1e-7
    for tk in (1.0, 11.0):   # speed continuous at the ramp joints
        assert ramped(tk - eps)[1] == pytest.approx(ramped(tk + eps)[1], abs=1e-6)


def test_baseline_source_leads_by_the_delay(task):
    law = TimeLaw(lap_time=10.0, laps=1)
    point = PathPoint(task, Placement(**REFERENCE_PLACEMENT))
    source = BaselineSource(law, lead=0.012, point=point)
    context = source.CreateDefaultContext()
    context.SetTime(2.0)
    # On the path at theta(2.012 s), moving along it at theta_dot(2.012 s).
    theta, theta_dot, _ = law(2.012)
    q, dq, _ = point.at(theta)
    reference = source.GetOutputPort("joint_reference").Eval(context)
    assert reference[:3] == pytest.approx(q, abs=1e-12)
    assert reference[3:6] == pytest.approx(dq * theta_dot, abs=1e-12)


def test_horizontal_placement():
    p = Placement(alpha=0.6, beta=0.2, gamma=0.1, x_c=0.7, y_c=0.05, z_c=0.3)
    flat = horizontal(p)
    assert (flat.alpha, flat.gamma, flat.beta) == (0.0, 0.0, 0.2)
    assert (flat.x_c, flat.y_c, flat.z_c) == (0.7, 0.05, 0.3)


def test_torque_beyond_bounds_is_reported_not_clipped(task, grid_dynamics, settings):
    weak = dataclasses.replace(task, robot=dataclasses.replace(
        task.robot, torque_max=np.full(3, 20.0), torque_min=np.full(3, -20.0)))
    motion = dataclasses.replace(_profile_motion(task, grid_dynamics, A_PROFILE),
                                 planned_lap_time=1.0)
    e = execute(weak, settings, motion, laps=1)
    assert e.torque_bound_exceeded
    assert e.peak_torque[1] > 20.0           # the commanded torque went past the bound ...
    assert e.torque_excess[1] == pytest.approx(e.peak_torque[1] - 20.0, rel=1e-9)
    assert e.rms_tcp_error < 1e-3            # ... and reached the plant (tracking held)
    report = execution_dict(task, settings, [e])["motions"]["optimised"]
    assert report["torque_bound_exceeded"] is True
    assert report["torque_excess_Nm"][1] > 0


def test_mass_scale_changes_the_plant(task):
    robot = make_robot(task.robot)
    context = robot.plant.CreateDefaultContext()
    before = robot.plant.CalcTotalMass(context)
    _scale_masses(robot, context, 1.1)
    assert robot.plant.CalcTotalMass(context) == pytest.approx(1.1 * before)


def _parse_robtargets(text):
    pattern = re.compile(r"CONST robtarget (\w+):=\[\[([^\]]*)\],\[([^\]]*)\],\[([^\]]*)\]")
    return {m.group(1): (np.array([float(v) for v in m.group(2).split(",")]) * 1e-3,
                         np.array([float(v) for v in m.group(3).split(",")]),
                         tuple(int(c) for c in m.group(4).split(",")))
            for m in pattern.finditer(text)}


def _parse_wobjs(text):
    """name -> 4x4 user frame of each wobjdata (object frame the identity)."""
    from pydrake.common.eigen_geometry import Quaternion
    from pydrake.math import RotationMatrix
    out = {}
    for m in re.finditer(r"PERS wobjdata (\w+):=\[FALSE,TRUE,\"\",\[\[([^\]]*)\],\[([^\]]*)\]\],"
                         r"\[\[0,0,0\],\[1,0,0,0\]\]\];", text):
        X = np.eye(4)
        quat = np.array([float(v) for v in m.group(3).split(",")])
        X[:3, :3] = RotationMatrix(Quaternion(quat / np.linalg.norm(quat))).matrix()
        X[:3, 3] = np.array([float(v) for v in m.group(2).split(",")]) * 1e-3
        out[m.group(1)] = X
    return out


@pytest.mark.parametrize("task_name", ["circle_r15", "rectangle_glue"])
def test_rapid_module_targets_and_moves(settings, task_name):
    """Work objects at the placements, targets in their frames on the moves'
    points, each target reached by the 6 joints."""
    from pydrake.common.eigen_geometry import Quaternion
    from pydrake.math import RotationMatrix

    from irb_drake.formats.task_file import load_task
    from irb_drake.output.rapid import RapidStyle, baseline_targets, lap_points, rapid_prefix
    task = load_task(task_name)
    path = task.path
    placement = (Placement(**REFERENCE_PLACEMENT) if task_name == "circle_r15" else
                 Placement(alpha=1.04, beta=1.56, x_c=0.665, z_c=0.585))
    placements = {SAME_PLANE: placement, HORIZONTAL: horizontal(placement)}
    r = settings.rapid
    style = RapidStyle.of(r)
    prefix = rapid_prefix(task.name)
    text = rapid_module(task.robot, path, placements, style, 12.0, prefix)
    targets, wobjs = _parse_robtargets(text), _parse_wobjs(text)
    points, _ = lap_points(path, path.moves(style.tolerance))
    expected_moves = (["MoveC", "MoveC"] if task_name == "circle_r15" else
                      ["MoveL", "MoveC", "MoveC", "MoveC", "MoveC"] * 4)
    short = {SAME_PLANE: "same_plane", HORIZONTAL: "horizontal"}
    for name, p in placements.items():
        proc = f"{prefix}_{short[name]}"
        # The work object is the placement's path frame.
        X = wobjs[f"wobj_{proc}"]
        assert X[:3, :3] == pytest.approx(p.rotation(), abs=1e-7)
        assert X[:3, 3] == pytest.approx(p.centre(), abs=1e-6)
        body = text.split(f"PROC {proc}_lap()")[1].split("ENDPROC")[0]
        moves = re.findall(rf"(MoveL|MoveC) [^;]*\\T:=([0-9.]+), \w+, {r.tool}"
                           rf"\\WObj:=wobj_{proc};", body)
        assert [m[0] for m in moves] == expected_moves
        side, solved = baseline_targets(task.robot, p, proc, style.tool_tilt, points)
        previous = None
        for k, (point, target) in enumerate(zip(points, solved)):
            position, quat, conf = targets[f"{proc}_{k}"]
            # In the work object: the shape's own coordinates.
            assert position == pytest.approx(point, abs=1e-6)
            R_local = RotationMatrix(Quaternion(quat / np.linalg.norm(quat))).matrix()
            assert R_local == pytest.approx(tool_rotation(side), abs=1e-7)
            # The joints behind each target put the flange at wobj * target, within
            # the ranges, away from the wrist singularity, with the written confdata.
            q = target.joints
            fk = flange_pose(task.robot, q)
            assert fk[:3, 3] == pytest.approx(X[:3, :3] @ position + X[:3, 3], abs=1e-6)
            assert fk[:3, :3] == pytest.approx(X[:3, :3] @ R_local, abs=1e-6)
            assert np.all(q >= task.robot.q_lower) and np.all(q <= task.robot.q_upper)
            assert abs(q[4]) > np.radians(10)
            assert conf == target.confdata
            # Axes 4 and 6 are followed, never wrapped: no jump of a half turn or more.
            if previous is not None:
                assert np.all(np.abs(q[[3, 5]] - previous[[3, 5]]) < np.pi)
            previous = q
    # Targets on the path itself: the circle's four; per polygon corner, where
    # it starts, its middle and where it ends (the biarcs' junctions and vias
    # lie within the tolerance of the blend, not on it).
    on_path = [k for k in range(len(points))
               if np.linalg.norm(points[k] - path.local(np.array(
                   [path.project_local(points[k])])).p[0]) < 1e-9]
    assert len(on_path) == (4 if task_name == "circle_r15" else 12)


# Hand-worked poses against the ABB manual's confdata rules: quadrants
# floor(q / 90 deg); cfx = 4 (wrist behind axis 1) + 2 (behind the lower arm)
# + 1 (axis 5 negative).
CONFDATA_CASES = [
    # q = 0 with the wrist bent: in front of axis 1 and of the (vertical) lower arm.
    ((0, 0, 0, 0, 30, 0), (0, 0, 0, 0)),
    ((0, 0, 0, 0, -30, 0), (0, 0, 0, 1)),
    # Quadrants: 100 deg -> 1, -10 deg -> -1, -190 deg -> -3, 370 deg -> 4.
    ((100, 0, 0, -190, 30, 370), (1, -3, 4, 0)),
    ((-10, 0, 0, 10, 30, -10), (-1, 0, -1, 0)),
    # Forearm turned back over the top (q3 = -180 deg): the wrist centre is
    # 0.15 - 0.6 = -0.45 m, behind axis 1, and behind the vertical lower arm.
    ((0, 0, -180, 0, 30, 0), (0, 0, 0, 6)),
    ((0, 0, -180, 0, -30, 0), (0, 0, 0, 7)),
    # Lower arm leaning back 60 deg (q2 = -60), forearm level ahead (q3 = 60):
    # the wrist centre is 0.15 - 0.411 + 0.6 = 0.339 m ahead of axis 1, and
    # ahead of the lower arm.
    ((0, -60, 60, 0, 30, 0), (0, 0, 0, 0)),
]


@pytest.mark.parametrize("degrees, expected", CONFDATA_CASES)
def test_confdata_follows_the_abb_rules(model, degrees, expected):
    from irb_drake.output.rapid import confdata
    assert confdata(model, np.radians(degrees)) == expected


def test_animation_html_is_self_contained_with_recording(task, grid_dynamics, settings):
    from irb_drake.output.animation import animation_html
    motion = dataclasses.replace(_profile_motion(task, grid_dynamics, A_PROFILE),
                                 planned_lap_time=0.5)
    e = execute(task, settings, motion, laps=1)
    html = animation_html(task, [e], {e.name: motion.placement})
    assert "set_animation" in html
    assert not re.search(r"<(script|link|img)[^>]*(src|href)=[\"']?(https?:)?//", html)
    assert len(html) > 100_000   # the viewer's scripts are inlined


def test_baseline_with_ramps_starts_and_ends_at_rest(task, settings):
    law = TimeLaw(lap_time=4.0, laps=1, ramps=True, ramp_time=0.5)
    placement = Placement(**REFERENCE_PLACEMENT)
    motion = TimedMotion("abb_same_plane", placement, 1.0, 4.0, law=law)
    e = execute(task, settings, motion, laps=1)
    assert np.abs(e.q_dot[0]).max() == 0.0
    assert np.abs(e.q_dot[-1]).max() < 0.02 * np.abs(e.q_dot).max()   # near rest
    assert e.simulated_time == pytest.approx(law.duration)
    # The lap is the constant-speed part, after the ramp up.
    assert e.lap_ends == pytest.approx([law.lap_start + 4.0])
    assert e.rms_tcp_error < 1e-3
    total = e.energy[-1].sum()
    assert 0 < e.energy_per_lap[0] < total


def test_friction_velocity_setting(task, settings):
    """'reference' evaluates the controller's friction at phi' theta_dot instead
    of the measured (predicted) velocity; nothing else changes."""
    dynamics = Dynamics(make_robot(dataclasses.replace(
        task.robot, friction=execution_friction(task.robot.friction, settings))))
    placement = Placement(**REFERENCE_PLACEMENT)
    point = PathPoint(task, placement)
    reference = point.joint_reference([0.4, 0.6, 0.05])
    q, dq, ddq = point.at(0.4)
    x = np.concatenate([q + 1e-3, dq * 0.6 + 0.02])          # off the reference
    measured = _controller(task, settings)
    by_reference = _controller(task, dataclasses.replace(
        settings, controller=dataclasses.replace(settings.controller,
                                                 friction_velocity="reference")))
    d = settings.delay
    a_ref = ddq * 0.6 ** 2 + dq * 0.05
    v_measured = x[3:] + a_ref * d
    expected = (dynamics.friction_torque(dq * 0.6, FrictionModel.SMOOTH)
                - dynamics.friction_torque(v_measured, FrictionModel.SMOOTH))
    difference = _command(by_reference, x, reference) - _command(measured, x, reference)
    assert difference == pytest.approx(expected, rel=1e-9, abs=1e-9)
    assert np.abs(expected).max() > 0.1


def test_time_keeping_holds_the_lap_time_under_model_error(task, grid_dynamics, settings):
    """With the +10 % mass / +20 % friction plant the path-parameterised
    reference lets the lap stretch; time keeping holds it within 1 % of the
    plan with the TCP within 3 mm RMS, and execution.yaml flags the stretch."""
    motion = _profile_motion(task, grid_dynamics, A_PROFILE)
    error = with_plant_error(settings, 1.1, 1.2)

    def run(gain):
        s = dataclasses.replace(error, controller=dataclasses.replace(
            error.controller, time_keeping_gain=gain))
        return s, execute(task, s, motion, laps=1)

    s_off, off = run(0.0)
    s_on, on = run(0.5)
    # Off: the lap stretches by more than 5 %, or does not end in 1.5x its time.
    assert len(off.lap_times) == 0 or off.lap_times[0] > 1.05 * motion.planned_lap_time
    assert on.lap_times[0] == pytest.approx(motion.planned_lap_time, rel=0.01)
    assert on.rms_tcp_error <= 3e-3
    window = dataclasses.replace(task, lap_window=LapWindow(motion.planned_lap_time - 0.5,
                                                            motion.planned_lap_time + 0.5))
    assert execution_dict(window, s_off, [off])["motions"]["optimised"][
        "within_lap_window"] is False
    report = execution_dict(window, s_on, [on])["motions"]["optimised"]
    assert report["within_lap_window"] is True
    # Energy per second is the lap's energy over the lap's time.
    assert report["executed_energy_per_second_W"] == pytest.approx(
        on.energy_per_lap[0] / on.lap_times[0], rel=1e-12)


def test_planned_theta_inverts_the_profile_time_law(task):
    placement = Placement(**REFERENCE_PLACEMENT)
    point = PathPoint(task, placement)
    reference = ProfileReference(point, task.profile, A_PROFILE, lead=0.0,
                                 time_keeping=0.5)
    # t(theta) = integral d theta / h by an independent quadrature, then back.
    for theta in (0.3, 2.0, 4.5):
        grid = np.linspace(0.0, theta, 20001)
        h = sample(task.profile.basis(grid), A_PROFILE).h
        t = np.trapezoid(1.0 / h, grid)
        assert reference.planned_theta(t) == pytest.approx(theta, abs=1e-6)


def test_figure_eight_estimate_stays_on_its_branch_through_the_crossing(grid_dynamics,
                                                                        settings):
    """A lap of a path that crosses itself: the controller's estimate of theta,
    each projection near the last sample's, runs through the crossing without
    jumping to the other branch, and the lap completes on time."""
    from irb_drake.formats.task_file import load_task
    task = load_task("figure_eight")
    placement = Placement(alpha=0.81, x_c=0.627, z_c=0.49)
    a = np.array([4 * np.pi / 10.0, 0.0, 0.0, 0.0, 0.0])     # constant speed, 10 s a lap
    planned = sample_plan(task, placement, a, 801, grid_dynamics)
    motion = ProfileMotion("optimised", placement, planned.energy(PowerModel()),
                           planned.lap_time, coefficients=a)
    e = execute(task, settings, motion, laps=1)
    assert planned.lap_time == pytest.approx(10.0)
    assert e.lap_times == pytest.approx([10.0], rel=2e-3)
    # Two passes through the crossing, each continuous: theta rises steadily.
    steps = np.diff(e.theta)      # (the last sample may repeat the last log time: 0)
    nominal = 2 * np.pi / 10.0 * settings.simulation.log_period_s
    assert steps.min() >= 0 and steps.max() < 3 * nominal
    assert e.max_tcp_error < 2e-3
    # The planned energy is met by the executed lap.
    assert e.energy_per_lap[0] == pytest.approx(motion.planned_energy, rel=0.02)


@pytest.mark.parametrize("name, tolerance", [("circle_r15", (1e-12, 1e-12, 1e-9)),
                                             ("figure_eight", (1e-11, 1e-10, 1e-7)),
                                             ("rectangle_glue", (1e-9, 1e-6, 2e-3))])
def test_path_point_tables_equal_the_joint_path(name, tolerance):
    """The controller's splines of the joint path at thetas off their knots
    equal the closed-form joint path there (phi, phi', phi''); the rounded
    rectangle is C2 only, so phi'' is least accurate where its blends meet."""
    from irb_drake.formats.task_file import load_task
    from irb_drake.planning.problem.joint_path import joint_path
    task = load_task(name)
    placement = (Placement(alpha=0.66, x_c=0.63, z_c=0.43) if name == "circle_r15"
                 else Placement(alpha=0.4, beta=1.5, x_c=0.75, z_c=0.3))
    point = PathPoint(task, placement)
    theta = np.random.default_rng(4).uniform(0, 2 * np.pi, 500)
    exact = joint_path(task.robot, task.path.tcp(theta, placement), task.arm.elbow)
    table = [point.at(t) for t in theta]
    for k, (values, tol) in enumerate(zip((exact.q, exact.dq, exact.ddq), tolerance)):
        assert np.abs(np.array([row[k] for row in table]) - values).max() < tol


def test_the_recording_prints_no_server_notice():
    """Drake's Meshcat says where it listens; the recording's server is gone
    when the command ends, so that line is not printed."""
    done = subprocess.run([sys.executable, "-c", "from irb_drake.output.animation import "
                           "_shared_meshcat; print(_shared_meshcat().port() > 0)"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and done.stdout.strip() == "True"
    assert "listening" not in done.stdout + done.stderr
