"""Friction identification: the simulated experiment's parameters recovered
from its noisy logs, gravity removed through the plant, a plan with the
identified file executing on that robot as planned, bad logs, the scripts."""

import dataclasses
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from irb_drake.execution.diagram import execute
from irb_drake.execution.friction_experiment import (
    plan_pieces,
    run_experiment,
)
from irb_drake.execution.identification import (
    LOG_BLOCK,
    IdentificationError,
    JointLog,
    friction_residual,
    identify,
    read_log,
    write_log,
)
from irb_drake.execution.motions import motions
from irb_drake.formats.robot_file import DEFAULT_ROBOT_FILE, load_robot, robot_file_text
from irb_drake.formats.settings_files import load_execution, load_friction_study
from irb_drake.planning.optimiser.evaluation import PlanRecord
from irb_drake.planning.optimiser.search import plan
from irb_drake.robot.cache import grid_dynamics
from irb_drake.robot.data import MODELS_DIR
from irb_drake.robot.dynamics import GridDynamics

ROOT = Path(__file__).resolve().parent.parent
TRUE_ROBOT = MODELS_DIR / "simulated_true_robot.yaml"   # a robot file with six friction rows
TOLERANCE = {"Fs": 0.02, "Fc": 0.02, "Fv": 0.02, "ws": 0.05}   # the issue's


@pytest.fixture(scope="module")
def settings():
    return load_friction_study()


@pytest.fixture(scope="module")
def experiment(model, settings):
    logs = run_experiment(model, settings.experiment)
    return logs, identify(model, logs, settings.identification)


def _true(settings, joint):
    e = settings.experiment
    return {"Fs": e.Fs[joint], "Fc": e.Fc[joint], "Fv": e.Fv[joint], "ws": e.ws[joint]}


def test_identification_recovers_the_simulated_robots_friction(model, settings, experiment):
    """Every parameter of every joint within 2 % (ws 5 %), for the fit of both
    directions and each direction alone; the data file's values are farther off."""
    _, result = experiment
    assert len(result.per_direction) == 6
    for fit in result.symmetric + result.per_direction:
        true = _true(settings, fit.joint)
        for name, tolerance in TOLERANCE.items():
            assert getattr(fit, name) == pytest.approx(true[name], rel=tolerance), (fit, name)
    before = model.friction
    for j in range(3):
        true = _true(settings, j)
        assert any(abs(getattr(before, n)[j] / true[n] - 1) > TOLERANCE[n] for n in TOLERANCE)


def test_each_run_is_one_speed_of_the_plan(settings, experiment):
    """Two runs per planned speed and joint, each at that speed within 0.1 %
    (the ends of a ramp inside the speed tolerance pull a run's mean a little)."""
    _, result = experiment
    speeds = settings.experiment.speeds
    for j in range(3):
        runs = [r for r in result.runs if r.joint == j]
        assert sorted(abs(r.speed) for r in runs) == pytest.approx(np.repeat(speeds, 2),
                                                                  rel=1e-3)


def test_the_plan_returns_each_joint_to_its_pose(settings):
    """Out and back at each speed: the plan's displacement sums to zero."""
    pieces = plan_pieces(settings.experiment)
    total = sum(p.at(p.start + p.duration)[0] for p in pieces)
    assert total == pytest.approx(0.0, abs=1e-12)


def test_gravity_is_removed_through_the_plant(model, dynamics):
    """A log at rest in random poses holding G(q) + 5 N m: the residual is
    5 N m, G from the one-arm plant (not the grid plant the residual uses)."""
    rng = np.random.default_rng(3)
    q = rng.uniform(model.q_lower[:3], model.q_upper[:3], (20, 3))
    tau = np.array([dynamics.gravity(qk) for qk in q]) + 5.0
    log = JointLog("rest", np.arange(20.0), q, np.zeros_like(q), tau)
    residual = friction_residual(GridDynamics(model, 8), log)
    assert residual == pytest.approx(np.full((20, 3), 5.0), abs=1e-9)


