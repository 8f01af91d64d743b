"""Monte Carlo robustness: draws reproducible from the seed, the drawn robot
as asked, statistics the same on every backend, and the script's files."""

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from irb_drake.execution.baseline import TimeLaw
from irb_drake.execution.diagram import SimulationStalled, TimedMotion, execute
from irb_drake.execution.motions import OPTIMISED, SAME_PLANE, assess_baseline, motions
from irb_drake.execution.robustness import (
    Sample,
    draw_samples,
    monte_carlo,
    perturbed,
    run_sample,
    summary,
)
from irb_drake.formats.settings_files import load_execution, load_robustness
from irb_drake.planning.optimiser.evaluation import GridPlants, PlanRecord
from irb_drake.planning.optimiser.sweep import Backend, Sweeper
from irb_drake.planning.problem.placement import Placement
from irb_drake.robot.dynamics import Dynamics
from irb_drake.robot.kinematics import dh_frames, tcp_position
from irb_drake.robot.plant import make_robot

from conftest import REFERENCE_PLACEMENT, copy_results, run_in_process

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def planned(task, circle_r15_plan):
    optimum = circle_r15_plan
    execution = load_execution()
    record = PlanRecord(optimum.placement, optimum.coefficients, optimum.lap_time,
                        optimum.energy)
    same = assess_baseline(task, GridPlants.for_task(task, search=False), SAME_PLANE,
                           optimum.placement, optimum.lap_time, "")
    return execution, motions(task, execution, record, 1, [same])


def test_draws_repeat_from_the_seed_and_differ_across_seeds():
    settings = load_robustness()
    a, b = draw_samples(settings, 5, seed=7), draw_samples(settings, 5, seed=7)
    other = draw_samples(settings, 5, seed=8)
    for x, y in zip(a, b):
        assert np.array_equal(x.mass_scale, y.mass_scale) and x.payload == y.payload
        assert np.array_equal(x.friction_factors, y.friction_factors)
    assert not np.array_equal(a[0].mass_scale, other[0].mass_scale)
    # The spread asked for: 400 draws of the common friction factor.
    scales = np.log([s.friction_scale for s in draw_samples(settings, 400)])
    assert np.std(scales) == pytest.approx(settings.friction_scale_log_std, rel=0.15)


def test_perturbed_robot_is_the_drawn_one(model, dynamics):
    """Masses x 1.2, c.o.m. moved, payload 1.5 kg: the plant's gravity torque
    at a pose changes as the statics of the moved masses say."""
    sample = Sample(0, np.array([1.0, 1.2, 1.0]), np.zeros((3, 3)), 1.3,
                    np.ones((3, 4)), 1.5)
    robot = perturbed(model, sample)
    assert robot.links[1].mass == pytest.approx(1.2 * model.links[1].mass)
    assert robot.friction.Fc == pytest.approx(1.3 * model.friction.Fc)
    assert robot.friction.ws == pytest.approx(model.friction.ws)
    assert robot.payload_mass == pytest.approx(model.payload_mass + 1.5)
    # The payload alone (a point mass at the TCP): its gravity torque about
    # joint 3 is m g times the TCP's horizontal lever from axis 3 (closed-form
    # kinematics; axis 3 is horizontal), at two poses.
    only_payload = perturbed(model, dataclasses.replace(sample, mass_scale=np.ones(3)))
    loaded = Dynamics(make_robot(only_payload))
    for q in (np.zeros(3), np.array([0.3, -0.4, 0.5])):
        delta = loaded.gravity(q) - dynamics.gravity(q)
        axis = dh_frames(model, q)[2]              # DH frame 2: joint 3's axis is its z
        arm = tcp_position(model, q) - axis[:3, 3]
        moment = np.cross(arm, [0.0, 0.0, -1.5 * model.gravity]) @ axis[:3, 2]
        assert abs(delta[2]) == pytest.approx(abs(moment), rel=1e-6)


