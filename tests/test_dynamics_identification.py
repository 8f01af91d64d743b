"""The six-joint identification (docs/method.md §7): the regressor against
the plant's own inverse dynamics, the base parameters, the three-joint model
of a six-link file, the Fourier run, and the estimate against a simulated
"true robot" (models/simulated_true_robot.yaml) the code never reads
otherwise."""

import dataclasses
import tempfile
from pathlib import Path

import numpy as np
import pytest

from irb_drake.execution.dynamics_identification import (
    DynamicsLog,
    Samples,
    check_log,
    identify_dynamics,
    predict,
    read_dynamics_log,
    samples,
    write_dynamics_log,
)
from irb_drake.execution.identification import IdentificationError, UnidentifiableLogs
from irb_drake.formats.robot_file import DEFAULT_ROBOT_FILE, identified_robot_text, load_robot
from irb_drake.formats.settings_files import load_dynamics_study
from irb_drake.formats.tool_file import load_tool
from irb_drake.planning.studies.fourier import FourierShape
from irb_drake.robot.data import MODELS_DIR
from irb_drake.robot.dynamics import GridDynamics
from irb_drake.robot.friction import FrictionModel, friction_torque
from irb_drake.robot.regressor import Regressor, base_parameters, spatial_inertia

TRUE_ROBOT = MODELS_DIR / "simulated_true_robot.yaml"
SETTINGS = load_dynamics_study().identification


@pytest.fixture(scope="module")
def prior():
    return load_robot()


@pytest.fixture(scope="module")
def true_robot():
    return load_robot(TRUE_ROBOT)


@pytest.fixture(scope="module")
def regressor(prior):
    return Regressor(prior, load_tool())


def _states(rng, n=300):
    return (rng.uniform(-2, 2, (n, 6)), rng.normal(size=(n, 6)), rng.normal(size=(n, 6)))


def test_regressor_times_the_plants_parameters_is_its_inverse_dynamics(prior, regressor):
    q, v, a = _states(np.random.default_rng(1))
    tau = GridDynamics(prior, 64, "arm6", load_tool()).inverse_dynamics(q, v, a)
    assert np.abs(regressor(q, v, a) @ regressor.prior - tau).max() < 1e-9 * np.abs(tau).max()


def test_base_parameters_give_every_parameter_vectors_torque(prior, regressor):
    """Y pi = Y_b beta(pi) for any pi, also one far from the prior."""
    base = base_parameters(regressor, prior)
    rng = np.random.default_rng(2)
    q, v, a = _states(rng, 100)
    Y = regressor(q, v, a)
    pi = regressor.prior * rng.uniform(0.5, 1.5, regressor.prior.shape)
    assert np.allclose(Y @ pi, Y[..., base.independent] @ base.of(pi), atol=1e-7)
    # As many base parameters as the regressor's rank at states it never saw.
    stacked = Y.reshape(-1, Y.shape[2])
    norms = np.linalg.norm(stacked, axis=0)
    shown = norms > 1e-10 * norms.max()       # a column of rounding is no parameter's
    singular = np.linalg.svd(stacked[:, shown] / norms[shown], compute_uv=False)
    assert np.sum(singular > 1e-6 * singular[0]) == len(base.independent)


def test_a_six_link_files_three_joint_model_carries_the_wrist_on_link_3(true_robot):
    """The planning model derived from six links is the six-joint arm with
    its wrist locked at 0."""
    rng = np.random.default_rng(3)
    q, v, a = _states(rng, 50)
    for x in (q, v, a):
        x[:, 3:] = 0.0
    six = GridDynamics(true_robot, 50, "arm6").inverse_dynamics(q, v, a)
    three = GridDynamics(true_robot, 50, "planning3").inverse_dynamics(
        q[:, :3], v[:, :3], a[:, :3])
    assert np.abs(six[:, :3] - three).max() < 1e-9 * np.abs(three).max()


def test_fourier_run_starts_at_the_pose_at_rest_and_its_derivatives_are_its_own():
    shape = FourierShape(np.radians([10, 20, -30, 0, 40, 5]), 3, 10.0, 2)
    rng = np.random.default_rng(4)
    rest = shape.rest_rows()
    x = rng.normal(size=shape.size)
    x -= np.linalg.pinv(rest) @ (rest @ x)
    q, v, a = shape.states(x, np.array([0.0, shape.period, shape.duration]))
    assert np.allclose(q, shape.q0) and np.allclose(v, 0) and np.allclose(a, 0)
    t = np.linspace(0.3, 9.7, 40)
    h = 1e-5
    q1, v1, _ = shape.states(x, t + h)
    q0, v0, _ = shape.states(x, t - h)
    _, v, a = shape.states(x, t)
    assert np.allclose((q1 - q0) / (2 * h), v, atol=1e-6)
    assert np.allclose((v1 - v0) / (2 * h), a, atol=1e-5)


