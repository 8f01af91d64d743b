"""The command-line entry points: outputs, exit codes, bad input."""

import csv
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from irb_drake.formats.task_file import TASKS_DIR

from conftest import copy_results, run_in_process, set_field

ROOT = Path(__file__).resolve().parent.parent


def run(script, *args, cwd=None):
    return subprocess.run([sys.executable, str(ROOT / "scripts" / script), *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, timeout=600)


def _task_file(tmp_path, mutate, name="task.yaml"):
    raw = yaml.safe_load((TASKS_DIR / "circle_r15.yaml").read_text())
    mutate(raw)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(raw))
    return path


def _small(raw):
    raw["solver"].update(starts=2, grid_points=20, refine_grid_points=30,
                         report_grid_points=601)


@pytest.fixture(scope="module")
def optimised(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("opt")
    task = _task_file(tmp, _small)
    out = tmp / "results" / "small"
    done = run("optimize.py", "--task", task, "--out", out, "--jobs", 2)
    return done, out, task


def test_optimize_writes_consistent_results(optimised):
    done, out, _ = optimised
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0].startswith("screening")
    for k in (1, 2):   # each start labels the optimiser's cost as such
        (line,) = [x for x in lines if x.startswith(f"start {k}/2")]
        assert "optimiser cost" in line and "penalised friction" in line
    assert any(x.startswith("refinement") and "optimiser cost" in x for x in lines)
    assert any(x.startswith("true energy") and "true friction" in x for x in lines)
    assert any(x.startswith("dense check") for x in lines)
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [".irb_drake", "result.yaml", "trajectory.csv", "path_3d.png", "joints.png",
         "torque.png", "power.png"])
    result = yaml.safe_load((out / "result.yaml").read_text())
    assert result["feasible"] is True
    assert result["power_model"]["name"] == "abs_per_joint"
    assert len(result["solver"]["starts"]) == 2
    # The delivered plan is the least true energy of its candidates, none
    # above the best constant-speed lap of the window.
    assert result["optimiser_friction"] == "true_energy"
    candidates = result["candidates_J"]
    assert result["energy_J"] == pytest.approx(candidates[result["delivered"]], rel=1e-12)
    assert result["energy_J"] == pytest.approx(min(candidates.values()), rel=1e-12)
    assert result["energy_J"] <= result["best_constant_speed"]["energy_J"]
    # The energy of result.yaml (report grid) against the table (check grid):
    # integral of sum |tau_j q_dot_j| dt from trajectory.csv, t periodic.
    with open(out / "trajectory.csv") as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["t_s"]) for r in rows] + [result["lap_time_s"]])
    P = np.array([sum(abs(float(r[f"power{j}_W"])) for j in (1, 2, 3)) for r in rows])
    P = np.append(P, P[0])
    energy = np.sum(0.5 * (P[1:] + P[:-1]) * np.diff(t))
    assert energy == pytest.approx(result["energy_J"], rel=2e-3)
    assert sum(result["energy_per_joint_J"]) == pytest.approx(result["energy_J"], rel=1e-9)


def _evaluate_args(result):
    p = result["placement"]
    return ["--alpha-deg", p["alpha_deg"], "--x-c", p["x_c_m"], "--z-c", p["z_c_m"],
            "--coefficients", ",".join(repr(a) for a in result["coefficients"])]


def test_evaluate_exit_codes(optimised):
    _, out, task = optimised
    result = yaml.safe_load((out / "result.yaml").read_text())
    ok = run_in_process("evaluate.py", "--task", task, *_evaluate_args(result))
    assert ok.returncode == 0, ok.stdout + ok.stderr
    energy = float(ok.stdout.split("energy (true)")[1].split()[0])
    assert energy == pytest.approx(result["energy_J"], rel=1e-3)
    # Twice as fast: the lap time window is missed.
    fast = dict(result, coefficients=[2 * a for a in result["coefficients"]])
    slow = run_in_process("evaluate.py", "--task", task, *_evaluate_args(fast))
    assert slow.returncode == 1 and "lap_time" in slow.stdout and "VIOLATED" in slow.stdout
    far = dict(result, placement=dict(result["placement"], x_c_m=2.0))
    unreachable = run_in_process("evaluate.py", "--task", task, *_evaluate_args(far))
    assert unreachable.returncode == 2
    assert "out of reach" in unreachable.stderr and "Traceback" not in unreachable.stderr


