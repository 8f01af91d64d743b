"""Honest savings: baselines judged by the arm's physical limits, the flat
baseline the arm can make, no plan beaten by constant speed, the waterfall
and the yearly figures by hand."""

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from irb_drake.execution.comparison import waterfall, yearly
from irb_drake.execution.motions import (
    FLAT_LEAST_ENERGY,
    HORIZONTAL,
    OPTIMISED,
    PROFILE_AT_BASELINE,
    SAME_PLANE,
    assess_baseline,
    horizontal,
)
from irb_drake.formats.settings_files import load_execution
from irb_drake.formats.task_file import load_task, shipped_tasks
from irb_drake.planning.optimiser.evaluation import (
    Delivered,
    GridPlants,
    dense_trajectory,
    evaluate_plan,
    sample_plan,
)
from irb_drake.planning.optimiser.search import plan
from irb_drake.planning.optimiser.sweep import Backend, Sweeper
from irb_drake.planning.problem.constraints import PHYSICAL, check_trajectory
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.problem.task import OptimiserFriction
from irb_drake.robot.kinematics import tcp_ik
from irb_drake.workflow.baselines import least_energy_flat

# circle_r15's optimum, as the search finds it (alpha 37.776 deg).
OPTIMUM = Placement(alpha=np.radians(37.776), x_c=0.6286, z_c=0.4343)
LAP_TIME = 10.0


@pytest.fixture(scope="module")
def plants(task):
    return GridPlants.for_task(task, search=False)


@pytest.fixture(scope="module")
def flat_at_centre(task, plants):
    return assess_baseline(task, plants, HORIZONTAL, horizontal(OPTIMUM), LAP_TIME, "")


def test_flat_at_the_optimum_centre_is_no_motion_the_arm_can_make(task, flat_at_centre):
    """Lying flat around circle_r15's optimum centre the arm leaves joint 3's
    range and the reach limit; joint 1's acceleration over the planner's
    smoothing bound is information, not a reason."""
    b = flat_at_centre
    assert not b.feasible
    assert set(b.broken) == {"joint_range", "reach"}
    assert "joint_acceleration" in b.information
    # Independently: q3 of the closed-form IK of every point of the flat circle.
    theta = np.linspace(0, 2 * np.pi, 721)
    points = task.path.tcp(theta, horizontal(OPTIMUM)).p
    q3 = max(tcp_ik(task.robot, p)[2] for p in points)
    over = q3 - task.robot.q_upper[2]
    assert np.degrees(over) == pytest.approx(6.9, abs=0.1)
    assert b.broken["joint_range"].max_violation == pytest.approx(over, abs=1e-4)
    # The shoulder (joint 2's axis) turned with joint 1 towards each point.
    q1 = np.arctan2(points[:, 1], points[:, 0])
    a1, d1 = task.robot.dh_a[0], task.robot.dh_d[0]
    shoulder = np.column_stack([a1 * np.cos(q1), a1 * np.sin(q1), np.full_like(q1, d1)])
    distance = np.linalg.norm(points - shoulder, axis=1)
    assert (task.arm.reach_min - distance.min()) * 1e3 == pytest.approx(12.3, abs=0.1)
    assert b.broken["reach"].max_violation == pytest.approx(task.arm.reach_min - distance.min(),
                                                            abs=1e-5)


def _plan_job(name: str):
    """A sweep job: the shipped task ``name`` and its plan."""
    task = load_task(name)
    return task, plan(task)


@pytest.fixture(scope="module")
def shipped_plans(task, circle_r15_plan):
    """Every shipped task planned (circle_r15 by the session's fixture), the
    others shared out over two processes."""
    others = [n for n in shipped_tasks() if n != task.name]
    with Sweeper(Backend(jobs=2)) as sweeper:
        planned = dict(zip(others, sweeper.map(_plan_job, [(n,) for n in others])))
    return planned | {task.name: (task, circle_r15_plan)}


