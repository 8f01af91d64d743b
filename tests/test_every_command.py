"""The README's tour, run as it stands, on every arm of planning/problem/arm.py's
ARMS: each command of it ends as the README says, writes what the README's
table says it writes, and what it writes holds (the plan no dearer than
constant speed at its own placement, its execution what it planned, the
RAPID module parsed, the map's masks the known reasons, ...)."""

import contextlib
import io
import re
import shlex
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from rapid_grammar import parse

from irb_drake.commands import main
from irb_drake.formats.task_file import load_task
from irb_drake.planning.problem.arm import ARMS, DEFAULT_ARM
from irb_drake.planning.studies.placement_map import REASON_ORDER

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()
TOUR_BLOCK = README.split("## A tour", 1)[1].split("```", 2)[1]
TOUR = [shlex.split(line)[1:] for line in TOUR_BLOCK.splitlines() if line.startswith("irb-drake ")]
# What each command writes into the task's results folder (the README's table).
WRITES = {"optimize": ["result.yaml", "trajectory.csv", "path_3d.png", "joints.png", "torque.png",
                       "power.png"],
          "simulate": ["execution/execution.yaml", "execution/execution.png"],
          "compare": ["comparison.yaml", "comparison.png"],
          "export-rapid": ["baseline.mod", "optimised_joint_table.csv"],
          "robustness": ["robustness/robustness.yaml", "robustness/samples.csv"],
          "pareto": ["pareto.yaml", "pareto.png"],
          "placement-map": ["map_optimised/map.yaml", "map_optimised/map.png"]}
# circle_r15 as shipped, in the six-axis cell.
ARM6_TASK = ("name: circle_r15_arm6\npath: {kind: circle, radius_mm: 150.0}\n"
             "lap_time_s: {min_s: 9.0, max_s: 10.0}\n"
             "solver: {starts: 1, grid_points: 30, refine_grid_points: 60}\nmodel: arm6\n")


def _run(argv: list[str]) -> tuple[int, str, str]:
    out, err, saved = io.StringIO(), io.StringIO(), sys.argv
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(argv)
    except SystemExit as done:
        code = done.code
    finally:
        sys.argv = saved
        from irb_drake.output import files
        files._PUT_IN_PLACE.clear()
        files.release_claims()
    return code, out.getvalue(), err.getvalue()


def test_the_tour_is_every_command_that_plans_executes_or_reports():
    """The README's tour names every command but the identification
    commands (their own logs and robot file: test_friction_identification.py,
    test_identification_commands.py) and the work cycle's (its own cycle file:
    test_cycle.py)."""
    from irb_drake.commands import COMMANDS
    assert {argv[0] for argv in TOUR} == set(COMMANDS) - {
        "friction-experiment", "identify-friction", "excitation", "identify-dynamics", "cycle"}


@pytest.mark.slow
@pytest.mark.parametrize("arm", list(ARMS))
def test_the_readme_tour_runs_on_every_arm(arm, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    if arm == DEFAULT_ARM:
        name, extra = "circle_r15", []
    else:
        assert arm == "arm6", "a new arm: give it its task here"
        (tmp_path / "task.yaml").write_text(ARM6_TASK)
        name, extra = "circle_r15_arm6", ["--task", str(tmp_path / "task.yaml")]
    results = tmp_path / "results" / name
    task = load_task(extra[-1] if extra else name)
    for argv in TOUR:
        command = argv[0]
        if command in ("evaluate", "placement-map") and arm != DEFAULT_ARM:
            # The README's values are the planning3 plan's: the arm's own plan's instead.
            plan = yaml.safe_load((results / "result.yaml").read_text())
            p = plan["placement"]
            argv = (["evaluate", "--alpha-deg", str(p["alpha_deg"]), "--x-c", str(p["x_c_m"]),
                     "--z-c", str(p["z_c_m"]), "--coefficients",
                     ",".join(str(a) for a in plan["coefficients"])]
                    if command == "evaluate" else
                    ["placement-map", "--alpha-deg", str(p["alpha_deg"]),
                     f"--x-c={p['x_c_m'] - 0.1}:{p['x_c_m'] + 0.1}:3",
                     f"--z-c={p['z_c_m'] - 0.1}:{p['z_c_m'] + 0.1}:3"])
        code, out, err = _run(argv + extra)
        assert code == 0, (command, out[-2000:], err)
        for file in WRITES.get(command, []):
            assert (results / file).is_file(), (command, file)
        if command == "evaluate":
            assert "verdict: feasible" in out
    plan = yaml.safe_load((results / "result.yaml").read_text())
    assert plan["feasible"] and plan["task_as_loaded"]["model"] == arm
    compared = yaml.safe_load((results / "comparison.yaml").read_text())["motions"]
    optimised, same = compared["optimised"], compared["abb_same_plane"]
    # Never dearer than constant speed at its own placement; executed as planned.
    assert optimised["planned"]["energy_J"] <= same["planned"]["energy_J"] + 1e-9
    assert optimised["executed"]["energy_J"] == pytest.approx(
        optimised["planned"]["energy_J"], rel=0.01)
    module = parse((results / "baseline.mod").read_text())
    assert any(re.fullmatch(r"\w+_same_plane_lap", p) for p in module.procedures)
    table = np.loadtxt(results / "optimised_joint_table.csv", delimiter=",", skiprows=1)
    moving = np.ptp(table[:, 2:8], axis=0) > 1e-6   # q1..q6 [deg]
    assert list(moving) == [j < task.joints for j in range(6)]
    assert (tmp_path / "results" / "paths" / "paths.png").is_file()
    masked = yaml.safe_load((results / "map_optimised" / "map.yaml").read_text())["masked"]
    assert set(masked) <= set(REASON_ORDER)
    # Toppra on the arm's own plant is no slower than the planner's time-optimal laps.
    fastest = yaml.safe_load((results / "pareto.yaml").read_text())["time_optimal_s"]
    assert fastest["toppra"] <= min(v for k, v in fastest.items() if k != "toppra") * 1.001
