"""Bad input of every family: each refused at once with one line naming what
is wrong (the field, the line, the limit), never computed on or half-written."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from irb_drake.execution.motions import plan_breaks
from irb_drake.formats.result_file import read_plan
from irb_drake.formats.robot_file import DEFAULT_ROBOT_FILE, load_robot
from irb_drake.formats.settings_files import DEFAULT_EXECUTION_FILE, load_execution
from irb_drake.formats.task_file import MAX_VERTICES, MAX_WAYPOINTS, TASKS_DIR, load_task
from irb_drake.output.files import OutputError, ResultFolder
from irb_drake.planning.optimiser.sweep import Backend, BackendError, Sweeper
from irb_drake.planning.problem.paths import PathError, Spline, _check_regular
from irb_drake.planning.problem.task import TaskError
from irb_drake.robot.typed_yaml import ConfigError

from conftest import run_in_process, set_field

CIRCLE = (TASKS_DIR / "circle_r15.yaml").read_text()


def _task(tmp_path, text, name="task.yaml"):
    path = tmp_path / name
    path.write_text(text) if isinstance(text, str) else path.write_bytes(text)
    return str(path)


def _refused(tmp_path, mutate, error=TaskError) -> str:
    raw = yaml.safe_load(CIRCLE)
    mutate(raw)
    with pytest.raises(error) as refused:
        load_task(_task(tmp_path, yaml.safe_dump(raw)))
    message = str(refused.value)
    assert "\n" not in message
    return message


# ---------------------------------------------------------------- text files


def test_a_byte_order_mark_is_read_and_a_non_utf8_byte_named_by_its_line(tmp_path):
    assert load_task(_task(tmp_path, b"\xef\xbb\xbf" + CIRCLE.encode())).name == "circle_r15"
    ascii_only = CIRCLE.encode("ascii", errors="replace").decode("ascii").splitlines()
    ascii_only.insert(3, "# caf\xe9")   # a Latin-1 comment on line 4
    with pytest.raises(TaskError, match=r"latin\.yaml: line 4: not UTF-8 text"):
        load_task(_task(tmp_path, "\n".join(ascii_only).encode("latin-1"), "latin.yaml"))

def test_a_key_given_twice_is_an_error_naming_its_line(tmp_path):
    text = CIRCLE + "\nlap_time_s: {min_s: 8.0, max_s: 9.0}\n"
    with pytest.raises(TaskError) as refused:
        load_task(_task(tmp_path, text))
    assert f"line {len(text.splitlines())}:" in str(refused.value)
    assert "duplicate key 'lap_time_s'" in str(refused.value)


def test_contour_csv_bytes_and_rows_the_csv_module_cannot_read(tmp_path):
    raw = yaml.safe_load(CIRCLE)
    raw["path"] = {"kind": "contour_csv", "file": "edge.csv", "tolerance_mm": 0.2}
    task = _task(tmp_path, yaml.safe_dump(raw))
    angles = np.linspace(0, 2 * np.pi, 60)
    rows = [f"{150 * np.cos(t):.3f},{100 * np.sin(t):.3f},0" for t in angles]
    (tmp_path / "edge.csv").write_bytes(("# x,y,z\n" + "\n".join(rows) + "\n").encode()
                                        .replace(b"# x", b"# \xe9 x"))
    with pytest.raises(TaskError, match=r"path\.file: .*line 1: not UTF-8"):
        load_task(task)
    (tmp_path / "edge.csv").write_text("x,y,z\n" + '"' + "1" * 200_000 + "\n")
    with pytest.raises(TaskError, match=r"path\.file: .*line 2: not a CSV row"):
        load_task(task)


# ------------------------------------------------------------ ranges, meaning


@pytest.mark.parametrize("field, value, named", [
    (["name"], "../escaped_by_name", "name: must be a plain identifier"),
    (["name"], "/tmp/absolute", "name: must be a plain identifier"),
    (["solver", "screen_samples"], 10 ** 9, "solver.screen_samples: must be in [1, 100000]"),
    (["solver", "report_grid_points"], 10 ** 8, "solver.report_grid_points: must be in"),
    (["solver", "check_factor"], 10 ** 6, "solver.check_factor: must be in [1, 100]"),
    (["solver", "grid_points"], 10 ** 6, "solver.grid_points: must be in [8, 2000]"),
    (["solver", "seed"], -1, "solver.seed: must be in [0,"),
    (["solver", "tolerance"], 1e300, "solver.tolerance: must be in [0.0, 0.01]"),
    (["profile", "order"], 26, "profile.order: must be <= 25, got 26 (more fourier"),
    (["profile"], {"kind": "spline", "order": 201}, "profile.order: must be <= 200"),
])
def test_a_value_no_real_robot_or_computer_allows_is_refused(tmp_path, field, value, named):
    assert named in _refused(tmp_path, set_field(field, value))


@pytest.mark.parametrize("field, value, named", [
    (["controller", "kp_1_s2"], [1e12] * 3, "controller.kp_1_s2[0]: must be in [0.0, 1000000.0]"),
    (["controller", "period_s"], 100.0, "controller.period_s: must be in [0.0001, 0.1]"),
    (["controller", "delay_samples"], 100_000, "controller.delay_samples: must be in [0, 50]"),
    (["simulation", "log_period_s"], 1e-9, "simulation.log_period_s: must be in [0.0001, 1.0]"),
    (["baseline", "ramp_time_s"], 1e6, "baseline.ramp_time_s: must be in [0.001, 60.0]"),
    (["simulation", "simulator", "accuracy"], 1e-300,
     "simulation.simulator.accuracy: must be in [1e-10, 0.1]"),
    (["simulation", "simulator", "max_step_size"], 1e-12,
     "simulation.simulator.max_step_size: must be in [1e-05, 1.0]"),
    (["simulation", "simulator", "integration_scheme"], "leapfrog",
     "simulation.simulator.integration_scheme: must be one of"),
    (["simulation", "simulator", "max_step_s"], 0.01,
     "simulation.simulator.max_step_s: unknown field (one of integration_scheme, max_step_size"),
    (["simulation", "accuracy"], 1e-4,
     "simulation.accuracy: now simulation.simulator.accuracy (this file is of an earlier"),
])
def test_execution_settings_no_controller_or_computer_has_are_refused(tmp_path, field, value,
                                                                      named):
    raw = yaml.safe_load(DEFAULT_EXECUTION_FILE.read_text())
    set_field(field, value)(raw)
    (tmp_path / "execution.yaml").write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError) as refused:
        load_execution(tmp_path / "execution.yaml")
    assert named in str(refused.value) and "\n" not in str(refused.value)


def test_gains_that_make_the_delayed_loop_unstable_are_refused_with_a_kd_that_is_not(tmp_path):
    raw = yaml.safe_load(DEFAULT_EXECUTION_FILE.read_text())
    # Kd 80 on joint 2: critically damped without the delay.
    raw["controller"]["kd_1_s"] = [40.0, 80.0, 40.0, 40.0, 40.0, 40.0]
    (tmp_path / "execution.yaml").write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError) as refused:
        load_execution(tmp_path / "execution.yaml")
    message = str(refused.value)
    assert "controller.kd_1_s[1]: kp_1_s2 1600 and kd_1_s 80" in message
    assert "unstable (spectral radius 1.0022 > 0.99)" in message
    # The Kd it names is accepted.
    hinted = float(message.split("kd_1_s[1] = ")[1].split()[0])
    raw["controller"]["kd_1_s"][1] = hinted
    (tmp_path / "execution.yaml").write_text(yaml.safe_dump(raw))
    assert load_execution(tmp_path / "execution.yaml").controller.kd_1_s[1] == hinted


def test_too_many_points_are_refused_before_any_work(tmp_path):
    def polygon(raw):
        angles = np.linspace(0, 2 * np.pi, MAX_VERTICES + 1, endpoint=False)
        raw["path"] = {"kind": "rounded_polygon", "corner_radius_mm": 0.1,
                       "vertices_mm": [[float(150 * np.cos(t)), float(100 * np.sin(t))]
                                       for t in angles]}
    assert f"more than {MAX_VERTICES}" in _refused(tmp_path, polygon)

    def spline(raw):
        angles = np.linspace(0, 2 * np.pi, MAX_WAYPOINTS + 1, endpoint=False)
        raw["path"] = {"kind": "spline",
                       "waypoints_mm": [[float(150 * np.cos(t)), float(100 * np.sin(t))]
                                        for t in angles]}
    assert f"more than {MAX_WAYPOINTS}" in _refused(tmp_path, spline)


def test_a_spline_through_points_on_one_line_is_no_loop(tmp_path):
    """Five collinear waypoints: the spline is a line walked out and back."""
    def line(raw):
        raw["path"] = {"kind": "spline",
                       "waypoints_mm": [[-100, 0], [-50, 0], [0, 0], [50, 0], [100, 0]]}
    assert "path.waypoints_mm: the spline turns back on itself" in _refused(tmp_path, line)


def test_a_curve_far_from_the_points_it_joins_is_refused():
    """The stray check, against points the curve does not pass: a 150 x 100 mm
    ellipse's spline held to the same points 1 m above it (their largest gap
    is 110 mm, the curve 1 m or more from them everywhere); held to its own
    points, it passes."""
    angles = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    points = np.c_[0.15 * np.cos(angles), 0.1 * np.sin(angles), np.zeros(8)]
    spline = Spline(points)
    _check_regular(spline, "waypoints", points)
    with pytest.raises(PathError, match=r"strays 100\d mm from points \d and \d \(more "
                       r"than 2 x the points' largest gap, 110 mm\)"):
        _check_regular(spline, "waypoints", points + [0.0, 0.0, 1.0])


def test_a_contour_tolerance_as_large_as_the_contour_is_refused(tmp_path):
    angles = np.linspace(0, 2 * np.pi, 80)
    (tmp_path / "edge.csv").write_text("\n".join(
        f"{300 * np.cos(t):.3f},{200 * np.sin(t):.3f},0" for t in angles) + "\n")

    def loose(raw):
        raw["path"] = {"kind": "contour_csv", "file": str(tmp_path / "edge.csv"),
                       "tolerance_mm": 1e6}
    message = _refused(tmp_path, loose)
    assert "path.tolerance_mm" in message and "of the contour's size (721 mm)" in message


def _robot(tmp_path, mutate) -> str:
    raw = yaml.safe_load(DEFAULT_ROBOT_FILE.read_text())
    mutate(raw)
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(raw))
    return str(path)


def test_a_dh_table_the_closed_form_does_not_solve_is_refused(tmp_path):
    """Joint 1's alpha at 90 deg: the plant and the closed-form FK part by metres."""
    with pytest.raises(ConfigError, match=r"joints: the DH table is not of the arm"):
        load_robot(_robot(tmp_path, lambda raw: raw["joints"][0].update(alpha_deg=90.0)))