@pytest.mark.slow
def test_the_flat_fallback_is_a_motion_the_arm_can_make(task, plants, flat_at_centre,
                                                         shipped_plans):
    """Where flat at the centre cannot be made, the least-energy flat
    placement that can: flat, every physical limit kept by an independent
    dense check, and no dearer than constant speed at the flat optimum that
    the planner finds for circle_r15_horizontal."""
    fallback = least_energy_flat(task, plants, LAP_TIME, flat_at_centre)
    assert fallback.name == FLAT_LEAST_ENERGY and fallback.feasible
    assert (fallback.placement.alpha, fallback.placement.gamma) == (0.0, 0.0)
    steady = task.profile.constant(LAP_TIME)
    again = evaluate_plan(task, fallback.placement, steady)
    assert all(again.checks[n].max_violation <= 1e-6 for n in PHYSICAL)
    assert again.energy == pytest.approx(fallback.energy, rel=1e-9)
    flat_optimum = shipped_plans["circle_r15_horizontal"][1].placement
    assert fallback.energy <= evaluate_plan(task, flat_optimum, steady).energy * (1 + 1e-3)
    # So the flat saving of circle_r15 is what the issue measured, not 60 %.
    optimum = evaluate_plan(task, OPTIMUM, steady).energy
    assert 100 * (1 - optimum / fallback.energy) <= 35.5


@pytest.mark.parametrize("name", shipped_tasks())
def test_no_shipped_plan_is_beaten_by_constant_speed(shipped_plans, plants, name):
    """At nine lap times across the window, no constant-speed lap at the
    plan's placement that keeps every limit spends less true energy than the
    delivered plan: each lap's energy through the plant on the report grid
    (not the closed form the delivery uses), its limits on the dense grid."""
    task, delivered = shipped_plans[name]
    assert delivered.feasible
    for lap_time in np.linspace(task.lap_window.min, task.lap_window.max, 9):
        steady = task.profile.constant(lap_time)
        checks = check_trajectory(task, dense_trajectory(task, delivered.placement, steady,
                                                         plants))
        if all(c.max_violation <= 1e-6 for c in checks.values()):
            energy = sample_plan(task, delivered.placement, steady,
                                 task.solver.report_grid_points, plants.refine)
            assert delivered.energy <= float(energy.energy(task.power)) + 1e-9, (name, lap_time)


def test_the_thesis_penalised_plan_stays_an_option(task, shipped_plans):
    """optimiser_friction: penalised delivers the penalised optimum as it is;
    the default delivers no more true energy than that optimum."""
    thesis = plan(dataclasses.replace(task, optimiser_friction=OptimiserFriction.PENALISED))
    default = shipped_plans["circle_r15"][1]
    assert thesis.delivered is Delivered.PENALISED_OPTIMUM and not thesis.true_energy_rounds
    assert default.delivered is not Delivered.PENALISED_OPTIMUM
    assert default.energy < thesis.energy
    assert default.candidates[Delivered.PENALISED_OPTIMUM] == pytest.approx(thesis.energy)


def _motion(energy, lap_time):
    """An executed motion's measures, as comparison.py reads them."""
    return SimpleNamespace(planned_energy=energy, planned_lap_time=lap_time,
                           mean_energy_per_lap=energy, mean_lap_time=lap_time)


