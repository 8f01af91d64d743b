"""irb-drake excitation and identify-dynamics end to end, with small
settings: the files each writes, what they hold, and one line for what
cannot be done."""

import numpy as np
import pytest
import yaml

from irb_drake.execution.dynamics_identification import read_dynamics_log
from irb_drake.formats.robot_file import load_robot
from irb_drake.formats.settings_files import DEFAULT_DYNAMICS_FILE, load_dynamics_study
from irb_drake.formats.tool_file import load_tool
from irb_drake.robot.data import MODELS_DIR
from irb_drake.robot.dynamics import GridDynamics

from conftest import run_in_process
from rapid_grammar import parse

TRUE_ROBOT = MODELS_DIR / "simulated_true_robot.yaml"


def _small_settings(path):
    """dynamics.yaml with a short, coarse design (seconds, not a minute)."""
    raw = yaml.safe_load(DEFAULT_DYNAMICS_FILE.read_text())
    raw["excitation"].update(harmonics=3, periods=2, grid_points=12, check_points=200,
                             random_candidates=4, max_iterations=4)
    path.write_text(yaml.safe_dump(raw))
    return path


@pytest.fixture(scope="module")
def excitation(tmp_path_factory):
    folder = tmp_path_factory.mktemp("excitation")
    settings = _small_settings(folder / "dynamics.yaml")
    done = run_in_process("excitation.py", "--settings", settings, "--true-robot", TRUE_ROBOT,
                          "--out", folder / "run")
    assert done.returncode == 0, done.stderr
    return folder, settings


@pytest.mark.slow
def test_excitation_writes_a_run_the_arm_can_make_its_module_and_its_log(excitation):
    folder, settings = excitation
    run = folder / "run"
    study = load_dynamics_study(settings)
    record = yaml.safe_load((run / "excitation.yaml").read_text())
    rows = np.loadtxt(run / "excitation.csv", delimiter=",", skiprows=1)
    t, q, v = rows[:, 0], rows[:, 1:7], rows[:, 7:13]
    model = load_robot()
    # At rest at the pose at both ends, inside the ranges and the speeds asked.
    pose = np.radians(study.excitation.pose_deg)
    assert np.allclose(q[0], pose) and np.allclose(q[-1], pose, atol=1e-9)
    assert np.allclose(v[[0, -1]], 0.0, atol=1e-9)
    margin = np.radians(study.excitation.joint_margin_deg)
    assert np.all(q >= model.q_lower + margin - 1e-9) and np.all(q <= model.q_upper - margin + 1e-9)
    assert np.all(np.abs(v) <= study.excitation.speed_fraction * model.v_max + 1e-9)
    # The speeds are the positions' own (a finite difference of the file's q).
    assert np.allclose(np.gradient(q, t, axis=0)[1:-1], v[1:-1], atol=2e-3)
    # Never worse than the random runs it started from.
    assert record["condition_number"] <= record["random_runs"]["joints_scaled"][
        "best_condition_number"]
    module = parse((run / "excitation.mod").read_text())
    assert len(module.declarations) == record["rapid"]["targets"]
    # The module's targets, run in the Diagram, stay near the design: joints
    # 1-3 within the targets' chord bound and their tracking (0.03 deg).
    deviation = np.array(record["rapid"]["simulated_deviation_deg"])
    assert deviation.shape == (6,)
    assert np.all(deviation[:3] < study.excitation.rapid_chord_deg + 0.05)
    # The logged torque is the true robot's, not the prior's: the tool of the
    # true robot weighs 1.8 kg, the prior's glue gun 1.5.
    log = read_dynamics_log(run / "excitation_log.csv")
    assert log.q.shape[1] == 6 and abs(log.t[1] - log.t[0] - 0.004032) < 1e-9
    pose_rows = np.abs(log.t - log.t[0]) < 0.05
    held = GridDynamics(load_robot(TRUE_ROBOT), 1, "arm6").inverse_dynamics(
        log.q[pose_rows][:1], np.zeros((1, 6)), np.zeros((1, 6)))
    assert np.allclose(log.tau[pose_rows][:5].mean(axis=0), held[0], atol=1.0)


@pytest.mark.slow
def test_identify_dynamics_writes_a_robot_file_every_command_takes(excitation, tmp_path):
    folder, settings = excitation
    log = folder / "run" / "excitation_log.csv"
    out = tmp_path / "mine.yaml"
    done = run_in_process("identify_dynamics.py", log, "--validate", log, "--settings", settings,
                          "--out", out, "--report", tmp_path / "report")
    assert done.returncode == 0, done.stderr
    mine = load_robot(out)
    assert not mine.wrist_assumed and len(mine.friction.Fc) == 6
    # The tool file beside it: the prior's TCP, the estimate's mass (only its sum
    # with the links is determined: docs/method.md §7.2).
    tool, prior_tool = load_tool(tmp_path / "mine_tool.yaml"), load_tool()
    assert np.allclose(tool.X_flange_tcp.GetAsMatrix4(), prior_tool.X_flange_tcp.GetAsMatrix4())
    report = yaml.safe_load((tmp_path / "report" / "identification.yaml").read_text())
    assert len(report["base_parameters"]) == 36
    assert all(p["std"] >= 0 for p in report["base_parameters"])
    # A second run into the same file replaces it; a file it did not write it refuses.
    again = run_in_process("identify_dynamics.py", log, "--settings", settings, "--out",
                           MODELS_DIR / "irb1600_6_12.yaml", "--report", tmp_path / "r2")
    assert again.returncode == 2 and "refusing to replace" in again.stderr
    assert len(again.stderr.strip().splitlines()) == 1


def test_a_log_too_short_ends_with_one_line_and_exit_1(tmp_path):
    from irb_drake.execution.dynamics_identification import DynamicsLog, write_dynamics_log
    t = np.arange(0.0, 5.0, 0.004)
    q = 0.3 * np.sin(np.outer(t, np.arange(1, 7)))
    write_dynamics_log(DynamicsLog("short", t, q, 10 * q + 1.0), tmp_path / "short.csv")
    done = run_in_process("identify_dynamics.py", tmp_path / "short.csv", "--out",
                          tmp_path / "mine.yaml", "--report", tmp_path / "report")
    assert done.returncode == 1
    assert done.stderr.strip().count("\n") == 0 and "at least 20 s" in done.stderr
    assert not (tmp_path / "mine.yaml").exists()


@pytest.mark.parametrize("pose, message", [
    ("0,0,0,0,0", "expected six finite numbers"),
    ("0,0,0,0,nan,0", "expected six finite numbers"),
    ("0,0,0,0,120,0", "joint 5 at 120 deg is not within its range"),
])
def test_a_pose_the_run_cannot_start_from_is_refused_in_one_line(pose, message, tmp_path):
    done = run_in_process("excitation.py", "--pose-deg", pose, "--out", tmp_path / "run")
    assert done.returncode == 2
    # One line: the error (argparse's usage above it for an option it refuses).
    assert message in done.stderr.strip().splitlines()[-1]
    assert not (tmp_path / "run" / "excitation.csv").exists()