def test_a_robot_without_the_watched_collision_boxes_is_refused(tmp_path):
    with pytest.raises(ConfigError, match=r"collision\.boxes: no box for base_link"):
        load_robot(_robot(tmp_path, lambda raw: raw["collision"].update(boxes=[])))
    with pytest.raises(ConfigError, match=r"collision\.boxes: no box for link_2"):
        load_robot(_robot(tmp_path, lambda raw: raw["collision"].update(
            boxes=[b for b in raw["collision"]["boxes"] if b["link"] != "link_2"])))


# ------------------------------------------------------------- command line


def test_a_negative_seed_an_empty_scheduler_and_endless_laps_are_bad_input(tmp_path):
    done = run_in_process("optimize.py", "--seed", "-1", "--out", tmp_path / "out")
    assert done.returncode == 2 and "argument --seed: must be in [0, 4294967295], got -1" in done.stderr
    assert not (tmp_path / "out").exists()
    with pytest.raises(BackendError, match="not a scheduler's address"):
        Sweeper(Backend(scheduler=""))
    # Laps by the hundred thousand would simulate for days without a word.
    done = run_in_process("simulate.py", "--laps", "100000", "--result", tmp_path / "none")
    assert done.returncode == 2 and "argument --laps: must be <= 100, got 100000" in done.stderr