BAD_TASKS = {
    "unknown key": (set_field(["solver", "speedup"], 2), "solver.speedup"),
    "wrong type": (set_field(["lap_time_s", "max_s"], "ten"), "lap_time_s.max_s"),
    "radius not positive": (set_field(["path", "radius_mm"], 0.0), "path.radius_mm: must be"),
    "polygon crossing itself": (set_field(["path"], {
        "kind": "rounded_polygon", "corner_radius_mm": 10.0,
        "vertices_mm": [[0, 0], [200, 200], [200, 0], [0, 200]]}),
        "path.vertices_mm: the polygon crosses itself"),
    "t_min above t_max": (set_field(["lap_time_s", "min_s"], 11.0), "lap_time_s.min_s"),
    "fixed placement out of reach": (
        lambda raw: raw.setdefault("placement", {}).update(x_c_m={"free": False, "value": 1.45}),
        "placement.x_c_m"),
    "NaN": (set_field(["placement", "alpha_deg", "upper"], float("nan")),
            "placement.alpha_deg.upper"),
    "empty window": (lambda raw: raw.update(lap_time_s={"min_s": 70.0, "max_s": 80.0}),
                     "lap_time_s"),
    "unknown solver": (set_field(["solver", "name"], "fmincon"), "solver.name"),
    "unknown objective": (set_field(["objective"], "cost"), "objective: must be one of"),
    "unknown profile kind": (set_field(["profile", "kind"], "chebyshev"), "profile.kind"),
    "spline of three knots": (set_field(["profile"], {"kind": "spline", "order": 3}),
                              "profile.order: must be >= 4"),
    "spline grid too coarse": (set_field(["profile"], {"kind": "spline", "order": 24}),
                               "solver.grid_points: must be >= 60 for a spline profile"),
    "start box outside bounds": (set_field(["placement", "z_c_m", "start_upper"], 2.0),
                                 "placement.z_c_m.start_upper"),
    "clearance beyond the query": (set_field(["collision", "clearance_mm"], 150.0),
                                   "collision.clearance_mm: must be < 150"),
}


@pytest.mark.parametrize("case", sorted(BAD_TASKS) + ["missing file"])
def test_bad_task_exits_2_naming_the_field_and_leaves_results(tmp_path, case):
    results = tmp_path / "results" / "circle"
    results.mkdir(parents=True)
    (results / ".irb_drake").write_text("an earlier run's folder\n")
    (results / "result.yaml").write_text("earlier: result\n")
    if case == "missing file":
        task, field = tmp_path / "absent.yaml", "absent.yaml"
    else:
        mutate, field = BAD_TASKS[case]
        task = _task_file(tmp_path, mutate)
    done = run_in_process("optimize.py", "--task", task, "--out", results, "--starts", 1)
    assert done.returncode == 2, done.stdout + done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and field in lines[0]
    assert [p.name for p in (tmp_path / "results").iterdir()] == ["circle"]
    assert sorted(p.name for p in results.iterdir()) == [".irb_drake", "result.yaml"]
    assert (results / "result.yaml").read_text() == "earlier: result\n"


@pytest.fixture(scope="module")
def simulated(optimised):
    _, out, task = optimised
    done = run("simulate.py", "--task", task, "--result", out)
    return done, out, task


def test_simulate_writes_execution(simulated):
    done, out, _ = simulated
    assert done.returncode == 0, done.stderr
    # Flat around the plan's centre the arm cannot go (joint 3 leaves its
    # range): one line says so, and the least-energy flat placement it can
    # make runs instead.
    (line,) = [x for x in done.stdout.splitlines() if x.startswith("abb_horizontal:")]
    assert "not a motion the arm can make" in line and "joint_range" in line
    files = sorted(p.name for p in (out / "execution").iterdir())
    assert files == [".irb_drake", "execution.png", "execution.yaml",
                     "log_abb_horizontal_least_energy.csv", "log_abb_same_plane.csv",
                     "log_optimised.csv"]
    report = yaml.safe_load((out / "execution" / "execution.yaml").read_text())
    assert list(report["motions"]) == ["optimised", "abb_same_plane",
                                       "abb_horizontal_least_energy"]
    for motion in report["motions"].values():
        assert motion["rms_tcp_error_mm"] <= 1.0
        assert motion["laps_completed"] == 1
        assert motion["executed_energy_per_lap_J"][0] == pytest.approx(
            motion["planned_energy_J"], rel=0.05)
        assert sum(motion["executed_energy_per_joint_J"][0]) == pytest.approx(
            motion["executed_energy_per_lap_J"][0], rel=1e-9)
        assert motion["torque_bound_exceeded"] is False