def _log(robot, shape, x, seed, noise=0.5, period=0.004):
    """What a controller following the run exactly would log on ``robot``."""
    t = np.arange(0.0, shape.duration, period)
    q, v, a = shape.states(x, t)
    tau = GridDynamics(robot, 256, "arm6").inverse_dynamics(q, v, a) + friction_torque(
        robot.friction.over(6), v, FrictionModel.EXACT)
    return DynamicsLog(f"run{seed}", t, q, tau + np.random.default_rng(seed).normal(
        0.0, noise, tau.shape))


def _random_run(seed, amplitude=0.1):
    shape = FourierShape(np.radians([0, 15, -15, 0, 40, 0]), 4, 12.0, 2)
    rest = shape.rest_rows()
    x = np.random.default_rng(seed).normal(size=shape.size) * amplitude
    return shape, x - np.linalg.pinv(rest) @ (rest @ x)


@pytest.fixture(scope="module")
def identified(prior, true_robot, regressor):
    shape, x = _random_run(10)
    return identify_dynamics(prior, regressor, [_log(true_robot, shape, x, 1)], SETTINGS)


def test_the_estimate_is_physical_and_predicts_a_run_it_has_not_seen(
        identified, prior, true_robot, regressor):
    for body in identified.bodies:
        spatial_inertia(identified.body(body.name))     # Drake accepts it (or raises)
    # The friction the true robot has, not the prior's (joints 1-3 differ by 10-30 %).
    assert np.allclose(identified.Fc, true_robot.friction.Fc, rtol=0.1)
    shape, x = _random_run(11)
    s = samples(_log(true_robot, shape, x, 2), SETTINGS)
    error = np.sqrt(np.mean((predict(identified, prior, regressor, s) - s.tau) ** 2, axis=0))
    prior_error = np.sqrt(np.mean((predict(dataclasses.replace(
        identified, pi=regressor.prior, Fc=prior.friction.over(6).Fc,
        Fv=prior.friction.over(6).Fv), prior, regressor, s) - s.tau) ** 2, axis=0))
    assert np.all(error[:3] < 0.03 * np.ptp(s.tau[:, :3], axis=0))
    assert np.all(error < 0.5 * prior_error)


def test_the_written_robot_file_is_the_estimate(identified, prior, regressor, tmp_path):
    """A plant built from the file identify-dynamics writes (its tool the
    payload) gives the estimate's torque."""
    path = tmp_path / "mine.yaml"
    path.write_text(identified_robot_text(DEFAULT_ROBOT_FILE, prior, identified, ["x"], []))
    mine = load_robot(path)
    assert not mine.wrist_assumed and len(mine.friction.Fc) == 6
    q, v, a = _states(np.random.default_rng(5), 60)
    v = np.where(np.abs(v) < 0.05, 0.05, v)
    expected = predict(identified, prior, regressor, Samples(q, v, a, np.zeros_like(q)))
    tau = GridDynamics(mine, 60, "arm6").inverse_dynamics(q, v, a) + friction_torque(
        mine.friction.over(6), v, FrictionModel.EXACT)
    assert np.abs(tau - expected).max() < 1e-6 * np.abs(expected).max()


@pytest.mark.parametrize("spoil, message", [
    (lambda log: dataclasses.replace(log, t=log.t[:500], q=log.q[:500], tau=log.tau[:500]),
     "needs at least"),
    (lambda log: dataclasses.replace(log, q=np.column_stack([log.q[:, :2], np.full(
        len(log.t), 0.3), log.q[:, 3:]])), "joint 3 moves"),
    (lambda log: dataclasses.replace(log, tau=np.column_stack([log.tau[:, :4], np.zeros(
        len(log.t)), log.tau[:, 5:]])), "tau5_Nm is all zeros"),
    (lambda log: dataclasses.replace(log, tau=np.column_stack([np.clip(
        log.tau[:, 0], -20, 20), log.tau[:, 1:]])), "clipped"),
    (lambda log: dataclasses.replace(log, tau=np.column_stack([log.tau[:, :1], np.where(
        np.arange(len(log.t))[:, None] == 100, 1200.0, log.tau[:, 1:2]), log.tau[:, 2:]])),
     r"tau2_Nm reaches 1200 N m, the drive's bound"),
    (lambda log: dataclasses.replace(log, **{f: np.delete(getattr(log, f), np.s_[3000:3100],
                                                           axis=0) for f in ("t", "q", "tau")}),
     "a gap of 0.404 s"),
])
def test_a_log_that_cannot_identify_is_refused_saying_why(prior, true_robot, spoil, message):
    shape, x = _random_run(12)
    with pytest.raises(UnidentifiableLogs, match=message):
        check_log(spoil(_log(true_robot, shape, x, 3)), prior, SETTINGS)