def _square(x):
    return x * x


def test_a_sweep_never_starts_more_workers_than_jobs():
    with Sweeper(Backend(jobs=8)) as sweeper:
        assert sweeper.map(_square, [(3,), (4,)]) == [9, 16]
        assert sweeper._workers == 2
        assert sweeper.map(_square, [(k,) for k in range(5)]) == [k * k for k in range(5)]
        assert sweeper._workers == 5   # a larger sweep gets a larger pool, never above --jobs


# ------------------------------------------------------------------ outputs


def test_an_output_under_a_file_is_refused_before_work(tmp_path):
    (tmp_path / "file").write_text("mine")
    with pytest.raises(OutputError, match="is a file, not a folder"):
        ResultFolder(tmp_path / "file" / "plan" / "deeper").check()
    assert (tmp_path / "file").read_text() == "mine"


def _result(tmp_path, task, **changes) -> Path:
    """A result.yaml of ``task`` at the reference plan, fields changed."""
    from irb_drake.planning.problem.placement import Placement, placement_record

    from conftest import REFERENCE_PLACEMENT
    from irb_drake.planning.problem.profiles import periodic_grid, sample
    coefficients = changes.get("coefficients", [1.4, 0.0, -0.29, 0.06, 0.03])
    # The lap time these coefficients give (by hand: 9.865 s), as a plan records it.
    lap = sample(task.profile.basis(periodic_grid(task.solver.report_grid_points)),
                 coefficients).lap_time if len(coefficients) == task.profile.order else 10.0
    record = {"task_file": str(Path(task.source).resolve()),
              "placement": placement_record(Placement(**REFERENCE_PLACEMENT)),
              "coefficients": coefficients, "lap_time_s": float(lap),
              "energy_J": 52.0, **changes}
    folder = tmp_path / "result"
    folder.mkdir(exist_ok=True)
    (folder / "result.yaml").write_text(yaml.safe_dump(record))
    return folder