def test_statistics_are_the_same_on_every_backend(task, planned):
    """Three samples in this process and on two local processes: identical
    measures, so identical statistics."""
    execution, moves = planned
    samples = draw_samples(load_robustness(), 3, seed=3)
    here = monte_carlo(task, execution, moves, samples, 1, Sweeper())
    with Sweeper(Backend(jobs=2)) as sweeper:
        there = monte_carlo(task, execution, moves, samples, 1, sweeper)
    assert here == there
    assert summary(here) == summary(there)
    # Each measure is the execution of that motion on that robot.
    again = execute(task, execution, moves[1], robot_model=perturbed(task.robot, samples[2]))
    assert here[2][1].energy_per_lap == again.mean_energy_per_lap


@pytest.mark.slow
def test_robustness_script_writes_its_files(tmp_path, circle_r15_folder):
    result = copy_results(circle_r15_folder, tmp_path / "circle")
    done = subprocess.run([sys.executable, str(ROOT / "scripts" / "robustness.py"), "--result",
                           result, "--samples", "2", "--jobs", "2"], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    out = result / "robustness"
    table = yaml.safe_load((out / "robustness.yaml").read_text())
    # Flat around circle_r15's centre the arm cannot go: the least-energy
    # flat placement it can make stands in.
    assert table["samples"] == 2 and set(table["motions"]) == {
        "optimised", "abb_same_plane", "abb_horizontal_least_energy"}
    rows = np.loadtxt(out / "samples.csv", delimiter=",", skiprows=1)
    assert rows.shape[0] == 2
    header = (out / "samples.csv").read_text().splitlines()[0].split(",")
    energy = rows[:, header.index("optimised_energy_per_lap_J")]
    assert "abb_same_plane_rms_tcp_error_m" in header
    assert table["motions"]["optimised"]["energy_per_lap_J"]["mean"] == pytest.approx(
        energy.mean())
    assert (out / "robustness.png").is_file()
    bad = run_in_process("robustness.py", "--result", result, "--samples", "0")
    assert bad.returncode == 2 and "must be >= 1" in bad.stderr


def test_a_stalling_simulation_is_one_error_and_a_counted_sample(task):
    """A simulation whose error control wants steps below
    simulation.min_step_s stops with one error naming the setting, and the
    Monte Carlo counts its sample as stalled, its measures left out, the
    other motions measured as usual. Constant-speed circle_r15 laps at the
    reference placement: the smallest step a lap needs falls with its lap
    time (measured on the nominal robot: 0.5 s lap 7.7e-5 s, 10 s 2.3e-4 s,
    30 s 3.5e-4 s), so with min_step_s = 1.6e-4 s the 0.5 s lap stalls and
    the 30 s lap does not."""
    shipped = load_execution()
    execution = dataclasses.replace(shipped, simulation=dataclasses.replace(
        shipped.simulation, min_step_s=1.6e-4))
    reference = Placement(**REFERENCE_PLACEMENT)
    fast = TimedMotion("fast", reference, 0.0, 0.5, law=TimeLaw(0.5, 1))
    robot = draw_samples(load_robustness(), 7)[6]
    with pytest.raises(SimulationStalled, match="simulation.min_step_s = 0.00016 s"):
        execute(task, execution, fast, robot_model=perturbed(task.robot, robot))
    assert execute(task, shipped, fast, robot_model=perturbed(task.robot, robot)).lap_times[0] \
        == pytest.approx(0.5, rel=0.01)
    # A slow constant-speed lap stands in for the plan.
    plan = TimedMotion(OPTIMISED, reference, 0.0, 30.0, law=TimeLaw(30.0, 1))
    measures = run_sample(task, execution, [plan, fast], robot, 1)
    assert [m.stalled for m in measures] == [False, True]
    assert np.isfinite(measures[0].energy_per_lap) and np.isnan(measures[1].energy_per_lap)
    stats = summary([measures])
    assert stats["motions"]["fast"]["stalled"] == 1
    assert stats["motions"]["fast"]["energy_per_lap_J"]["count"] == 0
    assert stats["motions"][OPTIMISED]["stalled"] == 0
    assert stats["savings_percent"]["vs_fast_energy_per_lap"][
        "count"] == 0