def test_the_waterfall_adds_up_by_hand():
    """80 J -> 52.4 J -> 52.2 J, all at 10 s: steps of 27.6 J (34.5 % of
    80 J) and 0.2 J (0.25 %), per second the same. With a profile step at
    the baseline's 10 s (52.3 J) and the plan at 9 s (52.2 J), the lap-time
    step saves 0.1 J a lap but costs power: 5.23 W -> 5.80 W."""
    by_name = {FLAT_LEAST_ENERGY: _motion(80.0, 10.0), SAME_PLANE: _motion(52.4, 10.0),
               OPTIMISED: _motion(52.2, 10.0)}
    fall = waterfall(by_name, "planned")
    steps = fall["steps"]
    assert [s["motion"] for s in steps] == [FLAT_LEAST_ENERGY, SAME_PLANE, OPTIMISED]
    assert steps[1]["saving_J"] == pytest.approx(27.6)
    assert steps[1]["saving_percent_per_lap"] == pytest.approx(34.5)
    assert steps[2]["saving_percent_per_lap"] == pytest.approx(0.25)
    assert fall["total"]["saving_percent_per_lap"] == pytest.approx(34.75)
    assert fall["total"]["saving_percent_per_second"] == pytest.approx(34.75)
    # A fourth step where the plan's lap time differs from the baseline's.
    by_name[PROFILE_AT_BASELINE] = _motion(52.3, 10.0)
    by_name[OPTIMISED] = _motion(52.2, 9.0)
    fall = waterfall(by_name, "planned")
    steps = fall["steps"]
    assert [s["step"] for s in steps] == ["flat baseline", "optimised placement, constant speed",
                                          "optimised profile", "optimised lap time"]
    # Per second: 8 W -> 5.24 -> 5.23 -> 5.8 W; the lap-time step costs 0.57 W.
    assert steps[3]["saving_W"] == pytest.approx(5.23 - 52.2 / 9.0)
    assert sum(s["saving_percent_per_second"] for s in steps[1:]) == pytest.approx(
        100 * (1 - (52.2 / 9.0) / 8.0))
    assert sum(s["saving_J"] for s in steps[1:]) == pytest.approx(80.0 - 52.2)


def test_yearly_figures_by_hand():
    """Own power: 5 W for 4000 h is 20 kWh, 6.10 NOK at 0.305 NOK/kWh, 14.06 kg
    CO2 at 0.703 kg/kWh. The thesis's reference: the flat baseline is the
    robot of 300 kWh a day, 33 397.50 NOK and 77 t CO2 a year."""
    settings = load_execution()
    own = yearly(settings, 5.0, 8.0)
    assert own["yearly_energy_kWh"] == pytest.approx(20.0)
    assert own["yearly_cost_NOK"] == pytest.approx(6.10)
    assert own["yearly_co2_kg"] == pytest.approx(14.06)
    thesis = dataclasses.replace(settings, economics=dataclasses.replace(
        settings.economics, basis="thesis_reference"))
    reference = yearly(thesis, 8.0, 8.0)
    assert reference["yearly_cost_NOK"] == pytest.approx(33397.5)
    assert reference["yearly_co2_kg"] == pytest.approx(77000.0)
    assert yearly(thesis, 4.0, 8.0)["yearly_cost_NOK"] == pytest.approx(33397.5 / 2)


def test_without_a_flat_baseline_the_report_says_so():
    """Where no flat placement can be made there is no waterfall, and the
    table says so rather than measuring a step against nothing."""
    from irb_drake.execution.comparison import comparison
    from irb_drake.execution.diagram import Motion
    from irb_drake.output.comparison_report import comparison_table
    placement = Placement(alpha=0.6, x_c=0.65, z_c=0.42)
    motions = [Motion(OPTIMISED, placement, 52.2, 10.0), Motion(SAME_PLANE, placement, 52.4, 10.0)]
    executions = [SimpleNamespace(name=m.name, **vars(_motion(m.planned_energy, 10.0)))
                  for m in motions]
    same = SimpleNamespace(name=SAME_PLANE, why="same", information={}, broken={},
                           feasible=True, placement=placement, lap_time=10.0)
    table = comparison(load_execution(), motions, executions, [same], {OPTIMISED: "the plan"})
    assert table["waterfall"] is None
    assert table["savings_percent"]["vs_abb_same_plane"]["planned_per_lap"] == pytest.approx(
        100 * (1 - 52.2 / 52.4))
    assert "no flat baseline the arm can make was found" in comparison_table(table)
