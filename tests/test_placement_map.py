"""Placement maps: each cell against an independent evaluation of the same
placement, the reasons a cell is masked, warm starts that change nothing,
and the script's files and bad input."""

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from irb_drake.planning.optimiser.evaluation import GridPlants, evaluate_plan, sample_plan
from irb_drake.planning.optimiser.program import FEASIBILITY_TOLERANCE
from irb_drake.planning.problem.constraints import check_trajectory
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.task import LapWindow, fixed_at
from irb_drake.planning.studies.placement_map import (
    REASON_ORDER,
    UNREACHABLE,
    MapProfile,
    _constant_cell,
    map_row,
    optimised_cell,
)
from irb_drake.robot.kinematics import UnreachableError

from conftest import copy_results, run_in_process

ROOT = Path(__file__).resolve().parent.parent
ALPHA = np.radians(38.0)


@pytest.fixture(scope="module")
def plants(task):
    return GridPlants.for_task(task, search=False)


@pytest.fixture(scope="module")
def optimum(circle_r15_plan):
    return circle_r15_plan


def test_constant_cell_energy_equals_a_finer_independent_grid(task, plants, grid_dynamics):
    """The cell's energy (on the 600-point dense check grid) equals the same lap
    on a 3001-point grid within 2e-5: |tau q_dot| has kinks where a joint
    reverses, so the trapezoid converges only at second order there."""
    placement = Placement(alpha=ALPHA, x_c=0.7, z_c=0.3)
    cell = _constant_cell(task, plants, placement, 10.0)
    assert cell.feasible
    fine = sample_plan(task, placement, task.profile.constant(10.0), 3001, grid_dynamics)
    assert cell.energy == pytest.approx(fine.energy(task.power), rel=2e-5)
    assert cell.lap_time == pytest.approx(10.0, rel=1e-12)


def test_optimised_cell_at_the_free_optimum_is_the_plan(task, plants, optimum):
    """Holding the placement at the free optimum, the cell's profile reaches
    the plan's energy (the plan's own refinement, from a constant start)."""
    cell = optimised_cell(task, plants, optimum.placement, None)
    assert cell.feasible
    assert cell.energy == pytest.approx(optimum.energy, rel=2e-4)


def test_optimised_cell_is_feasible_and_no_worse_than_its_constant_start(task, plants):
    """The cell's profile, checked afresh by evaluate_plan, keeps every limit,
    and its penalised energy (what the optimiser minimises) is below that of
    the feasible constant-speed lap it started from."""
    placement = Placement(alpha=ALPHA, x_c=0.75, z_c=0.35)
    cell = optimised_cell(task, plants, placement, None)
    assert cell.feasible
    held = fixed_at(task, placement)
    again = evaluate_plan(held, placement, cell.coefficients)
    assert again.feasible
    start = evaluate_plan(held, placement, task.profile.constant(task.lap_window.max))
    assert start.feasible
    assert again.energy_penalised < start.energy_penalised
    assert task.lap_window.min - 1e-9 <= cell.lap_time <= task.lap_window.max + 1e-9


def test_masked_cells_name_the_limit_an_independent_check_finds(task, plants):
    far = Placement(alpha=ALPHA, x_c=1.4, z_c=1.4)
    assert optimised_cell(task, plants, far, None).reasons == (UNREACHABLE,)
    # Close to the base, tilted: the dense check of a constant lap says which
    # limits break; the geometric ones come first, whatever the profile.
    near = Placement(alpha=ALPHA, x_c=0.4, z_c=0.33)
    cell = optimised_cell(task, plants, near, None)
    held = fixed_at(task, near)
    checks = evaluate_plan(held, near, task.profile.constant(task.lap_window.max)).checks
    broken = {n for n, c in checks.items() if c.max_violation > FEASIBILITY_TOLERANCE}
    assert not cell.feasible and set(cell.reasons) <= broken
    assert cell.reason == next(r for r in REASON_ORDER if r in broken)
    assert cell.reason == "joint_range"