@pytest.mark.parametrize("edit, message", [
    (lambda rows: rows[:5] + [rows[5].replace(rows[5].split(",")[3], "nan", 1)] + rows[6:],
     "not a finite number"),
    (lambda rows: rows[:5] + [rows[4]] + rows[5:], "does not increase"),
    (lambda rows: [rows[0].replace("tau2_Nm", "torque2")] + rows[1:], "missing column"),
])
def test_an_unreadable_log_is_refused_in_one_line(true_robot, tmp_path, edit, message):
    shape, x = _random_run(13)
    path = tmp_path / "log.csv"
    write_dynamics_log(_log(true_robot, shape, x, 4), path)
    path.write_text("\n".join(edit(path.read_text().splitlines())) + "\n")
    with pytest.raises(IdentificationError, match=message):
        read_dynamics_log(path)


@pytest.mark.slow
def test_a_robot_never_seen_is_identified_from_a_two_minute_run(prior, regressor):
    """The whole loop on a perturbed "true robot": an excitation of 96 s
    executed in the Diagram and logged at 4 ms with 0.5 N m noise; the
    estimate predicts an unseen run's torque within 3 % (joints 1-3) and
    6 % (4-6) of each joint's range, and the energy of a six-axis glue lap
    planned with the shipped file within 1 % of the true robot's."""
    from irb_drake.execution.excitation_run import moved_robot, run_excitation
    from irb_drake.formats.settings_files import load_execution
    from irb_drake.formats.task_file import load_task
    from irb_drake.planning.optimiser.evaluation import evaluate_plan
    from irb_drake.planning.optimiser.search import plan
    from irb_drake.planning.studies.excitation import ExcitationProblem
    from irb_drake.robot.cell_collision import CellCollision
    from irb_drake.robot.plant import make_robot
    study = load_dynamics_study()
    task = load_task("circle_r15", model="arm6")
    tool = task.arm.tool.tool
    # Moved by a seed no setting was chosen on, the tool 0.2 kg heavier still.
    moved = moved_robot(load_robot(TRUE_ROBOT), 2026)
    true = dataclasses.replace(moved, payload_mass=moved.payload_mass + 0.2)
    e = study.excitation
    problem = ExcitationProblem(prior, Regressor(prior, tool, e.grid_points),
                                base_parameters(regressor, prior), CellCollision(
                                    prior, tool, task.arm.tool_radius, task.arm.cell.boxes), e)
    execution, sim = load_execution(), study.simulation

    def run(seed, periods):
        x = problem.random_feasible(np.random.default_rng(seed))
        shape = dataclasses.replace(problem.shape, periods=periods)
        return run_excitation(shape, x, lambda: make_robot(true, "arm6"), execution,
                              sim.log_period_s, sim.torque_noise_Nm, seed)
    identified = identify_dynamics(prior, regressor, [run(21, e.periods).log], SETTINGS)
    for body in identified.bodies:
        spatial_inertia(identified.body(body.name))
    from irb_drake.output.dynamics_report import torque_error
    unseen = run(22, 2)
    # Against the torque the true robot needed (the log's noise is no model error).
    s = samples(unseen.noiseless, SETTINGS)
    error = np.array(torque_error(predict(identified, prior, regressor, s), s,
                                  SETTINGS)["rms_percent_of_range"])
    assert np.all(error[:3] < 3.0) and np.all(error[3:] < 6.0), error

    lap = plan(task)
    true_tool = dataclasses.replace(tool, mass=true.payload_mass, com=true.payload_com)

    def energy(model, held):
        arm = dataclasses.replace(task.arm, tool=dataclasses.replace(task.arm.tool, tool=held))
        return evaluate_plan(dataclasses.replace(task, robot=model, arm=arm), lap.placement,
                             lap.coefficients).energy
    E_true = energy(true, true_tool)
    path = Path(tempfile.mkdtemp()) / "mine.yaml"
    path.write_text(identified_robot_text(DEFAULT_ROBOT_FILE, prior, identified, ["x"], []))
    E_identified = energy(load_robot(path), identified.tool(tool))
    assert abs(E_identified / E_true - 1) < 0.01
    assert abs(lap.energy / E_true - 1) > 0.1     # the shipped file is far off this robot