def test_plan_with_the_identified_file_executes_as_planned(task, model, settings, experiment,
                                                           tmp_path):
    """Planned with the identified friction and executed on the simulated
    robot, the energy per lap is within 1 % of the plan's; planned with the
    data file's friction instead, it is not."""
    logs, result = experiment
    path = tmp_path / "identified.yaml"
    path.write_text(robot_file_text(DEFAULT_ROBOT_FILE, result, [log.name for log in logs]))
    identified = load_robot(path)
    robot = dataclasses.replace(model, friction=settings.experiment.friction(model.friction))
    execution = load_execution()
    for planning_model, within in ((identified, True), (model, False)):
        planning_task = dataclasses.replace(task, robot=planning_model)
        optimum = plan(planning_task)
        record = PlanRecord(optimum.placement, optimum.coefficients, optimum.lap_time,
                            optimum.energy)
        motion = motions(planning_task, execution, record, 1, [])[0]
        done = execute(planning_task, execution, motion, robot_model=robot)
        error = abs(done.mean_energy_per_lap / motion.planned_energy - 1)
        assert bool(error < 0.01) == within, (planning_model is identified, error)


def test_bad_logs_are_one_clear_error(tmp_path, experiment):
    logs, _ = experiment
    good = tmp_path / "good.csv"
    write_log(logs[0], good)
    assert read_log(good).tau == pytest.approx(logs[0].tau, rel=1e-8)
    text = good.read_text().splitlines()
    cases = {
        "missing.csv": None,
        "nocolumn.csv": "\n".join([text[0].replace(",tau3_Nm", "")]
                                  + [r.rsplit(",", 1)[0] for r in text[1:]]),
        "word.csv": "\n".join(text[:5] + ["1,a,2,3,4,5,6,7,8,9"]),
        "backwards.csv": "\n".join([text[0], text[2], text[1]] + text[3:]),
    }
    messages = {"missing.csv": "file not found", "nocolumn.csv": "missing column(s) tau3_Nm",
                "word.csv": "not numeric", "backwards.csv": "t_s must increase"}
    for name, content in cases.items():
        if content is not None:
            (tmp_path / name).write_text(content + "\n")
        with pytest.raises(IdentificationError, match=re.escape(messages[name])):
            read_log(tmp_path / name)


def test_robot_file_keeps_the_data_files_comments_or_falls_back(tmp_path, experiment):
    logs, result = experiment
    names = [log.name for log in logs]
    text = robot_file_text(DEFAULT_ROBOT_FILE, result, names)
    assert "READING ADOPTED" in text      # a comment of the shipped file, kept
    plain = tmp_path / "plain.yaml"      # the same data without comments or flow style
    plain.write_text(yaml.safe_dump(yaml.safe_load(DEFAULT_ROBOT_FILE.read_text()),
                                    default_flow_style=False))
    six = tmp_path / "six.yaml"          # a file with the wrist's friction too
    six.write_text(TRUE_ROBOT.read_text())
    for base, out in ((DEFAULT_ROBOT_FILE, tmp_path / "a.yaml"), (plain, tmp_path / "b.yaml"),
                      (six, tmp_path / "c.yaml")):
        out.write_text(robot_file_text(base, result, names))
        identified = load_robot(out)
        friction = identified.friction
        assert friction.Fs[:3] == pytest.approx([f.Fs for f in result.symmetric], rel=1e-5)
        assert friction.ws[:3] == pytest.approx([f.ws for f in result.symmetric], rel=1e-5)
        # The borrowed friction is no longer listed as assumed; the wrist's rows are kept.
        assert not any("IRB 2400" in line for line in identified.assumed)
        assert len(friction.Fc) == len(load_robot(base).friction.Fc)