def test_a_hand_edited_or_mixed_up_result_is_refused(tmp_path, task):
    assert len(read_plan(_result(tmp_path, task), task).coefficients) == 5
    with pytest.raises(ConfigError, match="3 coefficients, but the task's profile has 5"):
        read_plan(_result(tmp_path, task, coefficients=[1.0, 0.0, 0.0]), task)
    with pytest.raises(ConfigError, match="must be finite"):
        read_plan(_result(tmp_path, task, lap_time_s=float("nan")), task)
    rectangle = load_task("rectangle_glue")
    with pytest.raises(ConfigError, match=r"the plan of .*circle_r15\.yaml, not of .*rectangle"):
        read_plan(_result(tmp_path, task), rectangle)
    # Edited after planning: a lap time the coefficients do not give, a profile
    # that stops, a variable the task holds fixed moved, one outside its range.
    with pytest.raises(ConfigError, match=r"lap_time_s: 1 s, but the coefficients give 9.8"):
        read_plan(_result(tmp_path, task, lap_time_s=1.0), task)
    with pytest.raises(ConfigError, match=r"coefficients: the profile stops or reverses"):
        read_plan(_result(tmp_path, task, coefficients=[1.4, 0.0, 1.2, 0.0, 0.0],
                          lap_time_s=10.0), task)
    from irb_drake.planning.problem.placement import Placement, placement_record

    from conftest import REFERENCE_PLACEMENT
    for changed, named in ((dict(gamma=np.radians(80)), r"placement\.gamma_deg: 80, but the "
                                                        r"task holds it at 0"),
                           (dict(alpha=np.radians(120)), r"placement\.alpha_deg: 120 is "
                                                         r"outside the task's range")):
        moved = placement_record(Placement(**(REFERENCE_PLACEMENT | changed)))
        with pytest.raises(ConfigError, match=named):
            read_plan(_result(tmp_path, task, placement=moved), task)


def test_a_result_that_breaks_a_limit_says_which(tmp_path, task):
    """The reference plan keeps every limit; the same profile flat at its centre
    leaves the joint range."""
    from irb_drake.planning.problem.placement import Placement, placement_record

    from conftest import REFERENCE_PLACEMENT
    assert plan_breaks(task, read_plan(_result(tmp_path, task), task)) == ({}, {})
    flat = placement_record(Placement(**dict(REFERENCE_PLACEMENT, alpha=0.0)))
    broken, _ = plan_breaks(task, read_plan(_result(tmp_path, task, placement=flat), task))
    assert "joint_range" in broken and broken["joint_range"].max_violation > 0.01


# ---------------------------------------------------------------- big data


def test_a_dense_scan_is_fitted_to_its_averages_and_held_to_every_point():
    """20 000 noisy points (0.02 mm) around a 300 x 200 mm ellipse within
    0.2 mm: the fit has MAX_FIT_POINTS pieces, and every point -- checked
    here against the curve sampled every 5 um -- lies within the tolerance."""
    from irb_drake.planning.problem.paths import Contour
    count = 20_000
    theta = np.linspace(0, 2 * np.pi, count, endpoint=False)
    rng = np.random.default_rng(5)
    points = np.column_stack([0.15 * np.cos(theta), 0.1 * np.sin(theta), 0 * theta])
    points[:, :2] += rng.normal(0.0, 2e-5, (count, 2))
    contour = Contour(points, 2e-4)
    assert contour.curve.pieces == Contour.MAX_FIT_POINTS
    dense = contour.local(np.linspace(0, 2 * np.pi, int(contour.length() / 5e-6),
                                      endpoint=False)).p
    check = points[rng.choice(count, 500, replace=False)]
    nearest = np.array([np.min(np.linalg.norm(dense - p, axis=1)) for p in check])
    assert nearest.max() <= 2e-4 + 1e-6
    assert nearest.max() <= contour.fit_deviation + 1e-6
    # The fit follows the shape, not the noise: its length is the ellipse's.
    assert contour.length() == pytest.approx(0.7933, rel=2e-3)