def test_constant_map_masks_what_constant_speed_breaks(task, plants, grid_dynamics):
    """Constant speed at 9 s: a cell is masked exactly when the dense check of
    that lap, computed here, breaks a limit."""
    placements = [Placement(alpha=ALPHA, x_c=x, z_c=0.3) for x in np.linspace(0.45, 0.95, 6)]
    cells = map_row(task, MapProfile.CONSTANT, 9.0, placements)
    held_checks = []
    for p in placements:
        held = dataclasses.replace(fixed_at(task, p), lap_window=LapWindow.at(9.0))
        try:
            lap = sample_plan(held, p, task.profile.constant(9.0), 600, grid_dynamics,
                              collision=plants.collision)
        except UnreachableError:
            held_checks.append({UNREACHABLE})
            continue
        held_checks.append({n for n, c in check_trajectory(held, lap).items()
                            if c.max_violation > FEASIBILITY_TOLERANCE})
    assert [set(c.reasons) for c in cells] == held_checks
    assert any(c.feasible for c in cells) and any(not c.feasible for c in cells)


def test_warm_started_row_equals_cold_cells(task, plants):
    """A row walks its cells, each started from its neighbour's profile; every
    cell reaches the energy of a cold start at the same placement."""
    placements = [Placement(alpha=ALPHA, x_c=x, z_c=0.4) for x in (0.66, 0.68, 0.70, 0.72)]
    row = map_row(task, MapProfile.OPTIMISED, None, placements)
    for cell, p in zip(row, placements):
        cold = optimised_cell(task, plants, p, None)
        assert cell.feasible and cold.feasible
        assert cell.energy == pytest.approx(cold.energy, rel=2e-4)


def _run(*args):
    return subprocess.run([sys.executable, str(ROOT / "scripts" / "placement_map.py"),
                           *map(str, args)], capture_output=True, text=True, timeout=600)


@pytest.mark.slow
def test_placement_map_script_writes_map_and_rejects_bad_input(tmp_path, circle_r15_folder):
    result = copy_results(circle_r15_folder, tmp_path / "circle")
    free = yaml.safe_load((result / "result.yaml").read_text())
    done = _run("--result", result, "--x-c", "0.55:0.75:3", "--z-c", "0.3:0.5:3",
                "--profile", "constant", "--alpha-z-map", "3", "--jobs", "2")
    assert done.returncode == 0, done.stdout + done.stderr
    out = result / "map_constant"
    table = yaml.safe_load((out / "map.yaml").read_text())
    assert (out / "map.png").is_file()
    assert table["grid"]["x_c_m"] == pytest.approx([0.55, 0.65, 0.75])
    assert table["grid"]["alpha_deg"] == pytest.approx([0.0, free["placement"]["alpha_deg"]])
    assert table["constant_lap_time_s"] == pytest.approx(free["lap_time_s"])
    energy = np.array(table["energy_J"], dtype=float)     # None -> nan
    laps = np.array(table["lap_time_s"], dtype=float)
    reasons = np.array(table["reason"])
    assert energy.shape == reasons.shape == laps.shape == (2, 3, 3)
    assert np.array_equal(np.isnan(energy), reasons != "")
    assert laps[~np.isnan(laps)] == pytest.approx(free["lap_time_s"])
    assert set(reasons[reasons != ""]) <= set(REASON_ORDER)
    best = table["best_cell"]
    assert best["energy_J"] == pytest.approx(np.nanmin(energy))
    # Constant speed at the plan's lap time cannot beat the plan's free optimum.
    assert best["energy_J"] >= free["energy_J"]
    assert table["alpha_z_map"]["x_c_m"] == pytest.approx(best["x_c_m"])
    assert len(table["alpha_z_map"]["grid"]["alpha_deg"]) == 3
    before = (out / "map.yaml").read_bytes()
    for args, message in ((("--x-c", "0.2:3.0:5"), "--x-c: 0.2 to 3 m leaves"),
                          (("--x-c", "0.5:0.4:5"), "need A < B"),
                          (("--lap-time", "8"), "--lap-time: only for --profile constant"),
                          (("--alpha-deg", "95"), "--alpha-deg: 95 to 95 deg leaves")):
        full = {"--x-c": "0.55:0.75:3", "--z-c": "0.3:0.5:3",
                **dict(zip(args[::2], args[1::2]))}
        bad = run_in_process("placement_map.py", "--result", result,
                             *[x for kv in full.items() for x in kv])
        assert bad.returncode == 2, bad.stdout + bad.stderr
        assert message in bad.stderr and "Traceback" not in bad.stderr
        # One error line (argparse's usage lines before it are not errors).
        assert len([line for line in bad.stderr.splitlines() if "error" in line]) == 1
    assert (out / "map.yaml").read_bytes() == before