def test_every_result_repeats_what_its_robot_file_assumes(circle_r15_folder):
    """result.yaml lists the robot file's `assumed`: the borrowed friction and
    the placeholder wrist of the shipped file."""
    import yaml
    record = yaml.safe_load((circle_r15_folder / "result.yaml").read_text())
    assert record["assumed"] == list(load_robot().assumed)
    assert any("IRB 2400" in line for line in record["assumed"])


def test_a_weak_log_gives_a_physical_model_naming_what_it_could_not_see(
        prior, true_robot, regressor, identified):
    """Barely more than the least travel on every joint: the estimate is
    still physical, with no wild value, and names more poorly excited base
    parameters than a full run (they come from the prior)."""
    shape, x = _random_run(10, amplitude=0.05)
    log = _log(true_robot, shape, x, 5)
    assert np.all(np.degrees(np.ptp(log.q, axis=0)) > SETTINGS.min_travel_deg)
    weak = identify_dynamics(prior, regressor, [log], SETTINGS)
    total = sum(b.prior[0] for b in regressor.bodies)
    for body in weak.bodies:
        spatial_inertia(weak.body(body.name))
        assert 0 < weak.body(body.name)[0] < total
    assert len(weak.poorly_identified) > len(identified.poorly_identified)
    assert set(weak.poorly_identified) <= set(weak.base.names)



def test_the_regressor_s_gradient_is_its_finite_difference(prior):
    """Regressor.with_gradient's dY along a direction of the states against
    the central difference of Y (the excitation's criterion rests on it)."""
    from irb_drake.robot import dual
    tool = load_tool()
    small = Regressor(prior, tool, block=12)
    base = base_parameters(Regressor(prior, tool), prior)
    rng = np.random.default_rng(6)
    q, v, a = _states(rng, 12)
    grads = [rng.normal(size=(12, 6, 3)) for _ in range(3)]
    Y = small.with_gradient(*(dual.Dual(x, g) for x, g in zip((q, v, a), grads)),
                            base.independent)
    assert np.allclose(Y.value, small(q, v, a, base.independent), atol=1e-9)
    d, h = rng.normal(size=3), 1e-6
    ahead = small(*(x + h * g @ d for x, g in zip((q, v, a), grads)), base.independent)
    behind = small(*(x - h * g @ d for x, g in zip((q, v, a), grads)), base.independent)
    assert np.abs((ahead - behind) / (2 * h) - Y.grad @ d).max() < 1e-6 * np.abs(Y.grad @ d).max()


@pytest.mark.slow
def test_the_designed_run_is_three_times_better_conditioned_than_random_ones(prior, regressor):
    """A short design (16 grid points a period, 4 starts, 20 SNOPT
    iterations) against 50 random feasible runs of the same length on the
    same grid, random coefficients scaled as a whole to the limits; and
    never worse than its best start, a random run with each joint scaled to
    its own limits."""
    from irb_drake.formats.task_file import load_task
    from irb_drake.planning.studies.excitation import ExcitationProblem, design
    from irb_drake.robot.cell_collision import CellCollision
    task = load_task("circle_r15", model="arm6")
    tool = task.arm.tool.tool
    e = dataclasses.replace(load_dynamics_study().excitation, random_candidates=4,
                            max_iterations=20, grid_points=16)
    problem = ExcitationProblem(prior, Regressor(prior, tool, e.grid_points),
                                base_parameters(regressor, prior), CellCollision(
                                    prior, tool, task.arm.tool_radius, task.arm.cell.boxes), e)
    designed = design(problem)
    assert designed.excitation.margins.feasible
    assert designed.excitation.condition <= min(designed.scaled)
    rng = np.random.default_rng(99)
    plain = [problem.condition(problem.random_uniform(rng)) for _ in range(50)]
    assert 3.0 * designed.excitation.condition <= min(plain), (designed.excitation.condition,
                                                               min(plain))