def test_a_plan_the_arm_cannot_make_is_not_executed_or_exported_unless_asked(
        tmp_path, circle_r15_folder):
    """circle_r15's plan edited flat (alpha 0 at its centre: joint 3 leaves
    its range): simulate, export-rapid and compare refuse it in one line
    naming the limit, exit 2, writing nothing; simulate --allow-infeasible
    executes it and execution.yaml records what it breaks and by how much
    (the dense check's own figure); export-rapid --allow-infeasible writes."""
    from conftest import copy_results, run_in_process

    from irb_drake.execution.motions import plan_breaks
    out = copy_results(circle_r15_folder, tmp_path / "circle")
    raw = yaml.safe_load((out / "result.yaml").read_text())
    raw["placement"]["alpha_deg"] = 0.0
    (out / "result.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    before = sorted(p.name for p in out.iterdir())
    for script in ("simulate.py", "export_rapid.py", "compare.py"):
        done = run_in_process(script, "--result", out)
        assert done.returncode == 2, (script, done.stderr)
        assert done.stderr.count("\n") == 1 and "the plan breaks joint_range by" in done.stderr
        assert "--allow-infeasible" in done.stderr
        assert sorted(p.name for p in out.iterdir()) == before
    task = load_task("circle_r15")
    broken, _ = plan_breaks(task, read_plan(out, task))
    done = run_in_process("simulate.py", "--result", out, "--allow-infeasible")
    assert done.returncode == 0, done.stderr
    recorded = yaml.safe_load((out / "execution" / "execution.yaml").read_text())["plan_breaks"]
    assert set(recorded) == set(broken)
    assert recorded["joint_range"]["value"] == pytest.approx(
        broken["joint_range"].max_violation) and recorded["joint_range"]["unit"] == "rad"
    assert run_in_process("export_rapid.py", "--result", out,
                          "--allow-infeasible").returncode == 0


def test_a_result_whose_robot_or_tool_file_changed_since_is_refused(tmp_path):
    """result.yaml records its task, robot and tool files by content: with the
    tool file edited after planning (1.5 kg -> 6 kg), or the robot file,
    export-rapid and simulate refuse the plan in one line naming the file
    (they would write a 6 kg tooldata beside the 1.5 kg plan, or measure it
    against another robot: here a 2 kg payload), exit 2, writing nothing;
    as planned, they run."""
    import shutil

    from conftest import run_in_process

    from irb_drake.robot.data import MODELS_DIR
    for name in ("irb1600_6_12.yaml", "glue_gun_1_5kg.yaml"):
        shutil.copy(MODELS_DIR / name, tmp_path / name)
    task = tmp_path / "glued.yaml"
    task.write_text("name: glued\npath: {kind: circle, radius_mm: 150.0}\n"
                    "lap_time_s: {min_s: 9.0, max_s: 10.0}\nmodel: arm6\n"
                    "robot_file: irb1600_6_12.yaml\ntool: {file: glue_gun_1_5kg.yaml}\n"
                    "solver: {starts: 1, screen_samples: 100, grid_points: 24, "
                    "refine_grid_points: 40, report_grid_points: 401}\n")
    out = tmp_path / "out"
    assert run_in_process("optimize.py", "--task", task, "--out", out).returncode == 0
    recorded = yaml.safe_load((out / "result.yaml").read_text())["inputs"]
    assert set(recorded) == {"task_file", "robot_file", "tool_file"}
    assert run_in_process("export_rapid.py", "--task", task, "--result", out).returncode == 0
    for file, old, new in (("glue_gun_1_5kg.yaml", "mass_kg: 1.5", "mass_kg: 6.0"),
                           ("irb1600_6_12.yaml", "  mass_kg: 0.0", "  mass_kg: 2.0")):
        text = (tmp_path / file).read_text()
        assert old in text
        (tmp_path / file).write_text(text.replace(old, new, 1))
        before = sorted(p.name for p in out.iterdir())
        for script in ("export_rapid.py", "simulate.py"):
            done = run_in_process(script, "--task", task, "--result", out)
            role = "tool file" if "gun" in file else "robot file"
            assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
            assert f"planned from another {role}" in done.stderr and file in done.stderr
            assert sorted(p.name for p in out.iterdir()) == before
        (tmp_path / file).write_text(text)


def test_a_profile_of_more_terms_than_plan_in_minutes_is_refused_on_the_command_line_too(
        tmp_path):
    """--profile fourier:100 (which planned for 144 s) gets the task file's
    one line, exit 2, before any work."""
    from conftest import run_in_process
    done = run_in_process("optimize.py", "--profile", "fourier:100", "--out", tmp_path / "out")
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        "error: profile.order: must be <= 25, got 100 (more fourier coefficients take minutes "
        "to plan; for finer detail, a spline profile)"]
    assert not (tmp_path / "out").exists()