def _script(name, *args, cwd):
    return subprocess.run([sys.executable, str(ROOT / "scripts" / name), *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, timeout=600)


@pytest.mark.slow
def test_experiment_and_identification_scripts(tmp_path, settings):
    done = _script("friction_experiment.py", "--out", "exp", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    logs = sorted((tmp_path / "exp").glob("joint*.csv"))
    assert [p.name for p in logs] == ["joint1.csv", "joint2.csv", "joint3.csv"]
    # --out in a folder that does not exist yet: it is made.
    done = _script("identify_friction.py", *logs, "--out", "cell/robot.yaml", "--report", "fit",
                   cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    identified = load_robot(tmp_path / "cell" / "robot.yaml").friction
    for j in range(3):
        true = _true(settings, j)
        assert identified.Fc[j] == pytest.approx(true["Fc"], rel=0.02)
        assert identified.ws[j] == pytest.approx(true["ws"], rel=0.05)
    report = yaml.safe_load((tmp_path / "fit" / "friction_fit.yaml").read_text())
    assert [j["joint"] for j in report["joints"]] == [1, 2, 3]
    assert (tmp_path / "fit" / "friction_fit.png").is_file()
    # A file it did not write is never replaced; too few runs is bad input.
    foreign = tmp_path / "mine.yaml"
    foreign.write_text("my own notes\n")
    for args, message in (((*logs, "--out", foreign), "not written by identify_friction.py"),
                          ((logs[0], "--out", "other.yaml"), "joint 2: 0 steady runs")):
        bad = _script("identify_friction.py", *args, cwd=tmp_path)
        assert bad.returncode == 2 and message in bad.stderr, bad.stderr
        assert "Traceback" not in bad.stderr
    assert foreign.read_text() == "my own notes\n" and not (tmp_path / "other.yaml").exists()


def test_robot_file_keeps_every_comment_and_names_its_logs(tmp_path, experiment):
    """Every comment line of the data file is kept but the paragraph calling
    the friction values assumptions, which now names the logs; identified
    again, the file names only the newer logs."""
    logs, result = experiment
    shipped = DEFAULT_ROBOT_FILE.read_text().splitlines()
    text = robot_file_text(DEFAULT_ROBOT_FILE, result, ["a.csv", "b.csv"])
    assumptions = next(i for i, line in enumerate(shipped) if line.startswith("# ASSUMPTIONS"))
    friction = shipped.index("friction:")
    kept = [line.strip() for line in shipped[:assumptions] + shipped[friction:]
            if line.strip().startswith("#")]
    written = [line.strip() for line in text.splitlines()]
    assert all(comment in written for comment in kept)
    assert not any("ASSUMPTIONS" in line for line in written)
    assert any(line.startswith("# IDENTIFIED") and "a.csv, b.csv" in line for line in written)
    first = tmp_path / "first.yaml"
    first.write_text(text)
    again = robot_file_text(first, result, ["c.csv"])
    assert "c.csv" in again and "a.csv, b.csv" not in again.split("\n", 2)[2]
    assert load_robot(first).friction.Fs == pytest.approx([f.Fs for f in result.symmetric],
                                                          rel=1e-5)


@pytest.mark.parametrize("case, expected", [
    ("fast only", "the model needs runs at or below 0.02 rad/s"),
    ("torque zero", "no Coulomb friction"),
    ("torque negated", "no Coulomb friction"),
])
def test_logs_that_do_not_determine_the_model_are_refused(model, settings, experiment, case,
                                                          expected):
    """The simulated experiment's logs made to say too little: only the runs
    above 0.1 rad/s, the torque zeroed, the torque negated."""
    from irb_drake.execution.identification import UnidentifiableLogs
    logs, _ = experiment
    spoilt = []
    for log in logs:
        if case == "fast only":
            keep = np.all(np.abs(log.q_dot) < 1e-4, axis=1) | np.any(np.abs(log.q_dot) > 0.1,
                                                                      axis=1)
            spoilt.append(dataclasses.replace(log, t=log.t[keep], q=log.q[keep],
                                              q_dot=log.q_dot[keep], tau=log.tau[keep]))
        else:
            rigid = log.tau - friction_residual(grid_dynamics(model, LOG_BLOCK), log)
            friction = log.tau - rigid
            spoilt.append(dataclasses.replace(
                log, tau=rigid + (0.0 if case == "torque zero" else -1.0) * friction))
    with pytest.raises(UnidentifiableLogs, match=expected):
        identify(model, spoilt, settings.identification)