# A placement that keeps every circle_r15 limit (conftest.REFERENCE_PLACEMENT),
# as a cell's current one; and flat at the same centre, which the arm cannot make.
CURRENT = "alpha_deg=37.24,beta_deg=0,gamma_deg=0,x_c_m=0.65,y_c_m=0,z_c_m=0.42"


@pytest.mark.slow
def test_compare_table(simulated):
    _, out, task = simulated
    done = run_in_process("compare.py", "--task", task, "--result", out, "--current", CURRENT,
                          "--robustness", 2, "--jobs", 1)
    assert done.returncode == 0, done.stderr
    table = yaml.safe_load((out / "comparison.yaml").read_text())
    rows = table["motions"]
    result = yaml.safe_load((out / "result.yaml").read_text())
    # Only motions the arm can make, each with its placement and lap time.
    assert list(rows) == ["optimised", "abb_same_plane", "abb_horizontal_least_energy",
                          "current_cell"]
    assert rows["optimised"]["placement"] == pytest.approx(result["placement"])
    assert rows["current_cell"]["placement"]["x_c_m"] == pytest.approx(0.65)
    flat = rows["abb_horizontal_least_energy"]["placement"]
    assert flat["alpha_deg"] == 0.0 and flat["gamma_deg"] == 0.0
    broken = table["infeasible_baselines"]["abb_horizontal"]
    assert {"joint_range", "reach"} <= set(broken["breaks"])
    assert broken["placement"]["alpha_deg"] == 0.0
    assert broken["placement"]["x_c_m"] == pytest.approx(result["placement"]["x_c_m"])
    settings = yaml.safe_load((ROOT / "irb_drake" / "execution" / "execution.yaml").read_text())
    eco = settings["economics"]
    for kind in ("planned", "executed"):
        opt = rows["optimised"][kind]
        # The baselines run at the plan's own lap time (the default setting).
        for base in ("abb_same_plane", "abb_horizontal_least_energy", "current_cell"):
            assert rows[base]["lap_time_s"] == pytest.approx(result["lap_time_s"])
            saving = table["savings_percent"][f"vs_{base}"]
            assert saving[f"{kind}_per_lap"] == pytest.approx(
                100 * (1 - opt["energy_J"] / rows[base][kind]["energy_J"]))
            assert saving[f"{kind}_per_second"] == pytest.approx(
                100 * (1 - opt["power_W"] / rows[base][kind]["power_W"]))
        assert "vs_abb_horizontal" not in table["savings_percent"]
        # Yearly figures from the motion's own mean power: W x h / 1000 = kWh.
        assert opt["power_W"] == pytest.approx(opt["energy_J"] / opt["lap_time_s"])
        kwh = opt["power_W"] * eco["operating_hours_per_year"] / 1000
        assert opt["yearly_energy_kWh"] == pytest.approx(kwh)
        assert opt["yearly_cost_NOK"] == pytest.approx(kwh * eco["price_nok_per_kwh"])
        assert opt["yearly_co2_kg"] == pytest.approx(kwh * eco["co2_kg_per_kwh"])
        # The waterfall: flat -> placement -> profile, each step a motion above,
        # the steps adding up to the saving against the flat baseline.
        fall = table["waterfall"][kind]
        assert [r["motion"] for r in fall["steps"]] == [
            "abb_horizontal_least_energy", "abb_same_plane", "optimised"]
        assert sum(r["saving_J"] for r in fall["steps"][1:]) == pytest.approx(
            fall["total"]["saving_J"])
        assert sum(r["saving_percent_per_lap"] for r in fall["steps"][1:]) == pytest.approx(
            table["savings_percent"]["vs_abb_horizontal_least_energy"][f"{kind}_per_lap"])
        assert sum(r["saving_percent_per_second"] for r in fall["steps"][1:]) == pytest.approx(
            table["savings_percent"]["vs_abb_horizontal_least_energy"][f"{kind}_per_second"])
    # The Monte Carlo of the compared motions: each saving's spread.
    rob = table["robustness"]
    assert rob["samples"] == 2
    assert set(rob["savings_percent"]) == {
        f"vs_{b}_{q}" for b in ("abb_same_plane", "abb_horizontal_least_energy", "current_cell")
        for q in ("energy_per_lap", "energy_per_second")}
    for row in rob["savings_percent"].values():
        assert row["p5"] <= row["mean"] <= row["p95"]
    assert (out / "comparison.png").is_file()
    assert "savings vs_abb_horizontal_least_energy" in done.stdout
    assert "abb_horizontal: not a motion the arm can make" in done.stdout


def test_export_rapid_writes_module_and_joint_table(optimised):
    from irb_drake.formats.result_file import read_plan
    from irb_drake.formats.task_file import load_task
    from irb_drake.robot.kinematics import tcp_ik
    _, out, task_file = optimised
    done = run_in_process("export_rapid.py", "--task", task_file, "--result", out)
    assert done.returncode == 0, done.stderr
    text = (out / "baseline.mod").read_text()
    # A procedure per baseline the arm can make; none for flat at the centre.
    prefix = "circle_r15"   # the task file's name
    assert re.findall(r"^\s*PROC (\w+)", text, re.M) == [
        f"{prefix}_same_plane_lap", f"{prefix}_same_plane", f"{prefix}_flat_least_lap",
        f"{prefix}_flat_least", "main"]
    assert "abb_horizontal: not a motion the arm can make" in done.stdout
    assert len(re.findall(r"^\s+MoveC ", text, re.M)) == 4 and text.startswith("MODULE ")
    with open(out / "optimised_joint_table.csv") as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["t_s"]) for r in rows])
    assert np.diff(t) == pytest.approx(np.full(len(t) - 1, 0.004032))
    task = load_task(str(task_file))
    plan = read_plan(out, task)
    assert t[-1] <= plan.lap_time < t[-1] + 0.004032 + 1e-9
    # Each row lies on the path: q is the IK of the circle point at its theta;
    # six axes, the wrist held at 0 as planned, each in degrees beside radians.
    for r in rows[::200]:
        theta = float(r["theta_rad"])
        p = task.path.tcp(np.array([theta]), plan.placement).p[0]
        q = np.array([float(r[f"q{j}_rad"]) for j in (1, 2, 3)])
        assert q == pytest.approx(tcp_ik(task.robot, p), abs=1e-7)
        for j in range(1, 7):
            assert float(r[f"q{j}_deg"]) == pytest.approx(np.degrees(float(r[f"q{j}_rad"])))
            assert float(r[f"q_dot{j}_deg_s"]) == pytest.approx(
                np.degrees(float(r[f"q_dot{j}_rad_s"])))
        assert [float(r[f"q{j}_rad"]) for j in (4, 5, 6)] == [0.0, 0.0, 0.0]


def test_simulate_without_result_exits_2(tmp_path):
    done = run_in_process("simulate.py", "--result", tmp_path / "nothing")
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "result.yaml" in lines[0] and "file not found" in lines[0]


def test_infeasible_lap_window_fails_fast_naming_the_limit(tmp_path):
    task = _task_file(tmp_path, lambda raw: raw.update(lap_time_s={"min_s": 0.5, "max_s": 0.6}))
    done = run_in_process("optimize.py", "--task", task, "--out", tmp_path / "out")
    assert done.returncode == 2
    # Failed at the screening, before any local solve.
    assert not [x for x in done.stdout.splitlines() if x.startswith("start ")]
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "lap_time_s" in lines[0] and "joint_speed" in lines[0]
    assert not (tmp_path / "out").exists()


def test_evaluate_verdict_and_coefficient_count(optimised):
    _, out, task = optimised
    result = yaml.safe_load((out / "result.yaml").read_text())
    ok = run_in_process("evaluate.py", "--task", task, *_evaluate_args(result))
    assert ok.stdout.strip().splitlines()[-1].startswith("verdict: feasible")
    assert "tolerance 1e-06" in ok.stdout
    fast = dict(result, coefficients=[2 * a for a in result["coefficients"]])
    bad = run_in_process("evaluate.py", "--task", task, *_evaluate_args(fast))
    verdict = bad.stdout.strip().splitlines()[-1]
    assert verdict.startswith("verdict: INFEASIBLE") and "lap_time by" in verdict
    short = dict(result, coefficients=result["coefficients"][:3])
    wrong = run_in_process("evaluate.py", "--task", task, *_evaluate_args(short))
    assert wrong.returncode == 2
    assert wrong.stderr.strip().splitlines() == [
        "error: --coefficients: 3 given, but the task's fourier profile has 5"]


def test_a_constant_speed_plan_saves_nothing_against_constant_speed(optimised):
    """energy_constant_speed is at the plan's own lap time: evaluating a
    constant-speed plan reports 0 % saved."""
    _, out, task = optimised
    result = yaml.safe_load((out / "result.yaml").read_text())
    constant = dict(result, coefficients=[4 * np.pi / 9.7, 0.0, 0.0, 0.0, 0.0])
    done = run_in_process("evaluate.py", "--task", task, *_evaluate_args(constant))
    assert done.returncode == 0, done.stdout + done.stderr
    from irb_drake.formats.task_file import load_task
    from irb_drake.planning.optimiser.evaluation import evaluate_plan
    from irb_drake.planning.problem.placement import Placement
    p = result["placement"]
    plan = evaluate_plan(load_task(str(task)),
                         Placement(alpha=np.radians(p["alpha_deg"]), x_c=p["x_c_m"],
                                   z_c=p["z_c_m"]), np.array(constant["coefficients"]))
    assert plan.lap_time == pytest.approx(9.7, rel=1e-9)
    assert plan.energy_constant_speed == pytest.approx(plan.energy, rel=1e-12)


@pytest.mark.parametrize("script", sorted(p.name for p in (ROOT / "scripts").glob("*.py")))
def test_every_help_is_complete(script):
    done = run_in_process(script, "--help")
    assert done.returncode == 0, done.stderr
    text = done.stdout
    description = text.split("\n\n")[1].strip()
    assert description.endswith("."), description      # a whole sentence, not cut
    options = re.findall(r"^  (-[-\w]+)(.*(?:\n {4,}.*)*)", text, re.M)
    assert options
    for name, rest in options:
        if name in ("-h",):
            continue
        assert re.search(r"\s{2,}\S", rest), f"{script}: {name} has no help text"


def test_simulate_without_html_keeps_an_earlier_recording(optimised, tmp_path):
    """simulate.py replaces only the files it writes: without --html the
    animation.html of an earlier run stays byte for byte."""
    import shutil
    _, out, task = optimised
    copy = tmp_path / "copy"
    shutil.copytree(out, copy, ignore=shutil.ignore_patterns("execution"))
    (copy / "execution").mkdir()
    (copy / "execution" / ".irb_drake").write_text("an earlier run's folder\n")
    (copy / "execution" / "animation.html").write_text("<html>earlier recording</html>")
    done = run_in_process("simulate.py", "--task", task, "--result", copy)
    assert done.returncode == 0, done.stderr
    assert (copy / "execution" / "animation.html").read_text() == \
        "<html>earlier recording</html>"
    assert (copy / "execution" / "execution.yaml").is_file()


def test_a_failed_start_prints_its_reason_not_an_energy():
    from irb_drake.planning.optimiser.search import Progress, Stage
    from irb_drake.planning.optimiser.solver import LocalResult, SolveStatus
    from irb_drake.workflow.plans import progress_line
    failed = LocalResult(index=0, solver="snopt", status=SolveStatus.SOLVER_FAILED,
                         detail="kIterationLimit", iterations=300, evaluations=310,
                         wall_time=1.5, cost=53.2, z0=np.zeros(8), z=np.zeros(8))
    assert not failed.success
    line = progress_line(Progress(Stage.START, 1, 2, failed))
    assert "FAILED: solver_failed (kIterationLimit)" in line and " J" not in line \
        and "53.2" not in line


def test_evaluate_takes_the_in_plane_turn():
    """A rectangle turned by beta is another task; a circle turned by beta at
    constant speed is the same lap started elsewhere, so the same energy."""
    import math

    from irb_drake.formats.task_file import load_task
    from irb_drake.planning.optimiser.evaluation import evaluate_plan
    from irb_drake.planning.problem.placement import Placement
    steady = f"{4 * math.pi / 24:.12f},0,0,0,0"
    energies = {}
    for beta in ("89.6", "0"):
        done = run_in_process("evaluate.py", "--task", "rectangle_glue", "--alpha-deg", "59.4",
                              "--beta-deg", beta, "--x-c", "0.664", "--z-c", "0.583",
                              "--coefficients", steady)
        assert done.returncode in (0, 1), done.stderr
        energies[beta] = float(done.stdout.split("energy (true)")[1].split()[0])
    assert abs(energies["89.6"] - energies["0"]) > 1.0
    circle = load_task("circle_r15")
    a = np.array([4 * np.pi / 9.5, 0, 0, 0, 0])
    base = evaluate_plan(circle, Placement(alpha=0.65, x_c=0.65, z_c=0.42), a)
    turned = evaluate_plan(circle, Placement(alpha=0.65, beta=0.8, x_c=0.65, z_c=0.42), a)
    assert turned.energy == pytest.approx(base.energy, rel=1e-6)


@pytest.mark.slow
def test_time_objective_and_pareto_curve(tmp_path, circle_r15_folder):
    """optimize.py --objective time writes a faster plan than the window; pareto.py
    draws a short curve at the placement of a plan, both profile kinds."""
    out = copy_results(circle_r15_folder, tmp_path / "circle")
    timed = tmp_path / "circle_time"
    done = run_in_process("optimize.py", "--objective", "time", "--out", timed)
    assert done.returncode == 0, done.stderr
    fast = yaml.safe_load((timed / "result.yaml").read_text())
    # Toppra on the plan's joint path, printed beside it, is faster, but not by much.
    toppra = float(re.search(r"^toppra +([0-9.]+) s", done.stdout, re.M).group(1))
    assert toppra <= fast["lap_time_s"] <= 1.05 * toppra
    assert fast["task_as_loaded"]["objective"] == "time"
    assert fast["lap_time_s"] < 9.0 and "lap_time" not in fast["max_violation"]
    assert fast["solver"]["starts"][0]["cost_unit"] == "s"
    # The shortest lap with a 16-knot spline instead of the task's five cosines.
    done = run_in_process("optimize.py", "--objective", "time", "--profile", "spline:16",
                          "--out", tmp_path / "spline_time")
    assert done.returncode == 0, done.stderr
    free_form = yaml.safe_load((tmp_path / "spline_time" / "result.yaml").read_text())
    assert free_form["task_as_loaded"]["profile"] == {"kind": "spline", "order": 16}
    assert len(free_form["coefficients"]) == 16
    assert free_form["grids"]["search"] >= 40
    assert free_form["lap_time_s"] < fast["lap_time_s"]
    bad = run_in_process("optimize.py", "--profile", "spline:3", "--out", tmp_path / "never")
    assert bad.returncode == 2 and "order >= 4" in bad.stderr and not (tmp_path / "never").exists()
    done = run_in_process("pareto.py", "--result", out, "--lap-times", "7:9:2", "--placement",
                          "fixed", "--spline-order", "8", "--time-spline-order", "8")
    assert done.returncode == 0, done.stdout + done.stderr
    table = yaml.safe_load((out / "pareto.yaml").read_text())
    fastest = table["time_optimal_s"]
    # Neither planned profile beats Toppra beyond its grid; the spline not slower than Fourier
    # by more than the 8 knots' coarseness.
    assert fastest["fourier (5)"] >= fastest["toppra"] * (1 - 2e-4)
    assert fastest["spline (8)"] >= fastest["toppra"] * (1 - 2e-4)
    assert [c["profile"]["kind"] for c in table["curves"]] == ["fourier", "spline"]
    for curve in table["curves"]:
        assert [p["lap_time_s"] for p in curve["points"]] == [7.0, 9.0]
        assert all(p["feasible"] for p in curve["points"])
        # Energy per lap falls from 7 s to 9 s at the plan's placement.
        assert curve["points"][1]["energy_J"] < curve["points"][0]["energy_J"]
        for p in curve["points"]:
            assert p["mean_power_W"] == pytest.approx(p["energy_J"] / p["lap_time_s"])
    assert (out / "pareto.png").is_file() and (out / "result.yaml").is_file()
